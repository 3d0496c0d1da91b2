//! Calibration: each servo's zero offset, direction and measured range,
//! kept in a TOML file beside the config and applied when the config loads.
//!
//! The file is rewritten atomically (temporary file, fsync, rename) with the
//! previous one kept as `<file>.bak`, and edited with `toml_edit`, so the
//! user's comments in it survive. A calibration made for another set of
//! servos (ids, models) is refused at load.

mod changes;
mod offsets;
mod range;

pub mod lerobot;
pub mod steps;

pub use offsets::{reversed, seam_shift, zero_for, zero_offset_for};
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

/// The file as it is written: serde reads it (rejecting unknown keys and
/// wrong types, naming the key); the rules are checked after.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    servo: Vec<RawEntry>,
}

/// One `[[servo]]` table as written.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    dof: String,
    id: i64,
    model: String,
    #[serde(default)]
    zero_offset_ticks: i64,
    #[serde(default)]
    homing_offset_ticks: i64,
    #[serde(default)]
    direction: Option<Direction>,
    min_ticks: Option<i64>,
    max_ticks: Option<i64>,
}

/// A value within `range`, or the error naming `servo[i].key`.
fn within<T: TryFrom<i64>>(
    path: &Path,
    at: &str,
    key: &str,
    v: i64,
    range: std::ops::RangeInclusive<i64>,
) -> Result<T, CalibrationError> {
    range
        .contains(&v)
        .then(|| T::try_from(v).ok())
        .flatten()
        .ok_or_else(|| {
            fail(
                path,
                format!("{at}.{key}"),
                format!("must be in {}..={}, got {v}", range.start(), range.end()),
            )
        })
}

/// A checked entry.
fn entry(raw: RawEntry, path: &Path, at: &str) -> Result<Entry, CalibrationError> {
    // The bounds are those of the servo's family, its model's.
    let model: crate::servo::ServoModel = raw
        .model
        .parse()
        .map_err(|e: String| fail(path, format!("{at}.model"), e))?;
    let table = model.table();
    let last = table.ticks_max();
    let range_ticks = match (raw.min_ticks, raw.max_ticks) {
        (None, None) => None,
        (Some(lo), Some(hi)) if 0 <= lo && lo <= hi && hi <= last => Some((lo, hi)),
        (Some(lo), Some(hi)) => {
            return Err(fail(
                path,
                format!("{at}.min_ticks"),
                format!(
                    "the range must satisfy 0 <= min_ticks <= max_ticks <= {last}, got {lo}..{hi}"
                ),
            ))
        }
        _ => {
            return Err(fail(
                path,
                format!("{at}.min_ticks"),
                "min_ticks and max_ticks go together",
            ))
        }
    };
    Ok(Entry {
        id: within(path, at, "id", raw.id, 0..=252)?,
        zero_offset_ticks: within(
            path,
            at,
            "zero_offset_ticks",
            raw.zero_offset_ticks,
            -last..=last,
        )?,
        homing_offset_ticks: within(
            path,
            at,
            "homing_offset_ticks",
            raw.homing_offset_ticks,
            -table.homing_offset_max_ticks..=table.homing_offset_max_ticks,
        )?,
        direction: raw.direction.unwrap_or(Direction::Normal),
        dof: raw.dof,
        model: raw.model,
        range_ticks,
    })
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
        let de = toml::de::Deserializer::parse(text)
            .map_err(|e| fail(path, "(syntax)".into(), e.message().trim().to_string()))?;
        let raw: RawFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let key = if key == "." {
                "(top level)".to_string()
            } else {
                key
            };
            fail(path, key, e.into_inner().message().trim().to_string())
        })?;
        let entries = raw
            .servo
            .into_iter()
            .enumerate()
            .map(|(i, r)| entry(r, path, &format!("servo[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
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
                None => return Err(fail(&self.path, format!("servo[{i}].dof"), format!("made for another set of servos: the config has no servo DOF `{}`; calibrate again", e.dof))),
                Some((_, id, model)) if *id != e.id || *model != e.model => {
                    return Err(fail(
                        &self.path,
                        format!("servo[{i}]"),
                        format!(
                            "made for another set of servos: `{}` was servo {} ({}), the config says servo {id} ({model}); calibrate again",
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
    fn broken_files_name_the_key_and_the_rule() {
        let p = Path::new("c.toml");
        let base = "[[servo]]\ndof = \"a\"\nid = 1\nmodel = \"XM430-W350\"\n";
        for (extra, key, rule) in [
            (
                "zero_offset_ticks = \"three\"",
                "servo[0].zero_offset_ticks",
                "invalid type",
            ),
            ("colour = 1", "servo[0].colour", "unknown field `colour`"),
            (
                "direction = \"sideways\"",
                "servo[0].direction",
                "must be \"normal\" or \"reversed\", got \"sideways\"",
            ),
            (
                "homing_offset_ticks = 2000",
                "servo[0].homing_offset_ticks",
                "must be in -1024..=1024",
            ),
            ("min_ticks = 10", "servo[0].min_ticks", "go together"),
            (
                "min_ticks = 10\nmax_ticks = 4096",
                "servo[0].min_ticks",
                "max_ticks <= 4095",
            ),
        ] {
            let e = Calibration::parse(&format!("{base}{extra}\n"), p).err();
            let e = e.unwrap_or_else(|| panic!("accepted {extra}"));
            assert_eq!(e.key, key, "{extra}");
            assert!(e.rule.contains(rule), "{extra}: {}", e.rule);
        }
        let e = Calibration::parse("[[servo]]\nid = 1\nmodel = \"x\"\n", p).err();
        assert!(e.is_some_and(|e| e.rule.contains("missing field `dof`")));
        // The bounds are the model's family's: a model armctl does not know
        // has none, and is refused by its key.
        let e = Calibration::parse("[[servo]]\ndof = \"a\"\nid = 1\nmodel = \"XM999\"\n", p).err();
        let e = e.unwrap_or_else(|| panic!("accepted an unknown model"));
        assert_eq!(e.key, "servo[0].model");
        assert!(e.rule.contains("unknown servo model `XM999`"), "{}", e.rule);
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
