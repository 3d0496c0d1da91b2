//! Following a move to its end as the command line says it: `--wait` and
//! `--timeout`, where the effector came (the library's `Arrival`), and how
//! a move ends (a signal, a timeout: the arm brought to a controlled stop,
//! and said so).

use crate::exit::{self, BadInput};
use crate::report::{ByName, GoalOut, WaitOut};
use crate::signals;
use crate::text_table::{Align, TextTable};
use armctl::motion::{Arrival, Mover};
use armctl::servo::{Arm, WaitOutcome};
use armctl::units::m_to_mm;
use std::io::Write;
use std::process::ExitCode;
use std::time::Duration;

/// How often a stream looks at the signal flag while it waits for a line.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// How long `reach` and `pose` follow a move with `--wait` unless told.
pub(crate) const DEFAULT_TIMEOUT_S: f64 = 10.0;

/// `--timeout` (`default_s` when not given), checked before anything is
/// sent: a number of seconds, and only with `--wait`, the one thing that
/// waits (given without it, it would be ignored, and the person expects a
/// wait that does not happen).
pub(crate) fn timeout_of(
    seconds: Option<f64>,
    wait: bool,
    default_s: f64,
) -> Result<Duration, BadInput> {
    let Some(seconds) = seconds else {
        return Ok(Duration::from_secs_f64(default_s));
    };
    if !wait {
        return Err(BadInput(
            "--timeout is how long --wait follows the move, and nothing waits without --wait: add --wait or leave --timeout out; nothing was sent"
                .into(),
        ));
    }
    armctl::motion::wait_timeout(seconds)
        .map_err(|e| BadInput(format!("--timeout {e}; nothing was sent")))
}

/// `--svg FILE`, checked before anything is sent.
pub(crate) fn check_svg_path(path: Option<&std::path::Path>) -> Result<(), BadInput> {
    match path {
        Some(p) => armctl::files::check_writable(p).map_err(|e| {
            BadInput(format!(
                "--svg {}: cannot write there: {e}; nothing was sent",
                p.display()
            ))
        }),
        None => Ok(()),
    }
}

/// After a signal: a controlled stop, exit 6.
pub(crate) fn interrupted<B: armctl::servo::ServoBus>(
    mover: &mut Mover<'_, B>,
) -> crate::exit::CliResult<ExitCode> {
    mover.stop()?;
    Ok(stopped_by_signal(mover.arm()))
}

/// What the arm's last stop did, for a message: "the arm decelerated to
/// rest in 96 ms at 923 °/s² (…)".
pub(crate) fn stop_text<B: armctl::servo::ServoBus>(arm: &Arm<B>) -> String {
    arm.last_stop()
        .map_or_else(|| "the arm was stopped".to_string(), ToString::to_string)
}

/// Says that a signal stopped the arm (already stopped); exit 6.
pub(crate) fn stopped_by_signal<B: armctl::servo::ServoBus>(arm: &Arm<B>) -> ExitCode {
    crate::say::error(&format!(
        "interrupted by {}; {}",
        signals::name(),
        stop_text(arm)
    ));
    exit::Exit::Interrupted.into()
}

pub(crate) fn print_goals(out: &mut dyn Write, goals: &ByName<GoalOut>) -> std::io::Result<()> {
    let mut t = TextTable::new(&[
        ("DOF", Align::Left),
        ("goal°", Align::Right),
        ("servo", Align::Right),
        ("ticks", Align::Right),
        ("", Align::Left),
    ]);
    for (dof, g) in &goals.0 {
        t.row(vec![
            dof.clone(),
            format!("{:.3}", g.goal_deg),
            g.servo.to_string(),
            g.goal_ticks.to_string(),
            if g.clamped {
                "clamped".to_string()
            } else {
                String::new()
            },
        ]);
    }
    write!(out, "{}", t.render())
}

pub(crate) fn outcome_name(outcome: WaitOutcome) -> &'static str {
    match outcome {
        WaitOutcome::Arrived => "arrived",
        WaitOutcome::TimedOut => "timed out",
        WaitOutcome::Interrupted => "interrupted",
    }
}

pub(crate) fn wait_out(m: &Arrival) -> WaitOut {
    WaitOut {
        outcome: outcome_name(m.outcome),
        measured_effector: m.effector_m.to_array(),
        measured_error_mm: m_to_mm(m.error_m),
        measured_orientation_error_deg: m.orientation_error_rad.map(f64::to_degrees),
        resolution_mm: m_to_mm(m.resolution_m),
    }
}

/// The end of a single move: says how a wait ended, and stops the arm for
/// a signal that came after the goal was sent. `code` is the exit code
/// when neither a signal nor the wait says otherwise.
pub(crate) fn finish_move<B: armctl::servo::ServoBus>(
    mover: &mut Mover<'_, B>,
    waited: Option<WaitOutcome>,
    timeout: Duration,
    code: ExitCode,
) -> crate::exit::CliResult<ExitCode> {
    match waited {
        Some(WaitOutcome::Interrupted) => Ok(stopped_by_signal(mover.arm())),
        Some(WaitOutcome::TimedOut) => {
            crate::say::error(&format!(
                "the servos had not arrived after {} s; {}",
                timeout.as_secs_f64(),
                stop_text(mover.arm())
            ));
            Ok(code)
        }
        _ if signals::raised() => interrupted(mover),
        _ => Ok(code),
    }
}
