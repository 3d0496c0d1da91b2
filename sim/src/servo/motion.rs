//! The motion model: present position follows the goal under Profile
//! Velocity and Profile Acceleration (a trapezoidal velocity profile, or a
//! triangle when the move is too short to reach the profile velocity).

/// Ticks per second in one Profile Velocity unit (0.229 rev/min).
pub const TICKS_PER_S_PER_VELOCITY_UNIT: f64 = 0.229 * 4096.0 / 60.0;
/// Ticks per second² in one Profile Acceleration unit (214.577 rev/min²).
pub const TICKS_PER_S2_PER_ACCELERATION_UNIT: f64 = 214.577 * 4096.0 / 3600.0;

/// Which shape the current move has (Moving Status bits 4–5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileKind {
    /// No profile: jump at full speed.
    Step,
    /// Constant velocity, no acceleration limit.
    Rectangle,
    /// Accelerate then brake, never reaching the profile velocity.
    Triangle,
    /// Accelerate, cruise, brake.
    Trapezoid,
}

impl ProfileKind {
    /// The two Moving Status bits.
    pub fn bits(self) -> u8 {
        match self {
            ProfileKind::Step => 0b00,
            ProfileKind::Rectangle => 0b01,
            ProfileKind::Triangle => 0b10,
            ProfileKind::Trapezoid => 0b11,
        }
    }
}

/// One piece of a planned move: constant acceleration for a while.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    duration_s: f64,
    acceleration: f64,
}

/// A servo shaft's state.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionReading {
    /// Position, ticks.
    pub position_ticks: f64,
    /// Velocity, ticks/s.
    pub velocity_ticks_s: f64,
    target_ticks: f64,
    /// The planned move from the state at its start: constant-acceleration
    /// segments, computed in closed form so arrival times are exact.
    plan: Vec<Segment>,
    plan_start: (f64, f64),
    plan_elapsed_s: f64,
    kind: ProfileKind,
}

impl MotionReading {
    /// At rest at `position_ticks`.
    pub fn at_rest(position_ticks: f64) -> MotionReading {
        MotionReading {
            position_ticks,
            velocity_ticks_s: 0.0,
            target_ticks: position_ticks,
            plan: Vec::new(),
            plan_start: (position_ticks, 0.0),
            plan_elapsed_s: 0.0,
            kind: ProfileKind::Step,
        }
    }

    /// Starts a move to `target_ticks` from the present state with the given
    /// profile limits (acceleration `INFINITY` for none). A move already
    /// under way is re-planned from where the shaft is and how fast it goes.
    pub fn start(
        &mut self,
        target_ticks: f64,
        max_velocity_ticks_s: f64,
        max_acceleration_ticks_s2: f64,
    ) {
        let v_max = max_velocity_ticks_s.max(1e-9);
        let a = max_acceleration_ticks_s2;
        self.target_ticks = target_ticks;
        self.plan.clear();
        self.plan_start = (self.position_ticks, self.velocity_ticks_s);
        self.plan_elapsed_s = 0.0;
        let distance = (target_ticks - self.position_ticks).abs();
        if a.is_infinite() {
            self.start_rectangle(target_ticks, v_max, distance);
            return;
        }
        self.kind = if distance >= v_max * v_max / a {
            ProfileKind::Trapezoid
        } else {
            ProfileKind::Triangle
        };
        let mut pos = self.position_ticks;
        let mut vel = self.velocity_ticks_s;
        let push = |plan: &mut Vec<Segment>, pos: &mut f64, vel: &mut f64, t: f64, acc: f64| {
            if t > 0.0 {
                plan.push(Segment {
                    duration_s: t,
                    acceleration: acc,
                });
                *pos += *vel * t + 0.5 * acc * t * t;
                *vel += acc * t;
            }
        };
        // At most two passes: the first may only bring the shaft to rest
        // (it was moving away, or too fast to stop in time).
        for _ in 0..3 {
            let d = target_ticks - pos;
            if d.abs() < 1e-9 && vel.abs() < 1e-9 {
                break;
            }
            let dir = if d != 0.0 { d.signum() } else { -vel.signum() };
            let u = vel * dir; // speed toward the target
            let remaining = d.abs();
            if u < 0.0 || u * u / (2.0 * a) > remaining + 1e-9 {
                // Moving away, or too fast to stop in time: to rest first,
                // then plan again from there.
                let brake = -vel.signum() * a;
                push(&mut self.plan, &mut pos, &mut vel, u.abs() / a, brake);
                vel = 0.0;
                continue;
            }
            // From speed u toward the target: change speed to the peak,
            // cruise, and brake to rest exactly at the target.
            let peak = if u > v_max {
                v_max
            } else {
                v_max.min((a * remaining + 0.5 * u * u).sqrt())
            };
            let change_s = (peak - u).abs() / a;
            let change_m = (u * u - peak * peak).abs() / (2.0 * a);
            let brake_m = peak * peak / (2.0 * a);
            let cruise_s = ((remaining - change_m - brake_m) / peak).max(0.0);
            push(
                &mut self.plan,
                &mut pos,
                &mut vel,
                change_s,
                dir * a * (peak - u).signum(),
            );
            push(&mut self.plan, &mut pos, &mut vel, cruise_s, 0.0);
            push(&mut self.plan, &mut pos, &mut vel, peak / a, -dir * a);
            break;
        }
        if self.plan.is_empty() {
            self.velocity_ticks_s = 0.0;
        }
    }

