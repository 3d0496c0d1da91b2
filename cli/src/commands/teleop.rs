//! `armctl teleop --leader LEADER.toml`: a leader arm moved by hand (its
//! servos limp) drives this config's arm, joint by joint: each cycle the
//! leader is read in one sync read on its own bus and thread, and the
//! follower's goals go through the safe path in one Sync Write on its bus.
//! The follower first eases to the leader's pose; a jump of the leader is
//! not followed (the follower holds until the leader comes back); a fault
//! on either arm stops the follower, naming the arm and the servo.

use crate::connect::{self, Target};
use crate::exit::BadInput;
use crate::recording::{Writer, LEADER_TOPIC};
use crate::signals;
use armctl::config::ArmConfig;
use armctl::record::Frame;
use armctl::safe::replay::{ease_over, EASE_RATE_HZ};
use armctl::safe::teleop::{gripper_angle_rad, step_from, CartesianMap, JointMap};
use armctl::safe::{MoveError, Mover};
use armctl::servo::{Arm, ArmError, FamilyBus, Motion, HEALTH_CHECK_PERIOD};
use armctl::skeleton::JointAngles;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub(crate) struct TeleopArgs {
    /// The leader arm's config (moved by hand; its servos go limp).
    #[arg(long, value_name = "LEADER.toml")]
    leader: PathBuf,

    /// The leader's serial port (default: its config's; with --dry-run and
    /// no port, its simulated chain).
    #[arg(long, value_name = "PATH")]
    leader_port: Option<PathBuf>,

    /// Cycles a second.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    rate: f64,

    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,

    /// Follow the leader's tool, not its joints: its pose (relative to its
    /// home, scaled by --scale about the follower's home), solved by the
    /// follower's IK warm each cycle, so a leader of another shape or family
    /// drives it. The orientation goes with it where the follower has the
    /// DOFs (six: all of it; five: the pointing axis).
    #[arg(long)]
    cartesian: bool,

    /// With --cartesian: the follower's tool moves this many times as far
    /// as the leader's.
    #[arg(long, value_name = "S", default_value_t = 1.0, requires = "cartesian")]
    scale: f64,

    /// Record both arms to FILE.mcap (the follower on /joint_states, the
    /// leader on /leader/joint_states) or the follower to FILE.csv.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

/// How long the follower holds on a leader that does not answer before it
/// gives up (and stops).
const LEADER_LOST: Duration = Duration::from_secs(1);
/// How often the leader's health is checked.
const LEADER_HEALTH: Duration = Duration::from_millis(500);

/// A reading of the leader: its pose, its gripper's angle, and when.
type Sample = (JointAngles, Option<f64>, Instant);

/// What the leader's thread last read.
#[derive(Default)]
struct Leader {
    /// The latest reading.
    sample: Option<Sample>,
    /// Counts the reads, so the follower knows a new one.
    reads: u64,
    /// The last read's failure, while the leader does not answer.
    failing: Option<String>,
    /// A fault that ended the leader's thread.
    fault: Option<ArmError>,
}

/// Once a second: the loop's figures.
#[derive(serde::Serialize, Default, Clone)]
struct Stats {
    /// Goals sent to the follower a second (one a new reading of the leader).
    rate_hz: f64,
    lag_ms: f64,
    lag_cycles: f64,
    clamps: usize,
    held: usize,
    worst_error_deg: f64,
    holding: Option<String>,
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &TeleopArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    crate::recording::check_timing(args.rate, 2000.0, args.duration, "nothing was sent")?;
    if let Some(r) = &args.record {
        crate::recording::Format::of(r)?;
    }
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 10.0) {
        return Err(BadInput(format!(
            "--scale must be above 0 and at most 10, got {}; nothing was sent",
            args.scale
        ))
        .into());
    }
    let leader_config = ArmConfig::load(&args.leader)?;
    let map = if args.cartesian {
        Mapping::Tool(CartesianMap::new(config, &leader_config, args.scale)?)
    } else {
        Mapping::Joints(
            JointMap::by_name(config, &leader_config).map_err(|e| BadInput(e.to_string()))?,
        )
    };
    let stop = signals::catch()?;

    let leader_target = Target {
        port: args.leader_port.clone(),
        dry_run: target.dry_run && args.leader_port.is_none(),
        ..target.clone()
    };
    let (_leader_held, mut leader_arm) = connect::arm(&leader_config, &leader_target)?;
    // The leader is moved by hand.
    leader_arm.set_torque(false, None)?;
    let (_held, arm) = connect::arm(config, target)?;
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;

    let mut names: Vec<String> = mover
        .arm()
        .servos()
        .iter()
        .map(|s| s.dof_name.clone())
        .collect();
    names.extend(mover.arm().gripper().map(|g| g.name.clone()));
    let mut leader_names: Vec<String> = leader_arm
        .servos()
        .iter()
        .map(|s| s.dof_name.clone())
        .collect();
    leader_names.extend(leader_arm.gripper().map(|g| g.name.clone()));
    let mut writer = args
        .record
        .as_deref()
        .map(|r| Writer::create(r, &names))
        .transpose()?;

    let shared = Arc::new(Mutex::new(Leader::default()));
    let done = Arc::new(AtomicBool::new(false));
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let result = std::thread::scope(|scope| {
        let leader_shared = Arc::clone(&shared);
        let leader_done = Arc::clone(&done);
        let home = leader_config.skeleton.home_pose();
        scope.spawn(move || {
            lead(
                &mut leader_arm,
                &home,
                &leader_shared,
                &leader_done,
                stop,
                period,
            )
        });
        let followed = follow(
            config,
            &leader_config,
            &mut mover,
            &map,
            &shared,
            stop,
            period,
            args.duration,
            writer.as_mut().map(|w| (w, &names[..], &leader_names[..])),
            json_out,
            out,
        );
        done.store(true, Ordering::Relaxed);
        followed
    });
    // The follower comes to rest, whatever ended the loop.
    let stopped = mover.stop();
    if let Some(w) = writer {
        w.finish()?;
    }
    result?;
    stopped?;
    eprintln!(
        "\narmctl teleop: stopped; {}",
        crate::follow::stop_text(mover.arm())
    );
    Ok(ExitCode::SUCCESS)
}

