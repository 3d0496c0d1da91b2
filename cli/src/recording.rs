//! Recording files as the command line takes them: the library's
//! ([`armctl::record::file`], `.mcap` or `.csv` by the extension), with
//! the loops' `--rate` and `--duration` checked and the errors said with
//! what was not done.

use crate::exit::{BadInput, CliError};
use armctl::record::file::FileError;
pub(crate) use armctl::record::file::{unix_ns, Format, Read, Writer, LEADER_TOPIC, TOPIC};
use std::path::Path;

/// Checks a loop's `--rate` (above 0, at most `max_hz`) and `--duration`
/// (above 0), saying what was not done (`nothing was recorded`).
pub(crate) fn check_timing(
    rate_hz: f64,
    max_hz: f64,
    duration_s: Option<f64>,
    not_done: &str,
) -> Result<(), BadInput> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= max_hz) {
        return Err(BadInput(format!(
            "--rate must be above 0 and at most {max_hz} Hz, got {rate_hz}; {not_done}"
        )));
    }
    if let Some(d) = duration_s.filter(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(BadInput(format!(
            "--duration must be above 0 s, got {d}; {not_done}"
        )));
    }
    Ok(())
}

impl From<FileError> for CliError {
    fn from(e: FileError) -> CliError {
        match e {
            FileError::Format { .. } => BadInput(format!("{e}; nothing was done")).into(),
            FileError::Exists { .. } => BadInput(format!("{e} (nothing was recorded)")).into(),
            FileError::Bad { .. } => BadInput(e.to_string()).into(),
            other => CliError::Failure(other.into()),
        }
    }
}

/// Reads a recording (see [`armctl::record::file::read`]). A file that
/// cannot be read, or does not hold one, is bad input, said with where and
/// what was not done (`nothing was sent`).
pub(crate) fn read(path: &Path, not_done: &str) -> crate::exit::CliResult<Read> {
    armctl::record::file::read(path).map_err(|e| match e {
        FileError::Format { .. } => CliError::from(e),
        _ => BadInput(format!("{e}; {not_done}")).into(),
    })
}

/// The format `path` names, or why it names none (nothing was done).
pub(crate) fn format_of(path: &Path) -> Result<Format, BadInput> {
    Format::of(path).map_err(|e| BadInput(format!("{e}; nothing was done")))
}
