//! Keep-out zones at the command line: a target inside one is refused
//! before anything is solved or sent; the solvers take as met only answers
//! that keep out (`solve_admitting`), and a pose that enters one is never
//! sent.

use super::exit::BadInput;
use armctl::config::ArmConfig;
use armctl::ik::Solution;
use armctl::skeleton::Pose;
use armctl::workspace::Intrusion;
use glam::DVec3;

/// Refuses a target inside a zone, naming it.
pub(crate) fn check_target(config: &ArmConfig, target: DVec3) -> Result<(), BadInput> {
    match config.workspace.zone_of(target) {
        Some(zone) => Err(BadInput(format!(
            "the target ({:.4}, {:.4}, {:.4}) m lies in {zone}, a keep-out zone; nothing was sent",
            target.x, target.y, target.z
        ))),
        None => Ok(()),
    }
}

/// Refuses a target too far from the arm to be meant (`[workspace]
/// max_target_m`; `max_aim_m` for one to aim at), or not finite.
pub(crate) fn check_distance(config: &ArmConfig, target: DVec3, aim: bool) -> Result<(), BadInput> {
    let bound = &config.target_bound;
    let checked = if aim {
        bound.check_aim(target)
    } else {
        bound.check_reach(target)
    };
    checked.map_err(|e| BadInput(format!("{e}; nothing was sent")))
}

/// Refuses a pose (set joint by joint, not solved) that enters a zone.
pub(crate) fn check_pose(config: &ArmConfig, pose: &Pose) -> Result<(), BadInput> {
    match config.intrusion(pose) {
        Some(intrusion) => Err(BadInput(format!(
            "that pose enters a keep-out zone ({intrusion}); nothing was sent"
        ))),
        None => Ok(()),
    }
}

/// The answer if it keeps out of every zone (the solvers were asked for one
/// that does, and looked again from their restarts' seeds); else the zone
/// it enters, and nothing may be sent.
pub(crate) fn keep_out(config: &ArmConfig, solution: Solution) -> Result<Solution, Refused> {
    match config.intrusion(&solution.pose) {
        None => Ok(solution),
        Some(intrusion) => Err(Refused(intrusion)),
    }
}

/// Every answer found enters a zone: nothing is returned or sent.
#[derive(Debug, thiserror::Error)]
#[error("every answer found enters a keep-out zone ({0}); nothing was sent")]
pub(crate) struct Refused(pub(crate) Intrusion);

/// Whether a stream line's error is a keep-out one (the stream goes on).
pub(crate) fn is_line_error(e: &anyhow::Error) -> bool {
    e.downcast_ref::<Refused>().is_some() || e.downcast_ref::<BadInput>().is_some()
}

/// Reports a stream line's keep-out error (on stderr, and as a JSON error
/// line); returns whether it was bad input (a target in a zone) rather
/// than a target with no answer outside the zones.
pub(crate) fn report_line(
    e: &anyhow::Error,
    n: usize,
    json_out: bool,
    out: &mut dyn std::io::Write,
) -> anyhow::Result<bool> {
    let text = e.to_string();
    eprintln!("error: line {n}: {text}");
    if json_out {
        super::report::json_line(
            out,
            &super::report::LineError {
                line: n,
                error: &text,
            },
        )?;
    }
    Ok(e.downcast_ref::<BadInput>().is_some())
}
