//! Forward kinematics: world frames of every joint from a pose.

use super::joint::JointId;
use super::joint_angles::JointAngles;
use super::Skeleton;
use glam::{DQuat, DVec3};

/// A joint's world frame after its own DOF rotations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The joint's position, metres, world coordinates.
    pub position_m: DVec3,
    /// The joint's orientation: local → world. Its +Y is the child bone.
    pub rotation: DQuat,
}

impl Frame {
    /// A point given in this frame, in world coordinates.
    pub fn point(&self, local_m: DVec3) -> DVec3 {
        self.position_m + self.rotation * local_m
    }
}

/// The world frames of every joint for one pose.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frames {
    frames: Vec<Frame>,
    bone_lengths_m: Vec<f64>,
}

impl Frames {
    /// The frame of one joint.
    pub fn joint(&self, id: JointId) -> &Frame {
        &self.frames[id.0]
    }

    /// All frames, in the skeleton's joint order.
    pub fn all(&self) -> &[Frame] {
        &self.frames
    }

    /// The world position of the tip of `joint`'s child bone: the end
    /// effector E when `joint` is the chain's last joint.
    pub fn tip(&self, joint: JointId) -> DVec3 {
        let f = &self.frames[joint.0];
        f.point(DVec3::Y * self.bone_lengths_m[joint.0])
    }
}

impl Skeleton {
    /// World frames of every joint for the joint angles `angles` (used as
    /// given; see [`JointAngles::check`] for limits).
    ///
    /// ```
    /// let config = armctl::config::ArmConfig::load("config/arm.toml".as_ref())?;
    /// let sk = &config.skeleton;
    /// let mut angles = sk.home_angles();
    /// let elbow = sk.find_dof("elbow_flex").ok_or("no elbow")?;
    /// angles.set(elbow, 30f64.to_radians());
    /// let frames = sk.forward(&angles);
    /// let hand = frames.tip(config.ik.effector);
    /// assert!(hand.is_finite());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Panics
    ///
    /// If `angles` has fewer angles than the skeleton has DOFs (those of
    /// another skeleton).
    pub fn forward(&self, angles: &JointAngles) -> Frames {
        let mut frames = Frames::default();
        self.forward_into(angles, &mut frames);
        frames
    }

    /// [`Skeleton::forward`] into `out`, reusing its buffers: a control
    /// cycle's check against the keep-out zones allocates nothing.
    ///
    /// # Panics
    ///
    /// As [`Skeleton::forward`].
    pub fn forward_into(&self, angles: &JointAngles, out: &mut Frames) {
        let rad = angles.angles_rad();
        let frames = &mut out.frames;
        frames.clear();
        for joint in self.joints() {
            let (origin, parent_rot) = match joint.parent {
                Some(p) => (frames[p.0].position_m, frames[p.0].rotation),
                None => (DVec3::ZERO, DQuat::IDENTITY),
            };
            let mut rotation = parent_rot * joint.rest;
            for (dof, &angle) in self.dofs()[joint.dofs.clone()]
                .iter()
                .zip(&rad[joint.dofs.clone()])
            {
                rotation *= dof.axis.rotation(angle);
            }
            frames.push(Frame {
                position_m: origin + parent_rot * joint.offset_m,
                rotation: rotation.normalize(),
            });
        }
        out.bone_lengths_m.clear();
        out.bone_lengths_m
            .extend(self.bones().iter().map(|b| b.length_m));
    }
}
