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
    let id = skeleton.find_dof(name).ok_or_else(|| {
        let names: Vec<&str> = skeleton.dofs().iter().map(|d| d.name.as_str()).collect();
        format!(
            "no DOF is named `{}` (DOFs: {})",
            quoted(name),
            names.join(", ")
        )
    })?;
    if !angle_deg.is_finite() {
        return Err(format!("{name}: `{angle_deg}` is not a finite angle"));
    }
    let dof = skeleton.dof(id);
    let a = deg_to_rad(angle_deg);
    if !dof.limits.contains(a) {
        return Err(format!(
            "{name}: {angle_deg}° is outside its limits [{}, {}]°",
            fmt_deg(dof.limits.min_rad.to_degrees()),
            fmt_deg(dof.limits.max_rad.to_degrees())
        ));
    }
    pose.set(id, a);
    Ok(())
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

/// Degrees for messages: no trailing zeros.
pub(crate) fn fmt_deg(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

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

    #[test]
    fn degrees_print_without_trailing_zeros() {
        assert_eq!(fmt_deg(150.0), "150");
        assert_eq!(fmt_deg(-0.0001), "0");
        assert_eq!(fmt_deg(12.5), "12.5");
    }
}
