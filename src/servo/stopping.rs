//! Where a moving servo comes to rest, and with what deceleration.
//!
//! A servo under a position profile re-plans from its present position and
//! velocity whenever it is given a new goal. Goal := present position makes
//! it brake at Profile Acceleration, pass that point by v²/2a and come back.
//! A controlled stop instead gives it the point where it comes to rest
//! braking at the stop deceleration, and that deceleration as its Profile
//! Acceleration: it slows down along its way and halts there, never turning
//! back. This module is that computation alone, in ticks and the family's
//! units, with no bus.

use super::table::ControlTable;

/// The units a stop is planned in: the family's, and the stop's own
/// deceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopProfile {
    /// Ticks per second in one unit of Present Velocity.
    pub ticks_per_s_per_velocity_unit: f64,
    /// Ticks per second² in one unit of Profile Acceleration.
    pub ticks_per_s2_per_acceleration_unit: f64,
    /// The stop's deceleration, Profile Acceleration units.
    pub deceleration_units: u32,
    /// The largest Profile Acceleration the servos take (the hardest
    /// braking they can give), units.
    pub max_acceleration_units: u32,
}

impl StopProfile {
    /// The stop in `table`'s units, braking at `deceleration_units`
    /// (at least 1, at most what the family takes).
    pub fn new(table: &ControlTable, deceleration_units: u32) -> StopProfile {
        let max = table.profile_acceleration_max_units;
        StopProfile {
            ticks_per_s_per_velocity_unit: table.ticks_per_s_per_velocity_unit(),
            ticks_per_s2_per_acceleration_unit: table.ticks_per_s2_per_acceleration_unit(),
            deceleration_units: deceleration_units.clamp(1, max),
            max_acceleration_units: max,
        }
    }
}

/// Where one servo is sent by a controlled stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stopping {
    /// The goal: where it comes to rest, within its limits, ticks.
    pub goal_ticks: i64,
    /// The Profile Acceleration that brings it to rest there, units; `None`
    /// for a servo at rest (its own profile stays).
    pub acceleration_units: Option<u32>,
    /// How long braking takes, seconds (0 at rest).
    pub braking_s: f64,
}

