//! `--quat`, `--rpy`, `--axis` and `--tolerance-deg`: the orientation part
//! of a pose goal, for `solve` and `reach`.

use armctl::ik::{Goal, Orientation, PoseGoal};
use glam::DVec3;

/// The orientation tolerance unless `--tolerance-deg` says otherwise.
const DEFAULT_TOLERANCE_DEG: f64 = 0.1;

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
    #[arg(long, value_name = "T", default_value_t = DEFAULT_TOLERANCE_DEG)]
    tolerance_deg: f64,
}

impl OrientationArgs {
    /// No orientation asked for (a position goal).
    pub(crate) fn none() -> OrientationArgs {
        OrientationArgs {
            quat: None,
            rpy: None,
            axis: None,
            tolerance_deg: DEFAULT_TOLERANCE_DEG,
        }
    }

    /// Whether any orientation was asked for.
    pub(crate) fn given(&self) -> bool {
        self.quat.is_some() || self.rpy.is_some() || self.axis.is_some()
    }

    /// The orientation asked for, checked; `None` for a position goal.
    pub(crate) fn orientation(&self) -> Result<Option<Orientation>, String> {
        let made = match (&self.quat, &self.rpy, &self.axis) {
            (Some(q), _, _) => ("--quat", Orientation::quaternion([q[0], q[1], q[2], q[3]])),
            (_, Some(r), _) => ("--rpy", Orientation::rpy_deg([r[0], r[1], r[2]])),
            (_, _, Some(a)) => ("--axis", Orientation::axis([a[0], a[1], a[2]])),
            _ => return Ok(None),
        };
        match made {
            (_, Ok(o)) => Ok(Some(o)),
            (flag, Err(e)) => Err(format!("{flag} {e}")),
        }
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

/// The library's goal for a target, `--aim`, and an orientation (a pose
/// goal; `--aim` with one is refused before this).
pub(crate) fn goal(target: DVec3, aim: bool, orientation: Option<Orientation>) -> Goal {
    match orientation {
        Some(orientation) => Goal::Pose(PoseGoal {
            position: target,
            orientation,
        }),
        None if aim => Goal::Aim(target),
        None => Goal::Reach(target),
    }
}

/// One stdin line's goal: a position, and the orientation it asks for (or
/// `None`: the command line's, if any).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LineGoal {
    pub(crate) position: DVec3,
    pub(crate) orientation: Option<Orientation>,
}

/// The keys of a JSON goal line: `{"position": [x, y, z]}` with at most
/// one of `"quat": [x, y, z, w]`, `"rpy_deg": [r, p, y]`, `"axis": [x, y, z]`.
const JSON_KEYS: [&str; 4] = ["position", "quat", "rpy_deg", "axis"];

/// `key`'s array of `N` numbers in a goal object (`None` when absent or
/// null); an error names the key and what is wrong with it.
fn numbers<const N: usize>(
    goal: &serde_json::Map<String, serde_json::Value>,
    key: &str,
) -> Result<Option<[f64; N]>, String> {
    use serde_json::Value;
    let items = match goal.get(key) {
        None | Some(Value::Null) => return Ok(None),
        Some(Value::Array(items)) if items.len() == N => items,
        Some(Value::Array(items)) => {
            return Err(format!("{key} has {} numbers; it takes {N}", items.len()))
        }
        Some(other) => {
            return Err(format!(
                "{key} is {other}; it takes an array of {N} numbers"
            ))
        }
    };
    let mut out = [0.0; N];
    for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
        *slot = item
            .as_f64()
            .ok_or_else(|| format!("{key}[{i}] is {item}, not a number"))?;
    }
    Ok(Some(out))
}

/// A JSON goal line's goal (see [`JSON_KEYS`]).
fn json_goal(text: &str) -> Result<LineGoal, String> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let Some(goal) = value.as_object() else {
        return Err(format!(
            "a JSON goal line is an object such as {{\"position\": [0.2, 0, 0.1]}}, not {value}"
        ));
    };
    if let Some(key) = goal.keys().find(|k| !JSON_KEYS.contains(&k.as_str())) {
        return Err(format!(
            "unknown key `{}` (a goal object has position, and quat, rpy_deg or axis)",
            super::text::quoted(key)
        ));
    }
    let position = numbers::<3>(goal, "position")?
        .ok_or("a goal object needs \"position\": [x, y, z] (metres)")?;
    let orientation = match (
        numbers::<4>(goal, "quat")?,
        numbers::<3>(goal, "rpy_deg")?,
        numbers::<3>(goal, "axis")?,
    ) {
        (None, None, None) => None,
        (Some(q), None, None) => Some(Orientation::quaternion(q).map_err(|e| format!("quat {e}"))?),
        (None, Some(r), None) => Some(Orientation::rpy_deg(r).map_err(|e| format!("rpy_deg {e}"))?),
        (None, None, Some(a)) => Some(Orientation::axis(a).map_err(|e| format!("axis {e}"))?),
        _ => return Err("give at most one of quat, rpy_deg and axis".into()),
    };
    let position = DVec3::from_array(position);
    if !position.is_finite() {
        return Err(format!("position {position} is not three finite numbers"));
    }
    Ok(LineGoal {
        position,
        orientation,
    })
}

