//! How a leader's pose becomes the follower's: joint by joint (the
//! leader's DOFs mapped onto the follower's by name) or by the tool's pose
//! (for a leader of another shape), the gripper's opening mapped through
//! both configs, and the largest step of the leader, for the guard that
//! will not follow a jump (a glitch, a leader that dropped out and came
//! back elsewhere).

use crate::config::{ArmConfig, GripperConfig};
use crate::ik::{ChainError, Goal, Orientation, PoseGoal};
use crate::skeleton::{DofId, JointAngles};
use glam::{DQuat, DVec3};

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
    /// of the same name, or the one its `[teleop] map` names.
    pub fn by_name(follower: &ArmConfig, leader: &ArmConfig) -> Result<JointMap, UnmappedDofs> {
        let mut pairs = Vec::new();
        let mut missing = Vec::new();
        for servo in follower.arm_servos() {
            if pairs.iter().any(|(f, _)| *f == servo.dof) {
                continue;
            }
            let name = follower
                .teleop
                .map
                .iter()
                .find(|(f, _)| *f == servo.dof_name)
                .map_or(servo.dof_name.as_str(), |(_, l)| l.as_str());
            match leader.skeleton.find_dof(name) {
                Some(l) => pairs.push((servo.dof, l)),
                None => missing.push(name.to_string()),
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
        self.follower_pose_into(leader, &mut pose);
        pose
    }

    /// [`JointMap::follower_pose`] in place: `pose` (the base) with the
    /// mapped DOFs set from `leader`.
    pub fn follower_pose_into(&self, leader: &JointAngles, pose: &mut JointAngles) {
        for (f, l) in &self.pairs {
            pose.set(*f, leader.get(*l));
        }
    }
}

/// A leader of any shape driving the follower by its tool: the leader's
/// tool pose, taken relative to its home, scaled about the follower's home
/// tool pose; with the orientation the follower has the DOFs for (a full
/// one with six or more, its pointing axis with five, none with fewer).
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianMap {
    leader_home_m: DVec3,
    leader_home_rotation: DQuat,
    follower_home_m: DVec3,
    follower_home_rotation: DQuat,
    /// The follower's pointing axis at home, world frame.
    follower_pointer: DVec3,
    scale: f64,
    orientation: OrientationKept,
}

/// How much of the leader's orientation the follower takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrientationKept {
    /// The whole orientation (six or more DOFs).
    Full,
    /// The pointing axis (five).
    Axis,
    /// None: the tool point alone.
    None,
}

impl OrientationKept {
    /// What an arm of `dofs` movable DOFs can keep of an orientation.
    pub fn with_dofs(dofs: usize) -> OrientationKept {
        match dofs {
            6.. => OrientationKept::Full,
            5 => OrientationKept::Axis,
            _ => OrientationKept::None,
        }
    }

    /// What `config`'s arm can keep (its IK chain's movable DOFs).
    pub fn of(config: &ArmConfig) -> Result<OrientationKept, ChainError> {
        Ok(OrientationKept::with_dofs(
            config.chain()?.movable_dofs().len(),
        ))
    }
}

impl CartesianMap {
    /// The map between `leader`'s and `follower`'s home tool poses, the
    /// leader's motion scaled by `scale` (1: the same distance).
    pub fn new(
        follower: &ArmConfig,
        leader: &ArmConfig,
        scale: f64,
    ) -> Result<CartesianMap, ChainError> {
        let orientation = OrientationKept::of(follower)?;
        let lf = leader.skeleton.forward(&leader.skeleton.home_angles());
        let ff = follower.skeleton.forward(&follower.skeleton.home_angles());
        let l = leader.ik.effector_frame(&lf);
        let f = follower.ik.effector_frame(&ff);
        let joint = ff.joint(follower.ik.effector).rotation;
        Ok(CartesianMap {
            leader_home_m: l.position_m,
            leader_home_rotation: l.rotation,
            follower_home_m: f.position_m,
            follower_home_rotation: f.rotation,
            follower_pointer: (joint * follower.ik.pointer_local).normalize(),
            scale,
            orientation,
        })
    }

    /// How much orientation the follower takes.
    pub fn orientation(&self) -> OrientationKept {
        self.orientation
    }

