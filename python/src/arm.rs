//! `armctl.Arm`: a connected arm, moved through the library's safe path
//! (`motion::Mover`: keep-out zones, clamps, one Sync Write, health watched),
//! with the GIL released for every bus transfer and wait, and Ctrl-C,
//! an exception or the end of a `with` block bringing it to a controlled
//! stop.

use crate::config::Config;
use crate::convert::{self, angles_dict};
use crate::errors;
use crate::moves::{
    follow, linear_timing, reach_direct, reach_linear, timeout_of, Done, Sent,
    DEFAULT_GRIP_TIMEOUT_S, DEFAULT_TIMEOUT_S,
};
use crate::open_arm::{where_of, without_gil, Drive, Failure, Open};
use crate::results::{Move, ServoStatus};
use crate::solutions::{fk_of, Fk};
use armctl::config::ArmConfig;
use armctl::connection::{connect, ConnectError, ConnectOptions, Memory, Settings, Simulator};
use armctl::ik::Goal;
use armctl::servo::gripper::GripOutcome;
use armctl::servo::ArmError;
use armctl::skeleton::JointAngles;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// A connected arm; see the module's docstring for the safe path.
#[pyclass(frozen, module = "armctl", name = "Arm")]
pub(crate) struct Arm {
    config: Arc<ArmConfig>,
    open: Mutex<Option<Open>>,
    device: Option<String>,
    baud: u32,
    /// Raised by `stop()` from any thread (or Ctrl-C): the call that holds
    /// the arm, waiting on a move, brings it to a controlled stop at once
    /// and returns "interrupted".
    stop_asked: AtomicBool,
}

impl Drop for Arm {
    /// An arm nobody closed (its program ended, its last reference went)
    /// is brought to a controlled stop, as leaving a `with` block does.
    fn drop(&mut self) {
        let open = match self.open.get_mut() {
            Ok(open) => open.take(),
            Err(poisoned) => poisoned.into_inner().take(),
        };
        if let Some(mut open) = open {
            if let Ok(mut arm) = open.driven() {
                // Nobody is left to tell of a failed stop.
                let _ = arm.stop();
            }
        }
    }
}

impl Arm {
    /// The arm's config.
    pub(crate) fn config_arc(&self) -> &Arc<ArmConfig> {
        &self.config
    }

    /// The flag `stop()` raises.
    pub(crate) fn stop_flag(&self) -> &AtomicBool {
        &self.stop_asked
    }

    pub(crate) fn lock<'a>(&'a self, py: Python<'_>) -> PyResult<MutexGuard<'a, Option<Open>>> {
        match crate::lock::without_gil(py, &self.open) {
            Some(g) if g.is_some() => Ok(g),
            Some(_) => Err(PyValueError::new_err("the arm is closed")),
            None => Err(errors::BusError::new_err(
                "the arm was lost to a failure in another thread; open it again",
            )),
        }
    }

    /// Runs `work` on the open arm without the GIL (see [`without_gil`]).
    pub(crate) fn with_open<T: Send>(
        &self,
        py: Python<'_>,
        waits: bool,
        work: impl FnOnce(&mut Open, &Arc<ArmConfig>, &AtomicBool) -> Result<T, Failure> + Send,
    ) -> PyResult<T> {
        let mut guard = self.lock(py)?;
        let Some(open) = guard.as_mut() else {
            return Err(PyValueError::new_err("the arm is closed"));
        };
        let config = &self.config;
        without_gil(py, waits, &self.stop_asked, |stop| work(open, config, stop))?
            .map_err(|f| f.into_py(py, &self.config))
    }

    /// Sends a pose given joint by joint, and follows it when asked.
    fn send_pose(
        &self,
        py: Python<'_>,
        pose_of: impl FnOnce(&JointAngles) -> JointAngles + Send,
        wait: bool,
        timeout: Duration,
    ) -> PyResult<Move> {
        let done = self.with_open(py, wait, |open, config, stop| {
            let mover = open.mover(config)?;
            let pose = pose_of(mover.current());
            let sent = Sent::of(&mover.move_joints(&pose)?);
            // Measured where the angles put the tool; said as a position.
            let tool = config.ik.effector_m(&config.skeleton.forward(&pose));
            let measured = if wait {
                follow(mover, &Goal::Reach(tool), timeout, stop)?
            } else {
                None
            };
            Ok(Done {
                solution: None,
                sent,
                waited: wait,
                measured,
                to_target: false,
                frames: None,
            })
        })?;
        Move::of(py, &self.config, done)
    }
}

