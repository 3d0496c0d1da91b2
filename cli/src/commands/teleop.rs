//! `armctl teleop --leader LEADER.toml`: a leader arm moved by hand (its
//! servos limp) drives this config's arm, joint by joint: each cycle the
//! leader is read in one sync read on its own bus and thread, and the
//! follower's goals go through the safe path in one Sync Write on its bus.
//! The follower first eases to the leader's pose; a jump of the leader is
//! not followed (the follower holds until the leader comes back); a fault
//! on either arm stops the follower, naming the arm and the servo.

use crate::connect::{self, Target};
use crate::exit::BadInput;
use crate::recording::{Writer, LEADER_TOPIC, TOPIC};
use crate::signals;
use armctl::config::ArmConfig;
use armctl::motion::jump_guard::{JumpGuard, Verdict};
use armctl::motion::replay::{ease_over, EASE_RATE_HZ};
use armctl::motion::teleop::{gripper_angle_rad, step_from, CartesianMap, HandHold, JointMap};
use armctl::motion::{MoveError, Mover};
use armctl::record::Frame;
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
    #[arg(long, value_name = "LEADER.toml", required_unless_present = "pairs")]
    leader: Option<PathBuf>,

    /// The leader's serial port (default: its config's; with --dry-run and
    /// no port, its simulated chain).
    #[arg(long, value_name = "PATH", requires = "leader")]
    leader_port: Option<PathBuf>,

    /// A follower and its leader, each on its own buses (their configs'
    /// ports, or PORT after @): `--pair left.toml:left_leader.toml --pair
    /// right.toml@/dev/ttyUSB2:right_leader.toml@/dev/ttyUSB3` drives two
    /// pairs at once, as ALOHA's two arms (instead of -c and --leader).
    #[arg(
        long = "pair",
        value_name = "FOLLOWER.toml[@PORT]:LEADER.toml[@PORT]",
        conflicts_with = "leader"
    )]
    pub(crate) pairs: Vec<String>,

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
    /// leader on /leader/joint_states; with several pairs, each under its
    /// follower's name: /left/joint_states, /left/leader/joint_states) or
    /// the follower to FILE.csv.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

/// How often the follower's positions are read for the worst joint error
/// when nothing records them every cycle.
const WORST_ERROR_PERIOD: Duration = Duration::from_millis(200);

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
    /// Where the follower's speed cap (`[motion] max_velocity_dps`) bound
    /// this second: the DOF whose goals moved fastest beyond it.
    speed_capped: Option<SpeedCapped>,
    holding: Option<String>,
}

/// A pair's figures over the whole run, for `--json`'s last object.
#[derive(serde::Serialize, Default, Clone)]
struct Totals {
    /// Marks the run's summary among the objects a second.
    summary: bool,
    duration_s: f64,
    goals_sent: u64,
    /// Goals sent a second, over the run.
    rate_hz: f64,
    /// The mean lag over the run.
    lag_ms: f64,
    clamps: u64,
    held: u64,
    worst_error_deg: f64,
    /// Seconds in which the follower's speed cap bound.
    speed_capped_s: u64,
    #[serde(skip)]
    lag_sum_ms: f64,
    #[serde(skip)]
    lag_n: u64,
}

impl Totals {
    /// Takes in one second's figures.
    fn add(&mut self, second: &Stats, goals: u64, lag_sum_ms: f64, lag_n: u32) {
        self.goals_sent += goals;
        self.clamps += second.clamps as u64;
        self.held += second.held as u64;
        self.worst_error_deg = self.worst_error_deg.max(second.worst_error_deg);
        self.speed_capped_s += u64::from(second.speed_capped.is_some());
        self.lag_sum_ms += lag_sum_ms;
        self.lag_n += u64::from(lag_n);
    }

