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

impl Orientation {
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
