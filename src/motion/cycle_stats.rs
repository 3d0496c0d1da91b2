//! How a control loop kept time: each cycle's duration and its lateness
//! (how long after its due time it began), as a histogram that is
//! allocated once and then only counted into, so a loop that runs for days
//! keeps its figures exact to the bucket in constant memory and without
//! allocating in its cycle.

use std::time::Duration;

/// The width of a histogram bucket, microseconds: the figures' resolution.
pub const BUCKET_US: u64 = 10;

/// The longest time a bucket holds, microseconds; longer ones are counted
/// apart, the longest kept.
pub const HISTOGRAM_SPAN_US: u64 = 100_000;

const BUCKETS: usize = (HISTOGRAM_SPAN_US / BUCKET_US) as usize;

/// Durations counted into buckets of [`BUCKET_US`], with their quantiles.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Box<[u32]>,
    /// Durations beyond [`HISTOGRAM_SPAN_US`].
    beyond: u64,
    total: u64,
    max_us: u64,
    sum_us: u128,
}

impl Default for Histogram {
    fn default() -> Histogram {
        Histogram {
            counts: vec![0; BUCKETS].into_boxed_slice(),
            beyond: 0,
            total: 0,
            max_us: 0,
            sum_us: 0,
        }
    }
}

impl Histogram {
    /// Counts one duration.
    pub fn add(&mut self, d: Duration) {
        let us = u64::try_from(d.as_micros()).unwrap_or(u64::MAX);
        self.total += 1;
        self.max_us = self.max_us.max(us);
        self.sum_us += u128::from(us);
        match usize::try_from(us / BUCKET_US)
            .ok()
            .and_then(|i| self.counts.get_mut(i))
        {
            Some(c) => *c = c.saturating_add(1),
            None => self.beyond += 1,
        }
    }

    /// Durations counted.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The quantile `q` (0 to 1) of the durations, microseconds: the upper
    /// edge of the bucket it falls in (the longest duration when it falls
    /// beyond the buckets); 0 before any.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        // The rank of the quantile, 1-based: at least the first.
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen >= rank {
                let edge = (i as u64 + 1) * BUCKET_US;
                return edge.min(self.max_us.max(1)) as f64;
            }
        }
        self.max_us as f64
    }

    /// The longest duration, microseconds.
    pub fn max_us(&self) -> f64 {
        self.max_us as f64
    }

    /// The mean, microseconds (0 before any).
    pub fn mean_us(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.sum_us as f64 / self.total as f64
        }
    }
}

/// A control loop's timing over its run.
#[derive(Debug, Clone, Default)]
pub struct CycleStats {
    /// Each cycle's work: its write, its read and its health check, from
    /// its start to its end.
    pub cycle: Histogram,
    /// How long after its due time each cycle began (0 unpaced).
    pub lateness: Histogram,
    /// Cycles that began more than half a period after their due time.
    pub late_cycles: u64,
}

/// [`CycleStats`] as figures, microseconds (the JSON keys of a loop's
/// summary).
#[derive(serde::Serialize, Debug, Clone, Copy, Default, PartialEq)]
pub struct CycleSummary {
    /// Cycles run.
    pub cycles: u64,
    /// The median cycle time, µs.
    pub cycle_median_us: f64,
    /// The 99th percentile cycle time, µs.
    pub cycle_p99_us: f64,
    /// The 99.9th percentile cycle time, µs.
    pub cycle_p999_us: f64,
    /// The longest cycle, µs.
    pub cycle_max_us: f64,
    /// The median lateness, µs.
    pub late_median_us: f64,
    /// The 99th percentile lateness, µs.
    pub late_p99_us: f64,
    /// The 99.9th percentile lateness, µs.
    pub late_p999_us: f64,
    /// Cycles begun more than half a period late.
    pub late_cycles: u64,
}

impl CycleStats {
    /// The figures so far.
    pub fn summary(&self) -> CycleSummary {
        CycleSummary {
            cycles: self.cycle.count(),
            cycle_median_us: self.cycle.quantile_us(0.5),
            cycle_p99_us: self.cycle.quantile_us(0.99),
            cycle_p999_us: self.cycle.quantile_us(0.999),
            cycle_max_us: self.cycle.max_us(),
            late_median_us: self.lateness.quantile_us(0.5),
            late_p99_us: self.lateness.quantile_us(0.99),
            late_p999_us: self.lateness.quantile_us(0.999),
            late_cycles: self.late_cycles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn us(n: u64) -> Duration {
        Duration::from_micros(n)
    }

    #[test]
    fn quantiles_are_the_buckets_upper_edges() {
        let mut h = Histogram::default();
        assert_eq!(h.quantile_us(0.5), 0.0);
        for i in 1..=1000 {
            h.add(us(i * 10 - 5));
        }
        assert_eq!(h.count(), 1000);
        assert_eq!(h.quantile_us(0.5), 5000.0);
        assert_eq!(h.quantile_us(0.99), 9900.0);
        assert_eq!(h.quantile_us(0.999), 9990.0);
        assert_eq!(h.max_us(), 9995.0);
        assert!((h.mean_us() - 5000.0).abs() < 1e-9);
    }

    #[test]
    fn a_duration_beyond_the_span_is_counted_and_is_the_tail() {
        let mut h = Histogram::default();
        for _ in 0..999 {
            h.add(us(100));
        }
        h.add(Duration::from_secs(2));
        // 100 µs lies in the bucket [100, 110): its upper edge.
        assert_eq!(h.quantile_us(0.5), 110.0);
        assert_eq!(h.quantile_us(1.0), 2_000_000.0);
        assert_eq!(h.max_us(), 2_000_000.0);
    }
}
