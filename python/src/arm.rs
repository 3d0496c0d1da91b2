//! `armctl.Arm`: a connected arm, moved through the library's safe path
//! (`motion::Mover`: keep-out zones, clamps, one Sync Write, health watched),
//! with the GIL released for every bus transfer and wait, and Ctrl-C,
//! an exception or the end of a `with` block bringing it to a controlled
//! stop.

use crate::config::{fk_of, not_reached, Config, Fk, Solution};
use crate::convert::{self, angles_dict};
use crate::errors;
use armctl::config::ArmConfig;
use armctl::connection::{
    connect, ConnectError, ConnectOptions, Memory, OpenError, Settings, Simulator, Where,
};
use armctl::ik::{Goal, Orientation, Solution as LibSolution};
use armctl::motion::linear::{self, PathRefusal, Timing};
use armctl::motion::{MoveError, Mover, Planner};
use armctl::servo::gripper::GripOutcome;
use armctl::servo::{Arm as LibArm, ArmError, CommandReport, FamilyBus, WaitOutcome};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use pyo3::exceptions::{PyTimeoutError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// How often a wait looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(20);
/// How long a wait follows a move unless told.
const DEFAULT_TIMEOUT_S: f64 = 10.0;
/// How long a grip is followed unless told.
const DEFAULT_GRIP_TIMEOUT_S: f64 = 5.0;

/// Where an arm is opened: the simulated chain (`dry_run`), a port, or the
/// config's `[bus] port`; both given is refused.
pub(crate) fn where_of(dry_run: bool, port: Option<PathBuf>) -> PyResult<Where> {
    match port {
        Some(_) if dry_run => Err(PyValueError::new_err(
            "give dry_run=True or a port, not both",
        )),
        _ if dry_run => Ok(Where::Simulated),
        Some(p) => Ok(Where::Device(p)),
        None => Ok(Where::Config),
    }
}

/// What drives the arm: the arm alone until the first move (opening it
/// switches no torque on), then the safe path's mover.
enum Drive {
    Idle(Box<LibArm<FamilyBus>>),
    Moving(Box<Mover<'static, FamilyBus>>),
    /// Lost to an error that took the arm with it (the safe start failed).
    Broken(String),
}

/// An open arm. The drive is dropped before the simulated chain, so the
/// chain has every byte the arm sent before it is remembered.
pub(crate) struct Open {
    drive: Drive,
    /// Torque was switched off by `torque(False)`: the next move switches
    /// it on where the arm stands.
    limp: bool,
    _simulator: Option<Simulator>,
}

/// Why an operation failed, told to Python once the GIL is back.
pub(crate) enum Failure {
    Move(MoveError),
    Arm(ArmError),
    NotReached(Box<LibSolution>),
    Path(DVec3, PathRefusal),
    TimedOut(f64),
    Broken(String),
    Open(OpenError),
}

impl From<MoveError> for Failure {
    fn from(e: MoveError) -> Failure {
        Failure::Move(e)
    }
}

impl From<ArmError> for Failure {
    fn from(e: ArmError) -> Failure {
        Failure::Arm(e)
    }
}

impl Failure {
    pub(crate) fn into_py(self, py: Python<'_>, config: &ArmConfig) -> PyErr {
        match self {
            Failure::Move(e) => errors::move_error(py, &e),
            Failure::Arm(e) => errors::arm_error(py, &e),
            Failure::NotReached(s) => not_reached(py, Solution::of(config, *s, 0.0)),
            Failure::Path(target, r) => errors::path_refusal(py, target, &r),
            Failure::TimedOut(s) => PyTimeoutError::new_err(format!(
                "the arm had not arrived after {s} s; it was brought to a controlled stop"
            )),
            Failure::Broken(why) => errors::BusError::new_err(format!(
                "the arm was lost to an earlier error ({why}); open it again"
            )),
            Failure::Open(e) => errors::open_error(py, &e),
        }
    }
}

impl Open {
    /// The arm, to read it or drive it below the safe path.
    pub(crate) fn arm(&mut self) -> Result<&mut LibArm<FamilyBus>, Failure> {
        match &mut self.drive {
            Drive::Idle(arm) => Ok(arm),
            Drive::Moving(mover) => Ok(mover.arm_mut()),
            Drive::Broken(why) => Err(Failure::Broken(why.clone())),
        }
    }

    /// The arm limp and idle (a mover's torque switched off and the mover
    /// let go): a leader to be moved by hand, an arm recorded by hand.
    pub(crate) fn limp_arm(&mut self) -> Result<&mut LibArm<FamilyBus>, Failure> {
        if let Drive::Moving(_) = self.drive {
            let Drive::Moving(mut mover) =
                std::mem::replace(&mut self.drive, Drive::Broken(String::new()))
            else {
                return Err(Failure::Broken("the arm was not engaged".to_string()));
            };
            mover.release()?;
            self.drive = Drive::Idle(Box::new(mover.into_arm()));
        }
        let arm = self.arm()?;
        arm.set_torque(false, None)?;
        Ok(arm)
    }

    /// The mover, torque on where the arm stands (the safe start) the first
    /// time and after `torque(False)`.
    pub(crate) fn mover(
        &mut self,
        config: &Arc<ArmConfig>,
    ) -> Result<&mut Mover<'static, FamilyBus>, Failure> {
        if let Drive::Idle(_) = self.drive {
            self.engage(config)?;
        }
        match &mut self.drive {
            Drive::Moving(mover) => {
                if self.limp {
                    mover.engage()?;
                    self.limp = false;
                }
                Ok(mover)
            }
            Drive::Broken(why) => Err(Failure::Broken(why.clone())),
            Drive::Idle(_) => Err(Failure::Broken("the arm was not engaged".to_string())),
        }
    }

    /// The idle arm into a mover: torque on where it stands. The planner is
    /// made first, so that a config it refuses leaves the arm idle; a safe
    /// start that fails takes the arm with it (the mover owns it).
    fn engage(&mut self, config: &Arc<ArmConfig>) -> Result<(), Failure> {
        let planner = Planner::owning(config.clone()).map_err(MoveError::from)?;
        let Drive::Idle(arm) = std::mem::replace(&mut self.drive, Drive::Broken(String::new()))
        else {
            return Ok(());
        };
        match Mover::with_planner(planner, *arm) {
            Ok(mover) => {
                self.drive = Drive::Moving(Box::new(mover));
                self.limp = false;
                Ok(())
            }
            Err(e) => {
                self.drive = Drive::Broken(e.to_string());
                Err(e.into())
            }
        }
    }
}

/// Runs `work` without the GIL. When it waits on the arm (`waits`), it runs
/// on a thread of its own while this one looks for Ctrl-C every 20 ms: a
/// KeyboardInterrupt raises `work`'s stop flag (the arm comes to a
/// controlled stop) and is raised once `work` has returned.
pub(crate) fn without_gil<T: Send>(
    py: Python<'_>,
    waits: bool,
    stop: &AtomicBool,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    if !waits {
        return Ok(py.detach(|| work(stop)));
    }
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| work(stop));
        let mut interrupted = None;
        loop {
            py.detach(|| {
                let t0 = Instant::now();
                while !worker.is_finished() && t0.elapsed() < SIGNAL_POLL {
                    std::thread::sleep(Duration::from_millis(1));
                }
            });
            if worker.is_finished() {
                break;
            }
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
        }
        let result = py.detach(|| worker.join());
        if interrupted.is_some() {
            // Ctrl-C's stop is over with the call it stopped.
            stop.store(false, Ordering::Relaxed);
        }
        match (interrupted, result) {
            (Some(e), _) => Err(e),
            (None, Ok(v)) => Ok(v),
            (None, Err(_)) => Err(errors::BusError::new_err(
                "the arm's worker thread failed; the arm may still be moving",
            )),
        }
    })
}

