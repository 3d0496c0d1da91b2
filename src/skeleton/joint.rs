//! Joints and their rotational degrees of freedom.

use super::axis::Axis;
use glam::{DQuat, DVec3};
use std::ops::Range;

/// Index of a joint in its [`Skeleton`](super::Skeleton).
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub usize);

/// Index of a DOF in its [`Skeleton`](super::Skeleton); also the index of its
/// angle in a [`JointAngles`](super::JointAngles).
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DofId(pub usize);

/// The paper's joint forms, by the DOFs they carry. Read from a config by
/// its [`JointKind::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum JointKind {
    /// One swing, no twist (a finger, a knee).
    Hinge,
    /// The twist alone: a roll about the bone (a forearm or wrist roll, a
    /// waist whose axis runs up the post to the shoulder).
    Twist,
    /// Two swings, no twist (the wrist).
    Swing2,
    /// One swing plus the twist (the elbow with the forearm's twist).
    SwingTwist,
    /// Twist plus two swings (the shoulder).
    Ball,
}

impl TryFrom<String> for JointKind {
    type Error = String;

    fn try_from(name: String) -> Result<JointKind, String> {
        JointKind::from_name(&name).ok_or_else(|| {
            let names: Vec<&str> = JointKind::ALL.iter().map(|k| k.name()).collect();
            format!(
                "unknown joint kind \"{name}\" (known: {})",
                names.join(", ")
            )
        })
    }
}

impl JointKind {
    /// Every kind, for listing in messages.
    pub const ALL: [JointKind; 5] = [
        JointKind::Hinge,
        JointKind::Twist,
        JointKind::Swing2,
        JointKind::SwingTwist,
        JointKind::Ball,
    ];

    /// The name used in config files and output.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Hinge => "hinge",
            JointKind::Twist => "twist",
            JointKind::Swing2 => "swing2",
            JointKind::SwingTwist => "swing_twist",
            JointKind::Ball => "ball",
        }
    }

    /// Parses a config name.
    pub fn from_name(name: &str) -> Option<JointKind> {
        JointKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// What the DOF list of this kind must be, in words.
    pub fn expected_axes(self) -> &'static str {
        match self {
            JointKind::Hinge => "exactly one DOF, about swing_x or swing_z",
            JointKind::Twist => "exactly one DOF, about twist",
            JointKind::Swing2 => "two DOFs, one about swing_x and one about swing_z",
            JointKind::SwingTwist => "two DOFs, one twist and one swing (swing_x or swing_z)",
            JointKind::Ball => "three DOFs: twist, swing_x and swing_z, once each",
        }
    }

    /// Whether `axes` (in product order) form this kind: the right count,
    /// each axis at most once, and the right mix of twist and swings.
    pub fn accepts(self, axes: &[Axis]) -> bool {
        let count = |a: Axis| axes.iter().filter(|&&x| x == a).count();
        let (t, x, z) = (count(Axis::Twist), count(Axis::SwingX), count(Axis::SwingZ));
        if t > 1 || x > 1 || z > 1 {
            return false;
        }
        match self {
            JointKind::Hinge => axes.len() == 1 && t == 0,
            JointKind::Twist => axes.len() == 1 && t == 1,
            JointKind::Swing2 => axes.len() == 2 && x == 1 && z == 1,
            JointKind::SwingTwist => axes.len() == 2 && t == 1,
            JointKind::Ball => axes.len() == 3,
        }
    }
}

/// A closed angle range, radians, `min_rad <= max_rad`.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest allowed angle, radians.
    pub min_rad: f64,
    /// Highest allowed angle, radians.
    pub max_rad: f64,
}

impl Limits {
    /// `angle_rad` clamped into the range.
    pub fn clamp(&self, angle_rad: f64) -> f64 {
        angle_rad.clamp(self.min_rad, self.max_rad)
    }

    /// Whether the range holds `angle_rad`.
    pub fn contains(&self, angle_rad: f64) -> bool {
        (self.min_rad..=self.max_rad).contains(&angle_rad)
    }