#[pymethods]
impl Arm {
    /// Opens the arm of `config` (a path or a Config): its bus, every
    /// servo pinged and checked, limits and profiles written. `dry_run`
    /// uses the simulated chain (remembered between runs as `armctl
    /// --dry-run` remembers it; `fresh` starts it anew); `port` and `baud`
    /// override the config's. No torque is switched on until the first
    /// move, which takes the arm where it stands.
    #[staticmethod]
    #[pyo3(signature = (config, *, dry_run=false, port=None, baud=None, fresh=false))]
    fn open(
        py: Python<'_>,
        config: &Bound<'_, PyAny>,
        dry_run: bool,
        port: Option<PathBuf>,
        baud: Option<u32>,
        fresh: bool,
    ) -> PyResult<Arm> {
        let config = config_of(py, config)?;
        let options = ConnectOptions {
            at: where_of(dry_run, port)?,
            baud,
            memory: Memory::in_state_dir(fresh),
            settings: Settings::Refuse,
        };
        let connected = py.detach(|| connect(&config, &options));
        let connected = connected.map_err(|e| match e {
            // A rate the family does not have is refused before any port
            // is opened, as the command line refuses it.
            baud @ ConnectError::Baud { .. } => {
                PyValueError::new_err(format!("{baud}; nothing was opened"))
            }
            ConnectError::Open(e) => Failure::Open(e).into_py(py, &config),
            ConnectError::Arm(e) => Failure::from(e).into_py(py, &config),
        })?;
        let (arm, simulator, device, baud) = (
            connected.arm,
            connected.simulator,
            connected.device,
            connected.baud,
        );
        // A second arm of a config already in use: said once, as the
        // command line says it.
        if let Some(note) = simulator.as_ref().and_then(Simulator::note) {
            let message = std::ffi::CString::new(note).unwrap_or_default();
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            PyErr::warn(py, category.as_any(), &message, 1)?;
        }
        Ok(Arm {
            config,
            open: Mutex::new(Some(Open {
                drive: Drive::Idle(Box::new(arm)),
                limp: false,
                _simulator: simulator,
            })),
            device: device.map(|d| d.display().to_string()),
            baud,
            stop_asked: AtomicBool::new(false),
        })
    }

    /// The config.
    #[getter]
    fn config(&self) -> Config {
        Config::new(self.config.clone())
    }

    /// The serial device; None on the simulated chain.
    #[getter]
    fn port(&self) -> Option<String> {
        self.device.clone()
    }

    /// The baud rate the bus was opened at.
    #[getter]
    fn baud(&self) -> u32 {
        self.baud
    }

    /// Whether it is the simulated chain (nothing real moves).
    #[getter]
    fn simulated(&self) -> bool {
        self.device.is_none()
    }

    /// Whether it is closed.
    #[getter]
    fn closed(&self) -> bool {
        self.open.lock().map_or(true, |g| g.is_none())
    }

