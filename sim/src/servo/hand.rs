//! A hand on a servo: turning a limp one (or one that yields, held at a
//! low current), a path followed by hand, an obstruction that stops it.

use super::{HandPath, Servo};
use std::time::Duration;

impl Servo {
    /// Puts an object in the shaft's way at `actual_ticks` (what Present
    /// Position reads with no Homing Offset and Drive Mode 0): a move
    /// toward it stops there, and the servo presses on it, its current at
    /// the limit (Goal Current in current-based position control, Current
    /// Limit otherwise).
    pub fn obstruct(&mut self, actual_ticks: i64) {
        let at = actual_ticks as f64;
        let side = if self.motion.position_ticks >= at {
            1.0
        } else {
            -1.0
        };
        self.obstruction = Some((at, side));
    }

    /// Takes the object away: a goal beyond it is reached again.
    pub fn clear_obstruction(&mut self) {
        self.obstruction = None;
        if self.torque_on() {
            let goal = self.peek(self.model.layout.goal_position);
            self.start_move(goal);
        }
    }

    /// Whether the shaft presses on an object: stopped at it, its goal past it.
    pub fn pressing(&self) -> bool {
        self.obstruction.is_some_and(|(at, side)| {
            self.torque_on()
                && (self.motion.position_ticks - at).abs() < 0.5
                && (self.wanted_ticks - at) * side < 0.0
        })
    }

    /// Whether a hand can turn the shaft: limp, or holding in current-based
    /// position control with a Goal Current under half its Current Limit
    /// (a leader arm held at a small current, which a hand overpowers).
    pub fn yields_to_hand(&self) -> bool {
        if !self.torque_on() {
            return true;
        }
        let l = self.model.layout;
        match (l.current_position_mode, l.goal_current, l.current_limit) {
            (Some(mode), Some(goal), Some(limit)) => {
                self.peek(l.operating_mode) == mode && 2 * self.peek(goal).abs() < self.peek(limit)
            }
            _ => false,
        }
    }

    /// Moves the shaft by hand to the actual position `position_ticks` (what
    /// Present Position reads with no Homing Offset and Drive Mode 0), as a
    /// person turns a limp servo. Refused
    /// (returns false) while torque is on: the servo holds its position.
    pub fn turn_by_hand(&mut self, position_ticks: i64) -> bool {
        if self.torque_on() {
            return false;
        }
        self.motion.place(position_ticks as f64);
        true
    }

    /// Turns the limp shaft by hand along `waypoints`: each an offset from
    /// now and an actual position (ticks), passed through in order at a
    /// steady pace between them, as a person moves a leader arm. The shaft
    /// reads where the hand has it, with the hand's speed; torque on stops
    /// the hand (the servo holds). Refused (false) while torque is on,
    /// unless the servo yields to a hand ([`Servo::yields_to_hand`]): then
    /// the hand has the shaft until the path ends, and the servo goes back
    /// to its goal.
    pub fn follow_by_hand(&mut self, waypoints: &[(Duration, i64)]) -> bool {
        if !self.yields_to_hand() {
            return false;
        }
        let start = self.clock;
        let mut points = vec![(start, self.motion.position_ticks)];
        points.extend(waypoints.iter().map(|(at, t)| (start + *at, *t as f64)));
        self.hand_path = Some(HandPath { points });
        true
    }

    /// Where the hand has the shaft now, if it is moving it.
    pub(super) fn follow_hand_path(&mut self) {
        let Some(path) = &self.hand_path else {
            return;
        };
        let now = self.clock;
        let Some(last) = path.points.last().copied() else {
            self.hand_path = None;
            return;
        };
        if now >= last.0 {
            self.motion.place(last.1);
            self.hand_path = None;
            return;
        }
        let next = path.points.iter().position(|p| p.0 > now).unwrap_or(0);
        let (t0, p0) = path.points[next.saturating_sub(1)];
        let (t1, p1) = path.points[next];
        let span = (t1 - t0).as_secs_f64();
        let f = if span > 0.0 {
            (now - t0).as_secs_f64() / span
        } else {
            1.0
        };
        self.motion.place(p0 + (p1 - p0) * f);
        self.motion.velocity_ticks_s = if span > 0.0 { (p1 - p0) / span } else { 0.0 };
    }
}
