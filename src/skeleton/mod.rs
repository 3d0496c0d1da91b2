//! The skeleton model: a tree of joints and rigid bones.
//!
//! As in the paper, joints and bones alternate: every joint has exactly one
//! child bone, and a bone may carry several child joints (a hip carries both
//! thighs and the waist). The root joint (`JRoot`) sits in world coordinates.
//! Because each joint owns exactly one bone, bone `i` is the child of joint
//! `i`, and a joint's parent is identified by the joint that owns its parent
//! bone.
//!
//! A joint has 1–3 rotational DOFs. Its local frame at rest has the child
//! bone along +Y (the twist axis), X and Z being the swing axes; on a
//! physical arm each DOF is one servo axis, so the joint's rotation is the
//! ordered product of its single-axis rotations.

mod axis;
mod bone;
mod fk;
mod joint;
mod joint_angles;
mod spec;
mod tool;

pub use axis::Axis;
pub use bone::Bone;
pub use fk::{Frame, Frames};
pub use joint::{Dof, DofId, Joint, JointId, JointKind, Limits};
pub use joint_angles::{JointAngles, JointAnglesError, NamedAngleError};
pub use spec::{DofSpec, JointSpec, SpecError, SpecLocation, MAX_LENGTH_M, MIN_BONE_LENGTH_M};
pub use tool::Tool;

/// A checked skeleton: joints stored parents first, DOFs grouped by joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    joints: Vec<Joint>,
    bones: Vec<Bone>,
    dofs: Vec<Dof>,
    /// For each stored joint, its index in the specs it was built from.
    spec_index: Vec<usize>,
}

impl Skeleton {
    fn new_unchecked(
        joints: Vec<Joint>,
        bones: Vec<Bone>,
        dofs: Vec<Dof>,
        spec_index: Vec<usize>,
    ) -> Skeleton {
        Skeleton {
            joints,
            bones,
            dofs,
            spec_index,
        }
    }

    /// All joints, parents before children; index with [`JointId`].
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// All bones; bone `i` is the child of joint `i`.
    pub fn bones(&self) -> &[Bone] {
        &self.bones
    }

    /// All DOFs, grouped by joint; index with [`DofId`].
    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }

    /// One joint.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.0]
    }

    /// The child bone of a joint.
    pub fn bone(&self, id: JointId) -> &Bone {
        &self.bones[id.0]
    }

    /// One DOF.
    pub fn dof(&self, id: DofId) -> &Dof {
        &self.dofs[id.0]
    }

    /// The DOFs of one joint, in product order.
    pub fn dofs_of(&self, id: JointId) -> &[Dof] {
        &self.dofs[self.joints[id.0].dofs.clone()]
    }

    /// The root joint (`JRoot`).
    pub fn root(&self) -> JointId {
        JointId(0)
    }

    /// The index in the original spec list of a stored joint.
    pub fn spec_index(&self, id: JointId) -> usize {
        self.spec_index[id.0]
    }

    /// The joint with this name.
    pub fn find_joint(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// The DOF with this name.
    pub fn find_dof(&self, name: &str) -> Option<DofId> {
        self.dofs.iter().position(|d| d.name == name).map(DofId)
    }

    /// The joints with no child joints: the ends of the tree.
    pub fn leaves(&self) -> Vec<JointId> {
        (0..self.joints.len())
            .filter(|&j| self.bones[j].children.is_empty())
            .map(JointId)
            .collect()
    }

    /// The path from `joint` up to the root, `joint` first.
    pub fn path_to_root(&self, joint: JointId) -> Vec<JointId> {
        let mut path = vec![joint];
        let mut at = joint;
        while let Some(p) = self.joints[at.0].parent {
            path.push(p);
            at = p;
        }
        path
    }

    /// The home pose: every DOF at its configured home angle.
    pub fn home_angles(&self) -> JointAngles {
        JointAngles::from_angles(self.dofs.iter().map(|d| d.home_rad).collect())
    }
}
