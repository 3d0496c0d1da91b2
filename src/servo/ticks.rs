//! Conversion between DOF angles and servo position ticks: the one place,
//! and it takes the family's table (its ticks a turn and the tick at the
//! centre of the range: 4096 and 2048 in the Dynamixel X series).
//! Conversion rounds to the nearest tick: truncation would bias every goal
//! toward zero.

use super::table::ControlTable;
use super::Direction;
use std::f64::consts::TAU;

impl ControlTable {
    /// The exact (unrounded) ticks for a DOF angle:
    /// `centre + zero_offset + direction × angle × ticks_per_turn/2π`.
    pub fn exact_ticks(&self, angle_rad: f64, direction: Direction, zero_offset_ticks: i32) -> f64 {
        let turns = direction.sign() * angle_rad / TAU;
        self.ticks_centre as f64 + f64::from(zero_offset_ticks) + turns * self.ticks_per_turn
    }

    /// Ticks for a DOF angle, rounded to the nearest tick.
    pub fn ticks_for(&self, angle_rad: f64, direction: Direction, zero_offset_ticks: i32) -> i64 {
        let turns = direction.sign() * angle_rad / TAU;
        self.ticks_centre
            + i64::from(zero_offset_ticks)
            + (turns * self.ticks_per_turn).round() as i64
    }

    /// DOF angle for a tick value: the inverse of [`ControlTable::ticks_for`].
    pub fn angle_of(&self, ticks: i64, direction: Direction, zero_offset_ticks: i32) -> f64 {
        let from_zero = (ticks - self.ticks_centre - i64::from(zero_offset_ticks)) as f64;
        direction.sign() * from_zero / self.ticks_per_turn * TAU
    }

    /// Ticks a DOF angle spans with this direction, rounded (no offset).
    pub fn span_ticks(&self, angle_rad: f64, direction: Direction) -> i64 {
        (direction.sign() * angle_rad / TAU * self.ticks_per_turn).round() as i64
    }

    /// One tick as an angle, radians.
    pub fn rad_per_tick(&self) -> f64 {
        TAU / self.ticks_per_turn
    }

    /// The highest tick of one turn (4095 in the X series).
    pub fn ticks_max(&self) -> i64 {
        self.ticks_per_turn as i64 - 1
    }

    /// The Goal Position range a servo of the family takes in `mode`, ticks:
    /// one turn, or as many as it counts.
    pub fn position_range_ticks(&self, mode: super::OperatingMode) -> (i64, i64) {
        if mode.is_one_turn() {
            (0, self.ticks_max())
        } else {
            (
                -self.extended_position_max_ticks,
                self.extended_position_max_ticks,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::servo::{Direction, X_SERIES};
    use std::f64::consts::TAU;

    #[test]
    fn centre_and_quarter_turns() {
        let t = X_SERIES;
        assert_eq!(t.ticks_for(0.0, Direction::Normal, 0), 2048);
        assert_eq!(t.ticks_for(TAU / 4.0, Direction::Normal, 0), 3072);
        assert_eq!(t.ticks_for(TAU / 4.0, Direction::Reversed, 0), 1024);
        assert_eq!(t.ticks_for(0.0, Direction::Normal, -100), 1948);
        assert_eq!(t.ticks_max(), 4095);
    }

    #[test]
    fn rounds_instead_of_truncating() {
        // 0.9 of a tick must become 1, not 0.
        let t = X_SERIES;
        let tick = t.rad_per_tick();
        assert_eq!(t.ticks_for(0.9 * tick, Direction::Normal, 0), 2049);
        assert_eq!(t.ticks_for(-0.9 * tick, Direction::Normal, 0), 2047);
    }

    #[test]
    fn round_trip_within_half_a_tick() {
        let t = X_SERIES;
        let half_tick = t.rad_per_tick() / 2.0;
        for i in -100..=100 {
            let a = f64::from(i) * 0.0271;
            for dir in [Direction::Normal, Direction::Reversed] {
                let k = t.ticks_for(a, dir, 37);
                assert!((t.angle_of(k, dir, 37) - a).abs() <= half_tick + 1e-12);
                assert!((t.exact_ticks(a, dir, 37) - k as f64).abs() <= 0.5 + 1e-9);
            }
        }
    }

    #[test]
    fn another_family_counts_its_own_turn() {
        // 1024 ticks a turn, 512 at the centre.
        let t = crate::servo::ControlTable {
            ticks_per_turn: 1024.0,
            ticks_centre: 512,
            ..X_SERIES
        };
        assert_eq!(t.ticks_for(TAU / 4.0, Direction::Normal, 0), 768);
        assert_eq!(t.ticks_max(), 1023);
        assert!((t.angle_of(256, Direction::Normal, 0) + TAU / 4.0).abs() < 1e-12);
    }
}