    /// The follower's goal for the leader at `leader_pose`.
    pub fn goal(&self, leader: &ArmConfig, leader_pose: &JointAngles) -> Goal {
        let frame = leader
            .ik
            .effector_frame(&leader.skeleton.forward(leader_pose));
        let position = self.follower_home_m + (frame.position_m - self.leader_home_m) * self.scale;
        // The leader's turn from its home, in the world frame.
        let turn = (frame.rotation * self.leader_home_rotation.inverse()).normalize();
        let orientation = match self.orientation {
            OrientationKept::Full => {
                Orientation::Full((turn * self.follower_home_rotation).normalize())
            }
            OrientationKept::Axis => Orientation::Axis((turn * self.follower_pointer).normalize()),
            OrientationKept::None => return Goal::Reach(position),
        };
        Goal::Pose(PoseGoal {
            position,
            orientation,
        })
    }
}

/// How the leader's pose becomes the follower's.
#[derive(Debug, Clone, PartialEq)]
pub enum Mapping {
    /// Joint by joint, by name.
    Joints(JointMap),
    /// By the tool's pose, through the follower's IK.
    Tool(CartesianMap),
}

/// Why a leader cannot lead a follower.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MappingError {
    /// Joint by joint: the leader lacks a DOF of the follower's.
    #[error(transparent)]
    Unmapped(#[from] UnmappedDofs),
    /// By the tool's pose: the follower's chain cannot be solved.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

impl Mapping {
    /// How `leader` leads `follower`: by the tool's pose (`cartesian`,
    /// the leader's motion scaled by `scale`) or joint by joint by name.
    pub fn of(
        follower: &ArmConfig,
        leader: &ArmConfig,
        cartesian: bool,
        scale: f64,
    ) -> Result<Mapping, MappingError> {
        Ok(if cartesian {
            Mapping::Tool(CartesianMap::new(follower, leader, scale)?)
        } else {
            Mapping::Joints(JointMap::by_name(follower, leader)?)
        })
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

/// The largest step of any DOF from `last` to `next`, radians, and the
/// DOF that took it (to hold on one larger than `[teleop] max_step_deg`).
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

/// How far a hand may push a held leader's joint from its goal before the
/// goal follows it, radians (1°): more than the sag its own weight gives
/// at the hold current, so it holds where the hand leaves it.
pub const HOLD_DEADBAND_RAD: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// A leader held at a current (`[teleop] hold_current_ma`): its goal
/// stays put while only its weight pulls at it, and moves to where the hand
/// has it once the hand pushes it past [`HOLD_DEADBAND_RAD`].
#[derive(Debug, Clone, Default)]
pub struct HandHold {
    goal: Option<JointAngles>,
}

impl HandHold {
    /// A hold with no goal yet (the first pose read is the first goal).
    pub fn new() -> HandHold {
        HandHold::default()
    }

    /// The goal to send for the leader's `present` pose: the pose itself
    /// the first time and whenever a DOF is further than the deadband
    /// from the goal held; `None` while the goal holds.
    pub fn goal_for(&mut self, present: &JointAngles) -> Option<&JointAngles> {
        let moved = self
            .goal
            .as_ref()
            .is_none_or(|g| step_from(g, present).0 > HOLD_DEADBAND_RAD);
        if moved {
            self.goal = Some(present.clone());
        }
        self.goal.as_ref().filter(|_| moved)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_leaders_goal_follows_the_hand_not_its_weight() {
        let mut hold = HandHold::new();
        let at = |a: f64| JointAngles::from_angles(vec![a, 0.0]);
        assert_eq!(
            hold.goal_for(&at(0.0)).map(|g| g.angles_rad()[0]),
            Some(0.0)
        );
        // Sagging under its weight, within the deadband: the goal holds.
        assert!(hold.goal_for(&at(0.5_f64.to_radians())).is_none());
        assert!(hold.goal_for(&at(-0.9_f64.to_radians())).is_none());
        // Pushed by the hand: the goal goes where the hand has it.
        let pushed = 5.0_f64.to_radians();
        assert_eq!(
            hold.goal_for(&at(pushed)).map(|g| g.angles_rad()[0]),
            Some(pushed)
        );
        assert!(hold.goal_for(&at(pushed + 0.5_f64.to_radians())).is_none());
    }

    #[test]
    fn the_largest_step_is_found() {
        let a = JointAngles::from_angles(vec![0.0, 0.0, 0.0]);
        let b = JointAngles::from_angles(vec![0.1, -0.4, 0.2]);
        assert_eq!(step_from(&a, &b), (0.4, 1));
        assert_eq!(step_from(&a, &a), (0.0, 0));
    }
}
