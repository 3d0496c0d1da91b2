//! `armctl replay FILE`: a recording played back through the safe path:
//! checked whole first, eased in from where the arm stands, at the
//! recorded timing (scaled by `--speed`), the last pose held at the end.

use crate::connect::{self, Target};
use crate::exit::BadInput;
use crate::signals;
use armctl::config::ArmConfig;
use armctl::motion::replay::{play, prepare, Played};
use armctl::motion::Mover;
use armctl::servo::WaitOutcome;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(crate) struct ReplayArgs {
    /// A recording: FILE.mcap (its /joint_states) or FILE.csv.
    #[arg(value_name = "FILE")]
    file: PathBuf,

    /// Play at this many times the recorded pace.
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    speed: f64,

    /// Play again and again, easing back to the start each time, until a
    /// signal.
    #[arg(long = "loop")]
    repeat: bool,

    /// Start this many seconds into the recording.
    #[arg(long, value_name = "T")]
    from: Option<f64>,

    /// End this many seconds into the recording.
    #[arg(long, value_name = "T")]
    to: Option<f64>,

    /// Go limp at the end instead of holding the last pose.
    #[arg(long)]
    release: bool,
}

/// How long the end of a replay is followed for the servos to arrive.
const SETTLE: Duration = Duration::from_secs(5);

/// The summary `--json` prints.
#[derive(serde::Serialize)]
struct ReplayOut {
    file: String,
    frames: usize,
    played: usize,
    plays: usize,
    duration_s: f64,
    outcome: &'static str,
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &ReplayArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    check_args(args)?;
    // Everything is checked before the bus is opened.
    let read = crate::recording::read(&args.file, "nothing was sent")?;
    if let Some(cut) = &read.cut_short {
        eprintln!(
            "warning: {} ends early ({cut}): {} frames read, played as they are",
            args.file.display(),
            read.recording.frames.len()
        );
    }
    // A frame in a keep-out zone is refused as `pose` refuses one: bad
    // input, exit 5, as every other fault of the file.
    let playback = prepare(config, &read.recording, args.from, args.to)
        .map_err(|e| BadInput(format!("{}: {e}", args.file.display())))?;
    let stop = signals::catch()?;
    let (_held, arm) = connect::arm(config, target)?;
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    let mut plays = 0;
    let mut played;
    let outcome = loop {
        plays += 1;
        match play(&mut mover, &playback, args.speed, stop).map_err(crate::refusals::move_error)? {
            Played::Done { frames } => played = frames,
            Played::Interrupted { frames } => {
                played = frames;
                break WaitOutcome::Interrupted;
            }
        }
        if !args.repeat {
            break mover.wait(SETTLE, stop)?;
        }
    };
    if args.release {
        mover.release()?;
    }
    let duration_s = playback.times_s.last().copied().unwrap_or(0.0) / args.speed;
    let name = match outcome {
        WaitOutcome::Arrived => "arrived",
        WaitOutcome::TimedOut => "timed out",
        WaitOutcome::Interrupted => "interrupted",
    };
    let report = ReplayOut {
        file: args.file.display().to_string(),
        frames: playback.poses.len(),
        played,
        plays,
        duration_s,
        outcome: name,
    };
    print_report(&report, args.speed, json_out, out)?;
    Ok(match outcome {
        WaitOutcome::Interrupted => crate::waiting::stopped_by_signal(mover.arm()),
        WaitOutcome::TimedOut => crate::exit::Exit::TimedOut.into(),
        WaitOutcome::Arrived => ExitCode::SUCCESS,
    })
}

/// `--speed`, `--from` and `--to`, checked before anything is read.
fn check_args(args: &ReplayArgs) -> Result<(), BadInput> {
    if !(args.speed.is_finite() && args.speed > 0.0 && args.speed <= 10.0) {
        return Err(BadInput(format!(
            "--speed must be above 0 and at most 10, got {}; nothing was sent",
            args.speed
        )));
    }
    for (flag, v) in [("--from", args.from), ("--to", args.to)] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(BadInput(format!(
                "{flag} must be a time of 0 s or more, got {v}; nothing was sent"
            )));
        }
    }
    Ok(())
}

/// What a replay did: its JSON line, or a sentence.
fn print_report(
    report: &ReplayOut,
    speed: f64,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    if json_out {
        crate::report::json_line(out, report)?;
    } else {
        writeln!(
            out,
            "replayed {} of {} frames of {} ({:.2} s at {}x){}: {}",
            report.played,
            report.frames,
            report.file,
            report.duration_s,
            speed,
            if report.plays > 1 {
                format!(", {} times", report.plays)
            } else {
                String::new()
            },
            report.outcome
        )?;
    }
    Ok(())
}
