//! `armctl reach`, `point` and `pose`: solve, clamp, send, and optionally
//! follow the motion to the end.

use super::connect::{self, Target};
use super::exit::{self, BadInput, Outcome};
use super::report::{self, ByName, GoalOut, LineError, PoseOut, ReachOut, WaitOut};
use super::table::{Align, Table};
use super::{input, parse, signals};
use armctl::config::ArmConfig;
use armctl::ik::{Goal, Orientation, Solution};
use armctl::safe::Mover;
use armctl::servo::{Arm, FamilyBus, WaitOutcome, HEALTH_CHECK_PERIOD};
use armctl::skeleton::JointAngles;
use armctl::units::{m_to_mm, rad_to_deg};
use glam::DVec3;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// What `reach` and `point` both take.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct TargetArgs {
    /// The target `X Y Z`, metres in the base frame, or `-` to follow a
    /// stream of `x y z` lines on stdin.
    #[arg(value_name = "X Y Z|-", num_args = 1..=3, allow_negative_numbers = true, required = true)]
    target: Vec<String>,

    /// Follow the motion until the servos arrive, then report the error
    /// measured from the positions they read back.
    #[arg(long)]
    wait: bool,

    /// With --wait: give up after this many seconds (default 10).
    #[arg(long, value_name = "S")]
    timeout: Option<f64>,

    /// Tolerance, millimetres.
    #[arg(long, value_name = "T")]
    tolerance_mm: Option<f64>,

    /// Also draw the present pose and the goal pose to this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<std::path::PathBuf>,
}

/// `point`'s arguments: a target to aim at, nothing about the tool's
/// orientation or a straight line.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct PointArgs {
    #[command(flatten)]
    target: TargetArgs,
}

#[derive(Debug, Clone, clap::Args)]
pub(crate) struct ReachArgs {
    #[command(flatten)]
    target: TargetArgs,

    /// The orientation of a pose goal.
    #[command(flatten)]
    pose: super::orientation::OrientationArgs,

    /// Move the tool point on the straight line from where it is to the
    /// target (its orientation by slerp), as goals at 100 Hz, the whole path
    /// solved before anything moves; ends when the servos have arrived.
    #[arg(long)]
    linear: bool,

    /// With --linear: the speed along the line, m/s (default 0.05).
    #[arg(
        long,
        value_name = "M/S",
        requires = "linear",
        conflicts_with = "duration"
    )]
    speed: Option<f64>,

    /// With --linear: how long the move takes, seconds.
    #[arg(long, value_name = "S", requires = "linear")]
    duration: Option<f64>,
}

