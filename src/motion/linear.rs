//! A straight move (`reach --linear`): the tool point moves on the straight
//! segment from where it is to the target (its orientation by slerp, for a
//! pose goal), as a stream of goals at the control rate, each solved warm
//! from the last and sent in one Sync Write. The whole path is solved, and
//! every frame checked against the keep-out zones, before anything moves.

use super::cycle::{Cycle, CycleError, Ended as CycleEnded, Flow, NotSent};
use super::mover::Mover;
use super::planner::Planner;
use crate::ik::{admit_any, Goal, Orientation, PoseGoal};
use crate::servo::ServoBus;
use crate::skeleton::JointAngles;
use glam::{DQuat, DVec3};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Goals a second along the line.
pub const CONTROL_RATE_HZ: f64 = 100.0;
/// The speed along the line without `--speed` or `--duration`, m/s.
pub const DEFAULT_SPEED_M_S: f64 = 0.05;
/// How far an intermediate pose may stray from the line, metres.
pub const MAX_DEVIATION_M: f64 = 1e-3;

/// A path solved before anything moves.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlan {
    /// One pose per control period, the last at the target.
    pub frames: Vec<JointAngles>,
    /// The time between frames.
    pub period: Duration,
    /// The farthest any frame's tool point lies from the segment, metres.
    pub largest_deviation_m: f64,
    /// Where the tool point started.
    pub from: DVec3,
}

/// Why a path was refused: where on it, and what. Nothing was sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("at ({:.4}, {:.4}, {:.4}) m, {:.0} % of the way, {why}; nothing was sent", .at.x, .at.y, .at.z, .fraction * 100.0)]
pub struct PathRefusal {
    /// The point of the line the arm could not take.
    pub at: DVec3,
    /// How far along the line, 0..1.
    pub fraction: f64,
    /// What was wrong.
    pub why: String,
}

/// The distance from `p` to the segment `a`–`b`.
fn from_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length()
}

/// Solves the straight path from `start` to `target` at the control rate,
/// taking `duration` (or `speed` m/s): every frame must be reached and lie
/// within 1 mm of the line, or the path is refused where it first fails.
pub fn plan(
    planner: &mut Planner<'_>,
    orientation: Option<Orientation>,
    start: &JointAngles,
    target: DVec3,
    timing: Timing,
) -> Result<LinearPlan, PathRefusal> {
    let config = planner.config_ref();
    let frames0 = config.skeleton.forward(start);
    let tool0 = config.ik.effector_frame(&frames0);
    let from = tool0.position_m;
    let distance_m = (target - from).length();
    let duration_s = match timing {
        Timing::Duration(s) => s,
        Timing::Speed(v) => distance_m / v,
    };
    let n = ((duration_s * CONTROL_RATE_HZ).ceil() as usize).max(1);
    let period = Duration::from_secs_f64(duration_s / n as f64);
    let mut frames = Vec::with_capacity(n);
    let mut at = start.clone();
    let mut largest = 0.0f64;
    for i in 1..=n {
        let s = i as f64 / n as f64;
        let point = from.lerp(target, s);
        let refuse = |why: String| PathRefusal {
            at: point,
            fraction: s,
            why,
        };
        let o = orientation.map(|o| match o {
            Orientation::Full(q) => Orientation::Full(slerp(tool0.rotation, q, s)),
            axis => axis,
        });
        let goal = match o {
            Some(orientation) => Goal::Pose(PoseGoal {
                position: point,
                orientation,
            }),
            None => Goal::Reach(point),
        };
        // Each frame is checked against the zones below, where the path
        // is refused: a frame that found its way round one would leave
        // the line.
        let solution = planner
            .solve(goal, &at, &admit_any)
            .map_err(|e| refuse(e.to_string()))?;
        if !solution.reached {
            return Err(refuse(match solution.orientation_error_rad {
                Some(o) => format!(
                    "out of reach there ({:.2} mm, {:.2}° off)",
                    solution.error_m * 1e3,
                    o.to_degrees()
                ),
                None => format!("out of reach there ({:.2} mm off)", solution.error_m * 1e3),
            }));
        }
        if let Some(intrusion) = config.intrusion(&solution.angles) {
            return Err(refuse(format!(
                "the path crosses a keep-out zone: {intrusion}"
            )));
        }
        let e = config
            .ik
            .effector_m(&config.skeleton.forward(&solution.angles));
        let off = from_segment(e, from, target);
        if off > MAX_DEVIATION_M {
            return Err(refuse(format!("{:.2} mm off the line", off * 1e3)));
        }
        largest = largest.max(off);
        at = solution.angles;
        frames.push(at.clone());
    }
    Ok(LinearPlan {
        frames,
        period,
        largest_deviation_m: largest,
        from,
    })
}

/// The shorter way from `a` to `b`, `s` of the way.
fn slerp(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, s).normalize()
}

/// How long the move takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Timing {
    /// This many seconds.
    Duration(f64),
    /// At this speed along the line, m/s.
    Speed(f64),
}

/// The longest straight line a front end takes, seconds: an hour. Longer
/// is a typo, not a move.
pub const MAX_DURATION_S: f64 = 3600.0;

/// The fastest straight line a front end takes, m/s: faster than any
/// arm of serial-bus servos moves its tool.
pub const MAX_SPEED_M_S: f64 = 2.0;

