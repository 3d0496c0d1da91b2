//! `armctl reach`, `point` and `pose`: solve, clamp, send, and optionally
//! follow the motion to the end.

mod linear;

use crate::connect::{self, Target};
use crate::exit::{BadInput, CliError, Outcome};
use crate::report::{self, ByName, GoalOut, ReachOut};
use crate::stream::Lines;
use crate::waiting::{
    check_svg_path, finish_move, outcome_name, print_goals, stopped_by_signal, timeout_of,
    wait_out, DEFAULT_TIMEOUT_S, SIGNAL_POLL,
};
use crate::{input, parse, signals};
use armctl::config::ArmConfig;
use armctl::ik::{Goal, Orientation, Solution};
use armctl::motion::linear::Timing;
use armctl::motion::{Arrival, Cycle, Ended, Flow, Mover, NotSent};
use armctl::servo::{FamilyBus, WaitOutcome};
use armctl::units::m_to_mm;
use glam::DVec3;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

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
    pose: crate::orientation::OrientationArgs,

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
            pose: crate::orientation::OrientationArgs::none(),
            linear: false,
            speed: None,
            duration: None,
        }
    }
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

/// `--linear` with `--speed`/`--duration`, checked before the bus opens.
fn linear_timing(args: &ReachArgs, stream: bool) -> Result<Option<Timing>, BadInput> {
    if !args.linear {
        return Ok(None);
    }
    if stream {
        return Err(BadInput(
            "--linear is for one `reach` target, not a stream; nothing was sent".into(),
        ));
    }
    // The flags' names on the library's words: `--speed`, `--duration`.
    Timing::checked(args.speed, args.duration)
        .map(Some)
        .map_err(|e| BadInput(format!("--{e}; nothing was sent")))
}

/// `reach` (or `point` when `aim`).
pub(crate) fn run_reach(
    config: &ArmConfig,
    target: &Target,
    args: &ReachArgs,
    aim: bool,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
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
        armctl::motion::check_distance(config, t, aim).map_err(crate::refusals::refused)?;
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
        .map_err(crate::refusals::move_error)?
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
        (None, _) => reacher.stream(stop, out),
    }
}

