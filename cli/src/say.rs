//! The one place the command line prints `error:`: every message that ends
//! a command, or a stream's line, goes through [`error`], so they all read
//! alike (and a test can find them).

/// Prints `error: TEXT` on stderr.
pub(crate) fn error(text: &str) {
    eprintln!("error: {text}");
}

/// Writes `error: TEXT` as a line of `out` (a console's answer, such as
/// `armctl sim`'s on its stdout).
pub(crate) fn error_to(out: &mut dyn std::io::Write, text: &str) -> std::io::Result<()> {
    writeln!(out, "error: {text}")
}