impl ReachArgs {
    /// `point`'s arguments as `reach`'s: no orientation, no line.
    pub(crate) fn aiming(point: &PointArgs) -> ReachArgs {
        ReachArgs {
            target: point.target.clone(),
            pose: super::orientation::OrientationArgs::none(),
            linear: false,
            speed: None,
            duration: None,
        }
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct PoseArgs {
    /// `NAME=DEG` for each DOF to move (the others stay where they are).
    #[arg(value_name = "NAME=DEG", allow_negative_numbers = true)]
    angles: Vec<String>,

    /// Go to the home pose.
    #[arg(long, conflicts_with = "angles")]
    home: bool,

    /// Follow the motion until the servos arrive.
    #[arg(long)]
    wait: bool,

    /// With --wait: give up after this many seconds (default 10).
    #[arg(long, value_name = "S")]
    timeout: Option<f64>,

    /// Also draw the present pose and the goal pose to this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<std::path::PathBuf>,
}

/// The longest `--timeout` taken: a day. Longer is a typo, not a wait.
const MAX_TIMEOUT_S: f64 = 86_400.0;

/// How often a stream looks at the signal flag while it waits for a line.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// How long `reach` and `pose` follow a move with `--wait` unless told.
const DEFAULT_TIMEOUT_S: f64 = 10.0;

/// `--timeout` (`default_s` when not given), checked before anything is
/// sent: a number of seconds, and only with `--wait`, the one thing that
/// waits (given without it, it would be ignored, and the person expects a
/// wait that does not happen).
pub(crate) fn timeout_of(
    seconds: Option<f64>,
    wait: bool,
    default_s: f64,
) -> Result<Duration, BadInput> {
    let Some(seconds) = seconds else {
        return Ok(Duration::from_secs_f64(default_s));
    };
    if !wait {
        return Err(BadInput(
            "--timeout is how long --wait follows the move, and nothing waits without --wait: add --wait or leave --timeout out; nothing was sent"
                .into(),
        ));
    }
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIMEOUT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(BadInput(format!(
            "--timeout must be a number of seconds above 0 and at most {MAX_TIMEOUT_S} (a day), got {seconds}; nothing was sent"
        )))
    }
}

/// `--svg FILE`, checked before anything is sent.
fn check_svg_path(path: Option<&std::path::Path>) -> Result<(), BadInput> {
    match path {
        Some(p) => armctl::files::check_writable(p).map_err(|e| {
            BadInput(format!(
                "--svg {}: cannot write there: {e}; nothing was sent",
                p.display()
            ))
        }),
        None => Ok(()),
    }
}

/// After a signal: a controlled stop, exit 6.
fn interrupted<B: armctl::servo::ServoBus>(arm: &mut Arm<B>) -> anyhow::Result<ExitCode> {
    arm.stop()?;
    Ok(stopped_by_signal(arm))
}

/// What the arm's last stop did, for a message: "the arm decelerated to
/// rest in 96 ms at 923 °/s² (…)".
pub(crate) fn stop_text<B: armctl::servo::ServoBus>(arm: &Arm<B>) -> String {
    arm.last_stop()
        .map_or_else(|| "the arm was stopped".to_string(), ToString::to_string)
}

/// Says that a signal stopped the arm (already stopped); exit 6.
fn stopped_by_signal<B: armctl::servo::ServoBus>(arm: &Arm<B>) -> ExitCode {
    eprintln!(
        "error: interrupted by {}; {}",
        signals::name(),
        stop_text(arm)
    );
    exit::Exit::Interrupted.into()
}

fn print_goals(out: &mut dyn Write, goals: &ByName<GoalOut>) -> std::io::Result<()> {
    let mut t = Table::new(&[
        ("DOF", Align::Left),
        ("goal°", Align::Right),
        ("servo", Align::Right),
        ("ticks", Align::Right),
        ("", Align::Left),
    ]);
    for (dof, g) in &goals.0 {
        t.row(vec![
            dof.clone(),
            format!("{:.3}", g.goal_deg),
            g.servo.to_string(),
            g.goal_ticks.to_string(),
            if g.clamped {
                "clamped".to_string()
            } else {
                String::new()
            },
        ]);
    }
    write!(out, "{}", t.render())
}

/// The line of `reach --linear --json`.
#[derive(serde::Serialize)]
struct LinearOut {
    target: [f64; 3],
    goal: &'static str,
    /// Where the tool point started.
    from: [f64; 3],
    frames: usize,
    duration_s: f64,
    /// The farthest a goal's tool point lay from the line.
    largest_deviation_mm: f64,
    /// The last goal's tool point from the target.
    error_mm: f64,
    /// `arrived` (every goal sent and the servos at the last), `timed out`
    /// (they had not arrived within --timeout: stopped), or `interrupted`
    /// (a signal brought the arm to a controlled stop).
    outcome: &'static str,
    /// Goals sent (all of `frames` unless interrupted).
    frames_sent: usize,
    /// Where the tool point is by the positions read back at the end.
    measured_effector: [f64; 3],
    /// That point from the target.
    measured_error_mm: f64,
    /// How far along the line the tool point came, by the positions read
    /// back: 0 where it started, 1 at the target.
    progress: f64,
    /// The last goals sent.
    servos: ByName<GoalOut>,
}

/// The line of a refused `reach --linear --json`.
#[derive(serde::Serialize)]
struct LinearRefused {
    target: [f64; 3],
    refused_at: [f64; 3],
    fraction: f64,
    why: String,
}

/// After `--wait`: where the effector is by the positions read back.
struct Measured {
    outcome: WaitOutcome,
    effector: DVec3,
    error_m: f64,
    /// What whole ticks alone can account for, see [`resolution_m`].
    resolution_m: f64,
}

impl Measured {
    /// Whether the servos arrived with the effector within the tolerance,
    /// give or take what whole ticks account for.
    fn reached(&self, tolerance_m: f64) -> bool {
        self.outcome == WaitOutcome::Arrived && self.error_m <= tolerance_m + self.resolution_m
    }
}

fn follow(
    arm: &mut Arm<FamilyBus>,
    config: &ArmConfig,
    goal: &Goal,
    timeout: Duration,
    stop: &AtomicBool,
) -> anyhow::Result<Measured> {
    let outcome = arm.wait(timeout, stop)?;
    measure(arm, config, goal, outcome)
}

/// Where the effector is by the positions read back, after `outcome`.
fn measure(
    arm: &mut Arm<FamilyBus>,
    config: &ArmConfig,
    goal: &Goal,
    outcome: WaitOutcome,
) -> anyhow::Result<Measured> {
    let pose = arm.read_pose(&config.skeleton.home_pose())?;
    let frames = config.skeleton.forward(&pose);
    let effector = config.ik.effector_m(&frames);
    let pointer = frames.joint(config.ik.effector).rotation * config.ik.pointer_local;
    let error_m = goal.error_m(effector, pointer);
    Ok(Measured {
        outcome,
        effector,
        error_m,
        resolution_m: resolution_m(config, &pose, effector),
    })
}

/// How far the effector can be from where the solver put it only because
/// every servo sits on a whole tick: half a tick on each servo-driven DOF,
/// times that DOF's joint's distance to the effector, summed (a bound).
fn resolution_m(config: &ArmConfig, pose: &JointAngles, effector: DVec3) -> f64 {
    let frames = config.skeleton.forward(pose);
    config
        .actuators
        .iter()
        .map(|a| {
            let joint = config.skeleton.dof(a.dof).joint;
            let half_tick_rad = a.servo.table().rad_per_tick() / 2.0;
            half_tick_rad * (effector - frames.joint(joint).position_m).length()
        })
        .sum()
}

fn outcome_name(outcome: WaitOutcome) -> &'static str {
    match outcome {
        WaitOutcome::Arrived => "arrived",
        WaitOutcome::TimedOut => "timed out",
        WaitOutcome::Interrupted => "interrupted",
    }
}

