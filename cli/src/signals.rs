//! The signals that stop a move: SIGINT (Ctrl-C), SIGTERM (`kill`, a service
//! manager), SIGHUP (the terminal closed) and SIGQUIT (Ctrl-\). Each only
//! raises a flag; the command that is driving the arm looks at it between
//! bus transfers and at least every few tens of milliseconds while it waits
//! for input, brings the arm to a controlled stop, and exits 6. Without this, any of
//! them would end armctl mid-move with the servos still following their
//! last goals.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Raised by any of [`SIGNALS`].
static STOP: AtomicBool = AtomicBool::new(false);
/// The number of the last of them that arrived.
static WHICH: AtomicUsize = AtomicUsize::new(0);

/// The signals caught, with their names for messages.
const SIGNALS: [(libc::c_int, &str); 4] = [
    (libc::SIGINT, "SIGINT (Ctrl-C)"),
    (libc::SIGTERM, "SIGTERM"),
    (libc::SIGHUP, "SIGHUP"),
    (libc::SIGQUIT, "SIGQUIT"),
];

/// Catches the stopping signals from now on; returns the flag they raise.
/// Calling it again is harmless (the handlers are installed once).
pub(crate) fn catch() -> std::io::Result<&'static AtomicBool> {
    static INSTALLED: AtomicBool = AtomicBool::new(false);
    if !INSTALLED.swap(true, Ordering::SeqCst) {
        for (signal, _) in SIGNALS {
            // The number first: whoever sees the flag can then name it.
            signal_hook::flag::register_usize(signal, &WHICH, signal as usize)?;
            signal_hook::flag::register(signal, &STOP)?;
        }
    }
    Ok(&STOP)
}

/// Whether a stopping signal has arrived.
pub(crate) fn raised() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// The name of the signal that arrived last, for messages.
pub(crate) fn name() -> &'static str {
    let n = WHICH.load(Ordering::SeqCst);
    SIGNALS
        .iter()
        .find(|(s, _)| *s as usize == n)
        .map_or("a signal", |(_, name)| name)
}