    /// Closes the run after `duration_s`.
    fn close(&mut self, duration_s: f64) {
        self.summary = true;
        self.duration_s = duration_s;
        self.rate_hz = if duration_s > 0.0 {
            self.goals_sent as f64 / duration_s
        } else {
            0.0
        };
        self.lag_ms = if self.lag_n > 0 {
            self.lag_sum_ms / self.lag_n as f64
        } else {
            0.0
        };
    }
}

/// The follower's speed cap binding: the leader moved a DOF faster than
/// the follower's servos are let move, so the follower trails.
#[derive(serde::Serialize, Default, Clone)]
struct SpeedCapped {
    dof: String,
    wanted_dps: f64,
    cap_dps: f64,
}

/// One pair to drive: the follower's config and the leader's, with where
/// each is, and what it is called in messages and topics.
struct PairConfig<'c> {
    label: String,
    follower: &'c ArmConfig,
    leader: &'c ArmConfig,
    target: Target,
    leader_target: Target,
}

/// `armctl teleop --leader LEADER.toml`: this config's arm follows the
/// leader.
pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &TeleopArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    check(args)?;
    let Some(leader) = &args.leader else {
        return Err(BadInput(
            "give the leader with --leader LEADER.toml, or pairs with --pair; nothing was sent"
                .to_string(),
        )
        .into());
    };
    let leader_config = ArmConfig::load(leader)?;
    let leader_target = Target {
        port: args.leader_port.clone(),
        dry_run: target.dry_run && args.leader_port.is_none(),
        ..target.clone()
    };
    let pair = PairConfig {
        label: String::new(),
        follower: config,
        leader: &leader_config,
        target: target.clone(),
        leader_target,
    };
    drive(&[pair], args, json_out, out)
}

/// `armctl teleop --pair F.toml:L.toml …`: every pair at once, each on its
/// own buses; `target` gives the flags they share (`--dry-run`, …).
pub(crate) fn run_pairs(
    target: &Target,
    args: &TeleopArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    check(args)?;
    if target.port.is_some() {
        return Err(BadInput(
            "with --pair, each arm's port is its config's or given after @ (FOLLOWER.toml@PORT:LEADER.toml@PORT), not --port; nothing was sent".to_string(),
        )
        .into());
    }
    let specs: Vec<PairSpec> = args
        .pairs
        .iter()
        .map(|p| PairSpec::parse(p))
        .collect::<Result<_, _>>()?;
    if specs.len() > 1
        && args.record.as_deref().is_some_and(|r| {
            crate::recording::Format::of(r).is_ok_and(|f| f == crate::recording::Format::Csv)
        })
    {
        return Err(BadInput(
            "a CSV file holds one arm; record several pairs to FILE.mcap; nothing was sent"
                .to_string(),
        )
        .into());
    }
    let mut loaded = Vec::with_capacity(specs.len());
    for spec in &specs {
        loaded.push((
            ArmConfig::load(&spec.follower.0)?,
            ArmConfig::load(&spec.leader.0)?,
        ));
    }
    let labels = labels(&specs);
    let at = |port: &Option<PathBuf>| Target {
        port: port.clone(),
        dry_run: target.dry_run && port.is_none(),
        ..target.clone()
    };
    let pairs: Vec<PairConfig<'_>> = specs
        .iter()
        .zip(&loaded)
        .zip(labels)
        .map(|((spec, (f, l)), label)| PairConfig {
            label: if specs.len() > 1 {
                label
            } else {
                String::new()
            },
            follower: f,
            leader: l,
            target: at(&spec.follower.1),
            leader_target: at(&spec.leader.1),
        })
        .collect();
    for p in &pairs {
        if p.follower.role == armctl::config::Role::Leader {
            return Err(BadInput(format!(
                "{} is a leader arm (role = \"leader\"): it is moved by hand, not driven; nothing was sent",
                p.follower.path.display()
            ))
            .into());
        }
    }
    drive(&pairs, args, json_out, out)
}

/// A `--pair`: each config, and its port if given.
struct PairSpec {
    follower: (PathBuf, Option<PathBuf>),
    leader: (PathBuf, Option<PathBuf>),
}

