//! Joint angles: one angle per DOF (a pose in joint space; a "pose"
//! elsewhere in the crate is the tool's position and orientation).

use super::joint::DofId;
use super::Skeleton;

/// One angle per DOF of a skeleton, radians, indexed by [`DofId`].
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct JointAngles {
    angles_rad: Vec<f64>,
}

/// Joint angles that do not fit their skeleton.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum JointAnglesError {
    /// The pose has the wrong number of angles.
    #[error("the pose has {got} angles but the skeleton has {expected} DOFs")]
    WrongLength {
        /// DOFs in the skeleton.
        expected: usize,
        /// Angles in the pose.
        got: usize,
    },
    /// An angle is NaN or infinite.
    #[error("DOF `{dof}`: angle {angle_deg}° is not finite")]
    NotFinite {
        /// DOF name.
        dof: String,
        /// The angle, degrees.
        angle_deg: f64,
    },
    /// An angle lies outside its DOF's limits.
    #[error("DOF `{dof}`: {angle_deg:.3}° is outside its limits [{min_deg}, {max_deg}]")]
    OutOfLimits {
        /// DOF name.
        dof: String,
        /// The angle, degrees.
        angle_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
    },
}

impl JointAngles {
    /// A pose from its angles, radians, in DOF order.
    pub fn from_angles(angles_rad: Vec<f64>) -> JointAngles {
        JointAngles { angles_rad }
    }

    /// All angles, radians, in DOF order.
    pub fn angles_rad(&self) -> &[f64] {
        &self.angles_rad
    }

    /// One angle, radians.
    pub fn get(&self, dof: DofId) -> f64 {
        self.angles_rad[dof.0]
    }

    /// Sets one angle, radians.
    pub fn set(&mut self, dof: DofId, angle_rad: f64) {
        self.angles_rad[dof.0] = angle_rad;
    }

    /// Checks that the pose fits `skeleton`: one finite angle per DOF, each
    /// within its limits.
    pub fn check(&self, skeleton: &Skeleton) -> Result<(), JointAnglesError> {
        let dofs = skeleton.dofs();
        if dofs.len() != self.angles_rad.len() {
            return Err(JointAnglesError::WrongLength {
                expected: dofs.len(),
                got: self.angles_rad.len(),
            });
        }
        for (dof, &a) in dofs.iter().zip(&self.angles_rad) {
            if !a.is_finite() {
                return Err(JointAnglesError::NotFinite {
                    dof: dof.name.clone(),
                    angle_deg: a.to_degrees(),
                });
            }
            if !dof.limits.contains(a) {
                return Err(JointAnglesError::OutOfLimits {
                    dof: dof.name.clone(),
                    angle_deg: a.to_degrees(),
                    min_deg: dof.limits.min_rad.to_degrees(),
                    max_deg: dof.limits.max_rad.to_degrees(),
                });
            }
        }
        Ok(())
    }

    /// The largest absolute angle difference to `other`, radians.
    pub fn max_difference_rad(&self, other: &JointAngles) -> f64 {
        self.angles_rad
            .iter()
            .zip(&other.angles_rad)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }
}
