//! `armctl teleop --leader LEADER.toml`: a leader arm moved by hand (its
//! servos limp) drives this config's arm, joint by joint: each cycle the
//! leader is read in one sync read on its own bus and thread, and the
//! follower's goals go through the safe path in one Sync Write on its bus.
//! The loop is the library's (`armctl::motion::teleop`): this command
//! opens the arms, hands them over, and shows what the loop says.

mod report;

use crate::connect::{self, Target};
use crate::exit::BadInput;
use crate::recording::Writer;
use armctl::config::ArmConfig;
use armctl::motion::teleop::{
    prepare_leader, Mapping, MappingError, Pair, TeleopError, TeleopOptions, Totals,
};
use armctl::motion::Mover;
use armctl::servo::{Arm, FamilyBus};
use report::{report_while, Board, Reporter};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Duration;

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
            crate::recording::format_of(r).is_ok_and(|f| f == crate::recording::Format::Csv)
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
        crate::recording::format_of(r)?;
    }
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 10.0) {
        return Err(BadInput(format!(
            "--scale must be above 0 and at most 10, got {}; nothing was sent",
            args.scale
        )));
    }
    Ok(())
}

/// Drives every pair, each on threads of its own (the leader's reads, the
/// follower's cycle: the library's), this thread reporting their figures;
/// any pair's failure stops them all.
fn drive(
    pairs: &[PairConfig<'_>],
    args: &TeleopArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    // Every mapping checked before any bus is opened.
    let maps = mappings(pairs, args)?;
    let stop = crate::signals::catch()?;
    let (held, mut arms) = open_arms(pairs)?;
    let mut opened: Vec<Pair<'_, '_, FamilyBus>> = arms
        .iter_mut()
        .zip(pairs)
        .zip(maps)
        .map(|(((follower, leader), p), mapping)| Pair {
            label: p.label.clone(),
            follower,
            leader,
            leader_config: p.leader,
            mapping,
        })
        .collect();
    let writer = match &args.record {
        Some(r) if opened.len() == 1 => {
            Some(Writer::create(r, &opened[0].follower.arm().joint_names())?)
        }
        Some(r) => Some(Writer::create(r, &[])?),
        None => None,
    };
    let writer = writer.map(Mutex::new);
    let board = Board::new(opened.len());
    let mut reporters: Vec<Reporter<'_>> = opened
        .iter()
        .enumerate()
        .map(|(slot, pair)| Reporter::new(slot, pair, &board, writer.as_ref()))
        .collect();
    let options = TeleopOptions {
        rate_hz: args.rate,
        duration: args.duration.map(Duration::from_secs_f64),
        record: args.record.is_some(),
    };
    let (results, reported) = std::thread::scope(|scope| {
        let run = scope.spawn(|| {
            let mut observers: Vec<&mut dyn armctl::motion::teleop::Observer> = reporters
                .iter_mut()
                .map(|r| r as &mut dyn armctl::motion::teleop::Observer)
                .collect();
            armctl::motion::teleop::run_pairs(&mut opened, &options, stop, &mut observers)
        });
        let reported = report_while(&run, &board, pairs, json_out, out);
        (run.join(), reported)
    });
    if let Some(w) = writer {
        w.into_inner()
            .map_err(|_| anyhow::anyhow!("the recording's writer failed"))?
            .finish()?;
    }
    let results = results.map_err(|_| anyhow::anyhow!("the pairs' thread failed"))?;
    let totals = totals_of(pairs, results)?;
    reported?;
    if json_out {
        report::totals(pairs, &totals, out)?;
    }
    drop(opened);
    say_stopped(pairs, &arms);
    drop(held);
    Ok(ExitCode::SUCCESS)
}

/// Each pair's mapping, checked before any bus is opened: joint by joint
/// (the leader's DOFs by name), or by the tool's pose with `--cartesian`.
fn mappings(pairs: &[PairConfig<'_>], args: &TeleopArgs) -> crate::exit::CliResult<Vec<Mapping>> {
    pairs
        .iter()
        .map(|p| {
            Mapping::of(p.follower, p.leader, args.cartesian, args.scale).map_err(|e| match e {
                MappingError::Chain(e) => e.into(),
                e => BadInput(named(p, &e)).into(),
            })
        })
        .collect()
}

/// What must outlive a pair's arms: the leader's bus and the follower's.
type Held = (connect::Held, connect::Held);

/// A pair's arms: the follower's mover and the leader.
type Arms<'c> = (Mover<'c, FamilyBus>, Arm<FamilyBus>);

/// Each pair's arms: the leader prepared to be moved by hand (said where
/// it holds itself at a current), the follower's torque on where it stands.
fn open_arms<'c>(pairs: &[PairConfig<'c>]) -> crate::exit::CliResult<(Vec<Held>, Vec<Arms<'c>>)> {
    let mut held = Vec::with_capacity(pairs.len());
    let mut arms = Vec::with_capacity(pairs.len());
    for p in pairs {
        let (leader_held, mut leader) = connect::arm(p.leader, &p.leader_target)?;
        if let Some(ma) = prepare_leader(&mut leader, p.leader)? {
            eprintln!(
                "armctl teleop: the leader{} holds itself at {ma} mA; move it by hand",
                of_pair(&p.label)
            );
        }
        let (follower_held, arm) = connect::arm(p.follower, &p.target)?;
        let follower = Mover::new(p.follower, arm).map_err(crate::refusals::move_error)?;
        held.push((leader_held, follower_held));
        arms.push((follower, leader));
    }
    Ok((held, arms))
}