/// Reads a stream line: `x y z` (a position), `x y z qx qy qz qw` (a
/// pose), or a JSON object (`position`, and `quat`, `rpy_deg` or `axis`).
pub(crate) fn goal_line(text: &str) -> Result<LineGoal, String> {
    let trimmed = text.trim();
    if trimmed.starts_with('{') {
        return json_goal(trimmed);
    }
    let parts: Vec<&str> = trimmed
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .collect();
    if let Some(word) = parts.iter().find(|p| p.parse::<f64>().is_err()) {
        return Err(format!(
            "`{}` is not a number (a line is `x y z` in metres, `x y z qx qy qz qw`, or a JSON goal object)",
            super::text::quoted(word)
        ));
    }
    match parts.len() {
        3 => Ok(LineGoal {
            position: super::parse::target(trimmed)?,
            orientation: None,
        }),
        7 => {
            let position = super::parse::target(&parts[..3].join(" "))?;
            let mut q = [0.0; 4];
            for (slot, part) in q.iter_mut().zip(&parts[3..]) {
                *slot = part
                    .parse()
                    .map_err(|_| format!("`{}` is not a number", super::text::quoted(part)))?;
            }
            let orientation = Orientation::quaternion(q)
                .map_err(|e| format!("the last four numbers (qx qy qz qw) {e}"))?;
            Ok(LineGoal {
                position,
                orientation: Some(orientation),
            })
        }
        n => Err(format!(
            "expected three numbers `x y z` (metres), seven `x y z qx qy qz qw` (a pose) or a JSON goal object, got {n} value(s)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    #[test]
    fn stream_lines_of_every_form() {
        let p = goal_line("0.3 0 0.2").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (p.position, p.orientation),
            (DVec3::new(0.3, 0.0, 0.2), None)
        );
        let q = goal_line("0.3 0 0.2 0 0 0 2").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(q.orientation, Some(Orientation::Full(DQuat::IDENTITY)));
        let j = goal_line(r#"{"position": [0.3, 0, 0.2], "axis": [0, 0, -5]}"#)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(j.orientation, Some(Orientation::Axis(-DVec3::Z)));
        let r = goal_line(r#"{"position": [0.3, 0, 0.2], "rpy_deg": [0, 90, 0]}"#)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(r.orientation, Some(Orientation::Full(_))));
        for bad in [
            "0.3 0 0.2 0 0 0 0",
            "0.3 0 0.2 1",
            r#"{"position": [0.3, 0, 0.2], "quat": [0, 0, 0, 1], "axis": [0, 0, 1]}"#,
            r#"{"position": [0.3, 0, 0.2], "speed": 3}"#,
            r#"{"quat": [0, 0, 0, 1]}"#,
        ] {
            assert!(goal_line(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_bad_goal_object_is_told_by_the_key_at_fault() {
        for (bad, says) in [
            (
                r#"{"position": [0.3, 0]}"#,
                "position has 2 numbers; it takes 3",
            ),
            (
                r#"{"position": "up"}"#,
                "position is \"up\"; it takes an array of 3 numbers",
            ),
            (
                r#"{"position": [0.3, "a", 0.2]}"#,
                "position[1] is \"a\", not a number",
            ),
            (
                r#"{"position": [0.3, 0, 0.2], "quat": [0, 1]}"#,
                "quat has 2 numbers; it takes 4",
            ),
            (r#"{"pos": [0.3, 0, 0.2]}"#, "unknown key `pos`"),
            (r#"{"quat": [0, 0, 0, 1]}"#, "needs \"position\""),
            ("{bad", "not JSON"),
            ("foo", "`foo` is not a number"),
            ("0.1 x 0.2", "`x` is not a number"),
        ] {
            let e = goal_line(bad).err().unwrap_or_default();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
