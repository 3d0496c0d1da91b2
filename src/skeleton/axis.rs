//! The three rotation axes of a joint, in the paper's convention.

use glam::{DQuat, DVec3};

/// A rotational DOF's axis in its joint's local frame.
///
/// The child bone grows along local +Y, so a rotation about Y turns the bone
/// about itself (twist); rotations about X and Z swing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum Axis {
    /// Rotation about the bone's own axis (local Y).
    Twist,
    /// Swing about local X.
    SwingX,
    /// Swing about local Z.
    SwingZ,
}

impl TryFrom<String> for Axis {
    type Error = String;

    fn try_from(name: String) -> Result<Axis, String> {
        Axis::from_name(&name).ok_or_else(|| {
            let known: Vec<&str> = Axis::ALL.iter().map(|a| a.name()).collect();
            format!("unknown axis \"{name}\" (known: {})", known.join(", "))
        })
    }
}

impl Axis {
    /// Every axis, in the order of the config's names.
    pub const ALL: [Axis; 3] = [Axis::Twist, Axis::SwingX, Axis::SwingZ];

    /// The axis as a unit vector in the joint's local frame.
    pub fn unit(self) -> DVec3 {
        match self {
            Axis::Twist => DVec3::Y,
            Axis::SwingX => DVec3::X,
            Axis::SwingZ => DVec3::Z,
        }
    }

    /// Whether this is the twist axis.
    pub fn is_twist(self) -> bool {
        self == Axis::Twist
    }

    /// The rotation by `angle_rad` about this axis, built directly (one
    /// `sin_cos`) because it is on the forward-kinematics hot path.
    pub fn rotation(self, angle_rad: f64) -> DQuat {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        match self {
            Axis::Twist => DQuat::from_xyzw(0.0, s, 0.0, c),
            Axis::SwingX => DQuat::from_xyzw(s, 0.0, 0.0, c),
            Axis::SwingZ => DQuat::from_xyzw(0.0, 0.0, s, c),
        }
    }

    /// `q * self.rotation(angle)` for the angle whose half has sine `s`
    /// and cosine `c`: the product with a rotation about one axis, written
    /// out (8 products where a general one takes 16), for forward
    /// kinematics.
    pub fn compose(self, q: DQuat, (s, c): (f64, f64)) -> DQuat {
        let DQuat { x, y, z, w } = q;
        match self {
            Axis::Twist => {
                DQuat::from_xyzw(c * x - s * z, c * y + s * w, c * z + s * x, c * w - s * y)
            }
            Axis::SwingX => {
                DQuat::from_xyzw(c * x + s * w, c * y + s * z, c * z - s * y, c * w - s * x)
            }
            Axis::SwingZ => {
                DQuat::from_xyzw(c * x + s * y, c * y - s * x, c * z + s * w, c * w - s * z)
            }
        }
    }

    /// The name used in config files and output.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Twist => "twist",
            Axis::SwingX => "swing_x",
            Axis::SwingZ => "swing_z",
        }
    }

    /// Parses a config name (`twist`, `swing_x`, `swing_z`).
    pub fn from_name(name: &str) -> Option<Axis> {
        Axis::ALL.into_iter().find(|a| a.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_matches_axis_angle() {
        for axis in [Axis::Twist, Axis::SwingX, Axis::SwingZ] {
            for a in [-2.0, -0.3, 0.0, 0.7, 3.0] {
                let fast = axis.rotation(a);
                let slow = DQuat::from_axis_angle(axis.unit(), a);
                assert!(fast.abs_diff_eq(slow, 1e-12), "{axis:?} {a}");
            }
        }
    }

    #[test]
    fn the_written_out_products_are_glam_s() {
        let q = DQuat::from_euler(glam::EulerRot::ZXY, 0.4, -1.1, 2.3);
        for axis in Axis::ALL {
            for a in [-2.0, -0.3, 0.0, 0.7, 3.0] {
                let half = (0.5f64 * a).sin_cos();
                let fast = axis.compose(q, half);
                assert!(
                    fast.abs_diff_eq(q * axis.rotation(a), 1e-14),
                    "{axis:?} {a}"
                );
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for axis in [Axis::Twist, Axis::SwingX, Axis::SwingZ] {
            assert_eq!(Axis::from_name(axis.name()), Some(axis));
        }
        assert_eq!(Axis::from_name("swing_y"), None);
    }
}
