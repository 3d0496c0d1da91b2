//! Calibration: each servo's zero offset, direction and measured range,
//! kept in a TOML file beside the config and applied when the config loads.
//!
//! The file is rewritten atomically (temporary file, fsync, rename) with the
//! previous one kept as `<file>.bak`, and edited with `toml_edit`, so the
//! user's comments in it survive. A calibration made for another set of
//! servos (ids, models) is refused at load.

mod offsets;
mod range;

pub use offsets::{reversed, seam_shift, zero_offset_for};
pub use range::RangeTracker;

use crate::servo::Direction;
use std::path::{Path, PathBuf};
use toml_edit::{value, ArrayOfTables, DocumentMut, Item, Table};

/// One servo's calibration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The DOF it drives.
    pub dof: String,
    /// Its id.
    pub id: u8,
    /// Its model's name.
    pub model: String,
    /// Ticks added to the centre (2048) for DOF angle 0.
    pub zero_offset_ticks: i32,
    /// The Homing Offset the servo runs with, ticks (0 unless `calibrate
    /// range` moved the 0/4095 seam out of the joint's travel). Every tick
    /// value here counts it.
    pub homing_offset_ticks: i32,
    /// Its direction.
    pub direction: Direction,
    /// The range measured by `calibrate range`, ticks (low, high), if any.
    pub range_ticks: Option<(i64, i64)>,
}

/// A calibration file, parsed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Calibration {
    /// Where it lives.
    pub path: PathBuf,
    /// Its entries, in file order.
    pub entries: Vec<Entry>,
}

/// Why a calibration file could not be used: where, and what rule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {key}: {rule}", path = .path.display())]
pub struct CalibrationError {
    /// The file.
    pub path: PathBuf,
    /// The key, e.g. `servo[2].id`.
    pub key: String,
    /// The rule broken.
    pub rule: String,
}

fn fail(path: &Path, key: String, rule: impl Into<String>) -> CalibrationError {
    CalibrationError {
        path: path.to_path_buf(),
        key,
        rule: rule.into(),
    }
}

/// The default calibration file for a config: `<stem>.calibration.toml` beside it.
pub fn default_path(config: &Path) -> PathBuf {
    let stem = config
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "arm".into());
    config.with_file_name(format!("{stem}.calibration.toml"))
}

fn int(t: &Table, key: &str, path: &Path, at: &str) -> Result<Option<i64>, CalibrationError> {
    match t.get(key) {
        None => Ok(None),
        Some(item) => item
            .as_integer()
            .map(Some)
            .ok_or_else(|| fail(path, format!("{at}.{key}"), "must be an integer")),
    }
}

impl Calibration {
    /// An empty calibration for `path`.
    pub fn new(path: PathBuf) -> Calibration {
        Calibration {
            path,
            entries: Vec::new(),
        }
    }

