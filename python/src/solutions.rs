//! What a config's calls return to Python: its DOFs, forward kinematics,
//! a solution and a batch's solutions, and NotReached with its solution.

use crate::errors;
use armctl::config::ArmConfig;
use armctl::ik::Solution as LibSolution;
use armctl::skeleton::JointAngles;
use glam::DQuat;
use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// An unreached target, as NotReached with its solution.
pub(crate) fn not_reached(py: Python<'_>, solution: Solution) -> PyErr {
    let text = match solution.orientation_error_deg {
        Some(o) => format!(
            "the target is out of reach ({:.3} mm, {:.2}° off); nothing was sent",
            solution.error_mm, o
        ),
        None => format!(
            "the target is out of reach ({:.3} mm off); nothing was sent",
            solution.error_mm
        ),
    };
    let err = errors::NotReached::new_err(text);
    if let Ok(s) = Py::new(py, solution) {
        let _ = err.value(py).setattr("solution", s);
    }
    err
}

/// One DOF of a config.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct Dof {
    /// Its name.
    pub(crate) name: String,
    /// The joint it belongs to.
    pub(crate) joint: String,
    /// Its axis: `twist`, `swing_x`, `swing_y`, …
    pub(crate) axis: String,
    /// Lower limit, degrees.
    pub(crate) min_deg: f64,
    /// Upper limit, degrees.
    pub(crate) max_deg: f64,
    /// Home, degrees.
    pub(crate) home_deg: f64,
    /// The servo that drives it; None where none does.
    pub(crate) servo_id: Option<u8>,
    /// The servo's family (`dynamixel`, `feetech`).
    pub(crate) family: Option<String>,
    /// The servo's model.
    pub(crate) model: Option<String>,
}

#[pymethods]
impl Dof {
    fn __repr__(&self) -> String {
        format!(
            "Dof(name={:?}, joint={:?}, axis={:?}, min_deg={}, max_deg={}, home_deg={}, servo_id={}, family={}, model={})",
            self.name,
            self.joint,
            self.axis,
            self.min_deg,
            self.max_deg,
            self.home_deg,
            self.servo_id.map_or("None".to_string(), |i| i.to_string()),
            self.family.as_ref().map_or("None".to_string(), |f| format!("{f:?}")),
            self.model.as_ref().map_or("None".to_string(), |m| format!("{m:?}")),
        )
    }
}

/// Forward kinematics: the tool frame, and where every joint is.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct Fk {
    /// The tool point, metres (base frame).
    pub(crate) position: (f64, f64, f64),
    /// The tool's orientation (x, y, z, w), w ≥ 0.
    pub(crate) quat: (f64, f64, f64, f64),
    /// The tool frame as a 4×4 homogeneous matrix.
    pub(crate) matrix: Py<PyArray2<f64>>,
    /// Every joint's position, metres, by name.
    pub(crate) joints: Py<PyDict>,
}

#[pymethods]
impl Fk {
    fn __repr__(&self) -> String {
        format!(
            "Fk(position=({:.6}, {:.6}, {:.6}), quat=({:.6}, {:.6}, {:.6}, {:.6}))",
            self.position.0,
            self.position.1,
            self.position.2,
            self.quat.0,
            self.quat.1,
            self.quat.2,
            self.quat.3
        )
    }
}

/// The tool's frame and the joints' positions for `pose`.
pub(crate) fn fk_of(py: Python<'_>, config: &ArmConfig, pose: &JointAngles) -> PyResult<Fk> {
    let frames = config.skeleton.forward(pose);
    let e = config.ik.effector_frame(&frames);
    // q and −q are one rotation: the one with w ≥ 0, as most tools print it.
    let q: DQuat = if e.rotation.w < 0.0 {
        -e.rotation
    } else {
        e.rotation
    };
    let m = glam::DMat4::from_rotation_translation(q, e.position_m);
    let rows: Vec<Vec<f64>> = (0..4).map(|r| m.row(r).to_array().to_vec()).collect();
    let matrix = PyArray2::from_vec2(py, &rows)
        .map_err(|e| PyValueError::new_err(e.to_string()))?
        .unbind();
    let joints = PyDict::new(py);
    for (j, f) in config.skeleton.joints().iter().zip(frames.all()) {
        let p = f.position_m;
        joints.set_item(&j.name, (p.x, p.y, p.z))?;
    }
    Ok(Fk {
        position: (e.position_m.x, e.position_m.y, e.position_m.z),
        quat: (q.x, q.y, q.z, q.w),
        matrix,
        joints: joints.unbind(),
    })
}

