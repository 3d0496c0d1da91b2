//! A mutex taken without holding the GIL while it waits: the thread that
//! holds it may need the GIL to finish (to look for Ctrl-C), so waiting
//! with the GIL held could deadlock.

use pyo3::Python;
use std::sync::{Mutex, MutexGuard, TryLockError};
use std::time::Duration;

/// How long to let go of the GIL between tries.
const RETRY: Duration = Duration::from_millis(1);

/// The guard, once the mutex is free; `None` when a thread panicked
/// holding it.
pub(crate) fn without_gil<'a, T>(py: Python<'_>, mutex: &'a Mutex<T>) -> Option<MutexGuard<'a, T>> {
    loop {
        match mutex.try_lock() {
            Ok(guard) => return Some(guard),
            Err(TryLockError::Poisoned(_)) => return None,
            Err(TryLockError::WouldBlock) => py.detach(|| std::thread::sleep(RETRY)),
        }
    }
}
