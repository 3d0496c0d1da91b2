//! Recording and replaying from the page: the files `armctl record` and
//! `armctl replay` use (FILE.mcap, FILE.csv), in the panel's folder of
//! recordings only (the page names a file, never a path). A recording
//! takes the frame the loop reads anyway, every cycle; a replay goes
//! through the library's player a step a cycle, so the page stays live.

use armctl::config::ArmConfig;
use armctl::motion::replay::{prepare, Gripper, Playback, Player};
use armctl::record::file::{unix_ns, Format, Writer};
use armctl::record::Frame;
use armctl::servo::MotionReading;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A recording under way.
pub(crate) struct Taking {
    pub file: String,
    writer: Writer,
    names: Vec<String>,
    frame: Frame,
    started: Instant,
    flushed: Instant,
    pub frames: u64,
}

/// A replay under way.
pub(crate) struct Replaying {
    pub file: String,
    pub player: Player<Playback>,
    pub gripper: Gripper,
}

/// The path of `name` in `folder`, if it is a recording's plain file name.
pub(crate) fn path_of(folder: &Path, name: &str) -> Result<PathBuf, String> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
    if !plain {
        return Err(format!(
            "{name:?} is not a recording's name: letters, digits, . _ - only (no folders); nothing was done"
        ));
    }
    let path = folder.join(name);
    Format::of(&path).map_err(|e| format!("{e}; nothing was done"))?;
    Ok(path)
}

/// The recordings in `folder`, by name.
pub(crate) fn list(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| path_of(folder, n).is_ok())
        .collect();
    names.sort();
    names
}

impl Taking {
    /// Starts `name` in `folder` for joints `names` (never over a file
    /// that is there).
    pub(crate) fn start(folder: &Path, name: &str, names: Vec<String>) -> Result<Taking, String> {
        let path = path_of(folder, name)?;
        let writer =
            Writer::create(&path, &names).map_err(|e| format!("{e} (nothing was recorded)"))?;
        let now = Instant::now();
        Ok(Taking {
            file: name.to_string(),
            writer,
            names,
            frame: Frame::default(),
            started: now,
            flushed: now,
            frames: 0,
        })
    }

    /// Writes the cycle's motion; what was taken goes to disk every second.
    pub(crate) fn take(&mut self, motion: &MotionReading) -> Result<(), String> {
        let time_s = self.started.elapsed().as_secs_f64();
        armctl::motion::record::fill_frame(&mut self.frame, motion, time_s);
        self.writer
            .write(&self.names, &self.frame, unix_ns())
            .map_err(|e| e.to_string())?;
        self.frames += 1;
        if self.flushed.elapsed().as_secs_f64() >= 1.0 {
            self.flushed = Instant::now();
            self.writer.flush().map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// How long it has run, seconds.
    pub(crate) fn seconds(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Ends the file.
    pub(crate) fn finish(self) -> Result<String, String> {
        let (file, frames) = (self.file.clone(), self.frames);
        self.writer.finish().map_err(|e| e.to_string())?;
        Ok(format!("recorded {frames} frames to {file}"))
    }
}

impl Replaying {
    /// `name` in `folder`, read and checked whole for this arm before
    /// anything moves; played from `from` (where the arm was sent last).
    pub(crate) fn start(
        config: &ArmConfig,
        folder: &Path,
        name: &str,
        speed: f64,
        from: &armctl::skeleton::JointAngles,
    ) -> Result<Replaying, String> {
        if !(speed.is_finite() && speed > 0.0 && speed <= 10.0) {
            return Err(format!(
                "a replay's speed is above 0 and at most 10, got {speed}; nothing was sent"
            ));
        }
        let path = path_of(folder, name)?;
        let read =
            armctl::record::file::read(&path).map_err(|e| format!("{e}; nothing was sent"))?;
        let playback = prepare(config, &read.recording, None, None).map_err(|e| e.to_string())?;
        Ok(Replaying {
            file: name.to_string(),
            player: Player::new(from, playback, speed),
            gripper: Gripper::new(config),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_names_a_file_never_a_path() {
        let folder = Path::new("/data");
        assert_eq!(
            path_of(folder, "take-1.mcap"),
            Ok(PathBuf::from("/data/take-1.mcap"))
        );
        for bad in [
            "../x.mcap",
            "a/b.mcap",
            "/etc/x.csv",
            ".hidden.mcap",
            "x.txt",
            "",
        ] {
            assert!(path_of(folder, bad).is_err(), "{bad}");
        }
    }
}
