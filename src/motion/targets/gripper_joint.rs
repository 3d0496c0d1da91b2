//! The gripper as one more joint (ROS 2's view of it, and a joint
//! command's): by its config name, its position the finger opening in
//! metres where the config maps one (a prismatic joint's unit), else its
//! servo's angle in radians.

use crate::config::{ArmConfig, GripperConfig};
use crate::servo::ServoMotionReading;
use std::f64::consts::TAU;

/// The gripper's joint.
#[derive(Debug, Clone)]
pub struct GripperJoint {
    config: GripperConfig,
}

impl GripperJoint {
    /// The config's gripper, if it has one.
    pub fn of(config: &ArmConfig) -> Option<GripperJoint> {
        config.gripper.clone().map(|config| GripperJoint { config })
    }

    /// Its joint name.
    pub fn name(&self) -> &str {
        &self.config.servo.name
    }

    /// Position and velocity of a reading, in the joint's unit (and per
    /// second).
    pub fn state(&self, m: &ServoMotionReading) -> (f64, f64) {
        match self.config.opening {
            Some(map) => (
                map.opening_m(m.position_rad),
                m.velocity_rad_s * map.m_per_tick * map.ticks_per_turn / TAU,
            ),
            None => (m.position_rad, m.velocity_rad_s),
        }
    }

    /// The range a command may ask for, low first: between closed and
    /// open, in the joint's unit (metres or radians).
    pub fn range(&self) -> (f64, f64) {
        let si = |p: f64| match self.config.opening {
            Some(_) => p,
            None => p.to_radians(),
        };
        let (a, b) = (si(self.config.open), si(self.config.closed));
        (a.min(b), a.max(b))
    }

    /// The unit of its position, for messages.
    pub fn unit(&self) -> &'static str {
        if self.config.opening.is_some() {
            "m"
        } else {
            "rad"
        }
    }

    /// Goal Position, ticks, for a position in the joint's unit.
    pub fn goal_ticks(&self, position: f64) -> i64 {
        let angle_rad = match self.config.opening {
            Some(map) => map.angle_rad(position),
            None => position,
        };
        self.config.servo.spec.ticks_for(angle_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(file: &str) -> GripperJoint {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config")
            .join(file);
        let config = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        GripperJoint::of(&config).unwrap_or_else(|| panic!("{file} has a gripper"))
    }

    #[test]
    fn positions_go_out_and_come_back_in_the_joints_unit() {
        for file in ["wx250s.toml", "open_manipulator_x.toml"] {
            let g = joint(file);
            let (lo, hi) = g.range();
            assert!(lo < hi, "{file}");
            for share in [0.0, 0.3, 1.0] {
                let p = lo + share * (hi - lo);
                let ticks = g.goal_ticks(p);
                let spec = &g.config.servo.spec;
                let angle = spec.angle_of(ticks);
                let (back, _) = g.state(&ServoMotionReading {
                    position_rad: angle,
                    ..ServoMotionReading::default()
                });
                // One tick of the servo, in the joint's unit.
                let tick =
                    (g.state(&ServoMotionReading {
                        position_rad: angle + spec.table().rad_per_tick(),
                        ..ServoMotionReading::default()
                    })
                    .0 - back)
                        .abs();
                assert!(
                    (back - p).abs() <= tick,
                    "{file}: {p} {} -> {back}",
                    g.unit()
                );
            }
            // The ends are the config's closed and open ticks.
            let ends = [g.goal_ticks(lo), g.goal_ticks(hi)];
            let (c, o) = (g.config.servo.closed_ticks, g.config.servo.open_ticks);
            assert!(
                (ends[0] - c.min(o)).abs() <= 1 && (ends[1] - c.max(o)).abs() <= 1
                    || (ends[0] - c.max(o)).abs() <= 1 && (ends[1] - c.min(o)).abs() <= 1,
                "{file}: {ends:?} vs closed {c}, open {o}"
            );
        }
    }
}