/// One solve's answer.
#[pyclass(frozen, module = "armctl")]
pub(crate) struct Solution {
    pub(crate) angles: JointAngles,
    pub(crate) names: Vec<String>,
    /// Whether the goal was met within the tolerances.
    #[pyo3(get)]
    pub(crate) reached: bool,
    /// How far the tool point is from the target, mm.
    #[pyo3(get)]
    pub(crate) error_mm: f64,
    /// For a goal with an orientation: how far from it the tool is turned,
    /// degrees.
    #[pyo3(get)]
    pub(crate) orientation_error_deg: Option<f64>,
    /// Where the tool point ended, metres.
    #[pyo3(get)]
    pub(crate) position: (f64, f64, f64),
    /// The temporary root the improved CCD chose (the paper's JTmpRoot).
    #[pyo3(get)]
    pub(crate) tmp_root: String,
    /// CCD passes, over every attempt.
    #[pyo3(get)]
    pub(crate) passes: u32,
    /// The DOFs on a limit.
    #[pyo3(get)]
    pub(crate) at_limit: Vec<String>,
    /// The solve's time, µs.
    #[pyo3(get)]
    pub(crate) micros: f64,
}

impl Solution {
    pub(crate) fn of(config: &ArmConfig, s: LibSolution, micros: f64) -> Solution {
        let sk = &config.skeleton;
        Solution {
            names: sk.dofs().iter().map(|d| d.name.clone()).collect(),
            reached: s.reached,
            error_mm: s.error_m * 1e3,
            orientation_error_deg: s.orientation_error_rad.map(f64::to_degrees),
            position: (s.effector_m.x, s.effector_m.y, s.effector_m.z),
            tmp_root: sk.joint(s.tmp_root).name.clone(),
            passes: s.passes,
            at_limit: s.at_limit.iter().map(|d| sk.dof(*d).name.clone()).collect(),
            micros,
            angles: s.angles,
        }
    }
}

#[pymethods]
impl Solution {
    /// Every DOF's angle, degrees, by name.
    #[getter]
    fn angles_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, a) in self.names.iter().zip(self.angles.angles_rad()) {
            dict.set_item(name, a.to_degrees())?;
        }
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        format!(
            "Solution(reached={}, error_mm={:.4}, orientation_error_deg={}, tmp_root={:?}, passes={}, micros={:.1})",
            if self.reached { "True" } else { "False" },
            self.error_mm,
            self.orientation_error_deg
                .map_or("None".to_string(), |o| format!("{o:.4}")),
            self.tmp_root,
            self.passes,
            self.micros
        )
    }
}

/// A batch's answers, one row per target.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct Solutions {
    /// The DOFs, the columns of `angles_deg`.
    pub(crate) names: Vec<String>,
    /// (N, DOFs) angles, degrees.
    pub(crate) angles_deg: Py<PyArray2<f64>>,
    /// (N,) whether each target was met.
    pub(crate) reached: Py<PyArray1<bool>>,
    /// (N,) whether each was refused (a keep-out zone): nothing solved.
    pub(crate) refused: Py<PyArray1<bool>>,
    /// (N,) the position error, mm (NaN where refused).
    pub(crate) error_mm: Py<PyArray1<f64>>,
    /// (N,) the orientation error, degrees (NaN for points, and where refused).
    pub(crate) orientation_error_deg: Py<PyArray1<f64>>,
    /// (N,) CCD passes.
    pub(crate) passes: Py<PyArray1<u32>>,
    /// The whole batch's solve time, µs.
    pub(crate) micros: f64,
}

#[pymethods]
impl Solutions {
    /// The targets in the batch.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.reached.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Solutions(n={}, dofs={}, micros={:.1})",
            self.reached.bind(py).len(),
            self.names.len(),
            self.micros
        )
    }
}
