//! The loop that serves targets: the one control cycle at its rate (a
//! read of every servo each cycle for the front end to publish, the
//! health check), and between cycles each target sent the moment it is
//! filed (the mailbox wakes the cycle), solved from where the arm was sent
//! last, through the safe path. A target the arm refuses is counted and
//! said; a servo's failure stops the arm and ends the loop.

use super::inbox::Mailbox;
use super::{Rejection, Target};
use crate::ik::{Goal, Orientation, PoseGoal};
use crate::motion::cycle::{Cycle, CycleError, Ended, Flow, Io, NotSent};
use crate::motion::{MoveError, Mover, Refusal};
use crate::servo::{MotionReading, ServoBus};
use std::sync::atomic::AtomicBool;
use std::time::{SystemTime, UNIX_EPOCH};

/// What a front end does with the loop: publish each cycle's reading, and
/// hear of the targets the arm refused.
pub trait Outlet {
    /// After each due cycle's read (and the target sent in it, if one
    /// came); [`Flow::Stop`] ends the loop with a controlled stop (the
    /// front end's own failure: its network, its output).
    fn cycle(&mut self, reading: &MotionReading) -> Flow;

    /// A target the arm refused (out of reach of the checks, in a zone),
    /// as counted: `target: <why>`.
    fn refused(&mut self, text: &str) {
        let _ = text;
    }
}

/// Now, ns since the Unix epoch: the clock senders stamp targets with.
pub fn unix_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// Runs `cycle` on `mover`'s arm until `stop` (or the cycle's own flag, or
/// the outlet) ends it, sending each target `mailbox` receives; give the
/// cycle the mailbox's wake ([`Cycle::woken_by`]) for a target to go out
/// the moment it arrives rather than at the next cycle. The arm ends at
/// rest (a controlled stop) unless a servo's failure ended the loop.
pub fn serve<B: ServoBus>(
    cycle: &mut Cycle,
    mover: &mut Mover<'_, B>,
    mailbox: &Mailbox,
    stop: &AtomicBool,
    outlet: &mut impl Outlet,
) -> Result<Ended, CycleError> {
    cycle.run_until(mover, stop, |io| {
        let waiting = mailbox.lock().take();
        if let Some((target, sent_ns)) = waiting {
            match send(io, &target) {
                Ok(reached) => {
                    let mut inbox = mailbox.lock();
                    inbox.counts.targets_sent += 1;
                    inbox.counts.not_reached += u64::from(!reached);
                    if let Some(ns) = sent_ns.filter(|&ns| ns > 0) {
                        inbox.latency.record((unix_now_ns() - ns) as f64 * 1e-6);
                    }
                }
                Err(Some(r)) => {
                    let text = mailbox.lock().refuse("target", r);
                    outlet.refused(&text);
                }
                // The servos failed: the cycle stops the arm and ends.
                Err(None) => return Flow::Continue,
            }
        }
        match (io.is_due(), io.reading()) {
            (true, Some(reading)) => outlet.cycle(reading),
            _ => Flow::Continue,
        }
    })
}

/// Sends `target` through the safe path: `Ok(reached)` (false: the
/// closest pose was sent), a refusal (nothing sent), or `Err(None)` when the
/// servos failed.
fn send<B: ServoBus>(io: &mut Io<'_, '_, B>, target: &Target) -> Result<bool, Option<Rejection>> {
    let sent = match target {
        Target::Point(p) => io.send_goal(Goal::Reach(*p)).map(|g| g.solution.reached),
        Target::Pose(p, q) => io
            .send_goal(Goal::Pose(PoseGoal {
                position: *p,
                orientation: Orientation::Full(*q),
            }))
            .map(|g| g.solution.reached),
        Target::Joints {
            angles,
            gripper_ticks,
        } => {
            let mut pose = io.sent().clone();
            for &(id, a) in angles {
                pose.set(id, a);
            }
            io.send(&pose)
                .map(|_| true)
                .and_then(|reached| match gripper_ticks {
                    Some(ticks) => io.grip(*ticks).map(|()| reached),
                    None => Ok(reached),
                })
        }
    };
    sent.map_err(|not| match not {
        NotSent::Goal(e) => Some(Rejection::new(reason_of(&e), e.to_string())),
        NotSent::AlreadySent => Some(Rejection::new("busy", "a goal was sent this cycle")),
        NotSent::Failed => None,
    })
}

/// The key a refusal of the arm's is counted under.
fn reason_of(e: &MoveError) -> &'static str {
    match e {
        MoveError::Refused(Refusal::TooFar(_)) => "too_far",
        MoveError::Refused(Refusal::InZone { .. }) => "in_keep_out_zone",
        MoveError::Refused(_) => "keep_out",
        _ => "no_answer",
    }
}