fn wait_out(m: &Measured) -> WaitOut {
    WaitOut {
        outcome: outcome_name(m.outcome),
        measured_effector: m.effector.to_array(),
        measured_error_mm: m_to_mm(m.error_m),
        resolution_mm: m_to_mm(m.resolution_m),
    }
}

/// `--linear` with `--speed`/`--duration`, checked before the bus opens.
fn linear_timing(
    args: &ReachArgs,
    stream: bool,
) -> Result<Option<super::linear::Timing>, BadInput> {
    use super::linear::{Timing, DEFAULT_SPEED_M_S};
    if !args.linear {
        return Ok(None);
    }
    if stream {
        return Err(BadInput(
            "--linear is for one `reach` target, not a stream; nothing was sent".into(),
        ));
    }
    let check = |what: &str, v: f64, max: f64| {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(BadInput(format!(
                "{what} must be above 0 and at most {max}, got {v}; nothing was sent"
            )))
        }
    };
    Ok(Some(match (args.speed, args.duration) {
        (_, Some(d)) => Timing::Duration(check("--duration", d, 3600.0)?),
        (Some(v), None) => Timing::Speed(check("--speed", v, 2.0)?),
        (None, None) => Timing::Speed(DEFAULT_SPEED_M_S),
    }))
}

/// `reach` (or `point` when `aim`).
pub(crate) fn run_reach(
    config: &ArmConfig,
    target: &Target,
    args: &ReachArgs,
    aim: bool,
    json_out: bool,
    out: &mut dyn Write,
) -> anyhow::Result<ExitCode> {
    // Every argument is checked before the bus is opened.
    let tolerance_m = match args.target.tolerance_mm {
        None => config.ik.tolerance_m,
        Some(t) if t.is_finite() && t > 0.0 && t <= armctl::config::MAX_TOLERANCE_MM => {
            armctl::units::mm_to_m(t)
        }
        Some(t) => {
            return Err(BadInput(format!(
                "--tolerance-mm must be above 0 and at most {} mm, got {t}; nothing was sent",
                armctl::config::MAX_TOLERANCE_MM
            ))
            .into())
        }
    };
    let stream = args.target.target.len() == 1 && args.target.target[0] == "-";
    if stream && (args.target.wait || args.target.svg.is_some()) {
        return Err(BadInput(
            "--wait and --svg are for one target; a stream (`-`) sends each target as its line comes and watches the servos between lines; nothing was sent"
                .into(),
        )
        .into());
    }
    let single = if stream {
        None
    } else {
        let t = parse::target(&args.target.target.join(" ")).map_err(BadInput)?;
        armctl::safe::check_distance(config, t, aim).map_err(super::keepout::refused)?;
        Some(t)
    };
    let orientation = args
        .pose
        .orientation()
        .map_err(|e| BadInput(format!("{e}; nothing was sent")))?;
    let tolerance_rad = args
        .pose
        .tolerance_rad()
        .map_err(|e| BadInput(format!("{e}; nothing was sent")))?;
    let timing = linear_timing(args, stream)?;
    // A straight-line move always follows the arm until it has arrived.
    let waits = args.target.wait || timing.is_some();
    let timeout = timeout_of(args.target.timeout, waits, DEFAULT_TIMEOUT_S)?;
    check_svg_path(args.target.svg.as_deref())?;
    let stop = signals::catch()?;
    let (_sim, arm) = connect::arm(config, target)?;
    // Torque on where the arm stands; the first solve starts there.
    let mover = Mover::new(config, arm)
        .map_err(super::keepout::move_error)?
        .with_tolerance_m(tolerance_m)
        .with_orientation_tolerance_rad(tolerance_rad);
    let mut reacher = Reacher {
        config,
        mover,
        aim,
        json_out,
        outcome: Outcome::default(),
        orientation,
    };
    match (single, timing) {
        (Some(t), Some(timing)) => reacher.linear(t, timing, timeout, stop, out),
        (Some(t), None) => reacher.one(t, args, timeout, stop, out),
        (None, _) => reacher.stream(out),
    }
}

