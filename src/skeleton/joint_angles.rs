//! Joint angles: one angle per DOF (a pose in joint space; a "pose"
//! elsewhere in the crate is the tool's position and orientation).

use super::joint::DofId;
use super::Skeleton;

/// One angle per DOF of a skeleton, radians, indexed by [`DofId`].
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, PartialEq)]
pub struct JointAngles {
    angles_rad: Vec<f64>,
}

impl Clone for JointAngles {
    fn clone(&self) -> JointAngles {
        JointAngles {
            angles_rad: self.angles_rad.clone(),
        }
    }

    /// Into the buffer it has (a derived `clone_from` would allocate a new
    /// one): a control cycle keeps the pose it sent without allocating.
    fn clone_from(&mut self, source: &JointAngles) {
        self.angles_rad.clone_from(&source.angles_rad);
    }
}

/// An angle given for a DOF by its name that cannot be taken (the
/// messages are the command line's, `armctl fk elbow_flex=200`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NamedAngleError {
    /// No DOF has the name.
    #[error("no DOF is named `{}` (DOFs: {})", crate::text::quoted(.name), .known.join(", "))]
    UnknownDof {
        /// The name given.
        name: String,
        /// The skeleton's DOFs.
        known: Vec<String>,
    },
    /// The angle is NaN or infinite.
    #[error("{dof}: `{angle_deg}` is not a finite angle")]
    NotFinite {
        /// The DOF.
        dof: String,
        /// The angle, degrees.
        angle_deg: f64,
    },
    /// The angle lies outside the DOF's limits (never clamped silently).
    #[error("{dof}: {}° is outside its limits [{}, {}]°", crate::text::degrees(*.angle_deg), crate::text::degrees(*.min_deg), crate::text::degrees(*.max_deg))]
    OutOfLimits {
        /// The DOF.
        dof: String,
        /// The angle, degrees.
        angle_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
    },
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

    /// Sets the DOF of `skeleton` named `name` to `angle_rad`, checking
    /// the name, that the angle is finite and within the DOF's limits
    /// (nothing is clamped: an angle outside is an error, the pose
    /// unchanged).
    pub fn set_named(
        &mut self,
        skeleton: &Skeleton,
        name: &str,
        angle_rad: f64,
    ) -> Result<DofId, NamedAngleError> {
        let id = skeleton
            .find_dof(name)
            .ok_or_else(|| NamedAngleError::UnknownDof {
                name: name.to_string(),
                known: skeleton.dofs().iter().map(|d| d.name.clone()).collect(),
            })?;
        let angle_deg = angle_rad.to_degrees();
        if !angle_rad.is_finite() {
            return Err(NamedAngleError::NotFinite {
                dof: name.to_string(),
                angle_deg,
            });
        }
        let dof = skeleton.dof(id);
        if !dof.limits.contains(angle_rad) {
            return Err(NamedAngleError::OutOfLimits {
                dof: name.to_string(),
                angle_deg,
                min_deg: dof.limits.min_rad.to_degrees(),
                max_deg: dof.limits.max_rad.to_degrees(),
            });
        }
        self.set(id, angle_rad);
        Ok(id)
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