    /// A move without an acceleration limit: velocity jumps to the limit at
    /// once (Present Velocity says so from the start), holds, and stops
    /// dead at the target.
    fn start_rectangle(&mut self, target_ticks: f64, v_max: f64, distance: f64) {
        self.kind = ProfileKind::Rectangle;
        self.velocity_ticks_s = 0.0;
        self.plan_start.1 = 0.0;
        if distance > 0.0 {
            let dir = (target_ticks - self.position_ticks).signum();
            self.velocity_ticks_s = dir * v_max;
            self.plan_start.1 = dir * v_max;
            self.plan.push(Segment {
                duration_s: distance / v_max,
                acceleration: 0.0,
            });
        }
    }

    /// Stops where it is (torque off, or a fault).
    pub fn halt(&mut self) {
        self.target_ticks = self.position_ticks;
        self.velocity_ticks_s = 0.0;
        self.plan.clear();
    }

    /// Puts the shaft somewhere by hand (only meaningful while limp).
    pub fn place(&mut self, position_ticks: f64) {
        self.position_ticks = position_ticks;
        self.halt();
    }

    /// Whether a profile is under way.
    pub fn in_profile(&self) -> bool {
        !self.plan.is_empty()
    }

    /// The current move's shape.
    pub fn kind(&self) -> ProfileKind {
        self.kind
    }

    /// The move's target, ticks.
    pub fn target_ticks(&self) -> f64 {
        self.target_ticks
    }

    /// Lets `dt_s` seconds pass.
    pub fn advance(&mut self, dt_s: f64) {
        if self.plan.is_empty() {
            return;
        }
        self.plan_elapsed_s += dt_s;
        let (mut pos, mut vel) = self.plan_start;
        let mut t = self.plan_elapsed_s;
        for seg in &self.plan {
            let h = t.min(seg.duration_s);
            pos += vel * h + 0.5 * seg.acceleration * h * h;
            vel += seg.acceleration * h;
            t -= h;
            if t <= 0.0 {
                self.position_ticks = pos;
                self.velocity_ticks_s = vel;
                return;
            }
        }
        // The whole plan has run: at the target, at rest.
        self.position_ticks = self.target_ticks;
        self.velocity_ticks_s = 0.0;
        self.plan.clear();
    }
}

/// The time the profile takes to move `distance_ticks`, seconds: the
/// closed form the motion model integrates.
pub fn profile_time_s(
    distance_ticks: f64,
    velocity_ticks_s: f64,
    acceleration_ticks_s2: f64,
) -> f64 {
    if acceleration_ticks_s2.is_infinite() {
        return distance_ticks / velocity_ticks_s;
    }
    let accel_distance = velocity_ticks_s * velocity_ticks_s / acceleration_ticks_s2;
    if distance_ticks >= accel_distance {
        distance_ticks / velocity_ticks_s + velocity_ticks_s / acceleration_ticks_s2
    } else {
        2.0 * (distance_ticks / acceleration_ticks_s2).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time_to_arrive(m: &mut MotionReading) -> f64 {
        let mut t = 0.0;
        while m.in_profile() && t < 100.0 {
            m.advance(0.001);
            t += 0.001;
        }
        t
    }

    #[test]
    fn trapezoid_arrives_when_the_closed_form_says() {
        let (v, a) = (
            100.0 * TICKS_PER_S_PER_VELOCITY_UNIT,
            20.0 * TICKS_PER_S2_PER_ACCELERATION_UNIT,
        );
        let mut m = MotionReading::at_rest(1000.0);
        m.start(3000.0, v, a);
        assert_eq!(m.kind(), ProfileKind::Trapezoid);
        let expected = profile_time_s(2000.0, v, a);
        let got = time_to_arrive(&mut m);
        assert!((got - expected).abs() < 0.002, "{got} vs {expected}");
        assert_eq!(m.position_ticks, 3000.0);
    }

    #[test]
    fn short_moves_are_triangles() {
        let (v, a) = (
            300.0 * TICKS_PER_S_PER_VELOCITY_UNIT,
            5.0 * TICKS_PER_S2_PER_ACCELERATION_UNIT,
        );
        let mut m = MotionReading::at_rest(2048.0);
        m.start(2000.0, v, a);
        assert_eq!(m.kind(), ProfileKind::Triangle);
        let expected = profile_time_s(48.0, v, a);
        let got = time_to_arrive(&mut m);
        assert!((got - expected).abs() < 0.002, "{got} vs {expected}");
    }

    #[test]
    fn e_manual_acceleration_time_formula_agrees() {
        // e-Manual: acceleration time t1 = 64 × Profile Velocity / Profile
        // Acceleration, in ms.
        let (pv, pa) = (200.0, 50.0);
        let t1_s = (pv * TICKS_PER_S_PER_VELOCITY_UNIT) / (pa * TICKS_PER_S2_PER_ACCELERATION_UNIT);
        assert!(
            (t1_s * 1000.0 - 64.0 * pv / pa).abs() < 0.5,
            "{}",
            t1_s * 1000.0
        );
    }
}
