//! [`Mover`]: a goal turned into motion the way every command of armctl
//! turns it, so that a program gets the same protection.

use super::error::MoveError;
use super::planner::Planner;
use super::refusal::Refusal;
use crate::config::ArmConfig;
use crate::ik::{Chain, Goal, Options, Solution};
use crate::servo::{Arm, ArmError, CommandReport, MotionReading, ServoBus, Vitals, WaitOutcome};
use crate::skeleton::{Frames, JointAngles};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// One goal solved and sent.
#[derive(Debug)]
pub struct Moved<'m> {
    /// The goal.
    pub goal: Goal,
    /// The answer sent (its `reached` says whether it met the tolerance,
    /// its `orientation_error_rad` how near a pose goal's orientation the
    /// tool came; an unmet one leans toward the target and is sent all the
    /// same).
    pub solution: Solution,
    /// The solve's time, microseconds.
    pub solve_us: f64,
    /// The goals the servos were sent, clamped, in one Sync Write.
    pub sent: CommandReport<'m>,
}

/// The safe way to move an arm: a goal (a point to reach, one to aim at,
/// with or without an orientation; or a pose joint by joint) is checked
/// against `[workspace]` (too far to be meant, inside a keep-out zone:
/// refused, the zone named), solved from where the arm was sent last by
/// its [`Planner`] (the same solver as every command, for every goal
/// kind), admitting only answers that keep out of the zones, then clamped
/// to every limit and sent in one Sync Write. Waiting watches the
/// servos' health and stops the arm on a fault, a timeout or `stop`.
///
/// [`Arm::command`] below it sends what it is given, clamped but not
/// checked against the zones: use it only where that is meant.
///
/// ```
/// use armctl::config::ArmConfig;
/// use armctl::ik::Goal;
/// use armctl::connection::{open, Where};
/// use armctl::motion::{Mover, MoveError, Refusal};
/// use armctl::servo::Arm;
/// use glam::DVec3;
///
/// let config = ArmConfig::load("config/arm.toml".as_ref())?;
/// let connection = open(&config, &Where::Simulated, None)?;
/// let arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
/// // Torque on where the arm stands: the first solve starts there.
/// let mut mover = Mover::new(&config, arm)?;
/// let moved = mover.move_to(Goal::Reach(DVec3::new(0.25, 0.1, 0.2)))?;
/// assert!(moved.solution.reached);
/// // Below the floor of `[workspace]`: refused, nothing sent.
/// let below = mover.move_to(Goal::Reach(DVec3::new(0.25, 0.1, -0.3)));
/// assert!(matches!(below, Err(MoveError::Refused(Refusal::InZone { .. }))));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Mover<'c, B: ServoBus> {
    planner: Planner<'c>,
    arm: Arm<B>,
    /// Where the arm was sent last: the next solve starts here.
    current: JointAngles,
    /// The gripper's last goal, ticks (`None` before the first, its torque
    /// not yet switched on by the mover).
    gripper_ticks: Option<i64>,
    /// The arm's frames for the zone check of a pose, kept for their
    /// buffers.
    frames: Frames,
}

impl<'c, B: ServoBus> Mover<'c, B> {
    /// Takes the connected `arm` of `config` and switches its torque on
    /// where it stands (the safe start: no joint moved by hand snaps back);
    /// the first solve starts from that pose. The config's tolerance and
    /// pass budget, the improved CCD (for points and poses), the default
    /// orientation tolerance ([`crate::ik::DEFAULT_TOLERANCE_RAD`]).
    pub fn new(config: &'c ArmConfig, arm: Arm<B>) -> Result<Mover<'c, B>, MoveError> {
        Mover::with_planner(Planner::new(config)?, arm)
    }

    /// Takes the connected `arm`, switching its torque on where it stands,
    /// to move it with `planner` (one that holds its config, say:
    /// [`Planner::owning`], for a mover that lives on its own).
    pub fn with_planner(planner: Planner<'c>, mut arm: Arm<B>) -> Result<Mover<'c, B>, MoveError> {
        let current = arm.torque_on_here(&planner.config().skeleton.home_angles())?;
        Ok(Mover {
            planner,
            arm,
            current,
            gripper_ticks: None,
            frames: Frames::default(),
        })
    }

    /// With this position tolerance, metres.
    pub fn with_tolerance_m(mut self, tolerance_m: f64) -> Mover<'c, B> {
        self.planner.options_mut().tolerance_m = tolerance_m;
        self
    }

    /// With this orientation tolerance for pose goals, radians.
    pub fn with_orientation_tolerance_rad(mut self, tolerance_rad: f64) -> Mover<'c, B> {
        self.planner.options_mut().tolerance_rad = tolerance_rad;
        self
    }

