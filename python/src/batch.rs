//! `Config.solve_many`'s batch: the targets checked as one array, solved
//! in turn from one start (each from the last answer), the answers as
//! arrays.

use crate::convert::{self};
use crate::solutions::Solutions;
use armctl::config::ArmConfig;
use armctl::ik::{Goal, Orientation, PoseGoal};
use armctl::motion::{MoveError, Planner, Refusal};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::time::Instant;

/// The targets of a batch, checked: an array-like of numbers, (N, 3) or
/// (N, 7), every value finite.
pub(crate) fn batch_goals(py: Python<'_>, targets: &Bound<'_, PyAny>) -> PyResult<Vec<Goal>> {
    let np = py.import("numpy")?;
    let array = np.call_method1("asarray", (targets,)).map_err(|_| {
        PyTypeError::new_err(format!(
            "targets must be an array of numbers (N, 3) or (N, 7), got {}",
            convert::type_name(targets)
        ))
    })?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = array.getattr("dtype")?.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "targets must be real numbers (a float or int array), got dtype {dtype}"
        )));
    }
    let array = array.call_method1("astype", (np.getattr("float64")?,))?;
    let array = array.cast_into::<PyArray2<f64>>().map_err(|e| -> PyErr {
        let shape = e
            .into_inner()
            .getattr("shape")
            .and_then(|s| s.str().map(|s| s.to_string()))
            .unwrap_or_default();
        PyValueError::new_err(format!(
            "targets must be a 2-D array, (N, 3) or (N, 7), got shape {shape}"
        ))
    })?;
    let shape = array.shape().to_vec();
    if shape[1] != 3 && shape[1] != 7 {
        return Err(PyValueError::new_err(format!(
            "targets must have 3 columns (x, y, z) or 7 (x, y, z, qx, qy, qz, qw), got shape ({}, {})",
            shape[0], shape[1]
        )));
    }
    let view = array.readonly();
    let rows = view.as_array();
    let mut goals = Vec::with_capacity(shape[0]);
    for (i, row) in rows.outer_iter().enumerate() {
        if let Some(bad) = row.iter().find(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "targets[{i}]: {bad} is not a finite number"
            )));
        }
        let position = DVec3::new(row[0], row[1], row[2]);
        goals.push(if shape[1] == 7 {
            let q = convert::quaternion([row[3], row[4], row[5], row[6]], "the quaternion")
                .map_err(|e| PyValueError::new_err(format!("targets[{i}]: {}", e.value(py))))?;
            Goal::Pose(PoseGoal {
                position,
                orientation: Orientation::Full(q),
            })
        } else {
            Goal::Reach(position)
        });
    }
    Ok(goals)
}

/// A batch's answers, gathered without the GIL.
pub(crate) struct Batch {
    pub(crate) angles_rad: Vec<f64>,
    pub(crate) reached: Vec<bool>,
    pub(crate) refused: Vec<bool>,
    pub(crate) error_mm: Vec<f64>,
    pub(crate) orientation_error_deg: Vec<f64>,
    pub(crate) passes: Vec<u32>,
    pub(crate) micros: f64,
    pub(crate) dofs: usize,
}

/// Solves `goals` in order, each from the answer before; a row refused by
/// a keep-out zone keeps the start it had. A goal the solver cannot take
/// at all (checked already, so not expected) is the error, with its row.
pub(crate) fn solve_batch(
    planner: &mut Planner<'static>,
    goals: &[Goal],
    start: JointAngles,
    dofs: usize,
) -> Result<Batch, (usize, MoveError)> {
    let n = goals.len();
    let mut batch = Batch {
        angles_rad: Vec::with_capacity(n * dofs),
        reached: Vec::with_capacity(n),
        refused: Vec::with_capacity(n),
        error_mm: Vec::with_capacity(n),
        orientation_error_deg: Vec::with_capacity(n),
        passes: Vec::with_capacity(n),
        micros: 0.0,
        dofs,
    };
    let t0 = Instant::now();
    let mut at = start;
    for (row, goal) in goals.iter().enumerate() {
        match planner.plan(*goal, &at) {
            Ok(found) => {
                batch.reached.push(found.reached);
                batch.refused.push(false);
                batch.error_mm.push(found.error_m * 1e3);
                batch.orientation_error_deg.push(
                    found
                        .orientation_error_rad
                        .map_or(f64::NAN, f64::to_degrees),
                );
                batch.passes.push(found.passes);
                at = found.angles;
            }
            Err(MoveError::Refused(r)) if !matches!(r, Refusal::TooFar(_)) => {
                batch.reached.push(false);
                batch.refused.push(true);
                batch.error_mm.push(f64::NAN);
                batch.orientation_error_deg.push(f64::NAN);
                batch.passes.push(0);
            }
            Err(e) => return Err((row, e)),
        }
        batch.angles_rad.extend_from_slice(at.angles_rad());
    }
    batch.micros = t0.elapsed().as_secs_f64() * 1e6;
    Ok(batch)
}

impl Batch {
    pub(crate) fn into_python(self, py: Python<'_>, config: &ArmConfig) -> Solutions {
        let n = self.reached.len();
        let degrees: Vec<f64> = self.angles_rad.iter().map(|a| a.to_degrees()).collect();
        let angles = Array2::from_shape_vec((n, self.dofs), degrees)
            .map(|a| a.into_pyarray(py).unbind())
            .unwrap_or_else(|_| PyArray2::zeros(py, [n, self.dofs], false).unbind());
        Solutions {
            names: config
                .skeleton
                .dofs()
                .iter()
                .map(|d| d.name.clone())
                .collect(),
            angles_deg: angles,
            reached: PyArray1::from_vec(py, self.reached).unbind(),
            refused: PyArray1::from_vec(py, self.refused).unbind(),
            error_mm: PyArray1::from_vec(py, self.error_mm).unbind(),
            orientation_error_deg: PyArray1::from_vec(py, self.orientation_error_deg).unbind(),
            passes: PyArray1::from_vec(py, self.passes).unbind(),
            micros: self.micros,
        }
    }
}
