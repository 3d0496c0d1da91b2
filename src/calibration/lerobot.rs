//! LeRobot's calibration files, read into armctl's calibration: an arm
//! calibrated with LeRobot is driven by armctl without calibrating again.
//!
//! A LeRobot file is JSON, one object per motor name: `{"shoulder_pan":
//! {"id": 1, "drive_mode": 0, "homing_offset": -12, "range_min": 750,
//! "range_max": 3300}, …}`. LeRobot writes `homing_offset` into the servo's
//! Homing Offset (in its family's sign), `drive_mode` into Drive Mode, and
//! reads a joint's zero at the middle of `range_min..range_max`. armctl
//! keeps the Homing Offset and the range, puts the DOF's zero at the middle
//! of the range (plus the zero offset the config gives, for a DOF whose zero
//! is off the middle of its travel), and — keeping Drive Mode 0, as it
//! always does — turns a reversed Dynamixel motor's ticks round in software.

use super::Entry;
use crate::servo::{ArmServo, Direction};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One motor as LeRobot writes it.
#[derive(Debug, serde::Deserialize)]
struct RawMotor {
    id: i64,
    drive_mode: i64,
    homing_offset: i64,
    range_min: i64,
    range_max: i64,
}

/// Why a LeRobot file could not be read into the calibration. Nothing is
/// written when it cannot.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The file could not be read.
    #[error("{}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// Not LeRobot's JSON: where and why.
    #[error("{}:{line}:{column}: {message} (a LeRobot calibration file is one object per motor: {{\"shoulder_pan\": {{\"id\": 1, \"drive_mode\": 0, \"homing_offset\": 0, \"range_min\": 750, \"range_max\": 3300}}, …}})", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Its line, from 1.
        line: usize,
        /// Its column, from 1.
        column: usize,
        /// What is wrong there.
        message: String,
    },
    /// A motor that does not fit the config, by its name.
    #[error("{}: motor `{motor}`: {rule}; nothing was imported", .path.display())]
    Motor {
        /// The file.
        path: PathBuf,
        /// The motor's name in the file.
        motor: String,
        /// What does not fit.
        rule: String,
    },
}

/// What a file brought.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Imported {
    /// One entry per DOF the file calibrates, in the config's order.
    pub entries: Vec<Entry>,
    /// Motors read and left out, each with why (the gripper: its open and
    /// closed angles are the config's).
    pub left_out: Vec<(String, String)>,
    /// The config's DOFs the file has no motor for (their calibration is
    /// kept as it was).
    pub missing: Vec<String>,
}

/// Reads the LeRobot calibration at `path` for `servos` (the config's arm
/// servos; `gripper_id` its gripper's id, if it has one; `configured_zero`
/// each DOF's zero offset as the config file gives it).
pub fn import_file(
    path: &Path,
    servos: &[ArmServo],
    gripper_id: Option<u8>,
    configured_zero: &BTreeMap<String, i32>,
) -> Result<Imported, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    import(&text, path, servos, gripper_id, configured_zero)
}

/// serde's message of `e` in a person's words: where is said once (the
/// error names the line and column), the motor's type by what it is.
fn json_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let text = match text.rfind(" at line ") {
        Some(at) => &text[..at],
        None => &text,
    };
    text.replace("struct RawMotor", "a motor object")
}

