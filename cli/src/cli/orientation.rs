//! `--quat`, `--rpy`, `--axis` and `--tolerance-deg`: the orientation part
//! of a pose goal, for `solve` and `reach`.

use armctl::ik::Orientation;
use glam::{DQuat, DVec3};

#[derive(Debug, Clone, clap::Args)]
pub(crate) struct OrientationArgs {
    /// A full pose: the tool turned as this quaternion (base frame; not unit
    /// length is normalised).
    #[arg(long, value_names = ["X", "Y", "Z", "W"], num_args = 4, allow_negative_numbers = true,
          conflicts_with_all = ["rpy", "axis"])]
    quat: Option<Vec<f64>>,

    /// A full pose: the tool turned by roll, pitch, yaw, degrees (URDF/ROS:
    /// fixed axes x, y, z).
    #[arg(long, value_names = ["R", "P", "Y"], num_args = 3, allow_negative_numbers = true,
          conflicts_with = "axis")]
    rpy: Option<Vec<f64>>,

    /// Position and the tool's pointing axis (the config's `pointer`) along
    /// this direction, base frame: 5 constraints.
    #[arg(long, value_names = ["AX", "AY", "AZ"], num_args = 3, allow_negative_numbers = true)]
    axis: Option<Vec<f64>>,

    /// Orientation tolerance for --quat/--rpy/--axis, degrees.
    #[arg(long, value_name = "T", default_value_t = 0.1)]
    tolerance_deg: f64,
}

impl OrientationArgs {
    /// Whether any orientation was asked for.
    pub(crate) fn given(&self) -> bool {
        self.quat.is_some() || self.rpy.is_some() || self.axis.is_some()
    }

    /// The orientation asked for, checked; `None` for a position goal.
    pub(crate) fn orientation(&self) -> Result<Option<Orientation>, String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if let Some(q) = &self.quat {
            let q = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
            if !(finite(&q.to_array()) && q.length() > 1e-12) {
                return Err(format!(
                    "--quat must be four finite numbers, not all zero, got {:?}",
                    q.to_array()
                ));
            }
            return Ok(Some(Orientation::Full(q.normalize())));
        }
        if let Some(r) = &self.rpy {
            if !finite(r) {
                return Err(format!("--rpy must be three finite angles, got {r:?}"));
            }
            let [roll, pitch, yaw] = [r[0], r[1], r[2]].map(f64::to_radians);
            return Ok(Some(Orientation::Full(armctl::units::rpy_rotation(
                roll, pitch, yaw,
            ))));
        }
        if let Some(a) = &self.axis {
            let v = DVec3::new(a[0], a[1], a[2]);
            // Scaled first, so huge (finite) numbers still make a direction.
            return match (v / v.abs().max_element())
                .try_normalize()
                .filter(|_| v.is_finite())
            {
                Some(unit) => Ok(Some(Orientation::Axis(unit))),
                None => Err(format!(
                    "--axis must be three finite numbers, not all zero, got {a:?}"
                )),
            };
        }
        Ok(None)
    }

    /// `--tolerance-deg` in radians, checked.
    pub(crate) fn tolerance_rad(&self) -> Result<f64, String> {
        let t = self.tolerance_deg;
        if t.is_finite() && t > 0.0 && t <= 180.0 {
            Ok(t.to_radians())
        } else {
            Err(format!(
                "--tolerance-deg must be above 0 and at most 180, got {t}"
            ))
        }
    }
}

/// The goal's kind, as the output names it.
pub(crate) fn goal_name(orientation: Option<Orientation>, aim: bool) -> &'static str {
    match orientation {
        Some(Orientation::Full(_)) => "pose",
        Some(Orientation::Axis(_)) => "axis",
        None if aim => "aim",
        None => "reach",
    }
}