/// What `reach`/`point` keep from one target to the next: the arm, moved
/// through the library's safe path (`armctl::motion::Mover`: zones checked,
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
    fn send(&mut self, t: DVec3) -> crate::exit::CliResult<Sent> {
        self.send_with(t, self.orientation)
    }

    /// As [`Reacher::send`], with this target's orientation.
    fn send_with(
        &mut self,
        t: DVec3,
        orientation: Option<Orientation>,
    ) -> crate::exit::CliResult<Sent> {
        let goal = crate::orientation::goal(t, self.aim, orientation);
        let moved = self
            .mover
            .move_to(goal)
            .map_err(crate::refusals::move_error)?;
        let servos = report::goals(self.config, &moved.sent);
        self.outcome.not_reached |= !moved.solution.reached;
        Ok(Sent {
            goal,
            solution: moved.solution,
            micros: moved.solve_us,
            servos,
            goal_name: crate::orientation::goal_name(orientation, self.aim),
        })
    }

    /// The result line of one target.
    fn print(
        &self,
        sent: &Sent,
        line: Option<usize>,
        measured: Option<&Arrival>,
        out: &mut dyn Write,
    ) -> crate::exit::CliResult<()> {
        let tolerance_m = self.mover.options().tolerance_m;
        print_sent(
            self.config,
            self.json_out,
            tolerance_m,
            sent,
            line,
            measured,
            out,
        )
    }

    /// The goal's kind, as the output names it.
    fn goal_name(&self) -> &'static str {
        crate::orientation::goal_name(self.orientation, self.aim)
    }

    /// One target from the command line, followed with `--wait`.
    fn one(
        &mut self,
        t: DVec3,
        args: &ReachArgs,
        timeout: Duration,
        stop: &AtomicBool,
        out: &mut dyn Write,
    ) -> crate::exit::CliResult<ExitCode> {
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
            crate::commands::render::write_svg(
                self.config,
                path,
                Some(&start),
                &sent.solution.angles,
                Some(t),
                title,
            )?;
        }
        let measured = if args.target.wait {
            Some(self.mover.follow(&sent.goal, timeout, stop)?)
        } else {
            None
        };
        self.print(&sent, None, measured.as_ref(), out)?;
        self.outcome.timed_out =
            measured.as_ref().map(|m| m.outcome) == Some(WaitOutcome::TimedOut);
        finish_move(
            &mut self.mover,
            measured.map(|m| m.outcome),
            timeout,
            self.outcome.code(),
        )
    }

    /// Targets from stdin, one Sync Write each, on the library's control
    /// cycle (unpaced: a line is sent as it comes); the cycle reads the
    /// servos' health every [`armctl::servo::HEALTH_CHECK_PERIOD`] whether
    /// lines come or not, and a signal is acted on within [`SIGNAL_POLL`],
    /// even while no line comes.
    fn stream(
        &mut self,
        stop: &AtomicBool,
        out: &mut dyn Write,
    ) -> crate::exit::CliResult<ExitCode> {
        let lines = input::stdin_lines();
        let Reacher {
            config,
            mover,
            aim,
            json_out,
            outcome,
            orientation,
        } = self;
        let (config, aim, json_out, orientation) = (*config, *aim, *json_out, *orientation);
        let lines_of = Lines {
            aim_refusal: aim.then_some("point aims at a target; an orientation is for `reach`"),
            bad_line_note: "; nothing sent",
            json_out,
        };
        let tolerance_m = mover.options().tolerance_m;
        // The stream sends and never needs the arm's positions: one read at
        // the start, the bus's time for the targets.
        let mut cycle = Cycle::unpaced().reading_every(Duration::MAX);
        let mut failed: Option<CliError> = None;
        let ended = cycle.run_until(mover, stop, |io| {
            let line = match lines.recv_timeout(SIGNAL_POLL) {
                Ok(Some(line)) => line,
                Ok(None) | Err(mpsc::RecvTimeoutError::Disconnected) => return Flow::Finish,
                Err(mpsc::RecvTimeoutError::Timeout) => return Flow::Continue,
            };
            let n = line.number;
            let sent = lines_of.each(line, outcome, out, |g| {
                let orientation = g.orientation.or(orientation);
                let goal = crate::orientation::goal(g.position, aim, orientation);
                let moved = io.send_goal(goal).map_err(|not| match not {
                    NotSent::Goal(e) => crate::refusals::move_error(e),
                    // The cycle stops the arm and ends with the servo's error.
                    NotSent::Failed | NotSent::AlreadySent => {
                        CliError::Failure(anyhow::anyhow!("the servos failed"))
                    }
                })?;
                Ok(Sent {
                    goal,
                    servos: report::goals(config, &io.mover().arm().last_command()),
                    solution: moved.solution,
                    micros: moved.solve_us,
                    goal_name: crate::orientation::goal_name(orientation, aim),
                })
            });
            let printed = sent.and_then(|sent| match sent {
                Some(sent) => {
                    outcome.not_reached |= !sent.solution.reached;
                    print_sent(config, json_out, tolerance_m, &sent, Some(n), None, out)
                }
                None => Ok(()),
            });
            match printed {
                Ok(()) => Flow::Continue,
                Err(_) if io.failure().is_some() => Flow::Continue,
                Err(e) => {
                    failed = Some(e);
                    Flow::Stop
                }
            }
        });
        let ended = ended.map_err(|e| crate::refusals::move_error(e.error))?;
        if let Some(e) = failed {
            return Err(e);
        }
        match ended {
            Ended::Stopped => Ok(stopped_by_signal(mover.arm())),
            Ended::Finished => {
                // One last look at the servos before the stream says all
                // went well.
                mover.check_health()?;
                Ok(outcome.code())
            }
        }
    }
}

/// The result line of one target (`tolerance_m`: what a measured error
/// must be within to count as reached).
fn print_sent(
    config: &ArmConfig,
    json_out: bool,
    tolerance_m: f64,
    sent: &Sent,
    line: Option<usize>,
    measured: Option<&Arrival>,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    let (sol, t) = (&sent.solution, sent.goal.target());
    if json_out {
        let line_out = ReachOut {
            target: t.to_array(),
            goal: sent.goal_name,
            reached: sol.reached && measured.is_none_or(|m| m.reached(tolerance_m)),
            errors: report::GoalErrors::of(sol),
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
        // An orientation the arm cannot take at a point it reaches is
        // not the out-of-reach case: the point is met, and how far the
        // orientation is off is said.
        let verdict = match (sol.reached, sol.orientation_error_rad) {
            (true, _) => "reached".to_string(),
            (false, Some(o)) if sol.position_met => format!(
                "the point met, not the orientation ({:.1}° off)",
                o.to_degrees()
            ),
            (false, _) => "NOT reached, leaning toward it".to_string(),
        };
        writeln!(
            out,
            "{prefix}target {:.4} {:.4} {:.4} m: {verdict} (solved to {:.4} mm, JTmpRoot {}), sent in one sync write",
            t.x,
            t.y,
            t.z,
            m_to_mm(sol.error_m),
            config.skeleton.joint(sol.tmp_root).name
        )?;
        if line.is_none() {
            print_goals(out, &sent.servos)?;
        }
        if let Some(m) = measured {
            writeln!(
                out,
                "after the move ({}): measured error {:.3} mm{}{}",
                outcome_name(m.outcome),
                m_to_mm(m.error_m),
                m.orientation_error_rad
                    .map_or_else(String::new, |o| format!(
                        ", orientation {:.2}° off",
                        o.to_degrees()
                    )),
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