/// What `reach`/`point` keep from one target to the next: the arm, moved
/// through the library's safe path (`armctl::safe::Mover`: zones checked,
/// the one choice of solver, where it was sent last).
struct Reacher<'a> {
    config: &'a ArmConfig,
    mover: Mover<'a, FamilyBus>,
    aim: bool,
    json_out: bool,
    outcome: Outcome,
    /// A pose goal's orientation.
    orientation: Option<Orientation>,
}

/// One target solved and sent.
struct Sent {
    goal: Goal,
    solution: Solution,
    micros: f64,
    /// The goals sent, by DOF.
    servos: ByName<GoalOut>,
    /// The goal's kind, as the output names it.
    goal_name: &'static str,
}

impl Reacher<'_> {
    /// Solves for `t` from the present goal and sends the answer in one Sync
    /// Write; a refusal (a servo's recorded fault) stops the arm.
    fn send(&mut self, t: DVec3) -> anyhow::Result<Sent> {
        self.send_with(t, self.orientation)
    }

    /// As [`Reacher::send`], with this target's orientation.
    fn send_with(&mut self, t: DVec3, orientation: Option<Orientation>) -> anyhow::Result<Sent> {
        let goal = super::orientation::goal(t, self.aim, orientation);
        let moved = self
            .mover
            .move_to(goal)
            .map_err(super::keepout::move_error)?;
        let servos = report::goals(self.config, &moved.sent);
        self.outcome.not_reached |= !moved.solution.reached;
        Ok(Sent {
            goal,
            solution: moved.solution,
            micros: moved.solve_us,
            servos,
            goal_name: super::orientation::goal_name(orientation, self.aim),
        })
    }

    /// The result line of one target.
    fn print(
        &self,
        sent: &Sent,
        line: Option<usize>,
        measured: Option<&Measured>,
        out: &mut dyn Write,
    ) -> anyhow::Result<()> {
        let (config, sol, t) = (self.config, &sent.solution, sent.goal.target());
        if self.json_out {
            let line_out = ReachOut {
                target: t.to_array(),
                goal: sent.goal_name,
                reached: sol.reached
                    && measured.is_none_or(|m| m.reached(self.mover.options().tolerance_m)),
                error_mm: m_to_mm(sol.error_m),
                aim_error_deg: sol.aim_error_rad.map(rad_to_deg),
                orientation_error_deg: sol.orientation_error_rad.map(rad_to_deg),
                position_met: sent.goal.orientation().map(|_| sol.position_met),
                passes: sol.passes,
                tmp_root: config.skeleton.joint(sol.tmp_root).name.clone(),
                angles_deg: report::angles_deg(config, sol),
                at_limit: report::at_limit(config, sol),
                micros: sent.micros,
                line,
                servos: sent.servos.clone(),
                wait: measured.map(wait_out),
            };
            report::json_line(out, &line_out)?;
        } else {
            let prefix = line.map_or_else(String::new, |n| format!("line {n}: "));
            writeln!(
                out,
                "{prefix}target {:.4} {:.4} {:.4} m: {} (solved to {:.4} mm, JTmpRoot {}), sent in one sync write",
                t.x,
                t.y,
                t.z,
                if sol.reached { "reached" } else { "NOT reached, leaning toward it" },
                m_to_mm(sol.error_m),
                config.skeleton.joint(sol.tmp_root).name
            )?;
            if line.is_none() {
                print_goals(out, &sent.servos)?;
            }
            if let Some(m) = measured {
                writeln!(
                    out,
                    "after the move ({}): measured error {:.3} mm{}",
                    outcome_name(m.outcome),
                    m_to_mm(m.error_m),
                    if m.outcome == WaitOutcome::TimedOut {
                        "; the arm was brought to a controlled stop"
                    } else {
                        ""
                    }
                )?;
            }
        }
        out.flush()?;
        Ok(())
    }

    /// One target reached along the straight line: the path solved first
    /// (refused with where and why, exit 4, nothing sent), then streamed.
    fn linear(
        &mut self,
        t: DVec3,
        timing: super::linear::Timing,
        timeout: Duration,
        stop: &AtomicBool,
        out: &mut dyn Write,
    ) -> anyhow::Result<ExitCode> {
        use super::linear::{execute, plan, progress, Ended};
        let (planner, current) = self.mover.planning();
        let from_pose = current.clone();
        let planned = plan(planner, self.orientation, &from_pose, t, timing);
        let path = match planned {
            Ok(p) => p,
            Err(r) => {
                eprintln!(
                    "error: the straight line to ({:.4}, {:.4}, {:.4}) cannot be followed: at ({:.4}, {:.4}, {:.4}) m, {:.0} % of the way, {}; nothing was sent",
                    t.x, t.y, t.z, r.at.x, r.at.y, r.at.z, r.fraction * 100.0, r.why
                );
                if self.json_out {
                    report::json_line(
                        out,
                        &LinearRefused {
                            target: t.to_array(),
                            refused_at: r.at.to_array(),
                            fraction: r.fraction,
                            why: r.why,
                        },
                    )?;
                }
                return Ok(exit::Exit::NotReached.into());
            }
        };
        let arm = self.mover.arm_mut();
        let ended = execute(arm, &path, stop)?;
        // The servos trail the goals: the move ends when they have arrived
        // at the last (or were stopped), and says where the tool point is.
        let goal = Goal::Reach(t);
        let (outcome, sent, measured) = match ended {
            Ended::Done => {
                let m = follow(arm, self.config, &goal, timeout, stop)?;
                (m.outcome, path.frames.len(), m)
            }
            Ended::Interrupted { sent } => {
                // Already at rest: where it stopped.
                let m = measure(arm, self.config, &goal, WaitOutcome::Interrupted)?;
                (WaitOutcome::Interrupted, sent, m)
            }
        };
        let last = path
            .frames
            .get(sent.saturating_sub(1))
            .cloned()
            .unwrap_or(from_pose);
        let servos = report::goals(self.config, &arm.last_command());
        let e = self
            .config
            .ik
            .effector_m(&self.config.skeleton.forward(&last));
        let came = progress(measured.effector, path.from, t);
        if self.json_out {
            report::json_line(
                out,
                &LinearOut {
                    target: t.to_array(),
                    goal: self.goal_name(),
                    from: path.from.to_array(),
                    frames: path.frames.len(),
                    duration_s: path.period.as_secs_f64() * path.frames.len() as f64,
                    largest_deviation_mm: m_to_mm(path.largest_deviation_m),
                    error_mm: m_to_mm((e - t).length()),
                    outcome: outcome_name(outcome),
                    frames_sent: sent,
                    measured_effector: measured.effector.to_array(),
                    measured_error_mm: m_to_mm(measured.error_m),
                    progress: came,
                    servos,
                },
            )?;
        } else {
            writeln!(
                out,
                "straight line ({:.4}, {:.4}, {:.4}) → ({:.4}, {:.4}, {:.4}) m: {} goals in {:.2} s, at most {:.3} mm off the line",
                path.from.x,
                path.from.y,
                path.from.z,
                t.x,
                t.y,
                t.z,
                path.frames.len(),
                path.period.as_secs_f64() * path.frames.len() as f64,
                m_to_mm(path.largest_deviation_m)
            )?;
            print_goals(out, &servos)?;
            writeln!(
                out,
                "after the move ({}): {sent} of {} goals sent, the tool point {:.0} % of the way, measured error {:.3} mm",
                outcome_name(outcome),
                path.frames.len(),
                came * 100.0,
                m_to_mm(measured.error_m)
            )?;
        }
        self.mover.set_current(last);
        if outcome == WaitOutcome::Interrupted {
            eprintln!(
                "armctl: the straight-line move was stopped {:.0} % of the way, at ({:.4}, {:.4}, {:.4}) m",
                came * 100.0,
                measured.effector.x,
                measured.effector.y,
                measured.effector.z
            );
        }
        finish_move(
            self.mover.arm_mut(),
            Some(outcome),
            timeout,
            ExitCode::SUCCESS,
        )
        .map(|code| {
            if outcome == WaitOutcome::TimedOut {
                exit::Exit::TimedOut.into()
            } else {
                code
            }
        })
    }

    /// The goal's kind, as the output names it.
    fn goal_name(&self) -> &'static str {
        super::orientation::goal_name(self.orientation, self.aim)
    }

    /// One target from the command line, followed with `--wait`.
    fn one(
        &mut self,
        t: DVec3,
        args: &ReachArgs,
        timeout: Duration,
        stop: &AtomicBool,
        out: &mut dyn Write,
    ) -> anyhow::Result<ExitCode> {
        let start = self.mover.current().clone();
        let sent = self.send(t)?;
        if let Some(path) = &args.target.svg {
            let title = format!(
                "{}: {} ({:.3}, {:.3}, {:.3}) m, from the present pose",
                self.config.name,
                if self.aim { "point at" } else { "reach" },
                t.x,
                t.y,
                t.z
            );
            super::render::write_svg(
                self.config,
                path,
                Some(&start),
                &sent.solution.pose,
                Some(t),
                title,
            )?;
        }
        let measured = if args.target.wait {
            Some(follow(
                self.mover.arm_mut(),
                self.config,
                &sent.goal,
                timeout,
                stop,
            )?)
        } else {
            None
        };
        self.print(&sent, None, measured.as_ref(), out)?;
        self.outcome.timed_out =
            measured.as_ref().map(|m| m.outcome) == Some(WaitOutcome::TimedOut);
        finish_move(
            self.mover.arm_mut(),
            measured.map(|m| m.outcome),
            timeout,
            self.outcome.code(),
        )
    }

    /// Targets from stdin, one Sync Write each; the servos' health is read
    /// every [`HEALTH_CHECK_PERIOD`] whether lines come or not, and a signal
    /// is acted on within [`SIGNAL_POLL`], even while no line comes.
    fn stream(&mut self, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
        let lines = input::stdin_lines();
        let mut checked = Instant::now();
        loop {
            if signals::raised() {
                return interrupted(self.mover.arm_mut());
            }
            if checked.elapsed() >= HEALTH_CHECK_PERIOD {
                checked = Instant::now();
                let arm = self.mover.arm_mut();
                if let Err(e) = arm.check_health() {
                    return Err(arm.halt_for(e).into());
                }
            }
            let until_check = HEALTH_CHECK_PERIOD.saturating_sub(checked.elapsed());
            let line = match lines.recv_timeout(until_check.min(SIGNAL_POLL)) {
                Ok(Some(line)) => line,
                Ok(None) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
            };
            if line.is_blank_or_comment() {
                continue;
            }
            let n = line.number;
            let goal = line
                .text
                .and_then(|text| super::orientation::goal_line(&text))
                .and_then(|g| {
                    if self.aim && g.orientation.is_some() {
                        Err("point aims at a target; an orientation is for `reach`".to_string())
                    } else {
                        Ok(g)
                    }
                });
            match goal {
                Ok(g) => {
                    let orientation = g.orientation.or(self.orientation);
                    let sent = match self.send_with(g.position, orientation) {
                        Ok(s) => s,
                        // A target in a keep-out zone, or no answer
                        // outside them: nothing sent for this line.
                        Err(e) if super::keepout::is_line_error(&e) => {
                            if super::keepout::report_line(&e, n, self.json_out, out)? {
                                self.outcome.bad_input = true;
                            } else {
                                self.outcome.not_reached = true;
                            }
                            continue;
                        }
                        Err(e) => return Err(e),
                    };
                    self.print(&sent, Some(n), None, out)?;
                }
                Err(e) => {
                    self.outcome.bad_input = true;
                    eprintln!("error: line {n}: {e}; nothing sent");
                    if self.json_out {
                        report::json_line(out, &LineError { line: n, error: &e })?;
                    }
                }
            }
        }
        // One last look at the servos before the stream says all went well.
        let arm = self.mover.arm_mut();
        if let Err(e) = arm.check_health() {
            return Err(arm.halt_for(e).into());
        }
        Ok(self.outcome.code())
    }
}