/// The controlled stop of a servo at `position_ticks` moving at
/// `velocity_units` (Present Velocity, signed as ticks grow), whose goal
/// reaches it `lead_s` after these were read (it keeps moving meanwhile),
/// within `limits` (min, max) ticks, heading for `heading_ticks` (its Goal
/// Position, where it was read).
///
/// The goal is the rest point under `profile`'s deceleration, rounded on
/// along the way it goes (a goal a fraction short would make it turn back);
/// where a limit comes first, the limit, braking harder to stop there (up to
/// the servos' hardest). A servo never goes past the goal it was heading
/// for, so where that goal lies ahead and comes first it is the rest point,
/// braking harder as at a limit: a read that took long (a busy machine)
/// adds the lead it measured to the way on, and must not carry the servo
/// past where it was going anyway. A servo at rest keeps its position,
/// clamped.
pub fn stopping_point(
    position_ticks: i64,
    velocity_units: i64,
    lead_s: f64,
    limits: (i64, i64),
    heading_ticks: Option<i64>,
    profile: &StopProfile,
) -> Stopping {
    let (mut lo, mut hi) = limits;
    if velocity_units == 0 {
        return Stopping {
            goal_ticks: position_ticks.clamp(lo, hi),
            acceleration_units: None,
            braking_s: 0.0,
        };
    }
    let dir = velocity_units.signum();
    // The goal ahead bounds the way on as a limit does (a goal behind: the
    // servo is braking to turn back, and the stop keeps it from turning).
    match heading_ticks {
        Some(goal) if dir > 0 && goal >= position_ticks => hi = hi.min(goal).max(lo),
        Some(goal) if dir < 0 && goal <= position_ticks => lo = lo.max(goal).min(hi),
        _ => {}
    }
    let speed = velocity_units.unsigned_abs() as f64 * profile.ticks_per_s_per_velocity_unit;
    let per_unit = profile.ticks_per_s2_per_acceleration_unit;
    let lead_ticks = speed * lead_s.max(0.0);
    let braking_ticks = speed * speed / (2.0 * f64::from(profile.deceleration_units) * per_unit);
    let rest = position_ticks as f64 + dir as f64 * (lead_ticks + braking_ticks);
    let rest_ticks = if dir > 0 {
        rest.ceil() as i64
    } else {
        rest.floor() as i64
    };
    let goal_ticks = rest_ticks.clamp(lo, hi);
    let mut units = profile.deceleration_units;
    if goal_ticks != rest_ticks {
        // The limit (or the goal ahead) is nearer than the stopping
        // distance: brake harder.
        let room = (goal_ticks - position_ticks) as f64 * dir as f64 - lead_ticks;
        units = if room > 0.0 {
            let needed = speed * speed / (2.0 * room) / per_unit;
            (needed.ceil() as u32).max(units)
        } else {
            profile.max_acceleration_units
        }
        .min(profile.max_acceleration_units);
    }
    Stopping {
        goal_ticks,
        acceleration_units: Some(units),
        braking_s: speed / (f64::from(units) * per_unit),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::X_SERIES;

    /// The X series stopping at 43 units (≈ 923 °/s², what the default arm
    /// gets: its 90 °/s profile to rest in 100 ms).
    fn x_stop() -> StopProfile {
        StopProfile::new(&X_SERIES, 43)
    }

    /// v²/2a in ticks for `velocity_units` braking at `units`.
    fn closed_form(velocity_units: i64, units: u32) -> f64 {
        let v = velocity_units.abs() as f64 * 0.229 * 4096.0 / 60.0;
        let a = f64::from(units) * 214.577 * 4096.0 / 3600.0;
        v * v / (2.0 * a)
    }

    #[test]
    fn the_rest_point_is_v_squared_over_2a_ahead_either_way() {
        let p = x_stop();
        let d = closed_form(66, 43);
        assert!((d - 50.7).abs() < 0.1, "{d}");
        let up = stopping_point(2000, 66, 0.0, (0, 4095), None, &p);
        assert_eq!(up.goal_ticks, 2000 + d.ceil() as i64);
        assert_eq!(up.acceleration_units, Some(43));
        let down = stopping_point(2000, -66, 0.0, (0, 4095), None, &p);
        assert_eq!(down.goal_ticks, 2000 - d.ceil() as i64);
        assert_eq!(down.acceleration_units, Some(43));
        // 66 units (90.7 °/s) to rest at 43 units (923 °/s²): 98 ms.
        assert!((up.braking_s - 0.0983).abs() < 0.001, "{}", up.braking_s);
        assert_eq!(up.braking_s, down.braking_s);
    }

    #[test]
    fn the_goal_is_rounded_on_never_short() {
        let p = x_stop();
        for v in [1, 7, 33, 66, 200, -1, -7, -33, -66, -200] {
            let s = stopping_point(1000, v, 0.0, (0, 4095), None, &p);
            let d = (s.goal_ticks - 1000) as f64 * v.signum() as f64;
            let exact = closed_form(v, 43);
            assert!(d >= exact && d < exact + 1.0, "v {v}: {d} vs {exact}");
        }
    }

    #[test]
    fn what_it_travels_before_the_goal_arrives_is_added() {
        let p = x_stop();
        let v = 66.0 * 0.229 * 4096.0 / 60.0;
        let s = stopping_point(2000, 66, 0.002, (0, 4095), None, &p);
        let expected = 2000.0 + closed_form(66, 43) + v * 0.002;
        assert_eq!(s.goal_ticks, expected.ceil() as i64);
    }

    #[test]
    fn near_a_limit_it_brakes_harder_to_stop_at_the_limit() {
        let p = x_stop();
        // 20 ticks from the max, half the stopping distance.
        let s = stopping_point(3000, 66, 0.0, (1000, 3020), None, &p);
        assert_eq!(s.goal_ticks, 3020);
        let units = s.acceleration_units.unwrap_or(0);
        // Braking at `units` stops within the 20 ticks; one unit less would not.
        assert!(closed_form(66, units) <= 20.0, "{units}");
        assert!(closed_form(66, units - 1) > 20.0, "{units}");
        // The other way, near the min.
        let s = stopping_point(1010, -66, 0.0, (1000, 3020), None, &p);
        assert_eq!(s.goal_ticks, 1000);
        assert!(closed_form(66, s.acceleration_units.unwrap_or(0)) <= 10.0);
        // At the limit already: the hardest the servo gives.
        let s = stopping_point(3020, 66, 0.0, (1000, 3020), None, &p);
        assert_eq!(s.goal_ticks, 3020);
        assert_eq!(s.acceleration_units, Some(32_767));
        // Moving away from a near limit changes nothing.
        let s = stopping_point(3000, -66, 0.0, (1000, 3020), None, &p);
        assert_eq!(s.acceleration_units, Some(43));
    }

    #[test]
    fn a_servo_at_rest_keeps_its_position_and_profile() {
        let p = x_stop();
        let s = stopping_point(1234, 0, 0.01, (0, 4095), None, &p);
        assert_eq!(s.goal_ticks, 1234);
        assert_eq!(s.acceleration_units, None);
        assert_eq!(s.braking_s, 0.0);
        // Pushed past its limit by hand: held at the limit, never sent outside.
        let s = stopping_point(4000, 0, 0.0, (0, 3000), None, &p);
        assert_eq!(s.goal_ticks, 3000);
    }

    #[test]
    fn it_never_goes_past_the_goal_it_was_heading_for() {
        let p = x_stop();
        // Heading for 2030, 30 ticks on, inside its 51-tick stopping
        // distance: the stop is at the goal, braking harder.
        let s = stopping_point(2000, 66, 0.0, (0, 4095), Some(2030), &p);
        assert_eq!(s.goal_ticks, 2030);
        let units = s.acceleration_units.unwrap_or(0);
        assert!(closed_form(66, units) <= 30.0, "{units}");
        // A read that took 400 ms (a busy machine) would carry it 410 ticks
        // on: still no further than its goal.
        let s = stopping_point(2000, 66, 0.4, (0, 4095), Some(2057), &p);
        assert_eq!(s.goal_ticks, 2057);
        let s = stopping_point(2000, -66, 0.4, (0, 4095), Some(1943), &p);
        assert_eq!(s.goal_ticks, 1943);
        // A goal beyond the rest point changes nothing.
        let far = stopping_point(2000, 66, 0.0, (0, 4095), Some(3000), &p);
        assert_eq!(far, stopping_point(2000, 66, 0.0, (0, 4095), None, &p));
        // A goal behind (braking to turn back): the stop goes on to rest
        // ahead, never back.
        let behind = stopping_point(2000, 66, 0.0, (0, 4095), Some(1500), &p);
        assert_eq!(behind, far);
        // A limit nearer than the goal still comes first.
        let s = stopping_point(2000, 66, 0.0, (0, 2010), Some(2030), &p);
        assert_eq!(s.goal_ticks, 2010);
    }
}