impl PairSpec {
    fn parse(text: &str) -> Result<PairSpec, BadInput> {
        let arm = |part: &str| -> (PathBuf, Option<PathBuf>) {
            match part.split_once('@') {
                Some((config, port)) => (PathBuf::from(config), Some(PathBuf::from(port))),
                None => (PathBuf::from(part), None),
            }
        };
        match text.split(':').collect::<Vec<_>>()[..] {
            [f, l] if !f.is_empty() && !l.is_empty() && !f.ends_with('@') && !l.ends_with('@') => {
                Ok(PairSpec {
                    follower: arm(f),
                    leader: arm(l),
                })
            }
            _ => Err(BadInput(format!(
                "--pair {text}: give FOLLOWER.toml:LEADER.toml, each with @PORT if not its config's; nothing was sent"
            ))),
        }
    }
}

/// Each pair's name: its follower config's file name without `.toml`,
/// numbered where two are the same.
fn labels(specs: &[PairSpec]) -> Vec<String> {
    let stems: Vec<String> = specs
        .iter()
        .map(|s| {
            s.follower
                .0
                .file_stem()
                .map_or_else(|| "arm".to_string(), |n| n.to_string_lossy().into_owned())
        })
        .collect();
    stems
        .iter()
        .enumerate()
        .map(|(i, stem)| {
            if stems.iter().filter(|s| *s == stem).count() > 1 {
                format!("{stem}-{}", i + 1)
            } else {
                stem.clone()
            }
        })
        .collect()
}

/// The arguments every pair shares, checked before anything is opened.
fn check(args: &TeleopArgs) -> Result<(), BadInput> {
    crate::recording::check_timing(args.rate, 2000.0, args.duration, "nothing was sent")?;
    if let Some(r) = &args.record {
        crate::recording::Format::of(r)?;
    }
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 10.0) {
        return Err(BadInput(format!(
            "--scale must be above 0 and at most 10, got {}; nothing was sent",
            args.scale
        )));
    }
    Ok(())
}

/// A pair, connected.
struct Opened<'c> {
    pair: &'c PairConfig<'c>,
    map: Mapping,
    leader_arm: Arm<FamilyBus>,
    mover: Mover<'c, FamilyBus>,
    names: Vec<String>,
    leader_names: Vec<String>,
    _held: (connect::Held, connect::Held),
}

/// What the pairs share while they run: the stop they all obey, and each
/// one's figures of the last second for the reporter.
struct Shared {
    /// A signal (Ctrl-C, SIGTERM).
    signal: &'static AtomicBool,
    /// A pair that failed: the others stop too.
    quit: AtomicBool,
    /// Each pair's latest figures, and whether they are new.
    board: Mutex<Vec<(Stats, bool)>>,
    /// Each pair's figures over its run, once it has ended.
    totals: Mutex<Vec<Totals>>,
}

impl Shared {
    fn ended(&self) -> bool {
        self.signal.load(Ordering::Relaxed) || self.quit.load(Ordering::Relaxed)
    }

    fn post(&self, slot: usize, stats: &Stats) {
        if let Ok(mut board) = self.board.lock() {
            if let Some(entry) = board.get_mut(slot) {
                *entry = (stats.clone(), true);
            }
        }
    }
}

