//! Pose goals: the tool point at a position and the tool turned a given
//! way, fully (a quaternion: 6 constraints) or only its pointing axis (5:
//! what a 5-DOF arm can do, "come down from above"), and how far a chain
//! state is from one.

use super::chain::Chain;
use super::state::ChainState;
use super::IkError;
use glam::{DQuat, DVec3};

/// The orientation part of a pose goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// The tool's pointing axis (the config's `pointer`) along this unit
    /// vector, base frame; the roll about it free.
    Axis(DVec3),
    /// The tool frame turned as this unit quaternion, base frame.
    Full(DQuat),
}

/// Numbers that make no orientation: what was given, and what it must be.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OrientationError {
    /// Not four finite numbers, or all zero.
    #[error("must be a quaternion (x, y, z, w) of finite numbers and non-zero length, got {0:?}")]
    Quaternion([f64; 4]),
    /// Not three finite angles.
    #[error("must be three finite angles in degrees (roll, pitch, yaw), got {0:?}")]
    Rpy([f64; 3]),
    /// Not three finite numbers, or all zero.
    #[error("must be a direction (x, y, z) of finite numbers and non-zero length, got {0:?}")]
    Axis([f64; 3]),
}

/// The unit quaternion of `(x, y, z, w)` (normalised; not finite or all
/// zero refused).
pub fn unit_quaternion(xyzw: [f64; 4]) -> Result<DQuat, OrientationError> {
    let q = glam::DVec4::from_array(xyzw);
    // Scaled first, so huge (finite) numbers still make a rotation.
    match (q / q.abs().max_element()).try_normalize() {
        Some(unit) if q.is_finite() => Ok(DQuat::from_vec4(unit)),
        _ => Err(OrientationError::Quaternion(xyzw)),
    }
}

impl Orientation {
    /// The tool turned as the quaternion `(x, y, z, w)`, base frame
    /// (normalised; not finite or all zero refused).
    pub fn quaternion(xyzw: [f64; 4]) -> Result<Orientation, OrientationError> {
        unit_quaternion(xyzw).map(Orientation::Full)
    }

    /// The tool turned by roll, pitch and yaw, degrees (URDF/ROS: fixed
    /// axes x, y, z).
    pub fn rpy_deg(rpy_deg: [f64; 3]) -> Result<Orientation, OrientationError> {
        if !rpy_deg.iter().all(|v| v.is_finite()) {
            return Err(OrientationError::Rpy(rpy_deg));
        }
        let [roll, pitch, yaw] = rpy_deg.map(f64::to_radians);
        Ok(Orientation::Full(crate::units::rpy_rotation(
            roll, pitch, yaw,
        )))
    }

    /// The tool's pointing axis along `direction`, base frame (normalised;
    /// not finite or all zero refused).
    pub fn axis(direction: [f64; 3]) -> Result<Orientation, OrientationError> {
        let v = DVec3::from_array(direction);
        // Scaled first, so huge (finite) numbers still make a direction.
        match (v / v.abs().max_element()).try_normalize() {
            Some(unit) if v.is_finite() => Ok(Orientation::Axis(unit)),
            _ => Err(OrientationError::Axis(direction)),
        }
    }

    /// How far a tool turned `tool_rotation` (base frame), its pointing
    /// axis along `pointer`, is from this orientation: the angle between
    /// the two rotations for a full pose, between the pointer and the goal
    /// axis for an axis goal, radians. (For checking an answer by forward
    /// kinematics; the solvers measure it on their own chain.)
    pub fn angle_from(&self, tool_rotation: DQuat, pointer: DVec3) -> f64 {
        match *self {
            Orientation::Axis(a) => pointer.angle_between(a),
            Orientation::Full(q) => {
                let d = (q * tool_rotation.inverse()).normalize();
                2.0 * d.xyz().length().atan2(d.w.abs())
            }
        }
    }
}

