//! The kinematic chain an IK solve works on: the path from the end effector
//! up to the skeleton's root, with what the solvers need of each joint copied
//! out of the skeleton so that the hot loop touches only this.

use crate::skeleton::{Axis, DofId, Frames, JointId, Limits, Skeleton, Tool};
use glam::{DQuat, DVec3};
use std::ops::Range;

/// A joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ChainJoint {
    pub(crate) id: JointId,
    /// Position in the parent joint's frame (world for the root), metres.
    pub(crate) offset_m: DVec3,
    pub(crate) rest: DQuat,
    pub(crate) bone_length_m: f64,
    /// Its DOFs, as indices into [`Chain::dofs`], in product order.
    pub(crate) dofs: Range<usize>,
    /// The orientation vector O, local frame.
    pub(crate) orientation: DVec3,
    /// Whether any of its DOFs may move.
    pub(crate) movable: bool,
}

/// A DOF of the chain.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ChainDof {
    pub(crate) id: DofId,
    pub(crate) axis: Axis,
    pub(crate) limits: Limits,
    pub(crate) movable: bool,
    /// Index of its joint in [`Chain::joints`].
    pub(crate) joint: usize,
}

/// Why a chain could not be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// No DOF between the effector and the root may move.
    #[error("no DOF between `{effector}` and the root may move, so the IK has nothing to turn")]
    NothingToMove {
        /// The effector joint's name.
        effector: String,
    },
    /// The pointing axis is not a usable direction.
    #[error("the pointing axis {0:?} must be finite and non-zero")]
    BadPointer([f64; 3]),
    /// The tool point is not a finite point.
    #[error("the tool point {0:?} must be finite")]
    BadTool([f64; 3]),
}

/// The chain from an effector joint to the root, ready for the solvers.
///
/// Index 0 is J0, the joint nearest the end (its child bone's tip is the end
/// effector E); the last index is the skeleton's root.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    effector: JointId,
    pub(crate) joints: Vec<ChainJoint>,
    pub(crate) dofs: Vec<ChainDof>,
    /// The aim goal's pointing axis in J0's frame (unit).
    pub(crate) pointer_local: DVec3,
    /// The tool point E in J0's frame.
    pub(crate) tool_local: DVec3,
    /// The tool frame's rotation in J0's frame.
    pub(crate) tool_rotation: DQuat,
    /// For each chain joint J, the paper's Len: the summed lengths from J to E.
    pub(crate) len_to_effector_m: Vec<f64>,
    /// For each chain joint, how many movable DOFs lie in joints 0..=it.
    pub(crate) movable_upto: Vec<usize>,
    /// The highest chain index with a movable DOF.
    pub(crate) top: usize,
    /// Limits of every skeleton DOF, to clamp start poses.
    pub(crate) all_limits: Vec<Limits>,
    dof_names: Vec<String>,
    joint_names: Vec<String>,
}

