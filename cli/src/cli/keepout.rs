//! Keep-out zones at the command line: a target inside one is refused
//! before anything is solved or sent; an answer that enters one is not
//! taken — the solver looks again from other seeds — and a pose that would
//! is never sent.

use super::exit::BadInput;
use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::ik::Solution;
use armctl::skeleton::Pose;
use armctl::workspace::Intrusion;
use glam::DVec3;

/// Seeds tried after an answer that enters a zone.
const SEEDS: usize = 24;
/// Seed of the seeds (fixed: answers stay deterministic).
const SEED: u64 = 0x0EE9_0017;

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

/// `first` if it keeps out of every zone; else the first answer from
/// `again` (from seeded random poses) that is reached and keeps out; else
/// the intrusion of `first`.
pub(crate) fn outside(
    config: &ArmConfig,
    first: Solution,
    mut again: impl FnMut(&Pose) -> anyhow::Result<Solution>,
) -> anyhow::Result<Result<Solution, Intrusion>> {
    let Some(intrusion) = config.intrusion(&first.pose) else {
        return Ok(Ok(first));
    };
    let chain = config.chain()?;
    let mut sampler = PoseSampler::new(SEED);
    for _ in 0..SEEDS {
        let seed = sampler.pose(&config.skeleton, &chain);
        let sol = again(&seed)?;
        if sol.reached && config.intrusion(&sol.pose).is_none() {
            return Ok(Ok(sol));
        }
    }
    Ok(Err(intrusion))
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
