//! How long a front end may wait for a move to end: a timeout checked
//! once, here, for every front end.

use std::time::Duration;

/// The longest wait taken, seconds: a day. Longer is a typo, not a wait.
pub const MAX_WAIT_S: f64 = 86_400.0;

/// A timeout that is not a number of seconds above 0 and at most a day.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("must be a number of seconds above 0 and at most {MAX_WAIT_S} (a day), got {0}")]
pub struct BadTimeout(pub f64);

/// `seconds` as a wait's timeout.
pub fn wait_timeout(seconds: f64) -> Result<Duration, BadTimeout> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_WAIT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(BadTimeout(seconds))
    }
}