/// [`import_file`] of `text`, read from `path`.
///
/// ```
/// use armctl::calibration::lerobot::import;
/// use armctl::config::ArmConfig;
///
/// let config = ArmConfig::load("config/so101.toml".as_ref())?;
/// let file = r#"{"shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -12,
///                                 "range_min": 750, "range_max": 3300}}"#;
/// let got = import(file, "my_arm.json".as_ref(), &config.arm_servos(), Some(6),
///                  &config.configured_zero_ticks)?;
/// let pan = &got.entries[0];
/// // LeRobot's zero, the middle of the range: 2025, 23 ticks below the centre.
/// assert_eq!((pan.homing_offset_ticks, pan.zero_offset_ticks), (-12, -23));
/// assert_eq!(got.missing.len(), 4, "the other DOFs keep their calibration");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn import(
    text: &str,
    path: &Path,
    servos: &[ArmServo],
    gripper_id: Option<u8>,
    configured_zero: &BTreeMap<String, i32>,
) -> Result<Imported, ImportError> {
    let motors: BTreeMap<String, RawMotor> =
        serde_json::from_str(text).map_err(|e| ImportError::Json {
            path: path.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: json_message(&e),
        })?;
    let refuse = |motor: &str, rule: String| ImportError::Motor {
        path: path.to_path_buf(),
        motor: motor.to_string(),
        rule,
    };
    let mut out = Imported {
        entries: Vec::new(),
        left_out: Vec::new(),
        missing: Vec::new(),
    };
    for (name, m) in &motors {
        if servos.iter().any(|s| &s.dof_name == name) {
            continue;
        }
        if gripper_id.is_some_and(|g| i64::from(g) == m.id) {
            out.left_out.push((
                name.clone(),
                "the gripper: its open and closed angles are the config's".into(),
            ));
            continue;
        }
        // LeRobot names its gripper motor `gripper`: one of another id is
        // the config's gripper with the wrong id, not an unknown DOF.
        if let (Some(g), "gripper") = (gripper_id, name.as_str()) {
            return Err(refuse(
                name,
                format!(
                    "its id is {} in the file and {g} in the config (its gripper)",
                    m.id
                ),
            ));
        }
        let names: Vec<&str> = servos.iter().map(|s| s.dof_name.as_str()).collect();
        return Err(refuse(
            name,
            format!(
                "the config has no DOF of that name (its servo DOFs: {}) and it is not the gripper",
                names.join(", ")
            ),
        ));
    }
    for s in servos {
        let Some(m) = motors.get(&s.dof_name) else {
            out.missing.push(s.dof_name.clone());
            continue;
        };
        let zero = configured_zero
            .get(&s.dof_name)
            .copied()
            .unwrap_or(s.spec.zero_offset_ticks);
        let entry = motor_entry(s, m, zero).map_err(|rule| refuse(&s.dof_name, rule))?;
        out.entries.push(entry);
    }
    Ok(out)
}

/// One motor's entry, or why it does not fit.
fn motor_entry(s: &ArmServo, m: &RawMotor, configured_zero: i32) -> Result<Entry, String> {
    let t = s.spec.model.table();
    if m.id != i64::from(s.spec.id) {
        return Err(format!(
            "its id is {} in the file and {} in the config",
            m.id, s.spec.id
        ));
    }
    let last = t.ticks_max();
    // A range of one position would hold the joint still: refused as no
    // range at all.
    if !(0 <= m.range_min && m.range_min < m.range_max && m.range_max <= last) {
        return Err(format!(
            "range_min..range_max {}..{} is not a range of the {}'s positions 0..={last}",
            m.range_min, m.range_max, s.spec.model
        ));
    }
    let max_h = t.homing_offset_max_ticks;
    if m.homing_offset.abs() > max_h {
        return Err(format!(
            "homing_offset {} is beyond the ±{max_h} the {} takes",
            m.homing_offset, s.spec.model
        ));
    }
    let (homing, (lo, hi), direction) = match m.drive_mode {
        0 => (
            m.homing_offset,
            (m.range_min, m.range_max),
            s.spec.direction,
        ),
        1 if t.drive_mode.is_some() => unreversed(t, m, s.spec.direction)?,
        1 => {
            return Err(format!(
                "drive_mode 1, but the {} has no Drive Mode",
                t.family
            ))
        }
        other => return Err(format!("drive_mode must be 0 or 1, got {other}")),
    };
    // LeRobot's zero: the middle of the range.
    let middle = (lo + hi).div_euclid(2);
    let zero = middle - t.ticks_centre + i64::from(configured_zero);
    let zero = i32::try_from(zero)
        .ok()
        .filter(|z| i64::from(z.abs()) <= last)
        .ok_or_else(|| format!("its zero, {zero} ticks from the centre, is beyond a turn"))?;
    Ok(Entry {
        dof: s.dof_name.clone(),
        id: s.spec.id,
        model: s.spec.model.name().to_string(),
        zero_offset_ticks: zero,
        homing_offset_ticks: i32::try_from(homing).unwrap_or(0),
        direction,
        range_ticks: Some((lo, hi)),
    })
}