/// `pose`.
pub(crate) fn run_pose(
    config: &ArmConfig,
    target: &Target,
    args: &PoseArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> anyhow::Result<ExitCode> {
    if !args.home && args.angles.is_empty() {
        return Err(BadInput("name DOFs to move (NAME=DEG ...) or give --home".into()).into());
    }
    let timeout = timeout_of(args.timeout, args.wait, DEFAULT_TIMEOUT_S)?;
    check_svg_path(args.svg.as_deref())?;
    // The angles are checked against the names and limits before the bus
    // is opened.
    let mut named = config.skeleton.home_pose();
    for a in &args.angles {
        parse::assignment(&config.skeleton, &mut named, a)
            .map_err(|e| BadInput(format!("{e}; nothing sent")))?;
    }
    let stop = signals::catch()?;
    let (_sim, mut arm) = connect::arm(config, target)?;
    let mut pose = if args.home {
        config.skeleton.home_pose()
    } else {
        arm.read_pose(&config.skeleton.home_pose())?
    };
    for a in &args.angles {
        parse::assignment(&config.skeleton, &mut pose, a)
            .map_err(|e| BadInput(format!("{e}; nothing sent")))?;
    }
    // Refused before torque goes on; the move checks it again.
    armctl::safe::check_pose(config, &pose).map_err(super::keepout::refused)?;
    let mut mover = Mover::new(config, arm).map_err(super::keepout::move_error)?;
    let present = mover.current().clone();
    let servos = match mover.move_pose(&pose) {
        Ok(r) => report::goals(config, &r),
        Err(e) => return Err(super::keepout::move_error(e)),
    };
    let arm = mover.arm_mut();
    if let Some(path) = &args.svg {
        super::render::write_svg(
            config,
            path,
            Some(&present),
            &pose,
            None,
            format!("{}: pose, from the present pose", config.name),
        )?;
    }
    let measured = if args.wait {
        Some(arm.wait(timeout, stop)?)
    } else {
        None
    };
    if json_out {
        let pose_out = PoseOut {
            outcome: measured.map(|m| format!("{m:?}").to_lowercase()),
            servos,
        };
        report::json_line(out, &pose_out)?;
    } else {
        print_goals(out, &servos)?;
        if let Some(m) = measured {
            writeln!(out, "after the move: {m:?}")?;
        }
    }
    let code = if measured == Some(WaitOutcome::TimedOut) {
        exit::Exit::TimedOut.into()
    } else {
        ExitCode::SUCCESS
    };
    finish_move(arm, measured, timeout, code)
}

/// The end of a single move: says how a wait ended, and stops the arm for
/// a signal that came after the goal was sent. `code` is the exit code
/// when neither a signal nor the wait says otherwise.
fn finish_move<B: armctl::servo::ServoBus>(
    arm: &mut Arm<B>,
    waited: Option<WaitOutcome>,
    timeout: Duration,
    code: ExitCode,
) -> anyhow::Result<ExitCode> {
    match waited {
        Some(WaitOutcome::Interrupted) => Ok(stopped_by_signal(arm)),
        Some(WaitOutcome::TimedOut) => {
            eprintln!(
                "error: the servos had not arrived after {} s; {}",
                timeout.as_secs_f64(),
                stop_text(arm)
            );
            Ok(code)
        }
        _ if signals::raised() => interrupted(arm),
        _ => Ok(code),
    }
}