/// A speed or duration no straight line is given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// Both were given.
    #[error("give a speed or a duration, not both")]
    Both,
    /// Not a number above 0, or past its most.
    #[error("{what} must be above 0 and at most {max}, got {value}")]
    OutOfRange {
        /// `speed` or `duration`.
        what: &'static str,
        /// What was given.
        value: f64,
        /// Its most ([`MAX_SPEED_M_S`], [`MAX_DURATION_S`]).
        max: f64,
    },
}

impl Timing {
    /// The timing a front end was given: a speed (m/s) or a duration (s),
    /// else [`DEFAULT_SPEED_M_S`]; each checked against its most.
    pub fn checked(speed_m_s: Option<f64>, duration_s: Option<f64>) -> Result<Timing, TimingError> {
        let check = |what: &'static str, value: f64, max: f64| {
            if value.is_finite() && value > 0.0 && value <= max {
                Ok(value)
            } else {
                Err(TimingError::OutOfRange { what, value, max })
            }
        };
        match (speed_m_s, duration_s) {
            (Some(_), Some(_)) => Err(TimingError::Both),
            (None, Some(d)) => Ok(Timing::Duration(check("duration", d, MAX_DURATION_S)?)),
            (Some(v), None) => Ok(Timing::Speed(check("speed", v, MAX_SPEED_M_S)?)),
            (None, None) => Ok(Timing::Speed(DEFAULT_SPEED_M_S)),
        }
    }
}

/// How a linear move ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Every frame was sent.
    Done,
    /// A stop (a signal's) ended it after this many frames were sent, or
    /// a frame was refused: the arm decelerated to rest.
    Interrupted {
        /// Frames sent before the stop.
        sent: usize,
    },
}

/// A straight move made by [`Mover::move_linear`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearMove {
    /// The path as planned.
    pub plan: LinearPlan,
    /// How sending it ended.
    pub ended: Ended,
}

/// Why a straight move was not made, or did not end.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// The path was refused before anything moved.
    #[error(transparent)]
    Refused(#[from] PathRefusal),
    /// The servos failed on the way; the arm was stopped.
    #[error(transparent)]
    Arm(#[from] CycleError),
}

impl<B: ServoBus> Mover<'_, B> {
    /// Moves the tool point on the straight line from where the arm was
    /// sent last to `target` (with `orientation`, by slerp, where given),
    /// taking `timing`: the whole path solved and checked first ([`plan`]),
    /// then its frames sent one a cycle at the control rate on the control
    /// cycle (the health watched; `stop` or a fault brings the arm to a
    /// controlled stop). The next solve starts from the last frame sent.
    pub fn move_linear(
        &mut self,
        target: DVec3,
        orientation: Option<Orientation>,
        timing: Timing,
        stop: &AtomicBool,
    ) -> Result<LinearMove, LinearError> {
        let (planner, current) = self.planning();
        let from = current.clone();
        let plan = plan(planner, orientation, &from, target, timing)?;
        let mut cycle = Cycle::paced(1.0 / plan.period.as_secs_f64());
        let mut sent = 0;
        let frames = &plan.frames;
        let ended = cycle.run_until(self, stop, |io| {
            let Some(frame) = frames.get(sent) else {
                return Flow::Finish;
            };
            match io.send(frame) {
                Ok(_) => sent += 1,
                // Checked when planned: a refusal now ends it, stopped.
                Err(NotSent::Goal(_)) => return Flow::Stop,
                Err(_) => return Flow::Continue,
            }
            if sent == frames.len() {
                Flow::Finish
            } else {
                Flow::Continue
            }
        })?;
        let ended = match ended {
            CycleEnded::Finished if sent == frames.len() => Ended::Done,
            _ => Ended::Interrupted { sent },
        };
        Ok(LinearMove { plan, ended })
    }
}

/// How far along the line from `from` to `to` the point `p` has come: its
/// projection, 0 at `from`, 1 at `to` (clamped).
pub fn progress(p: DVec3, from: DVec3, to: DVec3) -> f64 {
    let d = to - from;
    let len2 = d.length_squared();
    if len2 <= 0.0 {
        return 1.0;
    }
    ((p - from).dot(d) / len2).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_segment() {
        let (a, b) = (DVec3::ZERO, DVec3::X);
        assert!((from_segment(DVec3::new(0.5, 1.0, 0.0), a, b) - 1.0).abs() < 1e-12);
        assert!((from_segment(DVec3::new(2.0, 0.0, 0.0), a, b) - 1.0).abs() < 1e-12);
        assert_eq!(from_segment(DVec3::new(0.3, 0.0, 0.0), a, b), 0.0);
    }

    #[test]
    fn progress_along_the_line() {
        let (a, b) = (DVec3::ZERO, DVec3::new(0.2, 0.0, 0.0));
        assert!((progress(DVec3::new(0.05, 0.01, 0.0), a, b) - 0.25).abs() < 1e-12);
        assert_eq!(progress(DVec3::new(-0.1, 0.0, 0.0), a, b), 0.0);
        assert_eq!(progress(DVec3::new(0.3, 0.0, 0.0), a, b), 1.0);
        assert_eq!(progress(a, a, a), 1.0);
    }
}
