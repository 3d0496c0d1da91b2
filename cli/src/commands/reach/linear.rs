//! `reach --linear`: one target along the straight line from where the
//! tool is, the path solved before anything is sent (refused with where
//! and why), then run on the library's control cycle.

use super::{LinearOut, Reacher};
use crate::exit::{self};
use crate::report::{self};
use crate::waiting::{finish_move, outcome_name, print_goals};
use armctl::ik::Goal;
use armctl::motion::linear::Timing;
use armctl::servo::WaitOutcome;
use armctl::units::m_to_mm;
use glam::DVec3;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// The line of a refused `reach --linear --json`.
#[derive(serde::Serialize)]
struct LinearRefused {
    target: [f64; 3],
    refused_at: [f64; 3],
    fraction: f64,
    why: String,
}

/// How a straight move ended, for its text.
struct Said {
    outcome: WaitOutcome,
    /// The frames sent.
    sent: usize,
    /// How far along the line the tool point came, 0 to 1.
    came: f64,
    measured_error_m: f64,
}

/// The text of a straight move: the line, the goals sent last, how it
/// ended.
fn print_line(
    path: &armctl::motion::linear::LinearPlan,
    t: DVec3,
    servos: &crate::report::ByName<crate::report::GoalOut>,
    said: &Said,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    writeln!(
        out,
        "straight line ({:.4}, {:.4}, {:.4}) → ({:.4}, {:.4}, {:.4}) m: {} goals in {:.2} s, at most {:.3} mm off the line",
        path.from.x,
        path.from.y,
        path.from.z,
        t.x,
        t.y,
        t.z,
        path.frames.len(),
        path.period.as_secs_f64() * path.frames.len() as f64,
        m_to_mm(path.largest_deviation_m)
    )?;
    print_goals(out, servos)?;
    writeln!(
        out,
        "after the move ({}): {} of {} goals sent, the tool point {:.0} % of the way, measured error {:.3} mm",
        outcome_name(said.outcome),
        said.sent,
        path.frames.len(),
        said.came * 100.0,
        m_to_mm(said.measured_error_m)
    )?;
    Ok(())
}

impl Reacher<'_> {
    /// A line that cannot be followed: where and why, exit 4, nothing sent.
    fn line_refused(
        &self,
        t: DVec3,
        r: armctl::motion::linear::PathRefusal,
        out: &mut dyn Write,
    ) -> crate::exit::CliResult<ExitCode> {
        crate::say::error(&format!(
            "the straight line to ({:.4}, {:.4}, {:.4}) cannot be followed: {r}",
            t.x, t.y, t.z
        ));
        if self.json_out {
            report::json_line(
                out,
                &LinearRefused {
                    target: t.to_array(),
                    refused_at: r.at.to_array(),
                    fraction: r.fraction,
                    why: r.why,
                },
            )?;
        }
        Ok(exit::Exit::NotReached.into())
    }

    /// One target reached along the straight line: the path solved first
    /// (refused with where and why, exit 4, nothing sent), then streamed.
    pub(super) fn linear(
        &mut self,
        t: DVec3,
        timing: Timing,
        timeout: Duration,
        stop: &AtomicBool,
        out: &mut dyn Write,
    ) -> crate::exit::CliResult<ExitCode> {
        use armctl::motion::linear::{progress, LinearError};
        let moved = match self.mover.move_linear(t, self.orientation, timing, stop) {
            Ok(m) => m,
            Err(LinearError::Arm(e)) => return Err(crate::refusals::move_error(e.error)),
            Err(LinearError::Refused(r)) => return self.line_refused(t, r, out),
        };
        let path = moved.plan;
        let (outcome, sent, measured) =
            self.where_it_ended(&moved.ended, t, path.frames.len(), timeout, stop)?;
        let last = self.mover.current().clone();
        let servos = report::goals(self.config, &self.mover.arm().last_command());
        let e = self
            .config
            .ik
            .effector_m(&self.config.skeleton.forward(&last));
        let came = progress(measured.effector_m, path.from, t);
        if self.json_out {
            report::json_line(
                out,
                &LinearOut {
                    target: t.to_array(),
                    goal: self.goal_name(),
                    from: path.from.to_array(),
                    frames: path.frames.len(),
                    duration_s: path.period.as_secs_f64() * path.frames.len() as f64,
                    largest_deviation_mm: m_to_mm(path.largest_deviation_m),
                    error_mm: m_to_mm((e - t).length()),
                    outcome: outcome_name(outcome),
                    frames_sent: sent,
                    measured_effector: measured.effector_m.to_array(),
                    measured_error_mm: m_to_mm(measured.error_m),
                    progress: came,
                    servos,
                },
            )?;
        } else {
            let said = Said {
                outcome,
                sent,
                came,
                measured_error_m: measured.error_m,
            };
            print_line(&path, t, &servos, &said, out)?;
        }
        if outcome == WaitOutcome::Interrupted {
            eprintln!(
                "armctl: the straight-line move was stopped {:.0} % of the way, at ({:.4}, {:.4}, {:.4}) m",
                came * 100.0,
                measured.effector_m.x,
                measured.effector_m.y,
                measured.effector_m.z
            );
        }
        finish_move(&mut self.mover, Some(outcome), timeout, ExitCode::SUCCESS).map(|code| {
            if outcome == WaitOutcome::TimedOut {
                exit::Exit::TimedOut.into()
            } else {
                code
            }
        })
    }

    /// How a line that was sent ended: the servos trail the goals, so a
    /// line sent whole ends when they have arrived at the last (or were
    /// stopped); one interrupted is at rest already, where it stopped.
    /// The outcome, the frames sent, and where the tool point is.
    fn where_it_ended(
        &mut self,
        ended: &armctl::motion::linear::Ended,
        t: DVec3,
        frames: usize,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> crate::exit::CliResult<(WaitOutcome, usize, armctl::motion::Arrival)> {
        use armctl::motion::linear::Ended;
        let goal = Goal::Reach(t);
        Ok(match ended {
            Ended::Done => {
                let m = self.mover.follow(&goal, timeout, stop)?;
                (m.outcome, frames, m)
            }
            Ended::Interrupted { sent } => {
                let m = self.mover.measure(&goal, WaitOutcome::Interrupted)?;
                (WaitOutcome::Interrupted, *sent, m)
            }
        })
    }
}