    /// Whether `angle_rad` sits on one of the two ends (within `eps_rad`).
    pub fn at_end(&self, angle_rad: f64, eps_rad: f64) -> bool {
        (angle_rad - self.min_rad).abs() <= eps_rad || (self.max_rad - angle_rad).abs() <= eps_rad
    }

    /// The width of the range, radians.
    pub fn span_rad(&self) -> f64 {
        self.max_rad - self.min_rad
    }

    /// Whether the range holds a whole turn, so that every rotation about
    /// the axis has an angle in it (a wrist roll of ±180°).
    pub fn is_full_turn(&self) -> bool {
        self.span_rad() >= std::f64::consts::TAU
    }

    /// `angle_rad` brought into the range: within it, as it is; past an end
    /// of a range that holds the same rotation a whole turn away (a wrist
    /// roll at +180° turning on), that angle; otherwise clamped.
    pub fn wrap_or_clamp(&self, angle_rad: f64) -> f64 {
        if self.contains(angle_rad) {
            return angle_rad;
        }
        let tau = std::f64::consts::TAU;
        let turns = ((angle_rad - self.min_rad) / tau).floor();
        let wrapped = angle_rad - turns * tau;
        if wrapped.is_finite() && self.contains(wrapped) {
            wrapped
        } else {
            self.clamp(angle_rad)
        }
    }
}

/// One rotational degree of freedom: a single revolute axis of its joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Dof {
    /// Unique name, e.g. `shoulder_pitch`.
    pub name: String,
    /// The joint it belongs to.
    pub joint: JointId,
    /// Its axis in the joint's local frame.
    pub axis: Axis,
    /// Its range.
    pub limits: Limits,
    /// The home angle, radians, within `limits`.
    pub home_rad: f64,
    /// Whether the IK may move it.
    pub movable: bool,
}

/// A joint: a pivot with 1–3 rotational DOFs and exactly one child bone.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique name, e.g. `elbow`.
    pub name: String,
    /// The joint whose child bone carries this joint; `None` for `JRoot`,
    /// which sits in world coordinates.
    pub parent: Option<JointId>,
    /// Where the joint sits, metres, in its parent joint's frame (in world
    /// coordinates for the root).
    pub offset_m: DVec3,
    /// The joint's frame at rest (all DOF angles zero) relative to its
    /// parent's frame; its local +Y is the child bone's rest direction.
    pub rest: DQuat,
    /// The paper's joint form.
    pub kind: JointKind,
    /// The joint's DOFs, in product order: the joint rotates by
    /// `R(dof0) · R(dof1) · …` after `rest`.
    pub dofs: Range<usize>,
    /// The orientation vector O in the joint's local frame (unit): the facing
    /// that the twist step turns toward the target.
    pub orientation: DVec3,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn a_whole_turn_range_wraps_and_a_shorter_one_clamps() {
        let full = Limits {
            min_rad: -PI,
            max_rad: PI,
        };
        assert!(full.is_full_turn());
        // Past +180°, the same rotation at the other end.
        let a = full.wrap_or_clamp(PI + 0.1);
        assert!((a - (-PI + 0.1)).abs() < 1e-12, "{a}");
        let b = full.wrap_or_clamp(-PI - 0.3 - 2.0 * TAU);
        assert!((b - (PI - 0.3)).abs() < 1e-9, "{b}");
        assert_eq!(full.wrap_or_clamp(0.5), 0.5);
        // A range short of a whole turn cannot hold the wrapped angle.
        let short = Limits {
            min_rad: -3.0,
            max_rad: 3.0,
        };
        assert!(!short.is_full_turn());
        assert_eq!(short.wrap_or_clamp(3.2), 3.0);
        assert_eq!(short.wrap_or_clamp(f64::INFINITY), 3.0);
        // 3.5 is −2.78 a turn away, inside.
        assert!((short.wrap_or_clamp(3.5) - (3.5 - TAU)).abs() < 1e-12);
    }
}