/// A position and an orientation for the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGoal {
    /// Where the tool point E should be, metres, base frame.
    pub position: DVec3,
    /// How the tool should be turned.
    pub orientation: Orientation,
}

/// The goal with a unit axis or quaternion; a zero or non-finite one is refused.
pub(crate) fn normalised(goal: &PoseGoal) -> Result<PoseGoal, IkError> {
    if !goal.position.is_finite() {
        return Err(IkError::TargetNotFinite(goal.position.to_array()));
    }
    let orientation = match goal.orientation {
        Orientation::Axis(a) => Orientation::Axis(
            a.try_normalize()
                .filter(|a| a.is_finite())
                .ok_or(IkError::BadOrientation)?,
        ),
        Orientation::Full(q) => {
            let len = q.length();
            if !(len.is_finite() && len > 1e-12) {
                return Err(IkError::BadOrientation);
            }
            Orientation::Full(q / len)
        }
    };
    Ok(PoseGoal {
        position: goal.position,
        orientation,
    })
}

/// The rotation that would turn the tool onto the goal, as an axis times
/// its angle (radians), base frame.
pub(crate) fn orientation_error(chain: &Chain, st: &ChainState, goal: &PoseGoal) -> DVec3 {
    match goal.orientation {
        Orientation::Axis(want) => {
            let have = st.pointer;
            let axis = have.cross(want);
            let angle = have.angle_between(want);
            match axis.try_normalize() {
                Some(a) => a * angle,
                // Parallel (0) or opposite (π, about any axis square to it).
                None if angle < 1.0 => DVec3::ZERO,
                None => have.any_orthonormal_vector() * angle,
            }
        }
        Orientation::Full(want) => {
            let have = (st.rot[0] * chain.tool_rotation).normalize();
            let mut d = (want * have.inverse()).normalize();
            if d.w < 0.0 {
                d = -d;
            }
            let (axis, angle) = d.to_axis_angle();
            if angle.is_finite() {
                axis * angle
            } else {
                DVec3::ZERO
            }
        }
    }
}

/// How far a radian of orientation error counts, metres: the chain's reach
/// (as far as the tool moves when the whole chain turns by one), so position
/// and orientation errors are comparable.
pub(crate) fn orientation_weight_m(chain: &Chain) -> f64 {
    chain.reach_m().max(1e-3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientations_from_numbers_are_unit_or_refused() {
        let Ok(Orientation::Full(q)) = Orientation::quaternion([0.0, 0.0, 0.0, 2.0]) else {
            panic!("a quaternion of length 2")
        };
        assert!((q.length() - 1.0).abs() < 1e-12 && (q.w - 1.0).abs() < 1e-12);
        let Ok(Orientation::Full(huge)) = Orientation::quaternion([0.0, 1e300, 0.0, 1e300]) else {
            panic!("huge numbers still make a rotation")
        };
        assert!((huge.y - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        for bad in [
            [0.0; 4],
            [f64::NAN, 0.0, 0.0, 1.0],
            [f64::INFINITY, 0.0, 0.0, 1.0],
        ] {
            assert!(Orientation::quaternion(bad).is_err(), "{bad:?}");
        }
        let Ok(Orientation::Axis(a)) = Orientation::axis([0.0, 0.0, -1e308]) else {
            panic!("a huge axis")
        };
        assert_eq!(a, DVec3::new(0.0, 0.0, -1.0));
        assert!(Orientation::axis([0.0; 3]).is_err());
        assert!(Orientation::axis([f64::NAN, 1.0, 0.0]).is_err());
        assert!(Orientation::rpy_deg([0.0, f64::INFINITY, 0.0]).is_err());
        let Ok(Orientation::Full(turned)) = Orientation::rpy_deg([0.0, 0.0, 90.0]) else {
            panic!("a yaw")
        };
        assert!((turned * DVec3::X - DVec3::Y).length() < 1e-12);
    }
}
