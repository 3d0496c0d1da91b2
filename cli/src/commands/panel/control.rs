//! The panel's control loop, on the library's control cycle: each cycle
//! one (fast) sync read of the servos' motion, temperature and supply,
//! then the orders that came in (every move through the safe path: limits,
//! keep-out, clamps; one goal a cycle, a second order that moves waits for
//! the next), the replay's frame, and the state every page shares; the
//! health check on its schedule. A servo's fault stops the arm and is
//! shown with the servo named; the loop goes on so it can be cleared.

use super::calibrating::{Calibrating, Shown};
use super::hub::{FromPage, Hub, PageId};
use super::protocol::{self, Files, Order, Preview, Said, ServoState, State, Tool};
use super::takes::{Replaying, Taking};
use armctl::config::ArmConfig;
use armctl::ik::Goal;
use armctl::motion::replay::Step;
use armctl::motion::{Cycle, Ended, Flow, Io, MoveError, Mover, NotSent};
use armctl::servo::{FamilyBus, MotionReading, Vitals};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Receiver;
use std::time::Instant;

/// One cycle's view of the arm.
type ArmIo<'i, 'c> = Io<'i, 'c, FamilyBus>;

/// Below this speed (every servo) the arm is at rest, degrees per second.
const AT_REST_DEG_S: f64 = 0.5;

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
    ) -> crate::exit::CliResult<()> {
        let mut cycle = Cycle::paced(rate_hz)
            .reading_vitals()
            .riding_out_servo_faults();
        let ended = cycle.run_until(mover, stop, |io| self.cycle(io, orders));
        self.end_recording();
        match ended {
            Ok(Ended::Stopped) => Ok(()),
            Ok(Ended::Finished) => Ok(mover.stop().map(|_| ())?),
            Err(e) => Err(crate::refusals::move_error(e.error)),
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
                // The calibration steps read a limp arm (no goal is sent):
                // the servo layer's reads, below the mover.
                if let Err(e) = Calibrating::track(trackers, io.mover_mut().arm_mut()) {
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
        let busy = if self.replaying.is_some() {
            Some("a replay is playing: STOP it first; nothing was sent")
        } else if self.recalibrated {
            Some(
                "the calibration was written: restart the panel to drive with it; nothing was sent",
            )
        } else if self.calibrating.is_some() {
            Some("calibrating: write or cancel the calibration first; nothing was sent")
        } else {
            None
        };
        if let Some(why) = busy.filter(|_| moves) {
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
            Order::Replay { file, speed } => {
                match Replaying::start(
                    self.config,
                    &self.folder,
                    &file,
                    speed.unwrap_or(1.0),
                    io.sent(),
                ) {
                    Ok(r) => {
                        self.replaying = Some(r);
                        Ok(format!("replaying {file}: easing in to its first frame"))
                    }
                    Err(e) => Err(e),
                }
            }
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

    /// A calibration step; see [`Calibrating`].
    fn calibrate(
        &mut self,
        io: &mut ArmIo<'_, '_>,
        page: PageId,
        order: &Order,
    ) -> Result<String, String> {
        let step = self.calibrating.take();
        let (next, said) = match (order, step) {
            (Order::CalibrateCancel, _) => (
                None,
                Ok("the calibration is as it was (a limp arm stays limp: each servo's torque button holds it)".to_string()),
            ),
            (Order::CalibrateLimp, _) => {
                self.replaying = None;
                match io.mover_mut().release() {
                    Ok(()) => (
                        Some(Calibrating::Limp),
                        Ok("torque is off: the arm is limp. For the zero, put it in its home pose; for the range, sweep each joint through its whole travel".to_string()),
                    ),
                    Err(e) => (None, Err(e.to_string())),
                }
            }
            (_, None) => (
                None,
                Err("calibration starts with the arm limp (Go limp); nothing was done".to_string()),
            ),
            (Order::CalibrateZero | Order::CalibrateRange, Some(Calibrating::Sweeping(t))) => (
                Some(Calibrating::Sweeping(t)),
                Err("a range sweep is under way: Done first".to_string()),
            ),
            (Order::CalibrateZero, Some(_)) => match Calibrating::zero(self.config, self.base(), io.mover_mut().arm_mut()) {
                Ok(m) => {
                    self.show(page, "zero", &m);
                    (
                        Some(Calibrating::Measured(m)),
                        Ok("the zero read: check it, then Write".to_string()),
                    )
                }
                Err(e) => (Some(Calibrating::Limp), Err(e)),
            },
            (Order::CalibrateRange, Some(_)) => match Calibrating::sweep(io.mover_mut().arm_mut()) {
                Ok(c) => (
                    Some(c),
                    Ok("sweeping: move each joint through its whole travel, then Done".to_string()),
                ),
                Err(e) => (Some(Calibrating::Limp), Err(e)),
            },
            (Order::CalibrateRangeDone, Some(Calibrating::Sweeping(mut t))) => {
                match Calibrating::ranges(self.config, self.base(), &mut t, io.mover_mut().arm_mut()) {
                    Ok(m) => {
                        self.show(page, "range", &m);
                        (
                            Some(Calibrating::Measured(m)),
                            Ok("the ranges measured: check them, then Write".to_string()),
                        )
                    }
                    Err(e) => (Some(Calibrating::Sweeping(t)), Err(e)),
                }
            }
            (Order::CalibrateWrite, Some(Calibrating::Measured(m))) => {
                let path = m.calibration.path.clone();
                let had = path.exists();
                match m.calibration.save() {
                    Ok(()) => {
                        self.recalibrated = true;
                        self.written = Some(m.calibration.clone());
                        let kept = if had {
                            format!(
                                " (the previous one kept as {})",
                                armctl::calibration::backup_path(&path).display()
                            )
                        } else {
                            String::new()
                        };
                        (
                            Some(Calibrating::Limp),
                            Ok(format!(
                                "written to {}{kept}; restart the panel to drive with it",
                                path.display()
                            )),
                        )
                    }
                    Err(e) => (
                        Some(Calibrating::Measured(m)),
                        Err(format!("{}: {e}", path.display())),
                    ),
                }
            }
            (_, Some(other)) => (
                Some(other),
                Err("not at this step of the calibration; nothing was done".to_string()),
            ),
        };
        self.calibrating = next;
        said
    }

    /// A broadcast ping at the bus's baud, between two cycles, the arm at
    /// rest: every servo that answers, and which the config drives.
    fn scan(&mut self, io: &mut ArmIo<'_, '_>, page: PageId) -> Result<String, String> {
        if self.moving || self.replaying.is_some() {
            return Err("the arm is moving: scan it at rest".to_string());
        }
        let arm = io.mover_mut().arm_mut();
        let heard = armctl::servo::scan::broadcast(arm.bus_mut(), 3).map_err(|e| e.to_string())?;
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

    /// The check: `dof` turned 5° (away from a limit), and which way the
    /// tool should go, in words.
    fn check(&mut self, io: &mut ArmIo<'_, '_>, dof: &str) -> Result<String, String> {
        if self.recalibrated {
            return Err(
                "the calibration was written: restart the panel, then check it".to_string(),
            );
        }
        if self.calibrating.is_some() {
            return Err(
                "the check moves the arm: Cancel the calibration and switch torque on first"
                    .to_string(),
            );
        }
        let s = servo_of(io, dof, "nothing was sent")?;
        let start = io.sent().clone();
        let here = start.get(s.dof);
        let step = 5f64.to_radians();
        let delta = if here + step <= s.joint_limits.max_rad {
            step
        } else {
            -step
        };
        let way = self.config.hand_moves(&start, s.dof, delta);
        let mut pose = start;
        pose.set(s.dof, here + delta);
        self.send_pose(io, &pose)?;
        Ok(format!(
            "{dof}: turned {:+.0}°: {way} on the drawing. If the real arm went the other way, press It went the other way",
            delta.to_degrees()
        ))
    }

    /// `dof` went the other way: its direction reversed, keeping its ticks
    /// at home; shown before it is written.
    fn reverse(&mut self, io: &ArmIo<'_, '_>, page: PageId, dof: &str) -> Result<String, String> {
        if self.recalibrated {
            return Err(
                "the calibration was written: restart the panel, then check it".to_string(),
            );
        }
        let s = servo_of(io, dof, "nothing was done")?;
        let mut cal = self.base();
        let home = self.config.skeleton.dof(s.dof).home_rad;
        let e = armctl::calibration::reversed(
            s.spec.table(),
            &armctl::calibration::steps::entry_for(&cal, &s),
            home,
        );
        let row = vec![
            s.dof_name.clone(),
            s.spec.id.to_string(),
            format!("{:?}", e.direction).to_lowercase(),
            e.zero_offset_ticks.to_string(),
        ];
        cal.set(e);
        let m = armctl::calibration::steps::Measured {
            calibration: cal,
            columns: vec!["DOF", "servo", "direction", "zero offset"],
            rows: vec![row],
            notes: Vec::new(),
        };
        self.show(page, "check", &m);
        self.calibrating = Some(Calibrating::Measured(m));
        Ok(format!("{dof}'s direction reversed: check it, then Write"))
    }

    /// The calibration a step builds on: the one written last, else the
    /// config's.
    fn base(&self) -> armctl::calibration::Calibration {
        self.written
            .clone()
            .unwrap_or_else(|| self.config.calibration_to_edit())
    }

    /// Shows a step's result to the page before it is written.
    fn show(&self, page: PageId, step: &str, m: &armctl::calibration::steps::Measured) {
        let shown = Shown {
            kind: "calibration",
            step,
            file: m.calibration.path.display().to_string(),
            columns: &m.columns,
            rows: &m.rows,
            notes: &m.notes,
        };
        self.hub
            .tell(page, serde_json::to_string(&shown).unwrap_or_default());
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

    fn servo_states(&self, io: &ArmIo<'_, '_>) -> Vec<ServoState> {
        let arm = io.mover().arm();
        let holding = arm.holding();
        let faults = arm.faults();
        let error_of = |id: u8| {
            faults
                .iter()
                .find(|f| f.id == id)
                .map(|f| f.names.join(", "))
        };
        let mut out = Vec::with_capacity(arm.servos().len() + 1);
        for (i, s) in arm.servos().iter().enumerate() {
            let p = self.motion.position_rad.get(i).copied().unwrap_or(f64::NAN);
            let (lo, hi) = (s.joint_limits.min_rad, s.joint_limits.max_rad);
            out.push(ServoState {
                id: s.spec.id,
                position_deg: p.to_degrees(),
                velocity_deg_s: self
                    .motion
                    .velocity_rad_s
                    .get(i)
                    .copied()
                    .unwrap_or(0.0)
                    .to_degrees(),
                current_ma: self
                    .motion
                    .current_a
                    .get(i)
                    .copied()
                    .flatten()
                    .map(|a| a * 1e3),
                temperature_c: self.vitals.temperature_c.get(i).copied(),
                voltage_v: self.vitals.voltage_v.get(i).copied(),
                torque: holding.get(i).copied().unwrap_or(false),
                error: error_of(s.spec.id),
                at_limit: (p - lo).abs() < 0.5f64.to_radians()
                    || (hi - p).abs() < 0.5f64.to_radians(),
                voltage_low: false,
            });
        }
        if let (Some(g), Some(m)) = (arm.gripper(), self.motion.gripper) {
            let i = arm.servos().len();
            out.push(ServoState {
                id: g.spec.id,
                position_deg: m.position_rad.to_degrees(),
                velocity_deg_s: m.velocity_rad_s.to_degrees(),
                current_ma: m.current_a.map(|a| a * 1e3),
                temperature_c: self.vitals.temperature_c.get(i).copied(),
                voltage_v: self.vitals.voltage_v.get(i).copied(),
                torque: holding.get(i).copied().unwrap_or(false),
                error: error_of(g.spec.id),
                ..ServoState::default()
            });
        }
        out
    }

    fn publish(&mut self, io: &ArmIo<'_, '_>) {
        let arm = io.mover().arm();
        let mut pose = io.sent().clone();
        for (s, p) in arm.servos().iter().zip(&self.motion.position_rad) {
            pose.set(s.dof, *p);
        }
        let servos = self.servo_states(io);
        self.moving = servos
            .iter()
            .any(|s| s.velocity_deg_s.abs() > AT_REST_DEG_S);
        let mut angles = serde_json::Map::new();
        for s in arm.servos() {
            angles.insert(s.dof_name.clone(), pose.get(s.dof).to_degrees().into());
        }
        let (points, tool) = points(self.config, &pose);
        let state = State {
            kind: "state",
            t_s: self.started.elapsed().as_secs_f64(),
            servos,
            angles_deg: angles,
            points,
            tool,
            target: self.target,
            clamps: self.clamps,
            moving: self.moving,
            fault: self.fault.clone(),
            controlled: self.hub.controlled(),
            recording: self.taking.as_ref().map(|t| protocol::Taking {
                file: t.file.clone(),
                frames: t.frames,
                seconds: t.seconds(),
            }),
            replaying: self.replaying.as_ref().map(|r| r.file.clone()),
            notice: self.notice.clone(),
            calibration: self.calibrating.as_ref().map(|c| match c {
                Calibrating::Limp => protocol::CalibrationState {
                    step: "limp",
                    rows: Vec::new(),
                },
                Calibrating::Sweeping(t) => protocol::CalibrationState {
                    step: "sweeping",
                    rows: Calibrating::sweep_rows(t, arm),
                },
                Calibrating::Measured(_) => protocol::CalibrationState {
                    step: "measured",
                    rows: Vec::new(),
                },
            }),
            recalibrated: self.recalibrated,
        };
        self.hub
            .publish(serde_json::to_string(&state).unwrap_or_default());
    }
}

/// The servo that drives `dof`, or why not (`not_done` said with it).
fn servo_of(
    io: &ArmIo<'_, '_>,
    dof: &str,
    not_done: &str,
) -> Result<armctl::servo::ArmServo, String> {
    io.mover()
        .arm()
        .servos()
        .iter()
        .find(|s| s.dof_name == dof)
        .cloned()
        .ok_or_else(|| format!("this arm has no servo-driven DOF `{dof}`; {not_done}"))
}

/// The ids of the arm's servos and its gripper.
fn servo_ids(io: &ArmIo<'_, '_>) -> Vec<u8> {
    let arm = io.mover().arm();
    let mut ids: Vec<u8> = arm.servos().iter().map(|s| s.spec.id).collect();
    ids.extend(arm.gripper().map(|g| g.spec.id));
    ids
}

/// Every joint's position and the tool's for `pose`, metres; the tool frame.
pub(crate) fn points(config: &ArmConfig, pose: &JointAngles) -> (Vec<[f64; 3]>, Tool) {
    let frames = config.skeleton.forward(pose);
    let mut points: Vec<[f64; 3]> = frames
        .all()
        .iter()
        .map(|f| f.position_m.to_array())
        .collect();
    let tool = config.ik.effector_frame(&frames);
    points.push(tool.position_m.to_array());
    let axes = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| (tool.rotation * a).to_array());
    (
        points,
        Tool {
            position: tool.position_m.to_array(),
            axes,
        },
    )
}