    /// Solves `goal` from where the arm was sent last and sends the
    /// answer; see [`Mover`] for what is checked. A servo that refuses
    /// stops the arm, and is the error.
    pub fn move_to(&mut self, goal: Goal) -> Result<Moved<'_>, MoveError> {
        let (solution, solve_us) = self.solve(goal)?;
        let sent = self.send(&solution.angles)?;
        Ok(Moved {
            goal,
            solution,
            solve_us,
            sent,
        })
    }

    /// What [`Mover::move_to`] would send for `goal`, without sending it:
    /// the checked, solved answer (keeping out of the zones), and how long
    /// the solve took, µs.
    pub fn solve(&mut self, goal: Goal) -> Result<(Solution, f64), MoveError> {
        let t0 = Instant::now();
        let solution = self.planner.plan(goal, &self.current)?;
        Ok((solution, t0.elapsed().as_secs_f64() * 1e6))
    }

    /// Sends joint angles given one by one (not solved): refused if it enters
    /// a keep-out zone, clamped, one Sync Write.
    pub fn move_joints(&mut self, angles: &JointAngles) -> Result<CommandReport<'_>, MoveError> {
        if let Some(intrusion) = self
            .planner
            .config()
            .intrusion_with(angles, &mut self.frames)
        {
            return Err(MoveError::Refused(Refusal::JointsEnterZone(intrusion)));
        }
        self.send(angles)
    }

    /// Sends an answer that was checked already, and makes it the start of
    /// the next solve; a servo that refuses stops the arm.
    fn send(&mut self, angles: &JointAngles) -> Result<CommandReport<'_>, MoveError> {
        if let Err(e) = self.arm.command(angles) {
            return Err(MoveError::Arm(self.arm.halt_for(e)));
        }
        // Into the buffer it had: a cycle's send allocates nothing.
        self.current.clone_from(angles);
        Ok(self.arm.last_command())
    }

    /// Follows the motion until the servos have arrived, `timeout` passes
    /// or `stop` is raised ([`Arm::wait`]: health watched, a controlled
    /// stop on a fault, a timeout or `stop`).
    pub fn wait(&mut self, timeout: Duration, stop: &AtomicBool) -> Result<WaitOutcome, ArmError> {
        self.arm.wait(timeout, stop)
    }

    /// Reads every servo's position, velocity and current, the gripper's
    /// too, into `out` ([`Arm::read_motion_into`]); a servo that fails the
    /// read stops the arm, and is the error.
    pub fn read_motion_into(&mut self, out: &mut MotionReading) -> Result<(), ArmError> {
        match self.arm.read_motion_into(out) {
            Ok(()) => Ok(()),
            Err(e) => Err(self.arm.halt_for(e)),
        }
    }

    /// Present positions as a pose (one Sync Read; DOFs without a servo
    /// as the arm was sent); a servo that fails the read stops the arm.
    pub fn read_angles(&mut self) -> Result<JointAngles, ArmError> {
        let mut pose = self.current.clone();
        match self.arm.read_angles_into(&mut pose) {
            Ok(()) => Ok(pose),
            Err(e) => Err(self.arm.halt_for(e)),
        }
    }

    /// [`Mover::read_motion_into`] with each servo's temperature and
    /// supply in the same transfer ([`Arm::read_live_into`]): what a live
    /// view reads every cycle.
    pub fn read_live_into(
        &mut self,
        out: &mut MotionReading,
        vitals: &mut Vitals,
    ) -> Result<(), ArmError> {
        match self.arm.read_live_into(out, vitals) {
            Ok(()) => Ok(()),
            Err(e) => Err(self.arm.halt_for(e)),
        }
    }

    /// Torque on or off on the servos `ids` (all if `None`): on holds each
    /// where it stands, and the next solve starts from where the arm now
    /// stands; off lets them go limp.
    pub fn set_torque(&mut self, on: bool, ids: Option<&[u8]>) -> Result<(), ArmError> {
        self.arm.set_torque(on, ids)?;
        // The gripper's next goal is written whatever the last one was: a
        // servo switched (or moved by hand) since may not stand there.
        self.gripper_ticks = None;
        if on {
            let mut here = self.current.clone();
            self.arm.read_angles_into(&mut here)?;
            self.current = here;
        }
        Ok(())
    }

    /// Clears the hardware errors of the servos `ids` (all if `None`) the
    /// family's way ([`Arm::clear_faults`]); the servos cleared are limp
    /// afterwards.
    pub fn clear_faults(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        self.gripper_ticks = None;
        self.arm.clear_faults(ids)
    }

    /// The health check ([`Arm::check_health`]); a servo silent, faulty or
    /// limp stops the arm, and is the error.
    pub fn check_health(&mut self) -> Result<(), ArmError> {
        match self.arm.check_health() {
            Ok(()) => Ok(()),
            Err(e) => Err(self.arm.halt_for(e)),
        }
    }

    /// Sends the gripper to `ticks`, clamped into its range ([`Arm::grip`]),
    /// switching its torque on the first time; a servo that refuses stops
    /// the arm. Nothing is written when the goal is the last one sent.
    pub fn grip(&mut self, ticks: i64) -> Result<(), MoveError> {
        if self.gripper_ticks == Some(ticks) {
            return Ok(());
        }
        self.grip_pressing(ticks, None)
    }

    /// [`Mover::grip`] pressing with `current_units` (Goal Current, the
    /// family's units; `None`: the config's) where the gripper runs in
    /// current-based position control; always written.
    pub fn grip_pressing(
        &mut self,
        ticks: i64,
        current_units: Option<i64>,
    ) -> Result<(), MoveError> {
        let Some(id) = self.arm.gripper().map(|g| g.spec.id) else {
            return Err(MoveError::Arm(ArmError::NoGripper));
        };
        if self.gripper_ticks.is_none() {
            self.arm.set_torque(true, Some(&[id]))?;
        }
        if let Err(e) = self.arm.grip(ticks, current_units) {
            return Err(MoveError::Arm(self.arm.halt_for(e)));
        }
        self.gripper_ticks = Some(ticks);
        Ok(())
    }

    /// Waits until the gripper has arrived, is holding, or `timeout`
    /// passes ([`Arm::wait_grip`]).
    pub fn wait_grip(
        &mut self,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<crate::servo::gripper::GripOutcome, ArmError> {
        self.arm.wait_grip(timeout, stop)
    }

    /// Every servo's state, each read on its own ([`Arm::status`]): a
    /// reading, nothing written.
    pub fn status(&mut self) -> Result<Vec<crate::servo::ServoStatus>, ArmError> {
        self.arm.status()
    }

    /// Reboots the servos `ids` (all if `None`; [`Arm::reboot`], where the
    /// family has the instruction): they are limp afterwards.
    pub fn reboot(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        self.gripper_ticks = None;
        self.arm.reboot(ids)
    }

    /// Lets the arm go limp: torque off on every servo, the gripper's too
    /// (a person may now move it by hand; [`Mover::engage`] takes it back).
    pub fn release(&mut self) -> Result<(), ArmError> {
        self.arm.set_torque(false, None)?;
        self.gripper_ticks = None;
        Ok(())
    }

    /// Torque on again where the arm stands (the safe start: a joint moved
    /// by hand while limp holds there); the next solve starts there.
    pub fn engage(&mut self) -> Result<(), ArmError> {
        let home = self.planner.config().skeleton.home_angles();
        self.current = self.arm.torque_on_here(&home)?;
        Ok(())
    }

    /// Brings the arm to a controlled stop ([`Arm::stop`]).
    pub fn stop(&mut self) -> Result<crate::servo::Halt, ArmError> {
        self.arm.stop()
    }

    /// What planning a path of moves from here takes: the planner (the
    /// chain, the solver and its options) and where the arm was sent last,
    /// borrowed together.
    pub fn planning(&mut self) -> (&mut Planner<'c>, &JointAngles) {
        (&mut self.planner, &self.current)
    }

    /// The chain it solves on.
    pub fn chain(&self) -> &Chain {
        self.planner.chain()
    }

    /// The config it keeps to.
    pub fn config(&self) -> &ArmConfig {
        self.planner.config()
    }

    /// The solve options (tolerances, passes).
    pub fn options(&self) -> &Options {
        self.planner.options()
    }

    /// Where the arm was sent last: the next solve starts here.
    pub fn current(&self) -> &JointAngles {
        &self.current
    }

    /// Makes `pose` the start of the next solve (after moving the arm by
    /// other means, e.g. a path of [`Arm::command`]s).
    pub fn set_current(&mut self, pose: JointAngles) {
        self.current = pose;
    }

    /// A broadcast ping on the arm's bus, `attempts` times
    /// ([`crate::servo::scan::broadcast`]): every servo that answers.
    /// Nothing is written; take it with the arm at rest, as the replies
    /// hold the bus for a while.
    pub fn scan(&mut self, attempts: u32) -> Result<crate::servo::scan::Heard, B::Error> {
        crate::servo::scan::broadcast(self.arm.bus_mut(), attempts)
    }

    /// The arm, to read it.
    pub fn arm(&self) -> &Arm<B> {
        &self.arm
    }

    /// The arm, to drive it directly: [`Arm::command`] checks no zone.
    pub fn arm_mut(&mut self) -> &mut Arm<B> {
        &mut self.arm
    }

    /// The arm back.
    pub fn into_arm(self) -> Arm<B> {
        self.arm
    }
}

/// The calibration steps' reads of a limp arm, through the mover: a servo
/// that fails one stops the arm, as every read of the mover's does.
impl<B: ServoBus> crate::calibration::steps::StepReads for Mover<'_, B> {
    fn servos(&self) -> &[crate::servo::ArmServo] {
        self.arm.servos()
    }
    fn present_ticks(&mut self) -> Result<Vec<i64>, ArmError> {
        self.arm.present_ticks().map_err(|e| self.arm.halt_for(e))
    }
    fn homing_offsets(&mut self) -> Result<Vec<i64>, ArmError> {
        self.arm.homing_offsets().map_err(|e| self.arm.halt_for(e))
    }
    fn homing_offset_max_ticks(&self) -> i64 {
        self.arm.homing_offset_max_ticks()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mover that holds its config goes to another thread (a binding's
    /// arm, a control loop of its own).
    #[test]
    fn an_owning_mover_is_send() {
        fn send<T: Send>() {}
        send::<Mover<'static, crate::servo::FamilyBus>>();
        send::<Planner<'static>>();
    }
}
