//! The panel's control loop, on the library's control cycle: each cycle
//! one (fast) sync read of the servos' motion, temperature and supply,
//! then the orders that came in (every move through the safe path: limits,
//! keep-out, clamps; one goal a cycle, a second order that moves waits for
//! the next), the replay's frame, and the state every page shares; the
//! health check on its schedule. A servo's fault stops the arm and is
//! shown with the servo named; the loop goes on so it can be cleared.

mod calibration;
mod state;

use super::calibrating::Calibrating;
use super::hub::{FromPage, Hub, PageId};
use super::protocol::{self, Files, Order, Preview, Said};
use super::takes::{Replaying, Taking};
use armctl::config::ArmConfig;
use armctl::ik::Goal;
use armctl::motion::replay::Step;
use armctl::motion::{Cycle, Ended, Flow, Io, MoveError, Mover, NotSent};
use armctl::servo::{FamilyBus, MotionReading, Vitals};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use state::points;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Receiver;
use std::time::Instant;

/// One cycle's view of the arm.
type ArmIo<'i, 'c> = Io<'i, 'c, FamilyBus>;

/// The loop's own state besides the mover.
pub(crate) struct Loop<'a, 'c> {
    config: &'c ArmConfig,
    hub: &'a Hub,
    /// Orders received and not yet carried out: a second that moves the
    /// arm in one cycle waits for the next.
    pending: VecDeque<FromPage>,
    motion: MotionReading,
    vitals: Vitals,
    target: Option<[f64; 3]>,
    clamps: usize,
    fault: Option<String>,
    moving: bool,
    started: Instant,
    /// Where recordings are written and read.
    folder: PathBuf,
    taking: Option<Taking>,
    replaying: Option<Replaying>,
    notice: Option<String>,
    calibrating: Option<Calibrating>,
    /// A calibration was written: no more driving until a restart.
    recalibrated: bool,
    /// The calibration written last, which the next step builds on.
    written: Option<armctl::calibration::Calibration>,
}

impl<'a, 'c> Loop<'a, 'c> {
    pub(crate) fn new(config: &'c ArmConfig, hub: &'a Hub, folder: PathBuf) -> Self {
        Loop {
            config,
            hub,
            pending: VecDeque::new(),
            motion: MotionReading::default(),
            vitals: Vitals::default(),
            target: None,
            clamps: 0,
            fault: None,
            moving: false,
            started: Instant::now(),
            folder,
            taking: None,
            replaying: None,
            notice: None,
            calibrating: None,
            recalibrated: false,
            written: None,
        }
    }

    /// Runs `rate_hz` cycles a second on `mover`'s arm until `stop`; the
    /// arm comes to rest (a controlled stop) whatever ends it. A failure
    /// that is not a servo's (the bus gone) ends it.
    pub(crate) fn run(
        &mut self,
        mover: &mut Mover<'c, FamilyBus>,
        orders: &Receiver<FromPage>,
        stop: &AtomicBool,
        rate_hz: f64,
    ) -> Result<(), MoveError> {
        let mut cycle = Cycle::paced(rate_hz)
            .reading_vitals()
            .riding_out_servo_faults();
        let ended = cycle.run_until(mover, stop, |io| self.cycle(io, orders));
        self.end_recording();
        match ended {
            Ok(Ended::Stopped) => Ok(()),
            Ok(Ended::Finished) => mover.stop().map(|_| ()).map_err(MoveError::from),
            Err(e) => Err(e.error),
        }
    }

