//! A wake-up another thread raises: it ends a loop's wait between cycles
//! early (a target arrived), so the loop acts on it at once.

use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Instant;

/// Raised by any thread, taken by the one loop that waits on it.
#[derive(Debug, Default)]
pub struct Wake {
    raised: Mutex<bool>,
    changed: Condvar,
}

impl Wake {
    /// Not raised.
    pub fn new() -> Wake {
        Wake::default()
    }

    /// Raises it: the loop's wait ends now (or its next wait at once).
    pub fn raise(&self) {
        *self.raised.lock().unwrap_or_else(PoisonError::into_inner) = true;
        self.changed.notify_one();
    }

    /// Waits until it is raised (true, and it is lowered again) or
    /// `deadline` passes (false).
    pub fn wait_until(&self, deadline: Instant) -> bool {
        let mut raised = self.raised.lock().unwrap_or_else(PoisonError::into_inner);
        loop {
            if *raised {
                *raised = false;
                return true;
            }
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            raised = self
                .changed
                .wait_timeout(raised, deadline - now)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::time::Duration;

    #[test]
    fn a_raise_ends_the_wait_once_and_a_deadline_ends_it_unraised() {
        let wake = Arc::new(Wake::new());
        let far = Instant::now() + Duration::from_secs(30);
        let other = Arc::clone(&wake);
        let raiser = std::thread::spawn(move || other.raise());
        assert!(wake.wait_until(far));
        raiser.join().ok();
        // Lowered by the wait that took it: the next wait runs to its deadline.
        let soon = Instant::now() + Duration::from_millis(20);
        assert!(!wake.wait_until(soon));
        assert!(Instant::now() >= soon);
    }
}
