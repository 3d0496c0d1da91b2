//! Following a joint through its range, across the tick boundary at the
//! end of a turn (0/4095 in the Dynamixel X series).
//!
//! Present Position in position mode wraps from the turn's last tick to 0;
//! a joint moved by hand across that boundary would otherwise seem to jump a
//! whole turn (the known pitfall of naive min/max tracking). Each reading is
//! unwrapped against the last one (a step of more than half a turn is taken
//! as a wrap), so the range comes out as the joint really moved.

/// The range one servo has been moved through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RangeTracker {
    /// Ticks in a turn, the servo family's.
    turn: i64,
    last_raw: i64,
    unwrapped: i64,
    min: i64,
    max: i64,
}

impl RangeTracker {
    /// Starts at a reading of a servo whose family's table is `table`.
    pub fn new(table: &crate::servo::ControlTable, raw: i64) -> RangeTracker {
        RangeTracker {
            turn: table.ticks_max() + 1,
            last_raw: raw,
            unwrapped: raw,
            min: raw,
            max: raw,
        }
    }

    /// Takes the next reading.
    pub fn update(&mut self, raw: i64) {
        let mut step = (raw - self.last_raw).rem_euclid(self.turn);
        if step > self.turn / 2 {
            step -= self.turn;
        }
        self.unwrapped += step;
        self.last_raw = raw;
        self.min = self.min.min(self.unwrapped);
        self.max = self.max.max(self.unwrapped);
    }

    /// The position now, unwrapped.
    pub fn current(&self) -> i64 {
        self.unwrapped
    }

    /// The range so far, unwrapped: may reach below 0 or past the turn.
    pub fn range(&self) -> (i64, i64) {
        (self.min, self.max)
    }

    /// Whether the range crosses the boundary at the end of the turn,
    /// where position mode cannot follow.
    pub fn crosses_boundary(&self) -> bool {
        self.min < 0 || self.max > self.turn - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::X_SERIES;

    #[test]
    fn follows_a_plain_range() {
        let mut t = RangeTracker::new(&X_SERIES, 2000);
        for raw in [2100, 2500, 1800, 1500, 2000] {
            t.update(raw);
        }
        assert_eq!(t.range(), (1500, 2500));
        assert!(!t.crosses_boundary());
    }

    #[test]
    fn unwraps_across_the_boundary_both_ways() {
        let mut t = RangeTracker::new(&X_SERIES, 4000);
        for raw in [4090, 10, 100] {
            t.update(raw);
        }
        assert_eq!(t.range(), (4000, 4196));
        assert!(t.crosses_boundary());
        let mut t = RangeTracker::new(&X_SERIES, 50);
        for raw in [0, 4050, 3900] {
            t.update(raw);
        }
        assert_eq!(t.range(), (-196, 50));
        assert!(t.crosses_boundary());
    }
}