/// Each pair's totals, or the first failure (a pair's name said where
/// there are several; a leader's failure with the options that reach it).
fn totals_of(
    pairs: &[PairConfig<'_>],
    results: Vec<Result<Totals, TeleopError>>,
) -> crate::exit::CliResult<Vec<Totals>> {
    let mut totals = Vec::with_capacity(results.len());
    let mut failure = None;
    for (p, r) in pairs.iter().zip(results) {
        match r {
            Ok(t) => totals.push(t),
            Err(e) => {
                if !p.label.is_empty() {
                    eprintln!(
                        "\narmctl teleop: {} failed; every pair was stopped",
                        p.label
                    );
                }
                let leader = e.is_the_leaders().then(|| leader_options(p));
                failure.get_or_insert(crate::exit::CliError::Teleop {
                    error: Box::new(e),
                    leader,
                });
            }
        }
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(totals),
    }
}

/// How each follower stopped, and where a leader holds itself.
fn say_stopped(pairs: &[PairConfig<'_>], arms: &[Arms<'_>]) {
    for ((follower, _), p) in arms.iter().zip(pairs) {
        eprintln!(
            "\narmctl teleop: stopped{}; {}",
            if p.label.is_empty() {
                String::new()
            } else {
                format!(" {}", p.label)
            },
            crate::waiting::stop_text(follower.arm())
        );
        if let Some(ma) = p.leader.teleop.hold_current_ma {
            eprintln!(
                "armctl teleop: the leader holds itself where it is at {ma} mA (`armctl -c {} torque off` lets it go limp)",
                p.leader.path.display()
            );
        }
    }
}

/// The options another command reaches this pair's leader with: its
/// config, and the port it was given (or the dry run it is).
fn leader_options(p: &PairConfig<'_>) -> String {
    let mut options = format!("-c {}", p.leader.path.display());
    match &p.leader_target.port {
        Some(port) => options.push_str(&format!(" --port {}", port.display())),
        None if p.leader_target.dry_run => options.push_str(" --dry-run"),
        None => {}
    }
    options
}

/// " of LABEL" where there are several pairs.
fn of_pair(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!(" of {label}")
    }
}

/// A pair's message with the pair named, where there are several.
fn named(pair: &PairConfig<'_>, e: &dyn std::fmt::Display) -> String {
    if pair.label.is_empty() {
        e.to_string()
    } else {
        format!("{}: {e}", pair.label)
    }
}