    /// Reads `path`; `Ok(None)` if there is no such file.
    pub fn load(path: &Path) -> Result<Option<Calibration>, CalibrationError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(fail(path, "(file)".into(), format!("cannot read: {e}"))),
        };
        Calibration::parse(&text, path).map(Some)
    }

    /// Parses calibration text; `path` is for messages.
    pub fn parse(text: &str, path: &Path) -> Result<Calibration, CalibrationError> {
        let doc: DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
            fail(path, "(syntax)".into(), e.message().to_string())
        })?;
        let mut entries = Vec::new();
        if let Some(item) = doc.get("servo") {
            let servos = item.as_array_of_tables().ok_or_else(|| {
                fail(path, "servo".into(), "must be an array of [[servo]] tables")
            })?;
            for (i, t) in servos.iter().enumerate() {
                let at = format!("servo[{i}]");
                for key in t.iter().map(|(k, _)| k.to_string()) {
                    if ![
                        "dof",
                        "id",
                        "model",
                        "zero_offset_ticks",
                        "homing_offset_ticks",
                        "direction",
                        "min_ticks",
                        "max_ticks",
                    ]
                    .contains(&key.as_str())
                    {
                        return Err(fail(path, format!("{at}.{key}"), "unknown key"));
                    }
                }
                let text_key = |key: &str| -> Result<String, CalibrationError> {
                    t.get(key)
                        .and_then(|v| v.as_str())
                        .map(str::to_string)
                        .ok_or_else(|| {
                            fail(path, format!("{at}.{key}"), "missing, or not a string")
                        })
                };
                let dof = text_key("dof")?;
                let model = text_key("model")?;
                let id = int(t, "id", path, &at)?
                    .ok_or_else(|| fail(path, format!("{at}.id"), "missing"))?;
                let id = u8::try_from(id).ok().filter(|i| *i <= 252).ok_or_else(|| {
                    fail(
                        path,
                        format!("{at}.id"),
                        format!("must be in 0..=252, got {id}"),
                    )
                })?;
                let zero = int(t, "zero_offset_ticks", path, &at)?.unwrap_or(0);
                let zero_offset_ticks = i32::try_from(zero)
                    .ok()
                    .filter(|z| (-4095..=4095).contains(z))
                    .ok_or_else(|| {
                        fail(
                            path,
                            format!("{at}.zero_offset_ticks"),
                            format!("must be in -4095..=4095, got {zero}"),
                        )
                    })?;
                let homing = int(t, "homing_offset_ticks", path, &at)?.unwrap_or(0);
                let homing_offset_ticks = i32::try_from(homing)
                    .ok()
                    .filter(|h| (-1024..=1024).contains(h))
                    .ok_or_else(|| {
                        fail(
                            path,
                            format!("{at}.homing_offset_ticks"),
                            format!("must be in -1024..=1024, got {homing}"),
                        )
                    })?;
                let direction = match t.get("direction").and_then(|v| v.as_str()) {
                    None | Some("normal") => Direction::Normal,
                    Some("reversed") => Direction::Reversed,
                    Some(other) => {
                        return Err(fail(
                            path,
                            format!("{at}.direction"),
                            format!("must be \"normal\" or \"reversed\", got \"{other}\""),
                        ))
                    }
                };
                let range_ticks = match (int(t, "min_ticks", path, &at)?, int(t, "max_ticks", path, &at)?) {
                    (None, None) => None,
                    (Some(lo), Some(hi)) if 0 <= lo && lo <= hi && hi <= 4095 => Some((lo, hi)),
                    (Some(lo), Some(hi)) => return Err(fail(path, format!("{at}.min_ticks"), format!("the range must satisfy 0 <= min_ticks <= max_ticks <= 4095, got {lo}..{hi}"))),
                    _ => return Err(fail(path, format!("{at}.min_ticks"), "min_ticks and max_ticks go together")),
                };
                entries.push(Entry {
                    dof,
                    id,
                    model,
                    zero_offset_ticks,
                    homing_offset_ticks,
                    direction,
                    range_ticks,
                });
            }
        }
        Ok(Calibration {
            path: path.to_path_buf(),
            entries,
        })
    }

    /// The entry for a DOF.
    pub fn entry(&self, dof: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.dof == dof)
    }

    /// Sets (or adds) the entry for a DOF.
    pub fn set(&mut self, entry: Entry) {
        match self.entries.iter_mut().find(|e| e.dof == entry.dof) {
            Some(e) => *e = entry,
            None => self.entries.push(entry),
        }
    }

    /// Checks that this calibration was made for exactly these servos
    /// (DOF, id, model).
    pub fn check_servos(&self, servos: &[(String, u8, String)]) -> Result<(), CalibrationError> {
        for (i, e) in self.entries.iter().enumerate() {
            match servos.iter().find(|(d, _, _)| *d == e.dof) {
                None => return Err(fail(&self.path, format!("servo[{i}].dof"), format!("made for another set of servos: the config has no servo DOF `{}`; recalibrate (`armctl calibrate zero`)", e.dof))),
                Some((_, id, model)) if *id != e.id || *model != e.model => {
                    return Err(fail(
                        &self.path,
                        format!("servo[{i}]"),
                        format!(
                            "made for another set of servos: `{}` was servo {} ({}), the config says servo {id} ({model}); recalibrate (`armctl calibrate zero`)",
                            e.dof, e.id, e.model
                        ),
                    ))
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// Writes the calibration: edits the existing file in place (keeping
    /// its comments), atomically, keeping the previous version as `.bak`.
    pub fn save(&self) -> std::io::Result<()> {
        let old = std::fs::read_to_string(&self.path).ok();
        let mut doc: DocumentMut =
            old.as_deref()
                .and_then(|t| t.parse().ok())
                .unwrap_or_else(|| {
                    let mut d = DocumentMut::new();
                    d.decor_mut().set_prefix(
                        "# armctl calibration, written by `armctl calibrate`. Comments are kept.\n",
                    );
                    d
                });
        if !doc.get("servo").is_some_and(Item::is_array_of_tables) {
            doc.insert("servo", Item::ArrayOfTables(ArrayOfTables::new()));
        }
        let Some(servos) = doc.get_mut("servo").and_then(Item::as_array_of_tables_mut) else {
            return Err(std::io::Error::other("calibration: no [[servo]] array"));
        };
        // Drop tables for DOFs no longer calibrated, update the others in place.
        servos.retain(|t| {
            t.get("dof")
                .and_then(|v| v.as_str())
                .is_some_and(|d| self.entry(d).is_some())
        });
        for e in &self.entries {
            let pos = servos
                .iter()
                .position(|t| t.get("dof").and_then(|v| v.as_str()) == Some(e.dof.as_str()));
            let t = match pos {
                Some(i) => match servos.get_mut(i) {
                    Some(t) => t,
                    None => continue,
                },
                None => {
                    servos.push(Table::new());
                    let n = servos.len() - 1;
                    match servos.get_mut(n) {
                        Some(t) => t,
                        None => continue,
                    }
                }
            };
            set_keeping_comments(t, "dof", e.dof.as_str().into());
            set_keeping_comments(t, "id", i64::from(e.id).into());
            set_keeping_comments(t, "model", e.model.as_str().into());
            set_keeping_comments(
                t,
                "zero_offset_ticks",
                i64::from(e.zero_offset_ticks).into(),
            );
            if e.homing_offset_ticks == 0 {
                t.remove("homing_offset_ticks");
            } else {
                set_keeping_comments(
                    t,
                    "homing_offset_ticks",
                    i64::from(e.homing_offset_ticks).into(),
                );
            }
            set_keeping_comments(t, "direction", e.direction.name().into());
            match e.range_ticks {
                Some((lo, hi)) => {
                    set_keeping_comments(t, "min_ticks", lo.into());
                    set_keeping_comments(t, "max_ticks", hi.into());
                }
                None => {
                    t.remove("min_ticks");
                    t.remove("max_ticks");
                }
            }
        }
        if let Some(previous) = &old {
            crate::files::write_atomically(&backup_path(&self.path), previous.as_bytes())?;
        }
        crate::files::write_atomically(&self.path, doc.to_string().as_bytes())
    }
}

/// Sets `key` to `new`, keeping the comments around the old value.
fn set_keeping_comments(t: &mut Table, key: &str, new: toml_edit::Value) {
    match t.get_mut(key).and_then(Item::as_value_mut) {
        Some(v) => {
            let decor = v.decor().clone();
            *v = new;
            *v.decor_mut() = decor;
        }
        None => {
            t.insert(key, value(new));
        }
    }
}

/// Where the previous calibration is kept.
pub fn backup_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".bak");
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_keeps_comments() {
        let dir = std::env::temp_dir().join(format!("armctl-cal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let path = dir.join("arm.calibration.toml");
        std::fs::write(&path, "# my notes\n[[servo]]\ndof = \"a\" # the shoulder\nid = 1\nmodel = \"XM430-W350\"\nzero_offset_ticks = 3\n").unwrap_or_else(|e| panic!("{e}"));
        let mut cal = Calibration::load(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|| panic!("none"));
        assert_eq!(cal.entries[0].zero_offset_ticks, 3);
        let mut e = cal.entries[0].clone();
        e.zero_offset_ticks = -7;
        e.range_ticks = Some((100, 3000));
        cal.set(e);
        cal.save().unwrap_or_else(|e| panic!("{e}"));
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            text.contains("# my notes") && text.contains("# the shoulder"),
            "{text}"
        );
        let again = Calibration::load(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|| panic!("none"));
        assert_eq!(again.entries[0].zero_offset_ticks, -7);
        assert_eq!(again.entries[0].range_ticks, Some((100, 3000)));
        assert!(std::fs::read_to_string(backup_path(&path))
            .unwrap_or_default()
            .contains("zero_offset_ticks = 3"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn refuses_another_set_of_servos() {
        let cal = Calibration::parse(
            "[[servo]]\ndof = \"a\"\nid = 9\nmodel = \"XM430-W350\"\n",
            Path::new("c.toml"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let err = cal
            .check_servos(&[("a".into(), 1, "XM430-W350".into())])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains("made for another set of servos") && err.contains("servo 9"),
            "{err}"
        );
    }
}
