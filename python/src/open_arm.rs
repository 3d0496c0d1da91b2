//! An open arm as the Python class holds it: idle, or its torque on and
//! moved through the library's safe path, and what can go wrong, said to
//! Python; the bus's work done without the GIL, Ctrl-C watched.

use crate::errors;
use crate::solutions::{not_reached, Solution};
use armctl::config::ArmConfig;
use armctl::connection::{OpenError, Simulator, Where};
use armctl::ik::Solution as LibSolution;
use armctl::motion::linear::PathRefusal;
use armctl::motion::{MoveError, Mover, Planner};
use armctl::servo::{Arm as LibArm, ArmError, FamilyBus};
use glam::DVec3;
use pyo3::exceptions::{PyTimeoutError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often a wait looks for Ctrl-C.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(20);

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
pub(crate) enum Drive {
    Idle(Box<LibArm<FamilyBus>>),
    Moving(Box<Mover<'static, FamilyBus>>),
    /// Lost to an error that took the arm with it (the safe start failed).
    Broken(String),
}

/// The arm as one operation uses it ([`Open::driven`]): each operation
/// goes through the mover once there is one, so the safe path keeps what
/// it knows (where the arm stands, the gripper's last goal).
pub(crate) enum Driven<'a> {
    Idle(&'a mut LibArm<FamilyBus>),
    Moving(&'a mut Mover<'static, FamilyBus>),
}

impl Driven<'_> {
    /// The arm, to look at (its servos, its faults).
    pub(crate) fn arm(&self) -> &LibArm<FamilyBus> {
        match self {
            Driven::Idle(arm) => arm,
            Driven::Moving(mover) => mover.arm(),
        }
    }

    /// Every servo's motion.
    pub(crate) fn read_motion_into(
        &mut self,
        out: &mut armctl::servo::MotionReading,
    ) -> Result<(), ArmError> {
        match self {
            Driven::Idle(arm) => arm.read_motion_into(out),
            Driven::Moving(mover) => mover.read_motion_into(out),
        }
    }

    /// The joint angles read (`base` for the DOFs without a servo while
    /// idle; the mover's own otherwise).
    pub(crate) fn read_angles(
        &mut self,
        base: &armctl::skeleton::JointAngles,
    ) -> Result<armctl::skeleton::JointAngles, ArmError> {
        match self {
            Driven::Idle(arm) => arm.read_angles(base),
            Driven::Moving(mover) => mover.read_angles(),
        }
    }

    /// Every servo's state, each read on its own.
    pub(crate) fn status(&mut self) -> Result<Vec<armctl::servo::ServoStatus>, ArmError> {
        match self {
            Driven::Idle(arm) => arm.status(),
            Driven::Moving(mover) => mover.status(),
        }
    }

    /// Torque on or off on `ids` (all if `None`).
    pub(crate) fn set_torque(&mut self, on: bool, ids: Option<&[u8]>) -> Result<(), ArmError> {
        match self {
            Driven::Idle(arm) => arm.set_torque(on, ids),
            Driven::Moving(mover) => mover.set_torque(on, ids),
        }
    }

    /// Reboots `ids` (all if `None`).
    pub(crate) fn reboot(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        match self {
            Driven::Idle(arm) => arm.reboot(ids),
            Driven::Moving(mover) => mover.reboot(ids),
        }
    }

    /// Clears hardware errors the family's way.
    pub(crate) fn clear_faults(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        match self {
            Driven::Idle(arm) => arm.clear_faults(ids),
            Driven::Moving(mover) => mover.clear_faults(ids),
        }
    }

    /// The gripper to `ticks`, pressing with `current` where it can; a
    /// refusal stops the arm.
    pub(crate) fn grip(&mut self, ticks: i64, current: Option<i64>) -> Result<(), Failure> {
        match self {
            Driven::Idle(arm) => {
                let id = arm
                    .gripper()
                    .map(|g| g.spec.id)
                    .ok_or(ArmError::NoGripper)?;
                arm.set_torque(true, Some(&[id]))?;
                match arm.grip(ticks, current) {
                    Ok(_) => Ok(()),
                    Err(e) => Err(arm.halt_for(e).into()),
                }
            }
            Driven::Moving(mover) => Ok(mover.grip_pressing(ticks, current)?),
        }
    }

    /// Waits for the gripper to arrive or hold.
    pub(crate) fn wait_grip(
        &mut self,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<armctl::servo::gripper::GripOutcome, ArmError> {
        match self {
            Driven::Idle(arm) => arm.wait_grip(timeout, stop),
            Driven::Moving(mover) => mover.wait_grip(timeout, stop),
        }
    }

    /// A controlled stop.
    pub(crate) fn stop(&mut self) -> Result<armctl::servo::Halt, ArmError> {
        match self {
            Driven::Idle(arm) => arm.stop(),
            Driven::Moving(mover) => mover.stop(),
        }
    }

    /// What a recording reads.
    pub(crate) fn recordable(&mut self) -> &mut dyn armctl::motion::record::Recordable {
        match self {
            Driven::Idle(arm) => &mut **arm,
            Driven::Moving(mover) => &mut **mover,
        }
    }
}

/// An open arm. The drive is dropped before the simulated chain, so the
/// chain has every byte the arm sent before it is remembered.
pub(crate) struct Open {
    pub(crate) drive: Drive,
    /// Torque was switched off by `torque(False)`: the next move switches
    /// it on where the arm stands.
    pub(crate) limp: bool,
    pub(crate) _simulator: Option<Simulator>,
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
    /// A recording file that could not be written or read.
    File(armctl::record::file::FileError),
}

impl From<armctl::record::file::FileError> for Failure {
    fn from(e: armctl::record::file::FileError) -> Failure {
        Failure::File(e)
    }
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
            Failure::File(e) => errors::file_error(&e),
        }
    }
}

impl Open {
    /// The arm as an operation uses it: alone while idle, through its
    /// mover once it moves (never past it).
    pub(crate) fn driven(&mut self) -> Result<Driven<'_>, Failure> {
        match &mut self.drive {
            Drive::Idle(arm) => Ok(Driven::Idle(arm)),
            Drive::Moving(mover) => Ok(Driven::Moving(mover)),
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
        match &mut self.drive {
            Drive::Idle(arm) => {
                arm.set_torque(false, None)?;
                Ok(arm)
            }
            Drive::Broken(why) => Err(Failure::Broken(why.clone())),
            Drive::Moving(_) => Err(Failure::Broken("the arm was not let go".to_string())),
        }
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
