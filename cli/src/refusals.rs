//! The safe path's refusals (`armctl::motion`: the keep-out rules and the
//! checks are the library's) as the command line's errors and exit codes
//! (a target in a zone or too far, a pose that enters one: bad input,
//! exit 5; no answer outside the zones: not reached, exit 4), and a stream
//! line's refusal reported while the stream goes on.

use super::exit::{BadInput, CliError, Exit};
use armctl::motion::{MoveError, Refusal};

/// The command line's error for a refusal: bad input, or (no answer
/// outside the zones) the refusal itself, which exits 4.
pub(crate) fn refused(r: Refusal) -> CliError {
    if r.is_bad_goal() {
        BadInput(r.to_string()).into()
    } else {
        r.into()
    }
}

/// The command line's error for a move that was not made.
pub(crate) fn move_error(e: MoveError) -> CliError {
    match e {
        MoveError::Refused(r) => refused(r),
        MoveError::Ik(e) => e.into(),
        MoveError::Chain(e) => e.into(),
        MoveError::Arm(e) => e.into(),
        other => CliError::Failure(anyhow::anyhow!(other)),
    }
}

/// Whether a stream line's error is a keep-out one (the stream goes on).
pub(crate) fn is_line_error(e: &CliError) -> bool {
    matches!(e, CliError::Refused(_) | CliError::BadInput(_))
}

/// Reports a stream line's keep-out error (on stderr, and as a JSON error
/// line); returns whether it was bad input (a target in a zone) rather
/// than a target with no answer outside the zones.
pub(crate) fn report_line(
    e: &CliError,
    n: usize,
    json_out: bool,
    out: &mut dyn std::io::Write,
) -> crate::exit::CliResult<bool> {
    let text = e.to_string();
    crate::say::error(&format!("line {n}: {text}"));
    if json_out {
        super::report::json_line(
            out,
            &super::report::LineError {
                line: n,
                error: &text,
            },
        )?;
    }
    Ok(e.exit() == Exit::BadInput)
}
