//! The teleoperation jump guard: a leader reading that moved faster than a
//! hand moves a leader (a glitch, a servo that dropped out and came back
//! elsewhere) is not followed. A jump is a glitch only while it is one:
//! once the leader's readings agree with each other again for a few in a
//! row, wherever it now is, the follower is to ease to it and follow
//! again. The bound is an angular speed, so it means the same at every
//! rate and across a missed reading.

use super::teleop::step_from;
use crate::skeleton::JointAngles;
use std::time::Duration;

/// How many readings in a row must agree (each within the speed bound of
/// the one before) before a leader that jumped is followed again.
pub const AGREEING_READINGS: u32 = 5;

/// What to do with a reading of the leader.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Follow it.
    Follow,
    /// Hold: it moved too fast to be a hand. `dof` is the leader's DOF
    /// (its index) that moved the most, at `speed_rad_s`; `jumped` is true
    /// for the reading that jumped, false while the guard waits for the
    /// readings to agree again.
    Hold {
        /// The leader DOF's index.
        dof: usize,
        /// How fast it moved from the reading before, rad/s.
        speed_rad_s: f64,
        /// Whether this reading is the jump itself.
        jumped: bool,
    },
    /// The readings agree again after a jump: ease the follower to this
    /// one, then follow.
    Rejoin,
}

/// The guard, fed each new reading of the leader in turn.
#[derive(Debug, Clone)]
pub struct JumpGuard {
    max_speed_rad_s: f64,
    /// The reading before and when it was taken (time since any fixed
    /// start).
    last: Option<(JointAngles, Duration)>,
    /// Since a jump: the readings in a row that agreed; `None` while no
    /// jump is held.
    agreeing: Option<u32>,
}

impl JumpGuard {
    /// A guard that holds on a leader DOF moving faster than
    /// `max_speed_rad_s` between two readings.
    pub fn new(max_speed_rad_s: f64) -> JumpGuard {
        JumpGuard {
            max_speed_rad_s,
            last: None,
            agreeing: None,
        }
    }

    /// Starts again from `reading`, taken `at`: the follower has been
    /// eased to it.
    pub fn restart(&mut self, reading: &JointAngles, at: Duration) {
        self.last = Some((reading.clone(), at));
        self.agreeing = None;
    }

    /// Whether a jump is being held on.
    pub fn holding(&self) -> bool {
        self.agreeing.is_some()
    }

    /// Judges `reading`, taken `at` (on the same clock as the ones before).
    pub fn judge(&mut self, reading: &JointAngles, at: Duration) -> Verdict {
        let Some((last, last_at)) = self.last.as_mut() else {
            self.last = Some((reading.clone(), at));
            return Verdict::Follow;
        };
        // Two readings no time apart: as far apart as one cycle of 1 ms.
        let dt = at
            .checked_sub(*last_at)
            .filter(|d| !d.is_zero())
            .unwrap_or(Duration::from_millis(1))
            .as_secs_f64();
        let (step, dof) = step_from(last, reading);
        // Into the buffer it had: a teleop cycle allocates nothing.
        last.clone_from(reading);
        *last_at = at;
        let speed_rad_s = step / dt;
        let agrees = speed_rad_s <= self.max_speed_rad_s;
        match (self.agreeing, agrees) {
            (None, true) => Verdict::Follow,
            (_, false) => {
                let jumped = self.agreeing.is_none();
                self.agreeing = Some(0);
                Verdict::Hold {
                    dof,
                    speed_rad_s,
                    jumped,
                }
            }
            (Some(n), true) if n + 1 >= AGREEING_READINGS => {
                self.agreeing = None;
                Verdict::Rejoin
            }
            (Some(n), true) => {
                self.agreeing = Some(n + 1);
                Verdict::Hold {
                    dof,
                    speed_rad_s,
                    jumped: false,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(a: f64) -> JointAngles {
        JointAngles::from_angles(vec![a, 0.0])
    }

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn a_jump_is_held_and_the_leader_followed_again_once_its_readings_agree() {
        let mut g = JumpGuard::new(10.0);
        assert_eq!(g.judge(&pose(0.0), ms(0)), Verdict::Follow);
        assert_eq!(g.judge(&pose(0.05), ms(10)), Verdict::Follow);
        // 1 rad in 10 ms: 100 rad/s, a jump.
        assert!(matches!(
            g.judge(&pose(1.05), ms(20)),
            Verdict::Hold {
                jumped: true,
                dof: 0,
                ..
            }
        ));
        assert!(g.holding());
        // It stays there, moving smoothly: held for a few, then rejoined.
        let mut verdicts = Vec::new();
        for i in 1..=AGREEING_READINGS {
            verdicts.push(g.judge(
                &pose(1.05 + 0.01 * f64::from(i)),
                ms(20 + 10 * u64::from(i)),
            ));
        }
        assert!(verdicts[..verdicts.len() - 1]
            .iter()
            .all(|v| matches!(v, Verdict::Hold { jumped: false, .. })));
        assert_eq!(verdicts.last(), Some(&Verdict::Rejoin));
        assert!(!g.holding());
        assert_eq!(g.judge(&pose(1.2), ms(80)), Verdict::Follow);
    }

    #[test]
    fn the_bound_is_a_speed_whatever_the_rate() {
        // 0.2 rad is a jump in 10 ms (20 rad/s) and a hand in 100 ms.
        let mut fast = JumpGuard::new(10.0);
        fast.judge(&pose(0.0), ms(0));
        assert!(matches!(
            fast.judge(&pose(0.2), ms(10)),
            Verdict::Hold { .. }
        ));
        let mut slow = JumpGuard::new(10.0);
        slow.judge(&pose(0.0), ms(0));
        assert_eq!(slow.judge(&pose(0.2), ms(100)), Verdict::Follow);
    }

    #[test]
    fn a_glitch_that_keeps_jumping_is_held_on() {
        let mut g = JumpGuard::new(10.0);
        g.judge(&pose(0.0), ms(0));
        for i in 1..20u64 {
            let a = if i % 2 == 0 { 0.0 } else { 1.0 };
            assert!(
                matches!(g.judge(&pose(a), ms(10 * i)), Verdict::Hold { .. }),
                "{i}"
            );
        }
    }
}
