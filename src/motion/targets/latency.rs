//! How long targets take from their sender's publish to their Sync Write:
//! the sender's timestamp against the clock once the write is on the wire
//! (the same machine's clock for a sender on loopback; across machines, as
//! good as their clocks agree).

/// The latencies kept (the newest; older ones drop out).
const KEPT: usize = 10_000;

/// Recent latencies, milliseconds.
#[derive(Debug, Default, Clone)]
pub struct Latencies {
    ms: Vec<f64>,
    next: usize,
}

/// Median and 99th percentile of what is kept.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct LatencySummary {
    /// How many the figures are over.
    pub count: usize,
    /// Median, milliseconds.
    pub median_ms: f64,
    /// 99th percentile, milliseconds.
    pub p99_ms: f64,
}

impl Latencies {
    /// Records one, unless it is not a number.
    pub fn record(&mut self, ms: f64) {
        if !ms.is_finite() {
            return;
        }
        if self.ms.len() < KEPT {
            self.ms.push(ms);
        } else {
            self.ms[self.next] = ms;
            self.next = (self.next + 1) % KEPT;
        }
    }

    /// The figures, if any were recorded.
    pub fn summary(&self) -> Option<LatencySummary> {
        let mut sorted = self.ms.clone();
        sorted.sort_by(f64::total_cmp);
        let last = sorted.len().checked_sub(1)?;
        let at = |p: f64| sorted[(last as f64 * p).round() as usize];
        Some(LatencySummary {
            count: sorted.len(),
            median_ms: at(0.5),
            p99_ms: at(0.99),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p99_of_what_is_kept() {
        let mut l = Latencies::default();
        assert_eq!(l.summary(), None);
        for i in 1..=100 {
            l.record(f64::from(i));
        }
        l.record(f64::NAN);
        let s = l.summary().unwrap_or_else(|| panic!("none"));
        assert_eq!((s.count, s.median_ms, s.p99_ms), (100, 51.0, 99.0));
    }
}
