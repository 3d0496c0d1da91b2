//! A LeRobot calibration file made a config's calibration: every motor
//! read against the config's own servos (by its name, its id, its range a
//! position range of the servo), and the calibration it makes checked to
//! fit the config before anyone writes it. `armctl calibrate import` and
//! Python's `Config.import_calibration` are shells on it.

use super::{ArmConfig, ConfigError};
use crate::calibration::lerobot::{import_file, ImportError};
use crate::calibration::steps::complete;
use crate::calibration::{Calibration, Entry};
use std::path::{Path, PathBuf};

/// What a LeRobot file makes of a config's calibration, not yet saved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LeRobotCalibration {
    /// The calibration it makes, in the config's calibration file's place
    /// ([`Calibration::save`] writes it there): the file's entries, and for
    /// every other servo the config's own zero and direction.
    pub calibration: Calibration,
    /// The entries the file gave, in the config's order.
    pub entries: Vec<Entry>,
    /// Motors read and left out, each with why (the gripper's open and
    /// closed angles are the config's).
    pub left_out: Vec<(String, String)>,
    /// The config's DOFs the file has no motor for (uncalibrated).
    pub missing: Vec<String>,
    /// What it changes from the calibration file as it is now, a line a
    /// DOF ([`Calibration::changes_from`]).
    pub changes: Vec<String>,
    /// Whether writing it would change that file (an import of what the
    /// file holds already need not write it).
    pub changes_the_file: bool,
}

/// Why a LeRobot file makes no calibration of a config; nothing is written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LeRobotImportError {
    /// The file could not be read, is not LeRobot's, or a motor does not fit.
    #[error(transparent)]
    File(#[from] ImportError),
    /// No motor of the file drives a DOF of the config.
    #[error("{}: no motor of it drives one of this config's DOFs; nothing was imported", .0.display())]
    NoMotor(PathBuf),
    /// The calibration it makes does not load with the config (a range that
    /// puts a limit outside its servo's positions).
    #[error("{}: it does not fit the config: {source}; nothing was imported", .path.display())]
    DoesNotFit {
        /// The file.
        path: PathBuf,
        /// The config's rule it breaks.
        #[source]
        source: Box<ConfigError>,
    },
}

impl ArmConfig {
    /// The calibration the LeRobot file at `file` makes of this config. It
    /// replaces the calibration, it is not laid over it: the motors are read
    /// against the config's own servos (a direction an earlier `calibrate
    /// check` reversed stays only if the file says so).
    pub fn import_lerobot_calibration(
        &self,
        file: &Path,
    ) -> Result<LeRobotCalibration, LeRobotImportError> {
        let does_not_fit = |source: ConfigError| LeRobotImportError::DoesNotFit {
            path: file.to_path_buf(),
            source: Box::new(source),
        };
        let bare = self
            .with_calibration(&Calibration::new(self.calibration_path.clone()))
            .map_err(does_not_fit)?;
        let servos = bare.arm_servos();
        let gripper = self.gripper.as_ref().map(|g| g.servo.spec.id);
        let got = import_file(file, &servos, gripper, &self.configured_zero_ticks)?;
        if got.entries.is_empty() {
            return Err(LeRobotImportError::NoMotor(file.to_path_buf()));
        }
        let mut calibration = Calibration::new(self.calibration_path.clone());
        for e in &got.entries {
            calibration.set(e.clone());
        }
        complete(&mut calibration, &servos);
        self.with_calibration(&calibration).map_err(does_not_fit)?;
        // Against the file as it is now, not as this config was loaded
        // with it (an import before may have written it since).
        let on_disk = Calibration::load(&self.calibration_path).ok().flatten();
        Ok(LeRobotCalibration {
            changes: calibration.changes_from(on_disk.as_ref()),
            changes_the_file: calibration.differs_from(on_disk.as_ref()),
            calibration,
            entries: got.entries,
            left_out: got.left_out,
            missing: got.missing,
        })
    }
}