/// The leader's thread: reads it every `period` until `done` or `stop`.
fn lead(
    arm: &mut Arm<FamilyBus>,
    home: &JointAngles,
    shared: &Mutex<Leader>,
    done: &AtomicBool,
    stop: &AtomicBool,
    period: Duration,
) {
    let mut motion = Motion::default();
    let start = Instant::now();
    let mut checked = start;
    let mut n: u32 = 0;
    while !done.load(Ordering::Relaxed) && !stop.load(Ordering::Relaxed) {
        std::thread::sleep((start + period * n).saturating_duration_since(Instant::now()));
        n = n.wrapping_add(1);
        let read = arm.read_motion_into(&mut motion);
        let Ok(mut state) = shared.lock() else {
            return;
        };
        match read {
            Ok(()) => {
                let mut pose = home.clone();
                for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                    pose.set(servo.dof, *p);
                }
                state.sample = Some((pose, motion.gripper.map(|g| g.position_rad), Instant::now()));
                state.reads += 1;
                state.failing = None;
            }
            Err(e) => state.failing = Some(e.to_string()),
        }
        drop(state);
        if checked.elapsed() >= LEADER_HEALTH {
            checked = Instant::now();
            if let Err(e) = arm.check_health() {
                if e.is_servo_fault() && matches!(e.root(), ArmError::Hardware(_)) {
                    if let Ok(mut state) = shared.lock() {
                        state.fault = Some(e);
                    }
                    return;
                }
            }
        }
    }
}

/// How the leader's pose becomes the follower's.
enum Mapping {
    /// Joint by joint, by name.
    Joints(JointMap),
    /// By the tool's pose, through the follower's IK.
    Tool(CartesianMap),
}

impl Mapping {
    /// The follower's pose for the leader's: mapped, or solved from where
    /// the follower was sent last (keeping out of the zones).
    fn follower_pose(
        &self,
        leader_config: &ArmConfig,
        leader: &JointAngles,
        mover: &mut Mover<'_, FamilyBus>,
    ) -> Result<JointAngles, MoveError> {
        match self {
            Mapping::Joints(map) => Ok(map.follower_pose(leader, mover.current())),
            Mapping::Tool(map) => {
                let goal = map.goal(leader_config, leader);
                mover.solve(goal).map(|(solution, _)| solution.angles)
            }
        }
    }
}

/// A failure of the follower loop, said with the arm it is on.
fn on_leader(e: ArmError) -> crate::exit::CliError {
    anyhow::anyhow!("the leader: {e}; the follower was stopped").into()
}

