//! Following a leader arm joint by joint: the leader's DOFs mapped onto
//! the follower's by name, the gripper's opening mapped through both
//! configs, and the guard that will not follow a jump (a glitch, a leader
//! that dropped out and came back elsewhere). The loop that reads one arm
//! and drives the other is the caller's.

use crate::config::{ArmConfig, GripperConfig};
use crate::skeleton::{DofId, JointAngles};

/// The most any DOF of the leader may move between two cycles and still be
/// followed, radians (a hand moves a leader well under 0.25 rad in 10 ms).
pub const MAX_STEP_RAD: f64 = 0.25;

/// The follower's DOFs, each with the leader's DOF it follows.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMap {
    /// `(follower DOF, leader DOF)` pairs.
    pub pairs: Vec<(DofId, DofId)>,
}

/// A leader that cannot lead this follower: names the DOFs it lacks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the leader {leader} has no DOF named {} (the follower's DOFs: {}); nothing was sent", .missing.join(", "), .follower.join(", "))]
pub struct UnmappedDofs {
    /// The leader's config.
    pub leader: String,
    /// The follower's DOFs the leader lacks.
    pub missing: Vec<String>,
    /// Every DOF of the follower.
    pub follower: Vec<String>,
}

impl JointMap {
    /// Maps each of the follower's servo-driven DOFs onto the leader's DOF
    /// of the same name.
    pub fn by_name(follower: &ArmConfig, leader: &ArmConfig) -> Result<JointMap, UnmappedDofs> {
        let mut pairs = Vec::new();
        let mut missing = Vec::new();
        for servo in follower.arm_servos() {
            if pairs.iter().any(|(f, _)| *f == servo.dof) {
                continue;
            }
            match leader.skeleton.find_dof(&servo.dof_name) {
                Some(l) => pairs.push((servo.dof, l)),
                None => missing.push(servo.dof_name.clone()),
            }
        }
        if !missing.is_empty() {
            return Err(UnmappedDofs {
                leader: leader.path.display().to_string(),
                missing,
                follower: follower
                    .arm_servos()
                    .iter()
                    .map(|s| s.dof_name.clone())
                    .collect(),
            });
        }
        Ok(JointMap { pairs })
    }

    /// The follower's pose for the leader's `leader` pose: `base` with the
    /// mapped DOFs set (clamping is the arm's, when it is sent).
    pub fn follower_pose(&self, leader: &JointAngles, base: &JointAngles) -> JointAngles {
        let mut pose = base.clone();
        for (f, l) in &self.pairs {
            pose.set(*f, leader.get(*l));
        }
        pose
    }
}

/// The follower gripper's servo angle for the leader gripper's: the same
/// fraction of the way from closed to open, each in its own config's units.
pub fn gripper_angle_rad(leader: &GripperConfig, follower: &GripperConfig, leader_rad: f64) -> f64 {
    let span = leader.open - leader.closed;
    let fraction = if span.abs() > 0.0 {
        ((leader.position(leader_rad) - leader.closed) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    follower.angle_rad(follower.closed + fraction * (follower.open - follower.closed))
}

/// Whether the leader's new pose is within [`MAX_STEP_RAD`] of the one
/// followed last on every DOF: the largest step, and the DOF that took it.
pub fn step_from(last: &JointAngles, next: &JointAngles) -> (f64, usize) {
    last.angles_rad()
        .iter()
        .zip(next.angles_rad())
        .map(|(a, b)| (b - a).abs())
        .enumerate()
        .fold(
            (0.0, 0),
            |(m, i), (j, d)| if d > m { (d, j) } else { (m, i) },
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_step_is_found() {
        let a = JointAngles::from_angles(vec![0.0, 0.0, 0.0]);
        let b = JointAngles::from_angles(vec![0.1, -0.4, 0.2]);
        assert_eq!(step_from(&a, &b), (0.4, 1));
        assert_eq!(step_from(&a, &a), (0.0, 0));
    }
}