/// A motor LeRobot runs with Drive Mode's reverse bit (Present = −actual +
/// offset, one turn) as armctl runs it, Drive Mode 0 (Present = actual +
/// offset'): its Homing Offset, its range in those ticks, and its
/// direction turned round. The offset' centres the range where the
/// family's offset reaches; a range that would still cross the seam does
/// not fit.
fn unreversed(
    t: &crate::servo::ControlTable,
    m: &RawMotor,
    direction: Direction,
) -> Result<(i64, (i64, i64), Direction), String> {
    let turn = t.ticks_max() + 1;
    // The shaft's actual positions over the range, counted up from the low
    // end, with no offset.
    let low = (m.homing_offset - m.range_max).rem_euclid(turn);
    let span = m.range_max - m.range_min;
    let ideal = t.ticks_centre - (low + span / 2);
    let max_h = t.homing_offset_max_ticks;
    // offset' = sign · shift within ±max.
    let (a, b) = (t.homing_offset_sign * -max_h, t.homing_offset_sign * max_h);
    let shift = ideal.clamp(a.min(b), a.max(b));
    let (lo, hi) = (low + shift, low + span + shift);
    if lo < 0 || hi > t.ticks_max() {
        return Err(format!(
            "drive_mode 1: turned round for Drive Mode 0 its range lies across the 0/{} seam, and no Homing Offset within ±{max_h} brings it inside one turn",
            t.ticks_max()
        ));
    }
    // LeRobot's ticks grow as the shaft turns back: armctl's the other way.
    let turned = match direction {
        Direction::Normal => Direction::Reversed,
        Direction::Reversed => Direction::Normal,
    };
    Ok((t.homing_offset_shifted(0, shift), (lo, hi), turned))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servos(model: &str) -> Vec<ArmServo> {
        let text = format!(
            r#"
name = "two"
[bus]
family = "{family}"
[ik]
effector = "elbow"
[[joint]]
name = "shoulder"
kind = "hinge"
bone = {{ name = "upper", length_m = 0.2 }}
[[joint.dof]]
name = "shoulder_pan"
axis = "swing_z"
min_deg = -170
max_deg = 170
servo = {{ id = 1, model = "{model}" }}
[[joint]]
name = "elbow"
parent = "upper"
kind = "hinge"
bone = {{ name = "lower", length_m = 0.2 }}
[[joint.dof]]
name = "elbow_flex"
axis = "swing_z"
min_deg = -170
max_deg = 170
servo = {{ id = 2, model = "{model}" }}
"#,
            family = if model == "STS3215" {
                "feetech"
            } else {
                "dynamixel"
            }
        );
        crate::config::ArmConfig::from_toml(&text, Path::new("two.toml"))
            .map(|c| c.arm_servos())
            .unwrap_or_else(|e| panic!("{e}"))
    }

    fn run(text: &str, servos: &[ArmServo]) -> Result<Imported, ImportError> {
        import(
            text,
            Path::new("cal.json"),
            servos,
            Some(6),
            &BTreeMap::new(),
        )
    }

    #[test]
    fn a_feetech_file_keeps_its_offset_and_range_and_zeroes_at_the_middle() {
        let s = servos("STS3215");
        let got = run(
            r#"{"shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -12, "range_min": 750, "range_max": 3300},
                "gripper": {"id": 6, "drive_mode": 0, "homing_offset": 100, "range_min": 2000, "range_max": 3400}}"#,
            &s,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(got.entries.len(), 1);
        let e = &got.entries[0];
        assert_eq!(
            (e.homing_offset_ticks, e.range_ticks),
            (-12, Some((750, 3300)))
        );
        // The middle, 2025, is 23 ticks below the centre.
        assert_eq!(e.zero_offset_ticks, -23);
        assert_eq!(got.left_out.len(), 1);
        assert_eq!(got.missing, ["elbow_flex"]);
    }

    #[test]
    fn what_does_not_fit_is_refused_by_the_motor_s_name() {
        let s = servos("STS3215");
        let motor = |body: &str| format!(r#"{{"elbow_flex": {body}}}"#);
        for (text, says) in [
            (r#"{"wrist": {"id": 9, "drive_mode": 0, "homing_offset": 0, "range_min": 0, "range_max": 10}}"#.to_string(), "motor `wrist`: the config has no DOF"),
            (r#"{"gripper": {"id": 9, "drive_mode": 0, "homing_offset": 0, "range_min": 0, "range_max": 10}}"#.to_string(), "motor `gripper`: its id is 9 in the file and 6 in the config (its gripper)"),
            (motor(r#"{"id": 3, "drive_mode": 0, "homing_offset": 0, "range_min": 0, "range_max": 10}"#), "its id is 3 in the file and 2"),
            (motor(r#"{"id": 2, "drive_mode": 0, "homing_offset": 0, "range_min": 10, "range_max": 4096}"#), "not a range of the STS3215's positions 0..=4095"),
            (motor(r#"{"id": 2, "drive_mode": 0, "homing_offset": 0, "range_min": 1000, "range_max": 1000}"#), "1000..1000 is not a range"),
            (motor(r#"{"id": 2, "drive_mode": 0, "homing_offset": 2048, "range_min": 0, "range_max": 10}"#), "beyond the ±2047"),
            (motor(r#"{"id": 2, "drive_mode": 1, "homing_offset": 0, "range_min": 0, "range_max": 10}"#), "has no Drive Mode"),
            (motor(r#"{"id": 2, "drive_mode": 0, "range_min": 0, "range_max": 10}"#), "missing field `homing_offset`"),
        ] {
            let e = run(&text, &s).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(says), "{text}: {e}");
        }
        let e = run("{\"elbow_flex\": [1, 2]", &s)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.starts_with("cal.json:1:"), "{e}");
        assert!(!e.contains("at line") && !e.contains("RawMotor"), "{e}");
        assert!(e.contains("expected a motor object"), "{e}");
    }

    #[test]
    fn a_reversed_dynamixel_motor_is_turned_round_for_drive_mode_0() {
        let s = servos("XL330-M077");
        let t = s[0].spec.model.table();
        // LeRobot's Koch elbow: reversed, offset 1000, range 1200..2800.
        let got = run(
            r#"{"elbow_flex": {"id": 2, "drive_mode": 1, "homing_offset": 1000, "range_min": 1200, "range_max": 2800}}"#,
            &s,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let e = &got.entries[0];
        let (lo, hi) = e.range_ticks.unwrap_or((0, 0));
        assert_eq!(hi - lo, 1600, "the same travel");
        assert_eq!(
            e.zero_offset_ticks,
            i32::try_from((lo + hi) / 2 - 2048).unwrap_or(0)
        );
        // Every physical position reads the same place in the travel,
        // counted the other way: LeRobot's tick v (Present = -actual +
        // offset) is armctl's lo + (2800 - v).
        for v in [1200i64, 1700, 2800] {
            let actual = (1000 - v).rem_euclid(4096);
            let ours = (actual + i64::from(e.homing_offset_ticks)).rem_euclid(4096);
            assert_eq!(ours, lo + (2800 - v), "{v}");
        }
        assert!(i64::from(e.homing_offset_ticks).abs() <= t.homing_offset_max_ticks);
        assert_eq!(e.direction, Direction::Reversed, "counted the other way");
    }
}