    /// One cycle after the read: the fault shown, the orders carried out,
    /// the replay's frame, the calibration's and the recording's reads,
    /// the state published.
    fn cycle(&mut self, io: &mut ArmIo<'_, '_>, orders: &Receiver<FromPage>) -> Flow {
        if let Some(fault) = io.fault() {
            // The arm was stopped; the page shows why, and the servo.
            self.fault = Some(fault.to_string());
        }
        if io.read_this_cycle() {
            if let Some(m) = io.reading() {
                self.motion.clone_from(m);
            }
            if let Some(v) = io.vitals() {
                self.vitals.clone_from(v);
            }
        }
        self.pending.extend(orders.try_iter());
        while let Some(from) = self.pending.pop_front() {
            if io.has_sent() && from.order.as_ref().is_some_and(Order::sends_a_goal) {
                self.pending.push_front(from);
                break;
            }
            self.carry_out(io, from);
        }
        self.replay_step(io);
        if io.read_this_cycle() {
            if let Some(Calibrating::Sweeping(trackers)) = self.calibrating.as_mut() {
                // The calibration steps read a limp arm (no goal is sent),
                // through the mover's reads.
                if let Err(e) = Calibrating::track(trackers, io.mover_mut()) {
                    self.notice = Some(format!("the range sweep failed: {e}"));
                    self.calibrating = Some(Calibrating::Limp);
                }
            }
            if let Some(t) = self.taking.as_mut() {
                if let Err(e) = t.take(&self.motion) {
                    self.notice = Some(format!("the recording stopped: {e}"));
                    self.end_recording();
                }
            }
        }
        self.publish(io);
        Flow::Continue
    }

    fn tell(&self, page: PageId, said: Said) {
        self.hub
            .tell(page, serde_json::to_string(&said).unwrap_or_default());
    }

