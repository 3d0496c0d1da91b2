//! A stream of goals on stdin (`solve -`, `reach -`, `point -`): each line
//! read as a goal, a line that is bad or whose goal is refused reported by
//! its number (stderr, and a JSON error line) and counted, and the stream
//! goes on with the next line. One way for every command that streams.

use crate::exit::Outcome;
use crate::input::InputLine;
use crate::orientation::{goal_line, LineGoal};
use crate::report::{self, LineError};
use std::io::Write;

/// How a command reads its stream's lines.
pub(crate) struct Lines<'a> {
    /// For a stream that aims: why a line with an orientation is refused.
    pub(crate) aim_refusal: Option<&'a str>,
    /// Said after a bad line's error (e.g. "; nothing sent").
    pub(crate) bad_line_note: &'a str,
    /// Whether stdout carries JSON lines.
    pub(crate) json_out: bool,
}

impl Lines<'_> {
    /// Runs `act` on `line`'s goal. A blank or comment line gives `None`;
    /// so do a bad line and a goal refused before anything was sent (a
    /// target in a keep-out zone, too far, or without an answer that keeps
    /// out), each reported and counted in `outcome`. Any other error of
    /// `act` ends the stream.
    pub(crate) fn each<T>(
        &self,
        line: InputLine,
        outcome: &mut Outcome,
        out: &mut dyn Write,
        act: impl FnOnce(LineGoal) -> crate::exit::CliResult<T>,
    ) -> crate::exit::CliResult<Option<T>> {
        if line.is_blank_or_comment() {
            return Ok(None);
        }
        let n = line.number;
        let goal = line.text.and_then(|text| goal_line(&text)).and_then(|g| {
            match (self.aim_refusal, g.orientation) {
                (Some(why), Some(_)) => Err(why.to_string()),
                _ => Ok(g),
            }
        });
        let goal = match goal {
            Ok(g) => g,
            Err(e) => {
                outcome.bad_input = true;
                crate::say::error(&format!("line {n}: {e}{}", self.bad_line_note));
                if self.json_out {
                    report::json_line(out, &LineError { line: n, error: &e })?;
                }
                return Ok(None);
            }
        };
        match act(goal) {
            Ok(done) => Ok(Some(done)),
            // Nothing was sent for this line, and the stream goes on.
            Err(e) if crate::refusals::is_line_error(&e) => {
                if crate::refusals::report_line(&e, n, self.json_out, out)? {
                    outcome.bad_input = true;
                } else {
                    outcome.not_reached = true;
                }
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }
}
