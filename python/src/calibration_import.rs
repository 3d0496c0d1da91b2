//! `cfg.import_calibration(path)`: a LeRobot calibration file made the
//! config's calibration, as `armctl calibrate import` does (the library's
//! `ArmConfig::import_lerobot_calibration`): checked whole against the
//! config, then written beside it (the one before kept). Load the config
//! again to use it.

use crate::config::Config;
use armctl::calibration::lerobot::ImportError;
use armctl::config::LeRobotImportError;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A file that makes no calibration as Python's own error: one that cannot
/// be read `OSError` (`FileNotFoundError` where it is not there), one that
/// does not fit `ValueError`.
fn import_error(e: &LeRobotImportError) -> PyErr {
    let text = e.to_string();
    match e {
        LeRobotImportError::File(ImportError::Read { source, .. })
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(text)
        }
        LeRobotImportError::File(ImportError::Read { .. }) => PyOSError::new_err(text),
        _ => PyValueError::new_err(text),
    }
}

#[pymethods]
impl Config {
    /// `armctl calibrate import FILE`: LeRobot's calibration (one object per
    /// motor) read against this config and written as its calibration
    /// file. Returns `{"file", "written", "dofs", "changes", "left_out",
    /// "missing"}`: the calibration file, whether it was written (not when
    /// it holds this already), the DOFs the file calibrated, what changed
    /// (a line a DOF), the motors left out (`[name, why]`) and the DOFs it
    /// has no motor for.
    fn import_calibration<'py>(
        &self,
        py: Python<'py>,
        path: PathBuf,
    ) -> PyResult<Bound<'py, PyDict>> {
        let got = self
            .inner
            .import_lerobot_calibration(&path)
            .map_err(|e| import_error(&e))?;
        if got.changes_the_file {
            crate::calibrate::save(&got.calibration)?;
        }
        let d = PyDict::new(py);
        d.set_item("file", got.calibration.path.display().to_string())?;
        let dofs: Vec<&str> = got.entries.iter().map(|e| e.dof.as_str()).collect();
        d.set_item("dofs", dofs)?;
        d.set_item("changes", got.changes)?;
        d.set_item("written", got.changes_the_file)?;
        d.set_item("left_out", got.left_out)?;
        d.set_item("missing", got.missing)?;
        Ok(d)
    }
}
