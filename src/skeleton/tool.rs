//! The tool: the effector's frame, fixed in its joint's frame. Its origin
//! is the tool point E the IK drives; its rotation is the hand's (or the
//! tool's) orientation, as a URDF's tip link gives it.

use super::fk::{Frame, Frames};
use super::joint::JointId;
use super::Skeleton;
use glam::{DQuat, DVec3};

/// The effector frame in its joint's frame (after the joint's DOFs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tool {
    /// The tool point, metres, in the joint's frame.
    pub point_m: DVec3,
    /// The tool frame's rotation: tool → joint frame.
    pub rotation: DQuat,
}

impl Tool {
    /// The paper's effector: the tip of `joint`'s bone, turned as the joint.
    pub fn tip_of(skeleton: &Skeleton, joint: JointId) -> Tool {
        Tool {
            point_m: DVec3::Y * skeleton.bone(joint).length_m,
            rotation: DQuat::IDENTITY,
        }
    }

    /// The tool frame in world coordinates, given its joint's world frame.
    pub fn frame_on(&self, joint: &Frame) -> Frame {
        Frame {
            position_m: joint.point(self.point_m),
            rotation: (joint.rotation * self.rotation).normalize(),
        }
    }

    /// The tool frame of `joint` among `frames`.
    pub fn frame_in(&self, frames: &Frames, joint: JointId) -> Frame {
        self.frame_on(frames.joint(joint))
    }
}
