//! Parsing of user-supplied values: `NAME=DEG` assignments and `x y z` lines.

use super::text::quoted;
use armctl::skeleton::{JointAngles, Skeleton};
use armctl::units::deg_to_rad;
use glam::DVec3;

/// Parses three finite numbers separated by white space (or commas).
pub(crate) fn target(text: &str) -> Result<DVec3, String> {
    let parts: Vec<&str> = text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three numbers `x y z` (metres), got {} value(s)",
            parts.len()
        ));
    }
    let mut xyz = [0.0; 3];
    for (slot, part) in xyz.iter_mut().zip(&parts) {
        let v: f64 = part
            .parse()
            .map_err(|_| format!("`{}` is not a number", quoted(part)))?;
        if !v.is_finite() {
            return Err(format!("`{}` is not a finite number", quoted(part)));
        }
        *slot = v;
    }
    Ok(DVec3::from_array(xyz))
}

/// Sets one DOF of `pose` to `angle_deg`, checking the name, finiteness and
/// the DOF's limits (never clamped silently).
pub(crate) fn set_angle(
    skeleton: &Skeleton,
    pose: &mut JointAngles,
    name: &str,
    angle_deg: f64,
) -> Result<(), String> {
    pose.set_named(skeleton, name, deg_to_rad(angle_deg))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Parses `NAME=DEG` and applies it.
pub(crate) fn assignment(
    skeleton: &Skeleton,
    pose: &mut JointAngles,
    text: &str,
) -> Result<(), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("`{}` is not NAME=DEG", quoted(text)))?;
    let deg: f64 = value.trim().parse().map_err(|_| {
        format!(
            "`{}`: `{}` is not a number of degrees",
            quoted(name),
            quoted(value)
        )
    })?;
    set_angle(skeleton, pose, name.trim(), deg)
}

/// A number with `digits` decimals, never printed as `-0.000`.
pub(crate) fn fixed(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

pub(crate) use armctl::text::degrees as fmt_deg;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse_or_say_why() {
        assert_eq!(target(" 0.1 -2 3e-1 "), Ok(DVec3::new(0.1, -2.0, 0.3)));
        assert_eq!(target("0.1,0.2,0.3"), Ok(DVec3::new(0.1, 0.2, 0.3)));
        assert!(target("1 2").unwrap_err().contains("three numbers"));
        assert!(target("1 2 x").unwrap_err().contains("`x` is not a number"));
        assert!(target("1 2 NaN").unwrap_err().contains("finite"));
        assert!(target("1 2 inf").unwrap_err().contains("finite"));
    }
}
