//! How `armctl.Arm` moves: a target reached directly or along a straight
//! line, followed to its end when asked, and what a move did before it is
//! told to Python.

use crate::open_arm::Failure;
use armctl::ik::{Goal, Orientation, Solution as LibSolution};
use armctl::motion::linear::{self, Timing};
use armctl::motion::{Arrival, Mover};
use armctl::servo::{CommandReport, FamilyBus, WaitOutcome};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// How long a wait follows a move unless told.
pub(crate) const DEFAULT_TIMEOUT_S: f64 = 10.0;
/// How long a grip is followed unless told.
pub(crate) const DEFAULT_GRIP_TIMEOUT_S: f64 = 5.0;

/// A wait's timeout, seconds (the library's rule: above 0, at most a day).
pub(crate) fn timeout_of(timeout_s: Option<f64>, default_s: f64) -> PyResult<Duration> {
    armctl::motion::wait_timeout(timeout_s.unwrap_or(default_s))
        .map_err(|e| PyValueError::new_err(format!("timeout {e}")))
}

/// The goals of one command, by DOF, degrees, and the DOFs clamped.
pub(crate) struct Sent {
    pub(crate) goals_deg: Vec<(String, f64)>,
    pub(crate) clamped: Vec<String>,
}

impl Sent {
    pub(crate) fn of(report: &CommandReport<'_>) -> Sent {
        let mut goals_deg = Vec::new();
        let mut clamped = Vec::new();
        for (servo, goal) in report.iter() {
            goals_deg.push((servo.dof_name.clone(), goal.sent_rad.to_degrees()));
            if goal.clamped {
                clamped.push(servo.dof_name.clone());
            }
        }
        Sent { goals_deg, clamped }
    }
}

/// What a move did, before it is told to Python.
pub(crate) struct Done {
    pub(crate) solution: Option<(LibSolution, f64)>,
    pub(crate) sent: Sent,
    pub(crate) waited: bool,
    /// Where the move ended, when it was followed and arrived.
    pub(crate) measured: Option<Arrival>,
    /// Whether it went to a target (its error is then said), not to joint
    /// angles.
    pub(crate) to_target: bool,
    pub(crate) frames: Option<usize>,
}

/// Follows the motion to the end, and measures where the tool came
/// against `goal` (the library's [`Arrival`]).
pub(crate) fn follow(
    mover: &mut Mover<'static, FamilyBus>,
    goal: &Goal,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Option<Arrival>, Failure> {
    let arrival = mover.follow(goal, timeout, stop)?;
    match arrival.outcome {
        WaitOutcome::Arrived => Ok(Some(arrival)),
        WaitOutcome::TimedOut => Err(Failure::TimedOut(timeout.as_secs_f64())),
        // Ctrl-C (raised itself) or `stop()` from another thread.
        WaitOutcome::Interrupted => Ok(None),
    }
}

/// One target, straight to it (the servos' own profile): solved, sent,
/// followed when asked.
pub(crate) fn reach_direct(
    mover: &mut Mover<'static, FamilyBus>,
    goal: Goal,
    strict: bool,
    wait: bool,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Done, Failure> {
    if strict {
        let (solution, _) = mover.solve(goal)?;
        if !solution.reached {
            return Err(Failure::NotReached(Box::new(solution)));
        }
    }
    let moved = mover.move_to(goal)?;
    let solution = (moved.solution, moved.solve_us);
    let sent = Sent::of(&moved.sent);
    let measured = if wait {
        follow(mover, &goal, timeout, stop)?
    } else {
        None
    };
    Ok(Done {
        solution: Some(solution),
        sent,
        waited: wait,
        measured,
        to_target: true,
        frames: None,
    })
}

/// One target along the straight line: the path solved first (refused
/// where it fails, nothing sent), then streamed and followed to the end.
pub(crate) fn reach_linear(
    mover: &mut Mover<'static, FamilyBus>,
    goal: Goal,
    timing: Timing,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Done, Failure> {
    let target = goal.target();
    let orientation: Option<Orientation> = match goal {
        Goal::Pose(p) => Some(p.orientation),
        _ => None,
    };
    let moved = match mover.move_linear(target, orientation, timing, stop) {
        Ok(m) => m,
        Err(linear::LinearError::Refused(r)) => return Err(Failure::Path(target, r)),
        Err(linear::LinearError::Arm(e)) => return Err(Failure::Move(e.error)),
    };
    let (path, ended) = (moved.plan, moved.ended);
    let sent = Sent::of(&mover.arm().last_command());
    let measured = match ended {
        linear::Ended::Done => follow(mover, &goal, timeout, stop)?,
        linear::Ended::Interrupted { .. } => None,
    };
    Ok(Done {
        solution: None,
        sent,
        waited: true,
        measured,
        to_target: true,
        frames: Some(path.frames.len()),
    })
}

/// `linear` with `speed` or `duration`.
pub(crate) fn linear_timing(
    linear: bool,
    speed: Option<f64>,
    duration: Option<f64>,
) -> PyResult<Option<Timing>> {
    if !linear {
        if speed.is_some() || duration.is_some() {
            return Err(PyValueError::new_err(
                "speed and duration are for linear=True moves",
            ));
        }
        return Ok(None);
    }
    Timing::checked(speed, duration)
        .map(Some)
        .map_err(|e| PyValueError::new_err(format!("{e}; nothing was sent")))
}
