//! A loop's pace: when each cycle is due, the wait for it, and how late it
//! began, counted. The control cycle ([`super::Cycle`]) and a recording
//! ([`super::record::record`]) keep time by it, so every loop of the
//! library falls behind and catches up the same way: after an overrun of
//! more than a period it goes on from now, never running the cycles it
//! missed in a burst.

use super::cycle_stats::CycleStats;
use super::wake::Wake;
use std::time::{Duration, Instant};

/// When the next cycle of a loop is due.
#[derive(Debug)]
pub(crate) struct Pace {
    period: Option<Duration>,
    due: Instant,
}

impl Pace {
    /// A pace of one cycle each `period` (`None`: each at once, as fast as
    /// the loop goes), the first due now.
    pub(crate) fn new(period: Option<Duration>) -> Pace {
        Pace {
            period,
            due: Instant::now(),
        }
    }

    /// Waits, when paced, until the cycle is due (its lateness counted
    /// into `stats`) or until `wake` is raised before it (true: the caller
    /// runs between cycles, and the cycle stays due).
    pub(crate) fn wait(&mut self, wake: Option<&Wake>, stats: &mut CycleStats) -> bool {
        let Some(period) = self.period else {
            return false;
        };
        let now = Instant::now();
        if now < self.due {
            match wake {
                Some(wake) => {
                    if wake.wait_until(self.due) {
                        return true;
                    }
                }
                None => std::thread::sleep(self.due - now),
            }
        }
        let late = Instant::now().saturating_duration_since(self.due);
        stats.lateness.add(late);
        if late > period / 2 {
            stats.late_cycles += 1;
        }
        false
    }

    /// The cycle that was due has run: the next is due a period on, or now
    /// after an overrun of more than a period. Unpaced, at once.
    pub(crate) fn advance(&mut self) {
        let Some(period) = self.period else {
            return;
        };
        let next = self.due + period;
        let now = Instant::now();
        self.due = if now > next + period { now } else { next };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loop_that_overran_goes_on_from_now_without_a_burst() {
        let period = Duration::from_millis(5);
        let mut pace = Pace::new(Some(period));
        let mut stats = CycleStats::default();
        assert!(!pace.wait(None, &mut stats));
        // An overrun of eight periods (a stall of the disk, the machine).
        std::thread::sleep(period * 8);
        pace.advance();
        let t0 = Instant::now();
        assert!(!pace.wait(None, &mut stats));
        assert_eq!(
            stats.late_cycles, 0,
            "the cycle after a stall is not late: it is due now"
        );
        pace.advance();
        // The next is a whole period on, not at once to catch up.
        assert!(!pace.wait(None, &mut stats));
        assert!(t0.elapsed() >= period * 9 / 10, "{:?}", t0.elapsed());
        assert_eq!(stats.lateness.count(), 3);
    }
}
