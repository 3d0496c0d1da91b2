//! How far from the arm a target may be before it is taken for a typo.
//!
//! `reach 250 100 200` (millimetres typed where metres are meant) asks for a
//! point 335 m away: the closest-pose rule would stretch the arm full length
//! toward it and send that. A target farther from the arm's base than
//! `[workspace] max_target_m` (by default three times the arm's reach) is
//! refused instead, before anything moves. Aiming (`point`) is about a
//! direction, so far targets are its business; only ones beyond
//! `max_aim_m` (1 km by default) are refused as absurd.

use glam::DVec3;

/// How many times the arm's reach a target may be from its base, unless the
/// config says otherwise.
pub const DEFAULT_TARGET_REACHES: f64 = 3.0;

/// How far an aim target may be, unless the config says otherwise, metres.
pub const DEFAULT_MAX_AIM_M: f64 = 1000.0;

/// The bounds a config's targets are checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetBound {
    /// The arm's base: its highest movable joint (fixed, whatever the pose),
    /// base frame, metres.
    pub base_m: DVec3,
    /// How far the tool point can be from the base, metres.
    pub reach_m: f64,
    /// Farther than this from the base, a target to reach is refused, metres.
    pub max_target_m: f64,
    /// Farther than this, a target to aim at is refused, metres.
    pub max_aim_m: f64,
}

/// A target refused before anything was solved or sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetRefused {
    /// A coordinate is not a finite number.
    NotFinite {
        /// The target as given.
        target_m: DVec3,
    },
    /// Farther from the base than the bound.
    TooFar {
        /// The target as given.
        target_m: DVec3,
        /// Its distance from the base, metres.
        distance_m: f64,
        /// The arm's reach, metres.
        reach_m: f64,
        /// The bound it broke, metres.
        bound_m: f64,
        /// Whether it was a target to aim at (`max_aim_m`) rather than to
        /// reach (`max_target_m`).
        aim: bool,
    },
}

impl std::fmt::Display for TargetRefused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            TargetRefused::NotFinite { target_m } => {
                write!(f, "the target {target_m} m is not three finite numbers")
            }
            TargetRefused::TooFar {
                target_m,
                distance_m,
                reach_m,
                bound_m,
                aim,
            } => {
                let key = if aim { "max_aim_m" } else { "max_target_m" };
                write!(
                    f,
                    "the target ({}, {}, {}) m is {distance_m:.1} m from the arm's base; the arm reaches {reach_m:.3} m and targets beyond {bound_m:.3} m are refused ([workspace] {key})",
                    target_m.x, target_m.y, target_m.z
                )?;
                if !aim {
                    let mm = target_m / 1000.0;
                    write!(
                        f,
                        ". Are the numbers millimetres? In metres that is {} {} {}",
                        mm.x, mm.y, mm.z
                    )?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for TargetRefused {}

impl TargetBound {
    /// Checks a target to reach: finite, and within `max_target_m` of the
    /// base.
    pub fn check_reach(&self, target_m: DVec3) -> Result<(), TargetRefused> {
        self.check(target_m, self.max_target_m, false)
    }

    /// Checks a target to aim at: finite, and within `max_aim_m`.
    pub fn check_aim(&self, target_m: DVec3) -> Result<(), TargetRefused> {
        self.check(target_m, self.max_aim_m, true)
    }

    fn check(&self, target_m: DVec3, bound_m: f64, aim: bool) -> Result<(), TargetRefused> {
        if !target_m.is_finite() {
            return Err(TargetRefused::NotFinite { target_m });
        }
        let distance_m = (target_m - self.base_m).length();
        if distance_m > bound_m {
            return Err(TargetRefused::TooFar {
                target_m,
                distance_m,
                reach_m: self.reach_m,
                bound_m,
                aim,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bound() -> TargetBound {
        TargetBound {
            base_m: DVec3::new(0.0, 0.0, 0.1),
            reach_m: 0.5,
            max_target_m: 1.5,
            max_aim_m: 1000.0,
        }
    }

    #[test]
    fn a_target_in_millimetres_is_refused_with_the_metres_it_may_mean() {
        let b = bound();
        assert_eq!(b.check_reach(DVec3::new(0.25, 0.1, 0.2)), Ok(()));
        // Exactly at the bound is still taken; just past it is not.
        assert_eq!(b.check_reach(DVec3::new(1.5, 0.0, 0.1)), Ok(()));
        assert!(b.check_reach(DVec3::new(1.5001, 0.0, 0.1)).is_err());
        let e = b.check_reach(DVec3::new(250.0, 100.0, 200.0));
        let text = e.map_err(|e| e.to_string()).err().unwrap_or_default();
        assert!(text.contains("the arm reaches 0.500 m"), "{text}");
        assert!(text.contains("max_target_m"), "{text}");
        assert!(text.contains("In metres that is 0.25 0.1 0.2"), "{text}");
    }

    #[test]
    fn aiming_takes_far_targets_but_not_absurd_or_non_finite_ones() {
        let b = bound();
        assert_eq!(b.check_aim(DVec3::new(250.0, 100.0, 200.0)), Ok(()));
        let far = b.check_aim(DVec3::new(1e6, 0.0, 0.0));
        assert!(
            matches!(far, Err(TargetRefused::TooFar { aim: true, .. })),
            "{far:?}"
        );
        let text = far.map_err(|e| e.to_string()).err().unwrap_or_default();
        assert!(!text.contains("millimetres"), "{text}");
        for t in [
            DVec3::new(f64::NAN, 0.0, 0.0),
            DVec3::new(0.0, f64::INFINITY, 0.0),
        ] {
            assert!(matches!(
                b.check_aim(t),
                Err(TargetRefused::NotFinite { .. })
            ));
            assert!(matches!(
                b.check_reach(t),
                Err(TargetRefused::NotFinite { .. })
            ));
        }
    }
}