/// The follower's loop; see the module.
#[allow(clippy::too_many_arguments)]
fn follow(
    config: &ArmConfig,
    leader_config: &ArmConfig,
    mover: &mut Mover<'_, FamilyBus>,
    map: &Mapping,
    shared: &Mutex<Leader>,
    stop: &AtomicBool,
    period: Duration,
    duration: Option<f64>,
    mut recording: Option<(&mut Writer, &[String], &[String])>,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    let latest = || -> crate::exit::CliResult<(Option<Sample>, u64, Option<String>)> {
        let mut state = shared
            .lock()
            .map_err(|_| anyhow::anyhow!("the leader's thread failed"))?;
        if let Some(f) = state.fault.take() {
            return Err(on_leader(f));
        }
        Ok((state.sample.clone(), state.reads, state.failing.clone()))
    };
    // The first reading of the leader, then the safe start: ease to it.
    let begun = Instant::now();
    let first = loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        if let (Some(s), _, _) = latest()? {
            break s;
        }
        if begun.elapsed() > LEADER_LOST {
            let (_, _, failing) = latest()?;
            return Err(anyhow::anyhow!(
                "the leader does not answer ({}); nothing was sent",
                failing.unwrap_or_else(|| "no reading".into())
            )
            .into());
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut followed = first.0.clone();
    for _ in 0..3 {
        let goal = map
            .follower_pose(leader_config, &followed, mover)
            .map_err(crate::refusals::move_error)?;
        let path = ease_over(mover.current(), &goal, config.teleop.ease_s.unwrap_or(0.0));
        let t0 = Instant::now();
        for (i, pose) in path.iter().enumerate() {
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            std::thread::sleep(
                (t0 + Duration::from_secs_f64(i as f64 / EASE_RATE_HZ))
                    .saturating_duration_since(Instant::now()),
            );
            mover.move_pose(pose).map_err(crate::refusals::move_error)?;
        }
        // Caught up if the leader has not moved on by more than a step.
        if let (Some((now, _, _)), _, _) = latest()? {
            let caught_up = step_from(&followed, &now).0 <= config.teleop.max_step_rad;
            followed = now;
            if caught_up {
                break;
            }
        }
    }
    let gripper = config
        .gripper
        .as_ref()
        .zip(leader_config.gripper.as_ref())
        .map(|(f, l)| (f.clone(), l.clone()));
    let mut gripper_ticks = None;
    let start = Instant::now();
    let mut second = Instant::now();
    let mut checked = Instant::now();
    // Cycles run, and goals sent this second (a cycle with no new reading
    // of the leader sends nothing).
    let (mut cycles, mut sent_this_second) = (0u64, 0u64);
    let mut stats = Stats::default();
    let (mut lag_sum_ms, mut lag_n) = (0.0, 0u32);
    let mut last_reads = 0;
    let mut lost_since: Option<Instant> = None;
    let mut motion = Motion::default();
    let mut frame = Frame::default();
    loop {
        if stop.load(Ordering::Relaxed)
            || duration.is_some_and(|d| start.elapsed().as_secs_f64() >= d)
        {
            return Ok(());
        }
        std::thread::sleep(
            (start + period * cycles as u32).saturating_duration_since(Instant::now()),
        );
        cycles += 1;
        let (sample, reads, failing) = latest()?;
        let Some((leader_pose, leader_gripper, at)) = sample else {
            continue;
        };
        match failing {
            Some(why) => {
                let since = *lost_since.get_or_insert_with(Instant::now);
                hold(&mut stats, format!("the leader does not answer ({why})"));
                if since.elapsed() > LEADER_LOST {
                    return Err(anyhow::anyhow!(
                        "the leader has not answered for {} s ({why}); the follower was stopped",
                        LEADER_LOST.as_secs_f64()
                    )
                    .into());
                }
                continue;
            }
            None => lost_since = None,
        }
        if reads != last_reads {
            last_reads = reads;
            let (step, dof) = step_from(&followed, &leader_pose);
            if step > config.teleop.max_step_rad {
                let name = &leader_config.skeleton.dofs()[dof].name;
                hold(
                    &mut stats,
                    format!(
                        "the leader's {name} is {:.1}° from where the follower follows it (more than {:.1}° in a step); holding until it comes back",
                        step.to_degrees(),
                        config.teleop.max_step_rad.to_degrees()
                    ),
                );
                continue;
            }
            followed = leader_pose.clone();
            let goal = match map.follower_pose(leader_config, &followed, mover) {
                Ok(g) => g,
                Err(MoveError::Refused(r)) => {
                    hold(&mut stats, r.to_string());
                    continue;
                }
                Err(e) => return Err(on_follower(e)),
            };
            match mover.move_pose(&goal) {
                Ok(sent) => {
                    sent_this_second += 1;
                    stats.clamps += sent.goals().iter().filter(|g| g.clamped).count();
                    if stats.holding.take().is_some() {
                        eprintln!("\narmctl teleop: following again");
                    }
                }
                Err(MoveError::Refused(r)) => {
                    hold(&mut stats, r.to_string());
                    continue;
                }
                Err(e) => return Err(on_follower(e)),
            }
            if let (Some((f, l)), Some(g)) = (&gripper, leader_gripper) {
                let ticks = f.servo.spec.ticks_for(gripper_angle_rad(l, f, g));
                if gripper_ticks != Some(ticks) {
                    let arm = mover.arm_mut();
                    if gripper_ticks.is_none() {
                        arm.set_torque(true, Some(&[f.servo.spec.id]))?;
                    }
                    if let Err(e) = arm.grip(ticks, None) {
                        return Err(on_follower(MoveError::Arm(arm.halt_for(e))));
                    }
                    gripper_ticks = Some(ticks);
                }
            }
            let lag = at.elapsed().as_secs_f64() * 1e3;
            lag_sum_ms += lag;
            lag_n += 1;
        }
        if let Some((writer, names, leader_names)) = recording.as_mut() {
            let sent = mover.current().clone();
            let arm = mover.arm_mut();
            if let Err(e) = arm.read_motion_into(&mut motion) {
                return Err(on_follower(MoveError::Arm(arm.halt_for(e))));
            }
            let ns = crate::recording::unix_ns();
            frame.time_s = start.elapsed().as_secs_f64();
            crate::commands::record::fill(&mut frame, &motion);
            for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                let goal = sent.get(servo.dof);
                stats.worst_error_deg = stats.worst_error_deg.max((p - goal).abs().to_degrees());
            }
            writer.write(names, &frame, ns)?;
            let mut leader_frame = frame.clone();
            leader_frame.position_rad.clear();
            leader_frame.velocity_rad_s.clear();
            leader_frame.effort_a.clear();
            // The leader's joints by name, as its servos are listed (the
            // gripper last).
            for name in leader_names.iter() {
                match leader_config.skeleton.find_dof(name) {
                    Some(d) => leader_frame.position_rad.push(leader_pose.get(d)),
                    None => leader_frame
                        .position_rad
                        .push(leader_gripper.unwrap_or(f64::NAN)),
                }
            }
            writer.write_on(LEADER_TOPIC, leader_names, &leader_frame, ns)?;
        }
        if checked.elapsed() >= HEALTH_CHECK_PERIOD {
            checked = Instant::now();
            let arm = mover.arm_mut();
            if let Err(e) = arm.check_health() {
                return Err(on_follower(MoveError::Arm(arm.halt_for(e))));
            }
        }
        if second.elapsed() >= Duration::from_secs(1) {
            let s = second.elapsed().as_secs_f64();
            stats.rate_hz = sent_this_second as f64 / s;
            stats.lag_ms = if lag_n > 0 {
                lag_sum_ms / f64::from(lag_n)
            } else {
                0.0
            };
            stats.lag_cycles = stats.lag_ms / (period.as_secs_f64() * 1e3);
            report(&stats, json_out, out)?;
            if let Some((writer, _, _)) = recording.as_mut() {
                writer.flush()?;
            }
            second = Instant::now();
            sent_this_second = 0;
            lag_sum_ms = 0.0;
            lag_n = 0;
            stats.clamps = 0;
            stats.held = 0;
            stats.worst_error_deg = 0.0;
        }
    }
}

/// The follower's failure (a fault names its servo), the arm stopped.
fn on_follower(e: MoveError) -> crate::exit::CliError {
    crate::refusals::move_error(e)
}

/// Holds the follower for `why`, said once on stderr.
fn hold(stats: &mut Stats, why: String) {
    stats.held += 1;
    if stats.holding.as_deref() != Some(why.as_str()) {
        eprintln!("\narmctl teleop: holding: {why}");
        stats.holding = Some(why);
    }
}

/// The live line on stderr (rewritten in place), or a JSON object a second.
fn report(stats: &Stats, json_out: bool, out: &mut dyn Write) -> crate::exit::CliResult<()> {
    if json_out {
        crate::report::json_line(out, stats)?;
        out.flush()?;
    } else {
        eprint!(
            "\rarmctl teleop: {:.1} Hz, lag {:.1} ms ({:.1} cycles), {} clamped, worst joint error {:.2}°   ",
            stats.rate_hz, stats.lag_ms, stats.lag_cycles, stats.clamps, stats.worst_error_deg
        );
    }
    Ok(())
}
