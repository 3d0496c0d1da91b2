//! `armctl.Config`: an arm's config, its DOFs, forward kinematics and the
//! safe solve (keep-out zones refused, the one solver), one target or a
//! batch; and what they return.

use crate::convert::{self, angles_dict, angles_onto};
use crate::errors;
use armctl::config::ArmConfig;
use armctl::ik::{Goal, Orientation, PoseGoal, Solution as LibSolution, SolverKind};
use armctl::motion::{MoveError, Planner, Refusal};
use armctl::skeleton::JointAngles;
use glam::{DQuat, DVec3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// An arm's config, loaded and checked.
#[pyclass(frozen, module = "armctl", name = "Config")]
pub(crate) struct Config {
    pub(crate) inner: Arc<ArmConfig>,
    /// The planner solves reuse (its solver keeps its buffers); a second
    /// thread solving meanwhile makes its own.
    planner: Mutex<Option<Planner<'static>>>,
}

impl Config {
    pub(crate) fn new(inner: Arc<ArmConfig>) -> Config {
        Config {
            inner,
            planner: Mutex::new(None),
        }
    }

    pub(crate) fn load_path(py: Python<'_>, path: PathBuf) -> PyResult<Arc<ArmConfig>> {
        py.detach(|| ArmConfig::load(&path))
            .map(Arc::new)
            .map_err(|e| errors::config_error(py, &e))
    }

    /// A planner with these options: the cached one when free.
    fn with_planner<T: Send>(
        &self,
        py: Python<'_>,
        solver: SolverKind,
        tolerance_m: Option<f64>,
        orientation_tolerance_rad: Option<f64>,
        work: impl FnOnce(&mut Planner<'static>) -> T + Send,
    ) -> PyResult<T> {
        let make = || Planner::owning(self.inner.clone());
        let set_up = |planner: &mut Planner<'static>| {
            let o = planner.options_mut();
            o.tolerance_m = tolerance_m.unwrap_or(self.inner.ik.tolerance_m);
            o.tolerance_rad =
                orientation_tolerance_rad.unwrap_or(armctl::ik::DEFAULT_TOLERANCE_RAD);
        };
        let result = py.detach(|| match self.planner.try_lock() {
            Ok(mut cached) => {
                if cached.as_ref().is_some_and(|p| p.solver() != solver) {
                    *cached = None;
                }
                let planner = match &mut *cached {
                    Some(p) => p,
                    None => cached.insert(make()?.with_solver(solver)),
                };
                set_up(planner);
                Ok(work(planner))
            }
            Err(_) => {
                let mut planner = make()?.with_solver(solver);
                set_up(&mut planner);
                Ok(work(&mut planner))
            }
        });
        result.map_err(|e: armctl::ik::ChainError| errors::chain_error(py, &e))
    }

    /// The start of a solve: `"home"`, `{name: degrees}` (the rest at
    /// home), or a Solution's angles.
    fn start(&self, start: Option<&Bound<'_, PyAny>>) -> PyResult<JointAngles> {
        let home = self.inner.skeleton.home_angles();
        let Some(start) = start else {
            return Ok(home);
        };
        if let Ok(s) = start.cast::<PyString>() {
            return match s.to_str()? {
                "home" => Ok(home),
                other => Err(PyValueError::new_err(format!(
                    "start must be \"home\", a dict of DOF names to degrees or a Solution, got {other:?}"
                ))),
            };
        }
        if let Ok(sol) = start.cast::<Solution>() {
            let angles = &sol.get().angles;
            if angles.angles_rad().len() != home.angles_rad().len() {
                return Err(PyValueError::new_err(format!(
                    "start: the Solution has {} angles, this config {} DOFs (a solution of another config?)",
                    angles.angles_rad().len(),
                    home.angles_rad().len()
                )));
            }
            return Ok(angles.clone());
        }
        if start.cast::<PyDict>().is_ok() {
            return angles_onto(&self.inner, &home, start);
        }
        Err(PyTypeError::new_err(format!(
            "start must be \"home\", a dict of DOF names to degrees or a Solution, got {}",
            convert::type_name(start)
        )))
    }
}

fn solver_kind(name: &str) -> PyResult<SolverKind> {
    name.parse::<SolverKind>().map_err(PyValueError::new_err)
}

#[pymethods]
impl Config {
    /// Loads and checks a config file (TOML, as `armctl -c` takes it).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Config> {
        Ok(Config::new(Config::load_path(py, path)?))
    }

    /// The file it was loaded from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// Its name: the file's stem.
    #[getter]
    fn name(&self) -> String {
        self.inner
            .path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
    }

    /// The DOFs, in order, with their limits and servos.
    #[getter]
    fn dofs(&self) -> Vec<Dof> {
        let servos = self.inner.arm_servos();
        let family = self.inner.bus.family.name();
        self.inner
            .skeleton
            .dofs()
            .iter()
            .map(|d| {
                let servo = servos.iter().find(|s| s.dof_name == d.name);
                Dof {
                    name: d.name.clone(),
                    joint: self.inner.skeleton.joint(d.joint).name.clone(),
                    axis: d.axis.name().to_string(),
                    min_deg: d.limits.min_rad.to_degrees(),
                    max_deg: d.limits.max_rad.to_degrees(),
                    home_deg: d.home_rad.to_degrees(),
                    servo_id: servo.map(|s| s.spec.id),
                    family: servo.map(|_| family.to_string()),
                    model: servo.map(|s| s.spec.model.name().to_string()),
                }
            })
            .collect()
    }

    /// Whether the config has a gripper.
    #[getter]
    fn has_gripper(&self) -> bool {
        self.inner.gripper.is_some()
    }

    /// The home pose, `{name: degrees}`.
    fn home<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        angles_dict(py, &self.inner, &self.inner.skeleton.home_angles())
    }

    /// Forward kinematics of `angles` (`{name: degrees}`; DOFs not named
    /// at home): the tool's position and orientation, and every joint's
    /// position.
    #[pyo3(signature = (angles=None))]
    fn fk(&self, py: Python<'_>, angles: Option<&Bound<'_, PyAny>>) -> PyResult<Fk> {
        let home = self.inner.skeleton.home_angles();
        let pose = match angles {
            Some(a) => angles_onto(&self.inner, &home, a)?,
            None => home,
        };
        fk_of(py, &self.inner, &pose)
    }

    /// Solves for a point (with `quat` an orientation, with `axis` a
    /// pointing direction) from `start`, by the safe path's planner: a
    /// target too far to be meant or in a keep-out zone is refused
    /// (ValueError, KeepOut), and so is every answer that enters a zone.
    /// With `strict`, an unreached target raises NotReached.
    #[pyo3(signature = (target, *, quat=None, rpy=None, axis=None, tolerance_mm=None, tolerance_deg=None, start=None, solver="improved", strict=false))]
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        quat: Option<&Bound<'_, PyAny>>,
        rpy: Option<&Bound<'_, PyAny>>,
        axis: Option<&Bound<'_, PyAny>>,
        tolerance_mm: Option<f64>,
        tolerance_deg: Option<f64>,
        start: Option<&Bound<'_, PyAny>>,
        solver: &str,
        strict: bool,
    ) -> PyResult<Solution> {
        let goal = convert::goal_with_rpy(target, quat, rpy, axis)?;
        let tolerance = tolerance_mm.map(convert::tolerance_m).transpose()?;
        let orientation = convert::orientation_tolerance_rad(tolerance_deg)?;
        let kind = solver_kind(solver)?;
        let start = self.start(start)?;
        let (found, micros) = self.with_planner(py, kind, tolerance, orientation, |p| {
            let t0 = Instant::now();
            let found = p.plan(goal, &start);
            (found, t0.elapsed().as_secs_f64() * 1e6)
        })?;
        let found = found.map_err(|e| errors::move_error(py, &e))?;
        let solution = Solution::of(&self.inner, found, micros);
        if strict && !solution.reached {
            return Err(not_reached(py, solution));
        }
        Ok(solution)
    }

    /// Solves a batch in one call, each target warm-started from the answer
    /// before it: `targets` an array (N, 3) of points, or (N, 7) of points
    /// with quaternions (x, y, z, w). Rows refused (a keep-out zone) are
    /// marked in `refused`, their angles those of the row before.
    #[pyo3(signature = (targets, *, tolerance_mm=None, tolerance_deg=None, start=None, solver="improved", strict=false))]
    #[allow(clippy::too_many_arguments)]
    fn solve_many(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        tolerance_mm: Option<f64>,
        tolerance_deg: Option<f64>,
        start: Option<&Bound<'_, PyAny>>,
        solver: &str,
        strict: bool,
    ) -> PyResult<Solutions> {
        let goals = batch_goals(py, targets)?;
        let tolerance = tolerance_mm.map(convert::tolerance_m).transpose()?;
        let orientation = convert::orientation_tolerance_rad(tolerance_deg)?;
        let kind = solver_kind(solver)?;
        let start = self.start(start)?;
        let dofs = self.inner.skeleton.dofs().len();
        let solved = self.with_planner(py, kind, tolerance, orientation, |p| {
            solve_batch(p, &goals, start, dofs)
        })?;
        let solved = solved.map_err(|(row, e)| {
            let err = errors::move_error(py, &e);
            let text = format!("targets[{row}]: {}", err.value(py));
            PyErr::from_type(err.get_type(py), text)
        })?;
        if strict {
            if let Some(row) = solved.reached.iter().position(|r| !r) {
                return Err(errors::NotReached::new_err(format!(
                    "targets[{row}] is out of reach ({:.3} mm off)",
                    solved.error_mm[row]
                )));
            }
        }
        Ok(solved.into_python(py, &self.inner))
    }

    fn __repr__(&self) -> String {
        format!(
            "Config({:?}, dofs={})",
            self.inner.path.display().to_string(),
            self.inner.skeleton.dofs().len()
        )
    }
}