/// A wait's timeout, seconds (the library's rule: above 0, at most a day).
fn timeout_of(timeout_s: Option<f64>, default_s: f64) -> PyResult<Duration> {
    armctl::motion::wait_timeout(timeout_s.unwrap_or(default_s))
        .map_err(|e| PyValueError::new_err(format!("timeout {e}")))
}

/// The goals of one command, by DOF, degrees, and the DOFs clamped.
struct Sent {
    goals_deg: Vec<(String, f64)>,
    clamped: Vec<String>,
}

impl Sent {
    fn of(report: &CommandReport<'_>) -> Sent {
        let mut goals_deg = Vec::new();
        let mut clamped = Vec::new();
        for (servo, goal) in report.iter() {
            goals_deg.push((servo.dof_name.clone(), goal.sent_rad.to_degrees()));
            if goal.clamped {
                clamped.push(servo.dof_name.clone());
            }
        }
        Sent { goals_deg, clamped }
    }
}

/// What a move did, before it is told to Python.
struct Done {
    solution: Option<(LibSolution, f64)>,
    sent: Sent,
    waited: bool,
    measured: Option<DVec3>,
    target: Option<DVec3>,
    frames: Option<usize>,
}

/// Follows the motion to the end, and measures where the tool point came.
fn follow(
    mover: &mut Mover<'static, FamilyBus>,
    config: &ArmConfig,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Option<DVec3>, Failure> {
    match mover.wait(timeout, stop)? {
        WaitOutcome::Arrived => {
            let pose = mover.read_angles()?;
            let frames = config.skeleton.forward(&pose);
            Ok(Some(config.ik.effector_m(&frames)))
        }
        WaitOutcome::TimedOut => Err(Failure::TimedOut(timeout.as_secs_f64())),
        // Ctrl-C (raised itself) or `stop()` from another thread.
        WaitOutcome::Interrupted => Ok(None),
    }
}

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
            if let Ok(arm) = open.arm() {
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

    fn moved(&self, py: Python<'_>, done: Done) -> PyResult<Move> {
        let goals = PyDict::new(py);
        for (name, deg) in &done.sent.goals_deg {
            goals.set_item(name, deg)?;
        }
        let measured_error_mm = match (done.measured, done.target) {
            (Some(m), Some(t)) => Some((m - t).length() * 1e3),
            _ => None,
        };
        let solution = done
            .solution
            .map(|(s, us)| Py::new(py, Solution::of(&self.config, s, us)))
            .transpose()?;
        Ok(Move {
            solution,
            goals_deg: goals.unbind(),
            clamped: done.sent.clamped,
            arrived: done.waited.then_some(done.measured.is_some()),
            outcome: done.waited.then_some(if done.measured.is_some() {
                "arrived"
            } else {
                "interrupted"
            }),
            measured_position: done.measured.map(|m| (m.x, m.y, m.z)),
            measured_error_mm,
            frames: done.frames,
        })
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
            let measured = if wait {
                follow(mover, config, timeout, stop)?
            } else {
                None
            };
            Ok(Done {
                solution: None,
                sent,
                waited: wait,
                measured,
                target: None,
                frames: None,
            })
        })?;
        self.moved(py, done)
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
            let arm = open.arm()?;
            let mut motion = armctl::servo::MotionReading::default();
            arm.read_motion_into(&mut motion)?;
            for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                pose.set(servo.dof, *p);
            }
            let gripper = arm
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
            Ok(open.arm()?.read_angles(&base)?)
        })?;
        fk_of(py, &self.config, &pose)
    }

    /// Every servo's state (the gripper's too), each read on its own.
    fn status(&self, py: Python<'_>) -> PyResult<Vec<ServoStatus>> {
        let all = self.with_open(py, false, |open, _, _| Ok(open.arm()?.status()?))?;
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
                Some(timing) => reach_linear(mover, config, goal, timing, timeout, stop),
                None => reach_direct(mover, config, goal, strict, wait, timeout, stop),
            }
        })?;
        self.moved(py, done)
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
        let id = g.servo.spec.id;
        let ticks = g.servo.spec.ticks_for(g.angle_rad(position));
        let outcome = self.with_open(py, wait, |open, _, stop| {
            let arm = open.arm()?;
            arm.set_torque(true, Some(&[id]))?;
            if let Err(e) = arm.grip(ticks, current) {
                return Err(arm.halt_for(e).into());
            }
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
                    open.arm()?.set_torque(on, ids.as_deref())?;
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
            open.arm()?.reboot(ids.as_deref())?;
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
            let arm = open.arm()?;
            arm.clear_faults(ids.as_deref())?;
            let left: Vec<_> = arm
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
                        open.arm()
                            .and_then(|arm| arm.stop().map(|_| ()).map_err(Failure::Arm))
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
        let stopped = py.detach(|| match open.arm() {
            Ok(arm) => arm.stop().map(|_| ()).map_err(Failure::Arm),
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

/// One target, straight to it (the servos' own profile): solved, sent,
/// followed when asked.
fn reach_direct(
    mover: &mut Mover<'static, FamilyBus>,
    config: &ArmConfig,
    goal: Goal,
    strict: bool,
    wait: bool,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Done, Failure> {
    if strict {
        let (solution, _) = mover.solve(goal)?;
        if !solution.reached {
            return Err(Failure::NotReached(Box::new(solution)));
        }
    }
    let moved = mover.move_to(goal)?;
    let solution = (moved.solution, moved.solve_us);
    let sent = Sent::of(&moved.sent);
    let measured = if wait {
        follow(mover, config, timeout, stop)?
    } else {
        None
    };
    Ok(Done {
        solution: Some(solution),
        sent,
        waited: wait,
        measured,
        target: Some(goal.target()),
        frames: None,
    })
}

/// One target along the straight line: the path solved first (refused
/// where it fails, nothing sent), then streamed and followed to the end.
fn reach_linear(
    mover: &mut Mover<'static, FamilyBus>,
    config: &ArmConfig,
    goal: Goal,
    timing: Timing,
    timeout: Duration,
    stop: &AtomicBool,
) -> Result<Done, Failure> {
    let target = goal.target();
    let orientation: Option<Orientation> = match goal {
        Goal::Pose(p) => Some(p.orientation),
        _ => None,
    };
    let moved = match mover.move_linear(target, orientation, timing, stop) {
        Ok(m) => m,
        Err(linear::LinearError::Refused(r)) => return Err(Failure::Path(target, r)),
        Err(linear::LinearError::Arm(e)) => return Err(Failure::Move(e.error)),
    };
    let (path, ended) = (moved.plan, moved.ended);
    let sent = Sent::of(&mover.arm().last_command());
    let measured = match ended {
        linear::Ended::Done => follow(mover, config, timeout, stop)?,
        linear::Ended::Interrupted { .. } => None,
    };
    Ok(Done {
        solution: None,
        sent,
        waited: true,
        measured,
        target: Some(target),
        frames: Some(path.frames.len()),
    })
}

/// `linear` with `speed` or `duration`.
fn linear_timing(
    linear: bool,
    speed: Option<f64>,
    duration: Option<f64>,
) -> PyResult<Option<Timing>> {
    if !linear {
        if speed.is_some() || duration.is_some() {
            return Err(PyValueError::new_err(
                "speed and duration are for linear=True moves",
            ));
        }
        return Ok(None);
    }
    Timing::checked(speed, duration)
        .map(Some)
        .map_err(|e| PyValueError::new_err(format!("{e}; nothing was sent")))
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

/// A servo's state.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct ServoStatus {
    /// What it drives: a DOF's name, or the gripper's.
    dof: String,
    /// Its bus id.
    id: u8,
    /// Its model.
    model: String,
    /// Present position, degrees of its DOF.
    position_deg: f64,
    /// Temperature, °C.
    temperature_c: f64,
    /// Input voltage, V.
    voltage_v: f64,
    /// Present current, mA; None for a model that measures load instead.
    current_ma: Option<f64>,
    /// Hardware Error Status (0: none).
    hardware_error: u8,
    /// Torque Enable.
    torque: bool,
    /// Whether it is moving.
    moving: bool,
    /// Whether it is the gripper.
    gripper: bool,
}

#[pymethods]
impl ServoStatus {
    fn __repr__(&self) -> String {
        format!(
            "ServoStatus(dof={:?}, id={}, model={:?}, position_deg={:.2}, temperature_c={}, voltage_v={:.1}, current_ma={}, hardware_error={}, torque={})",
            self.dof,
            self.id,
            self.model,
            self.position_deg,
            self.temperature_c,
            self.voltage_v,
            self.current_ma.map_or("None".to_string(), |c| format!("{c:.1}")),
            self.hardware_error,
            if self.torque { "True" } else { "False" }
        )
    }
}

/// What a move did.
#[pyclass(frozen, get_all, module = "armctl")]
pub(crate) struct Move {
    /// The answer sent, for a solved goal (None for a pose, home, or a
    /// straight path, which sends many).
    solution: Option<Py<Solution>>,
    /// The goals the servos were sent (the last, for a straight path),
    /// degrees by DOF, after clamping.
    goals_deg: Py<PyDict>,
    /// The DOFs whose goal the limits changed.
    clamped: Vec<String>,
    /// With wait: whether the servos arrived (False when Ctrl-C or
    /// `stop()` stopped them); None without.
    arrived: Option<bool>,
    /// With wait: "arrived", or "interrupted" (Ctrl-C, or `stop()` from
    /// another thread, brought the arm to a controlled stop); None without.
    outcome: Option<&'static str>,
    /// With wait: where the tool point came, metres, measured.
    measured_position: Option<(f64, f64, f64)>,
    /// With wait: how far that is from the target, mm.
    measured_error_mm: Option<f64>,
    /// For a straight path: its goals.
    frames: Option<usize>,
}

#[pymethods]
impl Move {
    fn __repr__(&self) -> String {
        format!(
            "Move(arrived={}, measured_error_mm={}, clamped={:?})",
            self.arrived
                .map_or("None".to_string(), |a| if a { "True" } else { "False" }
                    .to_string()),
            self.measured_error_mm
                .map_or("None".to_string(), |e| format!("{e:.3}")),
            self.clamped
        )
    }
}
