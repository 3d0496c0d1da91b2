//! Goals, each saying what it constrains, and how far a pose is from
//! meeting them.

use super::pose_goal::{Orientation, PoseGoal};
use glam::DVec3;

/// What the end effector should do: the one goal type every solver takes.
///
/// | goal | constrains |
/// |---|---|
/// | [`Goal::Reach`] | the tool point (3) |
/// | [`Goal::Aim`] | the pointing ray through a point (2) |
/// | [`Goal::Pose`] with [`Orientation::Axis`] | the tool point and its pointing axis (5) |
/// | [`Goal::Pose`] with [`Orientation::Full`] | the tool point and its whole frame (6) |
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Bring the end effector E to this point, metres, world coordinates.
    Reach(DVec3),
    /// Turn the end effector's pointing axis so that the ray from E along it
    /// passes through this point (a laser, a camera).
    Aim(DVec3),
    /// Bring E to a point with the tool turned a given way.
    Pose(PoseGoal),
}

impl Goal {
    /// The target point D (for a pose: its position).
    pub fn target(&self) -> DVec3 {
        match *self {
            Goal::Reach(d) | Goal::Aim(d) => d,
            Goal::Pose(p) => p.position,
        }
    }

    /// The goal's orientation, for a pose goal.
    pub fn orientation(&self) -> Option<Orientation> {
        match *self {
            Goal::Pose(p) => Some(p.orientation),
            Goal::Reach(_) | Goal::Aim(_) => None,
        }
    }

    /// The same kind of goal with another target.
    pub(crate) fn with_target(&self, d: DVec3) -> Goal {
        match *self {
            Goal::Reach(_) => Goal::Reach(d),
            Goal::Aim(_) => Goal::Aim(d),
            Goal::Pose(p) => Goal::Pose(PoseGoal { position: d, ..p }),
        }
    }

    /// Whether this is an aim goal.
    pub fn is_aim(&self) -> bool {
        matches!(self, Goal::Aim(_))
    }

    /// The point that CCD steps and the polish drive onto D: E itself for a
    /// reach or a pose; for an aim, the point on the pointing ray as far
    /// from E as D is, so that bringing it onto D puts D on the ray.
    pub(crate) fn driven_point(&self, effector: DVec3, pointer: DVec3) -> DVec3 {
        match *self {
            Goal::Reach(_) | Goal::Pose(_) => effector,
            Goal::Aim(d) => effector + pointer * (d - effector).length(),
        }
    }

    /// The residual, metres: |E − D| for a reach (and a pose's position);
    /// for an aim, the distance from D to the pointing ray (|E − D| when D
    /// lies behind E). `effector` is E and `pointer` the unit pointing
    /// axis, both in the base frame — from FK of a solved pose or of
    /// positions read back from the servos.
    pub fn error_m(&self, effector: DVec3, pointer: DVec3) -> f64 {
        match *self {
            Goal::Reach(d) => (d - effector).length(),
            Goal::Pose(p) => (p.position - effector).length(),
            Goal::Aim(d) => {
                let w = d - effector;
                let along = pointer.dot(w);
                if along > 0.0 {
                    (w - pointer * along).length()
                } else {
                    w.length()
                }
            }
        }
    }

    /// For an aim: the angle between the pointing axis and E → D, radians.
    pub(crate) fn aim_angle_rad(&self, effector: DVec3, pointer: DVec3) -> Option<f64> {
        match *self {
            Goal::Reach(_) | Goal::Pose(_) => None,
            Goal::Aim(d) => Some(pointer.angle_between(d - effector)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aim_error_is_the_ray_miss_distance() {
        let goal = Goal::Aim(DVec3::new(1.0, 0.1, 0.0));
        let e = goal.error_m(DVec3::ZERO, DVec3::X);
        assert!((e - 0.1).abs() < 1e-12);
        // Behind the effector: the full distance, never a near miss.
        let behind = Goal::Aim(DVec3::new(-1.0, 0.0, 0.0));
        assert!((behind.error_m(DVec3::ZERO, DVec3::X) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn driven_point_lies_on_the_ray_at_the_target_distance() {
        let goal = Goal::Aim(DVec3::new(0.0, 3.0, 4.0));
        let p = goal.driven_point(DVec3::ZERO, DVec3::X);
        assert!((p - DVec3::new(5.0, 0.0, 0.0)).length() < 1e-12);
    }
}
