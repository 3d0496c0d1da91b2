//! Why a goal is refused before anything is sent: a target too far to be
//! meant or inside a keep-out zone, a pose that enters one, or no answer
//! that keeps out of them.

use crate::config::ArmConfig;
use crate::ik::Solution;
use crate::skeleton::JointAngles;
use crate::workspace::Intrusion;
use glam::DVec3;

/// A goal refused, and why; nothing was sent for it.
///
/// ```
/// use armctl::config::ArmConfig;
/// use armctl::motion::{check_target, Refusal};
/// use glam::DVec3;
///
/// let config = ArmConfig::load("config/arm.toml".as_ref())?;
/// // Below the floor the config sets: refused, the zone named.
/// let below = check_target(&config, DVec3::new(0.2, 0.0, -0.5));
/// assert!(matches!(&below, Err(Refusal::InZone { zone, .. }) if zone == "the floor"));
/// assert!(below.is_err_and(|r| r.is_bad_goal()));
/// assert!(check_target(&config, DVec3::new(0.2, 0.0, 0.2)).is_ok());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// Farther from the arm than `[workspace] max_target_m` (`max_aim_m`
    /// to aim at) allows, or not finite: most likely a typo.
    #[error("{0}; nothing was sent")]
    TooFar(crate::workspace::TargetRefused),
    /// The target lies inside a keep-out zone.
    #[error("the target ({:.4}, {:.4}, {:.4}) m lies in {zone}, a keep-out zone; nothing was sent", .target.x, .target.y, .target.z)]
    InZone {
        /// The target, metres in the base frame.
        target: DVec3,
        /// The zone, as the config names it.
        zone: String,
    },
    /// A pose given joint by joint (not solved) enters a zone.
    #[error("that pose enters a keep-out zone ({0}); nothing was sent")]
    JointsEnterZone(Intrusion),
    /// Every answer the solvers found enters a zone.
    #[error("every answer found enters a keep-out zone ({0}); nothing was sent")]
    AnswerEntersZone(Intrusion),
}

impl Refusal {
    /// Whether the goal itself is bad input (a target too far or in a
    /// zone, a pose that enters one) rather than a goal with no answer
    /// outside the zones.
    pub fn is_bad_goal(&self) -> bool {
        !matches!(self, Refusal::AnswerEntersZone(_))
    }
}

/// Refuses a target too far from the arm to be meant (`[workspace]
/// max_target_m`; `max_aim_m` for one to aim at), or not finite.
pub fn check_distance(config: &ArmConfig, target: DVec3, aim: bool) -> Result<(), Refusal> {
    let bound = &config.target_bound;
    let checked = if aim {
        bound.check_aim(target)
    } else {
        bound.check_reach(target)
    };
    checked.map_err(Refusal::TooFar)
}

/// Refuses a target inside a zone, naming it.
pub fn check_target(config: &ArmConfig, target: DVec3) -> Result<(), Refusal> {
    match config.workspace.zone_of(target) {
        Some(zone) => Err(Refusal::InZone {
            target,
            zone: zone.to_string(),
        }),
        None => Ok(()),
    }
}

/// Refuses joint angles (set one by one, not solved) that enter a zone.
pub fn check_joints(config: &ArmConfig, angles: &JointAngles) -> Result<(), Refusal> {
    match config.intrusion(angles) {
        Some(intrusion) => Err(Refusal::JointsEnterZone(intrusion)),
        None => Ok(()),
    }
}

/// The answer if it keeps out of every zone (the solvers were asked for one
/// that does, and looked again from their restarts' seeds); else the zone
/// it enters, and nothing may be sent.
pub fn check_answer(config: &ArmConfig, solution: Solution) -> Result<Solution, Refusal> {
    check_answer_with(config, solution, &mut crate::skeleton::Frames::default())
}

/// [`check_answer`], the arm's frames worked out in `frames` (its buffers
/// reused, as a planner keeps them).
pub fn check_answer_with(
    config: &ArmConfig,
    solution: Solution,
    frames: &mut crate::skeleton::Frames,
) -> Result<Solution, Refusal> {
    match config.intrusion_with(&solution.angles, frames) {
        None => Ok(solution),
        Some(intrusion) => Err(Refusal::AnswerEntersZone(intrusion)),
    }
}