    /// Present positions, `{name: degrees}`, the gripper's too (by its
    /// name, its jaw's angle as the config's open_deg/closed_deg count
    /// it): one (Fast) Sync Read.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (pose, gripper) = self.with_open(py, false, |open, config, _| {
            let mut pose = match &open.drive {
                Drive::Moving(m) => m.current().clone(),
                _ => config.skeleton.home_angles(),
            };
            let mut arm = open.driven()?;
            let mut motion = armctl::servo::MotionReading::default();
            arm.read_motion_into(&mut motion)?;
            for (servo, p) in arm.arm().servos().iter().zip(&motion.position_rad) {
                pose.set(servo.dof, *p);
            }
            let gripper = arm
                .arm()
                .gripper()
                .map(|g| g.name.clone())
                .zip(motion.gripper.map(|g| g.position_rad));
            Ok((pose, gripper))
        })?;
        let dict = angles_dict(py, &self.config, &pose)?;
        if let Some((name, rad)) = gripper {
            dict.set_item(name, rad.to_degrees())?;
        }
        Ok(dict)
    }

    /// Where the tool is now, by forward kinematics of the present
    /// positions.
    #[pyo3(name = "where")]
    fn where_now(&self, py: Python<'_>) -> PyResult<Fk> {
        let pose = self.with_open(py, false, |open, config, _| {
            let base = config.skeleton.home_angles();
            Ok(open.driven()?.read_angles(&base)?)
        })?;
        fk_of(py, &self.config, &pose)
    }

    /// Every servo's state (the gripper's too), each read on its own.
    fn status(&self, py: Python<'_>) -> PyResult<Vec<ServoStatus>> {
        let all = self.with_open(py, false, |open, _, _| Ok(open.driven()?.status()?))?;
        Ok(all
            .into_iter()
            .map(|s| ServoStatus {
                dof: s.dof_name,
                id: s.id,
                model: s.model.name().to_string(),
                position_deg: s.position_rad.to_degrees(),
                temperature_c: s.temperature_c as f64,
                voltage_v: s.voltage_v,
                current_ma: s.model.current_ma_per_unit().map(|per| s.load as f64 * per),
                hardware_error: s.hardware_error,
                torque: s.torque_on,
                moving: s.moving,
                gripper: s.gripper,
            })
            .collect())
    }

    /// Moves the tool point to `target` (metres; with `quat` an
    /// orientation (x, y, z, w), with `axis` a pointing direction) by the
    /// safe path: refused if too far or in a keep-out zone (nothing sent),
    /// solved from where the arm was sent last, clamped, one Sync Write.
    /// `linear` moves it on the straight line (at `speed` m/s, or taking
    /// `duration` s), the whole path solved and checked first. `wait`
    /// follows the move to the end (TimeoutError after `timeout` s, the arm
    /// stopped). `strict` raises NotReached for a target out of reach
    /// instead of leaning toward it.
    #[pyo3(signature = (target, *, quat=None, rpy=None, axis=None, wait=false, timeout=None, linear=false, speed=None, duration=None, tolerance_mm=None, tolerance_deg=None, strict=false))]
    #[allow(clippy::too_many_arguments)]
    fn reach(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        quat: Option<&Bound<'_, PyAny>>,
        rpy: Option<&Bound<'_, PyAny>>,
        axis: Option<&Bound<'_, PyAny>>,
        wait: bool,
        timeout: Option<f64>,
        linear: bool,
        speed: Option<f64>,
        duration: Option<f64>,
        tolerance_mm: Option<f64>,
        tolerance_deg: Option<f64>,
        strict: bool,
    ) -> PyResult<Move> {
        let goal = convert::goal_with_rpy(target, quat, rpy, axis)?;
        let timeout = timeout_of(timeout, DEFAULT_TIMEOUT_S)?;
        let tolerance_m = tolerance_mm.map(convert::tolerance_m).transpose()?;
        let tolerance_rad = convert::orientation_tolerance_rad(tolerance_deg)?;
        let timing = linear_timing(linear, speed, duration)?;
        let done = self.with_open(py, wait || timing.is_some(), |open, config, stop| {
            let mover = open.mover(config)?;
            let (planner, _) = mover.planning();
            let o = planner.options_mut();
            o.tolerance_m = tolerance_m.unwrap_or(config.ik.tolerance_m);
            o.tolerance_rad = tolerance_rad.unwrap_or(armctl::ik::DEFAULT_TOLERANCE_RAD);
            match timing {
                Some(timing) => reach_linear(mover, goal, timing, timeout, stop),
                None => reach_direct(mover, goal, strict, wait, timeout, stop),
            }
        })?;
        Move::of(py, &self.config, done)
    }

    /// Moves to a pose given joint by joint (`{name: degrees}`; the DOFs
    /// not named stay where they were sent last): refused if it enters a
    /// keep-out zone, every angle within its limits.
    #[pyo3(signature = (angles, *, wait=false, timeout=None))]
    fn pose(
        &self,
        py: Python<'_>,
        angles: &Bound<'_, PyAny>,
        wait: bool,
        timeout: Option<f64>,
    ) -> PyResult<Move> {
        let timeout = timeout_of(timeout, DEFAULT_TIMEOUT_S)?;
        // Checked against the limits before the bus is touched.
        let named = convert::named_angles(&self.config, angles)?;
        self.send_pose(
            py,
            move |current| {
                let mut pose = current.clone();
                for (id, a) in named {
                    pose.set(id, a);
                }
                pose
            },
            wait,
            timeout,
        )
    }

    /// Moves every DOF to its home angle.
    #[pyo3(signature = (*, wait=false, timeout=None))]
    fn home(&self, py: Python<'_>, wait: bool, timeout: Option<f64>) -> PyResult<Move> {
        let timeout = timeout_of(timeout, DEFAULT_TIMEOUT_S)?;
        let home = self.config.skeleton.home_angles();
        self.send_pose(py, move |_| home, wait, timeout)
    }

    /// The gripper: `"open"`, `"close"`, or a position (metres of opening
    /// for a gripper with an opening map, degrees of its servo otherwise),
    /// at its current limit (or `current_ma`). With `wait`, the outcome:
    /// `"open"`, `"closed"`, `"arrived"` or `"holding"` (against an object).
    #[pyo3(signature = (goal, *, wait=false, current_ma=None, timeout=None))]
    fn grip(
        &self,
        py: Python<'_>,
        goal: &Bound<'_, PyAny>,
        wait: bool,
        current_ma: Option<f64>,
        timeout: Option<f64>,
    ) -> PyResult<Option<String>> {
        let g = self.config.gripper.as_ref().ok_or_else(|| {
            PyValueError::new_err(format!(
                "{}: the config has no [gripper]; nothing was sent",
                self.config.path.display()
            ))
        })?;
        let text = if let Ok(s) = goal.cast::<PyString>() {
            s.to_str()?.to_string()
        } else if let Ok(v) = goal.extract::<f64>() {
            v.to_string()
        } else {
            return Err(PyTypeError::new_err(format!(
                "goal must be \"open\", \"close\" or a number, got {}",
                convert::type_name(goal)
            )));
        };
        let position = g
            .position_for(&text)
            .map_err(|e| PyValueError::new_err(format!("{e}; nothing was sent")))?;
        let current = current_ma
            .map(|ma| g.current_units_for(ma))
            .transpose()
            .map_err(|e| PyValueError::new_err(format!("current_ma: {e}; nothing was sent")))?;
        let timeout = timeout_of(timeout, DEFAULT_GRIP_TIMEOUT_S)?;
        let ticks = g.servo.spec.ticks_for(g.angle_rad(position));
        let outcome = self.with_open(py, wait, |open, _, stop| {
            let mut arm = open.driven()?;
            arm.grip(ticks, current)?;
            if !wait {
                return Ok(None);
            }
            match arm.wait_grip(timeout, stop)? {
                GripOutcome::TimedOut => Err(Failure::TimedOut(timeout.as_secs_f64())),
                other => Ok(Some(other.name().to_string())),
            }
        })?;
        Ok(outcome)
    }

    /// Switches torque on (where the arm stands) or off (it goes limp;
    /// hold it). `dofs` names some DOFs' servos; all by default.
    #[pyo3(signature = (on, dofs=None))]
    fn torque(&self, py: Python<'_>, on: bool, dofs: Option<Vec<String>>) -> PyResult<()> {
        let ids = match &dofs {
            None => None,
            Some(names) => Some(self.ids_of(names)?),
        };
        self.with_open(py, false, |open, config, _| {
            match (on, ids) {
                (true, None) => {
                    open.limp = true;
                    open.mover(config)?;
                }
                (on, ids) => {
                    open.driven()?.set_torque(on, ids.as_deref())?;
                    if !on && ids.is_none() {
                        open.limp = true;
                    }
                }
            }
            Ok(())
        })
    }

    /// Reboots servos (`ids`; all by default): clears a hardware error.
    /// Torque is off after a reboot; the next move switches it on where
    /// the arm stands.
    #[pyo3(signature = (ids=None))]
    fn reboot(&self, py: Python<'_>, ids: Option<Vec<u8>>) -> PyResult<()> {
        let family = self.config.bus.family;
        if !family.has_reboot() {
            return Err(PyValueError::new_err(format!(
                "the {family} protocol has no reboot instruction (nothing was sent): arm.clear_fault() clears a hardware error on these servos, by {}",
                self.config.servo_table().fault_clearing.describe()
            )));
        }
        self.with_open(py, false, |open, _, _| {
            open.driven()?.reboot(ids.as_deref())?;
            open.limp = true;
            Ok(())
        })
    }

    /// Clears the hardware errors of servos (`ids`; all by default) the
    /// way their family does: a reboot on Dynamixel, torque switched on
    /// again on Feetech (whose servos have no reboot). An error whose cause
    /// is still there stays and raises ``ServoFault``. Torque is off
    /// afterwards; the next move switches it on where the arm stands.
    #[pyo3(signature = (ids=None))]
    fn clear_fault(&self, py: Python<'_>, ids: Option<Vec<u8>>) -> PyResult<()> {
        self.with_open(py, false, |open, _, _| {
            let mut arm = open.driven()?;
            arm.clear_faults(ids.as_deref())?;
            let left: Vec<_> = arm
                .arm()
                .faults()
                .iter()
                .filter(|f| ids.as_ref().is_none_or(|w| w.contains(&f.id)))
                .cloned()
                .collect();
            open.limp = true;
            if !left.is_empty() {
                return Err(ArmError::Hardware(left).into());
            }
            Ok(())
        })
    }

    /// Brings the arm to a controlled stop: every servo decelerates to rest
    /// where it is, never turning back.
    ///
    /// From any thread: a move another thread is waiting on comes to a
    /// controlled stop within one cycle, that call returning with the
    /// outcome "interrupted", and this one returns once the arm is at
    /// rest. On a closed arm it does nothing (closing stopped it).
    fn stop(&self, py: Python<'_>) -> PyResult<()> {
        self.stop_asked.store(true, Ordering::Relaxed);
        let stopped = match self.lock(py) {
            Err(_) => Ok(()),
            Ok(mut guard) => match guard.as_mut() {
                None => Ok(()),
                Some(open) => py
                    .detach(|| {
                        open.driven()
                            .and_then(|mut arm| arm.stop().map(|_| ()).map_err(Failure::Arm))
                    })
                    .map_err(|f| f.into_py(py, &self.config)),
            },
        };
        self.stop_asked.store(false, Ordering::Relaxed);
        stopped
    }

    /// Stops the arm (a controlled stop) and closes the bus. Closing twice
    /// does nothing.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        let taken = crate::lock::without_gil(py, &self.open).map(|mut g| g.take());
        let Some(Some(mut open)) = taken else {
            return Ok(());
        };
        let stopped = py.detach(|| match open.driven() {
            Ok(mut arm) => arm.stop().map(|_| ()).map_err(Failure::Arm),
            Err(_) => Ok(()),
        });
        py.detach(|| drop(open));
        stopped.map_err(|f| f.into_py(py, &self.config))
    }

    /// The arm itself, for `with armctl.Arm.open(...) as arm:`.
    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// Leaving the block, by its end or an exception: a controlled stop,
    /// and the bus closed. The exception (if any) goes on.
    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, py: Python<'_>, _exc: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<bool> {
        self.close(py)?;
        Ok(false)
    }

    fn __repr__(&self) -> String {
        format!(
            "Arm({:?}, port={}, baud={})",
            self.config.path.display().to_string(),
            self.device
                .as_ref()
                .map_or("'simulated'".to_string(), |d| format!("{d:?}")),
            self.baud
        )
    }
}

impl Arm {
    fn ids_of(&self, names: &[String]) -> PyResult<Vec<u8>> {
        self.config
            .servo_ids_of(names)
            .map_err(|e| PyValueError::new_err(format!("{e}; nothing was sent")))
    }
}

/// The config of `Arm.open`: a Config, or a path to load.
pub(crate) fn config_of(py: Python<'_>, config: &Bound<'_, PyAny>) -> PyResult<Arc<ArmConfig>> {
    if let Ok(c) = config.cast::<Config>() {
        return Ok(c.get().inner.clone());
    }
    let path: PathBuf = config.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "config must be a Config or a path, got {}",
            convert::type_name(config)
        ))
    })?;
    Config::load_path(py, path)
}