/// The targets of a batch, checked: an array-like of numbers, (N, 3) or
/// (N, 7), every value finite.
fn batch_goals(py: Python<'_>, targets: &Bound<'_, PyAny>) -> PyResult<Vec<Goal>> {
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
struct Batch {
    angles_rad: Vec<f64>,
    reached: Vec<bool>,
    refused: Vec<bool>,
    error_mm: Vec<f64>,
    orientation_error_deg: Vec<f64>,
    passes: Vec<u32>,
    micros: f64,
    dofs: usize,
}

/// Solves `goals` in order, each from the answer before; a row refused by
/// a keep-out zone keeps the start it had. A goal the solver cannot take
/// at all (checked already, so not expected) is the error, with its row.
fn solve_batch(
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
    fn into_python(self, py: Python<'_>, config: &ArmConfig) -> Solutions {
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
    name: String,
    /// The joint it belongs to.
    joint: String,
    /// Its axis: `twist`, `swing_x`, `swing_y`, …
    axis: String,
    /// Lower limit, degrees.
    min_deg: f64,
    /// Upper limit, degrees.
    max_deg: f64,
    /// Home, degrees.
    home_deg: f64,
    /// The servo that drives it; None where none does.
    servo_id: Option<u8>,
    /// The servo's family (`dynamixel`, `feetech`).
    family: Option<String>,
    /// The servo's model.
    model: Option<String>,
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
    position: (f64, f64, f64),
    /// The tool's orientation (x, y, z, w), w ≥ 0.
    quat: (f64, f64, f64, f64),
    /// The tool frame as a 4×4 homogeneous matrix.
    matrix: Py<PyArray2<f64>>,
    /// Every joint's position, metres, by name.
    joints: Py<PyDict>,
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
    names: Vec<String>,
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
    position: (f64, f64, f64),
    /// The temporary root the improved CCD chose (the paper's JTmpRoot).
    #[pyo3(get)]
    tmp_root: String,
    /// CCD passes, over every attempt.
    #[pyo3(get)]
    passes: u32,
    /// The DOFs on a limit.
    #[pyo3(get)]
    at_limit: Vec<String>,
    /// The solve's time, µs.
    #[pyo3(get)]
    micros: f64,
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
    names: Vec<String>,
    /// (N, DOFs) angles, degrees.
    angles_deg: Py<PyArray2<f64>>,
    /// (N,) whether each target was met.
    reached: Py<PyArray1<bool>>,
    /// (N,) whether each was refused (a keep-out zone): nothing solved.
    refused: Py<PyArray1<bool>>,
    /// (N,) the position error, mm (NaN where refused).
    error_mm: Py<PyArray1<f64>>,
    /// (N,) the orientation error, degrees (NaN for points, and where refused).
    orientation_error_deg: Py<PyArray1<f64>>,
    /// (N,) CCD passes.
    passes: Py<PyArray1<u32>>,
    /// The whole batch's solve time, µs.
    micros: f64,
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
