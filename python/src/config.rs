//! `armctl.Config`: an arm's config, its DOFs, forward kinematics and the
//! safe solve (keep-out zones refused, the one solver), one target or a
//! batch; and what they return.

use crate::batch::{batch_goals, solve_batch};
use crate::convert::{self, angles_dict, angles_onto};
use crate::errors;
use crate::solutions::{fk_of, not_reached, Dof, Fk, Solution, Solutions};
use armctl::config::ArmConfig;
use armctl::ik::SolverKind;
use armctl::motion::Planner;
use armctl::skeleton::JointAngles;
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
