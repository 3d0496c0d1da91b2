//! The calibration steps from Python, as `armctl calibrate` takes them,
//! each a thin binding over the library's (`calibration::steps`):
//! `arm.calibrate_zero()` (the arm limp in its home pose),
//! `arm.calibrate_range(duration)` (each joint swept by hand meanwhile)
//! and `arm.write_limits()`. A step writes the config's calibration file
//! (the one before kept beside it); the arm open now runs with the old
//! one: open it again to use the new.

use crate::arm::Arm;
use crate::open_arm::Failure;
use armctl::calibration::steps::{self, Measured, StepError};
use armctl::calibration::Calibration;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// How often a sweep reads the arm.
const SWEEP_PERIOD: Duration = Duration::from_millis(20);

fn step_failure(e: StepError) -> Failure {
    match e {
        StepError::Arm(e) => Failure::Arm(e),
        StepError::Unstorable(why) => Failure::Broken(why),
    }
}

/// Writes `calibration` to its file (atomically, the one before kept); a
/// failure is the system's `OSError`.
pub(crate) fn save(calibration: &Calibration) -> PyResult<()> {
    calibration.save().map_err(|e| {
        PyOSError::new_err(format!(
            "{}: cannot write the calibration: {e}",
            calibration.path.display()
        ))
    })
}

/// Writes the step's calibration; what it says as a dict.
fn written<'py>(py: Python<'py>, m: &Measured) -> PyResult<Bound<'py, PyDict>> {
    save(&m.calibration)?;
    let d = PyDict::new(py);
    d.set_item("file", m.calibration.path.display().to_string())?;
    d.set_item("columns", m.columns.clone())?;
    d.set_item("rows", m.rows.clone())?;
    d.set_item("notes", m.notes.clone())?;
    Ok(d)
}

#[pymethods]
impl Arm {
    /// `armctl calibrate zero`: torque off (the arm goes limp: hold it),
    /// then with the arm in its config's home pose each servo's zero read
    /// and written to the calibration file. Returns the file and the
    /// table (`columns`, `rows`). Open the arm again to use it.
    fn calibrate_zero<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let config = self.config_arc().clone();
        let measured = self.with_open(py, false, |open, _, _| {
            let arm = open.limp_arm()?;
            steps::read_zero(&config.skeleton, config.calibration_to_edit(), arm)
                .map_err(step_failure)
        })?;
        written(py, &measured)
    }

    /// `armctl calibrate range`: torque off, then for `duration` seconds
    /// (`stop()` from another thread ends it sooner) each joint's travel
    /// tracked while a person moves it through its whole range; the ranges
    /// written to the calibration file. Returns the file and the table.
    /// Ctrl-C abandons it: nothing is written.
    #[pyo3(signature = (duration))]
    fn calibrate_range<'py>(&self, py: Python<'py>, duration: f64) -> PyResult<Bound<'py, PyDict>> {
        if !(duration.is_finite() && duration > 0.0 && duration <= 3600.0) {
            return Err(PyValueError::new_err(format!(
                "duration must be above 0 and at most 3600 s, got {duration}"
            )));
        }
        let config = self.config_arc().clone();
        let measured = self.with_open(py, true, |open, _, stop| {
            let arm = open.limp_arm()?;
            let mut trackers = steps::start_sweep(arm).map_err(step_failure)?;
            let began = Instant::now();
            while began.elapsed().as_secs_f64() < duration && !stop.load(Ordering::Relaxed) {
                std::thread::sleep(SWEEP_PERIOD);
                steps::track(&mut trackers, arm).map_err(step_failure)?;
            }
            steps::finish_sweep(
                &config.skeleton,
                config.calibration_to_edit(),
                &mut trackers,
                arm,
            )
            .map_err(step_failure)
        })?;
        written(py, &measured)
    }

    /// `armctl calibrate write-limits`: each servo's Min/Max Position
    /// Limit written from the config (and its calibration), torque off,
    /// and read back. Returns them by DOF, ticks.
    fn write_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let limits = self.with_open(py, false, |open, _, _| {
            let arm = open.limp_arm()?;
            arm.write_position_limits().map_err(Failure::Arm)
        })?;
        let d = PyDict::new(py);
        for (s, (lo, hi)) in &limits {
            d.set_item(&s.dof_name, (lo, hi))?;
        }
        Ok(d)
    }
}