    /// Why `order` is refused now, if it is: it would move the arm while a
    /// replay plays or a calibration is under way or was written.
    fn busy_for(&self, order: &Order) -> Option<&'static str> {
        let moves = matches!(
            order,
            Order::Jog { .. }
                | Order::Reach { .. }
                | Order::Nudge { .. }
                | Order::Torque { .. }
                | Order::ClearFault { .. }
                | Order::Grip { .. }
                | Order::Replay { .. }
        );
        if !moves {
            None
        } else if self.replaying.is_some() {
            Some("a replay is playing: STOP it first; nothing was sent")
        } else if self.recalibrated {
            Some(
                "the calibration was written: restart the panel to drive with it; nothing was sent",
            )
        } else if self.calibrating.is_some() {
            Some("calibrating: write or cancel the calibration first; nothing was sent")
        } else {
            None
        }
    }

    fn carry_out(&mut self, io: &mut ArmIo<'_, '_>, from: FromPage) {
        let page = from.page;
        let Some(order) = from.order else {
            // The page that controlled the arm has gone: a move or a replay
            // under way stops, as Ctrl-C would stop it.
            if self.moving || self.replaying.is_some() {
                self.replaying = None;
                let _ = io.mover_mut().stop();
            }
            return;
        };
        if let Some(why) = self.busy_for(&order) {
            self.tell(page, Said::refused(why));
            return;
        }
        let done = match order.clone() {
            Order::Stop => {
                self.replaying = None;
                io.mover_mut()
                    .stop()
                    .map(|_| "stopped: the arm decelerates to rest".to_string())
                    .map_err(|e| e.to_string())
            }
            Order::Scan => self.scan(io, page),
            Order::SetupNext => Err(
                "servos are set up with `armctl panel --setup` (the arm need not answer); nothing was sent"
                    .to_string(),
            ),
            Order::Files => {
                let files = Files {
                    kind: "files",
                    folder: self.folder.display().to_string(),
                    files: super::takes::list(&self.folder),
                };
                self.hub
                    .tell(page, serde_json::to_string(&files).unwrap_or_default());
                return;
            }
            Order::CalibrateCheck { dof } => self.check(io, &dof),
            Order::CalibrateReverse { dof } => self.reverse(io, page, &dof),
            Order::CalibrateLimp
            | Order::CalibrateZero
            | Order::CalibrateRange
            | Order::CalibrateRangeDone
            | Order::CalibrateWrite
            | Order::CalibrateCancel => self.calibrate(io, page, &order),
            Order::Record { file } => self.record(io, &file),
            Order::RecordStop => match self.taking.take() {
                Some(t) => t.finish(),
                None => Err("no recording is under way".to_string()),
            },
            Order::Replay { file, speed } => self.start_replay(io, &file, speed),
            Order::Jog { dof, deg } => self.jog(io, &dof, deg),
            Order::Preview { target } => {
                self.preview(io, page, target);
                return;
            }
            Order::Reach { target } => self.reach(io, target),
            Order::Nudge { delta_m, turn_deg } => self.nudge(io, delta_m, turn_deg),
            Order::Torque { id, on } => self.torque(io, id, on),
            Order::ClearFault { id } => self.clear_fault(io, id),
            Order::Grip { fraction } => self.grip(io, fraction),
        };
        match done {
            Ok(text) => self.tell(page, Said::ok(text)),
            Err(text) => self.tell(page, Said::refused(text)),
        }
    }

    /// A broadcast ping at the bus's baud, between two cycles, the arm at
    /// rest: every servo that answers, and which the config drives.
    fn scan(&mut self, io: &mut ArmIo<'_, '_>, page: PageId) -> Result<String, String> {
        if self.moving || self.replaying.is_some() {
            return Err("the arm is moving: scan it at rest".to_string());
        }
        let heard = io.mover_mut().scan(3).map_err(|e| e.to_string())?;
        let arm = io.mover().arm();
        let known = |id: u8| {
            arm.servos()
                .iter()
                .find(|s| s.spec.id == id)
                .map(|s| s.dof_name.clone())
                .or_else(|| {
                    arm.gripper()
                        .filter(|g| g.spec.id == id)
                        .map(|g| g.name.clone())
                })
                .or_else(|| {
                    arm.servos()
                        .iter()
                        .find(|s| s.spec.shadow.is_some_and(|sh| sh.id == id))
                        .map(|s| format!("{} (its shadow)", s.dof_name))
                })
        };
        let mut rows = Vec::new();
        for (id, servos) in &heard.found {
            for p in servos {
                let role = match (known(*id), servos.len()) {
                    (_, n) if n > 1 => format!("{n} servos share id {id}"),
                    (Some(dof), _) => dof,
                    (None, _) => "not in the config".to_string(),
                };
                rows.push([
                    id.to_string(),
                    armctl::servo::ServoModel::describe_number(p.model),
                    p.firmware.to_string(),
                    role,
                ]);
            }
        }
        let n = rows.len();
        let scanned = protocol::Scanned { kind: "scan", rows };
        self.hub
            .tell(page, serde_json::to_string(&scanned).unwrap_or_default());
        let garbled = heard.unreadable.len();
        Ok(format!(
            "{n} servo(s) answered{}",
            if garbled > 0 {
                format!(", {garbled} reply(ies) garbled")
            } else {
                String::new()
            }
        ))
    }

    fn record(&mut self, io: &ArmIo<'_, '_>, file: &str) -> Result<String, String> {
        if let Some(t) = &self.taking {
            return Err(format!("already recording to {}", t.file));
        }
        let arm = io.mover().arm();
        let mut names: Vec<String> = arm.servos().iter().map(|s| s.dof_name.clone()).collect();
        names.extend(arm.gripper().map(|g| g.name.clone()));
        let t = Taking::start(&self.folder, file, names)?;
        self.taking = Some(t);
        Ok(format!("recording to {file}"))
    }

    fn end_recording(&mut self) {
        if let Some(t) = self.taking.take() {
            let ended = t.finish();
            self.notice = Some(ended.unwrap_or_else(|e| format!("the recording failed: {e}")));
        }
    }

    /// Starts replaying `file` (from the recordings folder) at `speed`,
    /// easing in from where the arm was sent last.
    fn start_replay(
        &mut self,
        io: &ArmIo<'_, '_>,
        file: &str,
        speed: Option<f64>,
    ) -> Result<String, String> {
        let r = Replaying::start(
            self.config,
            &self.folder,
            file,
            speed.unwrap_or(1.0),
            io.sent(),
        )?;
        self.replaying = Some(r);
        Ok(format!("replaying {file}: easing in to its first frame"))
    }

    /// The replay's step due this cycle, if one plays: its frame is the
    /// cycle's goal.
    fn replay_step(&mut self, io: &mut ArmIo<'_, '_>) {
        let Some(r) = self.replaying.as_mut() else {
            return;
        };
        if io.has_sent() {
            // An order moved the arm this cycle: the frame waits for the next.
            return;
        }
        let sent = match r.player.step(Instant::now()) {
            Step::WaitUntil(_) => return,
            Step::Done { frames } => {
                self.notice = Some(format!(
                    "replayed {} ({frames} frames); the arm holds the last pose",
                    r.file
                ));
                self.replaying = None;
                return;
            }
            Step::Send {
                pose, gripper_rad, ..
            } => match io.send(pose) {
                Ok(_) => match gripper_rad {
                    Some(g) => r
                        .gripper
                        .follow(io.mover_mut(), g)
                        .map_err(|e| e.to_string()),
                    None => Ok(()),
                },
                Err(not) => Err(self.not_sent(io, not)),
            },
        };
        if let Err(e) = sent {
            self.notice = Some(format!("the replay stopped: {e}"));
            self.replaying = None;
            let _ = io.mover_mut().stop();
        }
    }

    fn jog(&mut self, io: &mut ArmIo<'_, '_>, dof: &str, deg: f64) -> Result<String, String> {
        let mut pose = io.sent().clone();
        pose.set_named(&self.config.skeleton, dof, deg.to_radians())
            .map_err(|e| format!("{e}; nothing was sent"))?;
        self.send_pose(io, &pose)
            .map(|clamped| format!("{dof} to {deg:.1}°{clamped}"))
    }

    /// Sends a pose through the safe path; says a clamp.
    fn send_pose(&mut self, io: &mut ArmIo<'_, '_>, pose: &JointAngles) -> Result<String, String> {
        match io.send(pose) {
            Ok(clamped) => {
                self.clamps = clamped;
                Ok(if clamped > 0 {
                    format!(" ({clamped} goal(s) clamped to a limit)")
                } else {
                    String::new()
                })
            }
            Err(not) => Err(self.not_sent(io, not)),
        }
    }

    /// Why a goal was not sent, for the page; a servo's failure (the arm
    /// stopped) is shown as the fault too.
    fn not_sent(&mut self, io: &ArmIo<'_, '_>, not: NotSent) -> String {
        match not {
            NotSent::Goal(e) => e.to_string(),
            NotSent::AlreadySent => {
                "the arm was sent a goal this cycle already; nothing was sent".to_string()
            }
            NotSent::Failed => match io.failure() {
                Some(MoveError::Arm(a)) => {
                    self.fault = Some(a.to_string());
                    a.to_string()
                }
                Some(e) => e.to_string(),
                None => "the servos failed".to_string(),
            },
        }
    }

    fn reach(&mut self, io: &mut ArmIo<'_, '_>, target: [f64; 3]) -> Result<String, String> {
        if !target.iter().all(|v| v.is_finite()) {
            return Err("a target must be three finite numbers; nothing was sent".to_string());
        }
        match io.send_goal(Goal::Reach(DVec3::from_array(target))) {
            Ok(moved) => {
                let reached = moved.solution.reached;
                let error_mm = moved.solution.error_m * 1e3;
                self.target = Some(target);
                Ok(if reached {
                    "moving to the target".to_string()
                } else {
                    format!("out of reach: moving to the closest pose, {error_mm:.1} mm short")
                })
            }
            Err(not) => Err(self.not_sent(io, not)),
        }
    }

    /// The tool moved and turned from where it was sent last, the rest of
    /// its orientation kept as far as the arm's DOFs allow.
    fn nudge(
        &mut self,
        io: &mut ArmIo<'_, '_>,
        delta_m: [f64; 3],
        turn_deg: [f64; 3],
    ) -> Result<String, String> {
        use armctl::ik::{Orientation, PoseGoal};
        use armctl::motion::teleop::OrientationKept;
        if !delta_m.iter().chain(&turn_deg).all(|v| v.is_finite()) {
            return Err("a nudge is finite numbers; nothing was sent".to_string());
        }
        let frames = self.config.skeleton.forward(io.sent());
        let tool = self.config.ik.effector_frame(&frames);
        let position = tool.position_m + DVec3::from_array(delta_m);
        let r = turn_deg.map(f64::to_radians);
        let turn = glam::DQuat::from_euler(glam::EulerRot::ZYX, r[2], r[1], r[0]);
        let pointer = frames.joint(self.config.ik.effector).rotation * self.config.ik.pointer_local;
        let goal = match OrientationKept::of(self.config) {
            Ok(OrientationKept::Full) => Goal::Pose(PoseGoal {
                position,
                orientation: Orientation::Full((turn * tool.rotation).normalize()),
            }),
            Ok(OrientationKept::Axis) => Goal::Pose(PoseGoal {
                position,
                orientation: Orientation::Axis((turn * pointer).normalize()),
            }),
            _ => Goal::Reach(position),
        };
        match io.send_goal(goal) {
            Ok(moved) => {
                self.target = Some(position.to_array());
                let s = &moved.solution;
                Ok(if s.reached {
                    "nudged".to_string()
                } else {
                    let turned = s.orientation_error_rad.map_or(String::new(), |r| {
                        format!(", turned {:.2}° off", r.to_degrees())
                    });
                    format!(
                        "nudged to the closest pose: {:.1} mm short{turned}",
                        s.error_m * 1e3
                    )
                })
            }
            Err(not) => Err(self.not_sent(io, not)),
        }
    }

    fn preview(&mut self, io: &mut ArmIo<'_, '_>, page: PageId, target: [f64; 3]) {
        if !target.iter().all(|v| v.is_finite()) {
            self.tell(page, Said::refused("a target must be three finite numbers"));
            return;
        }
        match io.solve(Goal::Reach(DVec3::from_array(target))) {
            Ok(solution) => {
                let preview = Preview {
                    kind: "preview",
                    target,
                    reached: solution.reached,
                    error_mm: solution.error_m * 1e3,
                    points: points(self.config, &solution.angles).0,
                };
                self.hub
                    .tell(page, serde_json::to_string(&preview).unwrap_or_default());
            }
            Err(e) => self.tell(page, Said::refused(format!("{e}"))),
        }
    }

    fn torque(&mut self, io: &mut ArmIo<'_, '_>, id: u8, on: bool) -> Result<String, String> {
        if !servo_ids(io).contains(&id) {
            return Err(format!("this arm has no servo {id}; nothing was sent"));
        }
        // On: held where it stands, and the next solve starts there.
        io.mover_mut()
            .set_torque(on, Some(&[id]))
            .map_err(|e| e.to_string())?;
        Ok(format!(
            "servo {id}: torque {}",
            if on { "on" } else { "off" }
        ))
    }

    fn clear_fault(&mut self, io: &mut ArmIo<'_, '_>, id: u8) -> Result<String, String> {
        if !servo_ids(io).contains(&id) {
            return Err(format!("this arm has no servo {id}; nothing was sent"));
        }
        io.mover_mut()
            .clear_faults(Some(&[id]))
            .map_err(|e| e.to_string())?;
        // A cleared servo is limp: armctl knows it so (its torque button
        // holds it again where it stands).
        io.mover_mut()
            .set_torque(false, Some(&[id]))
            .map_err(|e| e.to_string())?;
        let how = match io.mover().arm().table().fault_clearing {
            armctl::servo::FaultClearing::Reboot => "rebooted",
            armctl::servo::FaultClearing::TorqueReenable => "cleared (torque on again, then off)",
        };
        if let Some(left) = io.mover().arm().faults().iter().find(|f| f.id == id) {
            return Err(format!(
                "{left}: still there after it was {how}; its cause stays (let it cool, check the supply), or switch its power off and on"
            ));
        }
        if io.mover().arm().faults().is_empty() {
            self.fault = None;
        }
        Ok(format!("servo {id} {how} (its torque is off)"))
    }

    fn grip(&mut self, io: &mut ArmIo<'_, '_>, fraction: f64) -> Result<String, String> {
        let Some(g) = &self.config.gripper else {
            return Err("this arm has no gripper; nothing was sent".to_string());
        };
        if !(fraction.is_finite() && (0.0..=1.0).contains(&fraction)) {
            return Err(format!(
                "a gripper opening is 0 (closed) to 1 (open), got {fraction}; nothing was sent"
            ));
        }
        let position = g.closed + fraction * (g.open - g.closed);
        let ticks = g.servo.spec.ticks_for(g.angle_rad(position));
        let id = g.servo.spec.id;
        if !io.mover().arm().holding().last().copied().unwrap_or(false) {
            io.mover_mut()
                .set_torque(true, Some(&[id]))
                .map_err(|e| e.to_string())?;
        }
        if let Err(not) = io.grip(ticks) {
            return Err(self.not_sent(io, not));
        }
        Ok(format!("gripper to {:.0} % open", fraction * 100.0))
    }
}

/// The ids of the arm's servos and its gripper.
fn servo_ids(io: &ArmIo<'_, '_>) -> Vec<u8> {
    let arm = io.mover().arm();
    let mut ids: Vec<u8> = arm.servos().iter().map(|s| s.spec.id).collect();
    ids.extend(arm.gripper().map(|g| g.spec.id));
    ids
}