/// Drives every pair, each on threads of its own (the leader's reads, the
/// follower's goals), this thread reporting their figures; any pair's
/// failure stops them all.
fn drive(
    pairs: &[PairConfig<'_>],
    args: &TeleopArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    // Every mapping checked before any bus is opened.
    let mut maps = Vec::with_capacity(pairs.len());
    for p in pairs {
        maps.push(if args.cartesian {
            Mapping::Tool(CartesianMap::new(p.follower, p.leader, args.scale)?)
        } else {
            Mapping::Joints(
                JointMap::by_name(p.follower, p.leader).map_err(|e| BadInput(named(p, &e)))?,
            )
        });
    }
    let signal = signals::catch()?;
    let mut opened = Vec::with_capacity(pairs.len());
    for (p, map) in pairs.iter().zip(maps) {
        let (leader_held, mut leader_arm) = connect::arm(p.leader, &p.leader_target)?;
        // The leader is moved by hand: limp, or held at a small current
        // where its config says so (it carries its own weight).
        leader_arm.set_torque(false, None)?;
        if let Some(ma) = p.leader.teleop.hold_current_ma {
            leader_arm.set_hold_current_ma(ma)?;
            // Where it stands (the gripper stays limp, for the hand).
            let ids = leader_arm.dof_servo_ids();
            leader_arm.set_torque(true, Some(&ids))?;
            eprintln!(
                "armctl teleop: the leader{} holds itself at {ma} mA; move it by hand",
                if p.label.is_empty() {
                    String::new()
                } else {
                    format!(" of {}", p.label)
                }
            );
        }
        let (held, arm) = connect::arm(p.follower, &p.target)?;
        let mover = Mover::new(p.follower, arm).map_err(crate::refusals::move_error)?;
        let names = joint_names(mover.arm());
        let leader_names = joint_names(&leader_arm);
        opened.push(Opened {
            pair: p,
            map,
            leader_arm,
            mover,
            names,
            leader_names,
            _held: (leader_held, held),
        });
    }
    let writer = match &args.record {
        Some(r) if opened.len() == 1 => Some(Writer::create(r, &opened[0].names)?),
        Some(r) => Some(Writer::create(r, &[])?),
        None => None,
    };
    let writer = writer.map(Mutex::new);
    let shared = Shared {
        signal,
        quit: AtomicBool::new(false),
        board: Mutex::new(vec![(Stats::default(), false); opened.len()]),
        totals: Mutex::new(vec![Totals::default(); opened.len()]),
    };
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let results: Vec<crate::exit::CliResult<()>> = std::thread::scope(|scope| {
        let runs: Vec<_> = opened
            .iter_mut()
            .enumerate()
            .map(|(slot, o)| {
                let (shared, writer) = (&shared, writer.as_ref());
                scope.spawn(move || {
                    let r = run_pair(o, slot, args, period, shared, writer);
                    if r.is_err() {
                        shared.quit.store(true, Ordering::Relaxed);
                    }
                    r
                })
            })
            .collect();
        let reported = report_while(&runs, &shared, pairs, json_out, out);
        let mut results: Vec<crate::exit::CliResult<()>> = runs
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a follower's thread failed").into()))
            })
            .collect();
        results.push(reported);
        results
    });
    if let Some(w) = writer {
        w.into_inner()
            .map_err(|_| anyhow::anyhow!("the recording's writer failed"))?
            .finish()?;
    }
    let mut failure = None;
    for (i, r) in results.into_iter().enumerate() {
        if let Err(e) = r {
            if let Some(p) = pairs.get(i).filter(|p| !p.label.is_empty()) {
                eprintln!(
                    "\narmctl teleop: {} failed; every pair was stopped",
                    p.label
                );
            }
            failure.get_or_insert(e);
        }
    }
    if let Some(e) = failure {
        return Err(e);
    }
    if json_out {
        let totals = shared.totals.lock().map(|t| t.clone()).unwrap_or_default();
        for (p, t) in pairs.iter().zip(&totals) {
            if p.label.is_empty() {
                crate::report::json_line(out, t)?;
            } else {
                crate::report::json_line(
                    out,
                    &PairTotals {
                        pair: &p.label,
                        totals: t,
                    },
                )?;
            }
        }
    }
    for o in &opened {
        eprintln!(
            "\narmctl teleop: stopped{}; {}",
            if o.pair.label.is_empty() {
                String::new()
            } else {
                format!(" {}", o.pair.label)
            },
            crate::follow::stop_text(o.mover.arm())
        );
        if let Some(ma) = o.pair.leader.teleop.hold_current_ma {
            eprintln!(
                "armctl teleop: the leader holds itself where it is at {ma} mA (`armctl -c {} torque off` lets it go limp)",
                o.pair.leader.path.display()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A pair's message with the pair named, where there are several.
fn named(pair: &PairConfig<'_>, e: &dyn std::fmt::Display) -> String {
    if pair.label.is_empty() {
        e.to_string()
    } else {
        format!("{}: {e}", pair.label)
    }
}

/// An arm's joints as recorded: its DOFs, then its gripper.
fn joint_names(arm: &Arm<FamilyBus>) -> Vec<String> {
    let mut names: Vec<String> = arm.servos().iter().map(|s| s.dof_name.clone()).collect();
    names.extend(arm.gripper().map(|g| g.name.clone()));
    names
}

/// One pair: the leader read on a thread of its own, the follower driven
/// on this one, until the end; the follower comes to rest whatever ended
/// it.
fn run_pair(
    o: &mut Opened<'_>,
    slot: usize,
    args: &TeleopArgs,
    period: Duration,
    shared: &Shared,
    writer: Option<&Mutex<Writer>>,
) -> crate::exit::CliResult<()> {
    let pair = o.pair;
    let leader_state = Arc::new(Mutex::new(Leader::default()));
    let done = Arc::new(AtomicBool::new(false));
    let topics = if pair.label.is_empty() {
        (TOPIC.to_string(), LEADER_TOPIC.to_string())
    } else {
        (
            format!("/{}{TOPIC}", pair.label),
            format!("/{}{LEADER_TOPIC}", pair.label),
        )
    };
    let mut totals = Totals::default();
    let started = Instant::now();
    let result = std::thread::scope(|scope| {
        let leader_shared = Arc::clone(&leader_state);
        let leader_done = Arc::clone(&done);
        let home = pair.leader.skeleton.home_pose();
        let leader_arm = &mut o.leader_arm;
        let hold = pair.leader.teleop.hold_current_ma.map(|_| HandHold::new());
        scope.spawn(move || {
            lead(
                leader_arm,
                &home,
                hold,
                &leader_shared,
                &leader_done,
                shared,
                period,
            )
        });
        let recording = writer.map(|w| Recorder {
            writer: w,
            topic: &topics.0,
            leader_topic: &topics.1,
            names: &o.names,
            leader_names: &o.leader_names,
        });
        let followed = follow(
            pair.follower,
            pair.leader,
            &mut o.mover,
            &o.map,
            &leader_state,
            shared,
            slot,
            period,
            args.duration,
            recording,
            &mut totals,
        );
        done.store(true, Ordering::Relaxed);
        followed
    });
    totals.close(started.elapsed().as_secs_f64());
    if let Ok(mut all) = shared.totals.lock() {
        if let Some(t) = all.get_mut(slot) {
            *t = totals;
        }
    }
    // The follower comes to rest, whatever ended the loop.
    let stopped = o.mover.stop();
    result?;
    stopped?;
    Ok(())
}

/// Where a pair records: the file, its topics and the joints' names.
struct Recorder<'a> {
    writer: &'a Mutex<Writer>,
    topic: &'a str,
    leader_topic: &'a str,
    names: &'a [String],
    leader_names: &'a [String],
}

/// Reports the pairs' figures until every run has ended: the live line on
/// stderr (rewritten in place), or each pair's JSON object a second.
fn report_while<T>(
    runs: &[std::thread::ScopedJoinHandle<'_, T>],
    shared: &Shared,
    pairs: &[PairConfig<'_>],
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    while !runs.iter().all(|h| h.is_finished()) {
        std::thread::sleep(Duration::from_millis(20));
        let fresh: Vec<(usize, Stats)> = match shared.board.lock() {
            Ok(mut board) if board.iter().any(|(_, f)| *f) => board
                .iter_mut()
                .enumerate()
                .map(|(i, (s, f))| {
                    let was = std::mem::replace(f, false);
                    (i, was, s.clone())
                })
                .filter(|(_, was, _)| !json_out || *was)
                .map(|(i, _, s)| (i, s))
                .collect(),
            _ => continue,
        };
        if json_out {
            for (i, stats) in &fresh {
                let pair = pairs.get(*i).map(|p| p.label.as_str()).unwrap_or("");
                if pair.is_empty() {
                    crate::report::json_line(out, stats)?;
                } else {
                    crate::report::json_line(out, &PairStats { pair, stats })?;
                }
            }
            out.flush()?;
        } else {
            let parts: Vec<String> = fresh
                .iter()
                .map(|(i, s)| {
                    let label = pairs.get(*i).map(|p| p.label.as_str()).unwrap_or("");
                    format!(
                        "{}{:.1} Hz, lag {:.1} ms ({:.1} cycles), {} clamped, worst joint error {:.2}°{}",
                        if label.is_empty() { String::new() } else { format!("{label} ") },
                        s.rate_hz,
                        s.lag_ms,
                        s.lag_cycles,
                        s.clamps,
                        s.worst_error_deg,
                        s.speed_capped.as_ref().map_or_else(String::new, |c| format!(
                            ", capped at {:.0} °/s ([motion] max_velocity_dps; {} wanted {:.0} °/s)",
                            c.cap_dps, c.dof, c.wanted_dps
                        ))
                    )
                })
                .collect();
            eprint!("\rarmctl teleop: {}   ", parts.join("; "));
        }
    }
    Ok(())
}

/// A pair's run, named, where there are several.
#[derive(serde::Serialize)]
struct PairTotals<'a> {
    pair: &'a str,
    #[serde(flatten)]
    totals: &'a Totals,
}

/// A pair's figures, named, where there are several.
#[derive(serde::Serialize)]
struct PairStats<'a> {
    pair: &'a str,
    #[serde(flatten)]
    stats: &'a Stats,
}

/// The leader's thread: reads it every `period` until `done` or `stop`.
fn lead(
    arm: &mut Arm<FamilyBus>,
    home: &JointAngles,
    mut hold: Option<HandHold>,
    shared: &Mutex<Leader>,
    done: &AtomicBool,
    ends: &Shared,
    period: Duration,
) {
    let mut motion = Motion::default();
    let start = Instant::now();
    let mut checked = start;
    let mut n: u32 = 0;
    while !done.load(Ordering::Relaxed) && !ends.ended() {
        std::thread::sleep((start + period * n).saturating_duration_since(Instant::now()));
        n = n.wrapping_add(1);
        let read = arm.read_motion_into(&mut motion).and_then(|()| {
            let mut pose = home.clone();
            for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                pose.set(servo.dof, *p);
            }
            // A held leader's goal follows the hand (not its weight).
            if let Some(goal) = hold.as_mut().and_then(|h| h.goal_for(&pose)) {
                arm.command(goal)?;
            }
            Ok(pose)
        });
        let Ok(mut state) = shared.lock() else {
            return;
        };
        match read {
            Ok(pose) => {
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
    ends: &Shared,
    slot: usize,
    period: Duration,
    duration: Option<f64>,
    recording: Option<Recorder<'_>>,
    totals: &mut Totals,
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
        if ends.ended() {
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
    // The guard's clock: the leader's reading times, from the first.
    let epoch = first.2;
    let mut guard = JumpGuard::new(config.teleop.max_leader_speed_rad_s);
    let Some((mut followed, at)) =
        ease_to_leader(config, leader_config, mover, map, ends, &latest, first)?
    else {
        return Ok(());
    };
    guard.restart(&followed, at.saturating_duration_since(epoch));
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
    // The speed cap: the follower's servos move at most this fast (their
    // Profile Velocity), so a brisker leader is trailed; said when it binds.
    let cap_rad_s = config.motion.max_velocity_dps.to_radians();
    let mut last_goal: Option<(JointAngles, Instant)> = None;
    let mut read_at = Instant::now();
    let mut read_pose = mover.current().clone();
    loop {
        if ends.ended() || duration.is_some_and(|d| start.elapsed().as_secs_f64() >= d) {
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
            match guard.judge(&leader_pose, at.saturating_duration_since(epoch)) {
                Verdict::Follow => {}
                Verdict::Hold {
                    dof, speed_rad_s, ..
                } => {
                    let name = leader_config
                        .skeleton
                        .dofs()
                        .get(dof)
                        .map_or("?", |d| d.name.as_str());
                    let why = format!(
                        "the leader's {name} jumped ({:.0} °/s, faster than a hand: above {:.0} °/s); holding until its readings agree again",
                        speed_rad_s.to_degrees(),
                        config.teleop.max_leader_speed_rad_s.to_degrees()
                    );
                    // Said once for the jump; the readings until they agree
                    // are counted as held.
                    if stats
                        .holding
                        .as_deref()
                        .is_some_and(|h| h.contains("jumped"))
                    {
                        stats.held += 1;
                    } else {
                        hold(&mut stats, why);
                    }
                    continue;
                }
                Verdict::Rejoin => {
                    eprintln!(
                        "\narmctl teleop: the leader's readings agree again; easing to it (at most 0.5 rad/s)"
                    );
                    let Some((pose, at)) = ease_to_leader(
                        config,
                        leader_config,
                        mover,
                        map,
                        ends,
                        &latest,
                        (leader_pose, leader_gripper, at),
                    )?
                    else {
                        return Ok(());
                    };
                    followed = pose;
                    guard.restart(&followed, at.saturating_duration_since(epoch));
                    last_goal = None;
                    if stats.holding.take().is_some() {
                        eprintln!("armctl teleop: following again");
                    }
                    continue;
                }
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
            let now = Instant::now();
            if let Some((last, when)) = &last_goal {
                let dt = now
                    .duration_since(*when)
                    .as_secs_f64()
                    .max(period.as_secs_f64());
                let (step, dof) = step_from(last, &goal);
                let wanted = step / dt;
                if wanted > cap_rad_s
                    && stats
                        .speed_capped
                        .as_ref()
                        .is_none_or(|c| wanted.to_degrees() > c.wanted_dps)
                {
                    stats.speed_capped = Some(SpeedCapped {
                        dof: config
                            .skeleton
                            .dofs()
                            .get(dof)
                            .map_or_else(String::new, |d| d.name.clone()),
                        wanted_dps: wanted.to_degrees(),
                        cap_dps: config.motion.max_velocity_dps,
                    });
                }
            }
            match mover.move_pose(&goal) {
                Ok(sent) => {
                    sent_this_second += 1;
                    stats.clamps += sent.goals().iter().filter(|g| g.clamped).count();
                    if stats.holding.take().is_some() {
                        eprintln!("\narmctl teleop: following again");
                    }
                    last_goal = Some((goal, now));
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
        // The follower's own positions (the worst joint error is always
        // from what it reads, never from what it was sent): every cycle
        // when recording, in the recording's read; else a read of the
        // positions alone five times a second, which costs the loop under
        // 1 % of its cycles at the rate the buses allow.
        if recording.is_some() {
            let sent = mover.current().clone();
            let arm = mover.arm_mut();
            if let Err(e) = arm.read_motion_into(&mut motion) {
                return Err(on_follower(MoveError::Arm(arm.halt_for(e))));
            }
            for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                let error = (p - sent.get(servo.dof)).abs().to_degrees();
                stats.worst_error_deg = stats.worst_error_deg.max(error);
            }
        } else if read_at.elapsed() >= WORST_ERROR_PERIOD {
            read_at = Instant::now();
            read_pose.clone_from(mover.current());
            let arm = mover.arm_mut();
            if let Err(e) = arm.read_pose_into(&mut read_pose) {
                return Err(on_follower(MoveError::Arm(arm.halt_for(e))));
            }
            let sent = mover.current();
            for servo in mover.arm().servos() {
                let error = (read_pose.get(servo.dof) - sent.get(servo.dof)).abs();
                stats.worst_error_deg = stats.worst_error_deg.max(error.to_degrees());
            }
        }
        if let Some(rec) = &recording {
            let ns = crate::recording::unix_ns();
            frame.time_s = start.elapsed().as_secs_f64();
            crate::commands::record::fill(&mut frame, &motion);
            let mut leader_frame = frame.clone();
            leader_frame.position_rad.clear();
            leader_frame.velocity_rad_s.clear();
            leader_frame.effort_a.clear();
            // The leader's joints by name, as its servos are listed (the
            // gripper last).
            for name in rec.leader_names {
                match leader_config.skeleton.find_dof(name) {
                    Some(d) => leader_frame.position_rad.push(leader_pose.get(d)),
                    None => leader_frame
                        .position_rad
                        .push(leader_gripper.unwrap_or(f64::NAN)),
                }
            }
            let mut writer = rec
                .writer
                .lock()
                .map_err(|_| anyhow::anyhow!("the recording's writer failed"))?;
            writer.write_on(rec.topic, rec.names, &frame, ns)?;
            writer.write_on(rec.leader_topic, rec.leader_names, &leader_frame, ns)?;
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
            ends.post(slot, &stats);
            totals.add(&stats, sent_this_second, lag_sum_ms, lag_n);
            if let Some(rec) = &recording {
                rec.writer
                    .lock()
                    .map_err(|_| anyhow::anyhow!("the recording's writer failed"))?
                    .flush()?;
            }
            second = Instant::now();
            sent_this_second = 0;
            lag_sum_ms = 0.0;
            lag_n = 0;
            stats.clamps = 0;
            stats.held = 0;
            stats.worst_error_deg = 0.0;
            stats.speed_capped = None;
        }
    }
}

/// Eases the follower from where it stands to the leader's pose of
/// `from` (and on, while the leader moves on by more than a cycle's worth
/// of its fastest hand, up to three times) at no more than the ease-in
/// speed: the start, and a leader that jumped and whose readings agree
/// again. The pose followed last and its reading's time; `None` when the
/// run ended meanwhile.
fn ease_to_leader(
    config: &ArmConfig,
    leader_config: &ArmConfig,
    mover: &mut Mover<'_, FamilyBus>,
    map: &Mapping,
    ends: &Shared,
    latest: &dyn Fn() -> crate::exit::CliResult<(Option<Sample>, u64, Option<String>)>,
    from: Sample,
) -> crate::exit::CliResult<Option<(JointAngles, Instant)>> {
    let (mut followed, _, mut at) = from;
    // How far a hand may take the leader in one reading at the rate the
    // leader is read: caught up within that.
    let caught_up_rad = config.teleop.max_leader_speed_rad_s / EASE_RATE_HZ;
    for _ in 0..3 {
        let goal = map
            .follower_pose(leader_config, &followed, mover)
            .map_err(crate::refusals::move_error)?;
        let path = ease_over(mover.current(), &goal, config.teleop.ease_s.unwrap_or(0.0));
        let t0 = Instant::now();
        for (i, pose) in path.iter().enumerate() {
            if ends.ended() {
                return Ok(None);
            }
            std::thread::sleep(
                (t0 + Duration::from_secs_f64(i as f64 / EASE_RATE_HZ))
                    .saturating_duration_since(Instant::now()),
            );
            mover.move_pose(pose).map_err(crate::refusals::move_error)?;
        }
        // Caught up if the leader has not moved on by more than a step.
        if let (Some((now, _, now_at)), _, _) = latest()? {
            let caught_up = step_from(&followed, &now).0 <= caught_up_rad;
            followed = now;
            at = now_at;
            if caught_up {
                break;
            }
        }
    }
    Ok(Some((followed, at)))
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