impl Chain {
    /// The chain from `effector`, whose `tool` point is E, to the root.
    /// Which DOFs move is each DOF's `movable` flag; `pointer_local` is the
    /// aim goal's pointing axis in the effector joint's frame (+Y, the last
    /// bone, is the usual choice).
    pub fn new(
        skeleton: &Skeleton,
        effector: JointId,
        tool: &Tool,
        pointer_local: DVec3,
    ) -> Result<Chain, ChainError> {
        let tool_local = tool.point_m;
        if !tool_local.is_finite() {
            return Err(ChainError::BadTool(tool_local.to_array()));
        }
        let pointer_local = pointer_local
            .try_normalize()
            .filter(|p| p.is_finite())
            .ok_or(ChainError::BadPointer(pointer_local.to_array()))?;
        let path = skeleton.path_to_root(effector);
        let mut joints = Vec::with_capacity(path.len());
        let mut dofs = Vec::new();
        for (ci, &jid) in path.iter().enumerate() {
            let joint = skeleton.joint(jid);
            let first = dofs.len();
            for (k, dof) in skeleton.dofs_of(jid).iter().enumerate() {
                dofs.push(ChainDof {
                    id: DofId(joint.dofs.start + k),
                    axis: dof.axis,
                    limits: dof.limits,
                    movable: dof.movable,
                    joint: ci,
                });
            }
            let movable = dofs[first..].iter().any(|d| d.movable);
            joints.push(ChainJoint {
                id: jid,
                offset_m: joint.offset_m,
                rest: joint.rest,
                bone_length_m: skeleton.bone(jid).length_m,
                dofs: first..dofs.len(),
                orientation: joint.orientation,
                movable,
            });
        }
        let top =
            joints
                .iter()
                .rposition(|j| j.movable)
                .ok_or_else(|| ChainError::NothingToMove {
                    effector: skeleton.joint(effector).name.clone(),
                })?;
        // Len(J0) is the distance from J0 to the tool point (its bone, for
        // the paper's effector); each step up adds the rigid distance from
        // the parent joint to the child joint (the child's offset): the true
        // distances along the chain, however the joints are placed.
        let mut len = Vec::with_capacity(joints.len());
        let mut acc = tool_local.length();
        len.push(acc);
        for i in 1..joints.len() {
            acc += joints[i - 1].offset_m.length();
            len.push(acc);
        }
        let mut movable_upto = Vec::with_capacity(joints.len());
        let mut count = 0;
        for j in &joints {
            count += dofs[j.dofs.clone()].iter().filter(|d| d.movable).count();
            movable_upto.push(count);
        }
        Ok(Chain {
            effector,
            joints,
            dofs,
            pointer_local,
            tool_local,
            tool_rotation: tool.rotation,
            len_to_effector_m: len,
            movable_upto,
            top,
            all_limits: skeleton.dofs().iter().map(|d| d.limits).collect(),
            dof_names: skeleton.dofs().iter().map(|d| d.name.clone()).collect(),
            joint_names: skeleton.joints().iter().map(|j| j.name.clone()).collect(),
        })
    }

    /// The effector joint (J0).
    pub fn effector(&self) -> JointId {
        self.effector
    }

    /// The tool point E among `frames` (of a pose of the chain's skeleton).
    pub fn effector_m(&self, frames: &Frames) -> DVec3 {
        frames.joint(self.effector).point(self.tool_local)
    }

    /// The chain's joints from J0 up to the root.
    pub fn joint_ids(&self) -> Vec<JointId> {
        self.joints.iter().map(|j| j.id).collect()
    }

    /// The highest joint of the chain that has a movable DOF: the last
    /// `JTmpRoot` the improved solver can escalate to.
    pub fn top_joint(&self) -> JointId {
        self.joints[self.top].id
    }

    /// The summed length from the top movable joint to E, metres: how far the
    /// effector can be from that joint.
    pub fn reach_m(&self) -> f64 {
        self.len_to_effector_m[self.top]
    }

    /// The summed length from a chain joint to E (the paper's Len), metres.
    pub fn len_to_effector_m(&self, joint: JointId) -> Option<f64> {
        self.joints
            .iter()
            .position(|j| j.id == joint)
            .map(|i| self.len_to_effector_m[i])
    }

    /// The DOFs of the chain that the IK may move.
    pub fn movable_dofs(&self) -> Vec<DofId> {
        self.dofs
            .iter()
            .filter(|d| d.movable)
            .map(|d| d.id)
            .collect()
    }

    /// How many DOFs the whole skeleton has (the length of a pose).
    pub fn skeleton_dof_count(&self) -> usize {
        self.all_limits.len()
    }

    /// A skeleton DOF's name.
    pub fn dof_name(&self, id: DofId) -> &str {
        &self.dof_names[id.0]
    }

    /// A skeleton joint's name.
    pub fn joint_name(&self, id: JointId) -> &str {
        &self.joint_names[id.0]
    }

    /// The chain index of the next joint above `i` that can move.
    pub(crate) fn next_movable_above(&self, i: usize) -> Option<usize> {
        (i + 1..=self.top).find(|&k| self.joints[k].movable)
    }
}
