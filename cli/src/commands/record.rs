//! `armctl record FILE`: the arm's joint positions, velocities and
//! currents (the gripper's too), timestamped, at a steady rate, into an
//! MCAP file (ROS 2 bag) or CSV; until a signal or `--duration`.

use crate::connect::{self, Target};
use crate::recording::Writer;
use crate::signals;
use armctl::config::ArmConfig;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(crate) struct RecordArgs {
    /// FILE.mcap (a ROS 2 bag: sensor_msgs/JointState on /joint_states) or
    /// FILE.csv (time_s, then degrees a DOF). Never written over.
    #[arg(value_name = "FILE")]
    file: PathBuf,

    /// Frames a second.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    rate: f64,

    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,

    /// Switch torque off first, so that the arm is moved by hand (a
    /// demonstration); it stays limp.
    #[arg(long)]
    limp: bool,
}

/// How often what was recorded is written out: a recording cut short
/// loses at most this much.
const FLUSH_PERIOD: Duration = Duration::from_secs(1);

/// The summary `--json` prints.
#[derive(serde::Serialize)]
struct RecordOut {
    file: String,
    frames: usize,
    duration_s: f64,
    rate_hz: f64,
    joints: Vec<String>,
    /// How the frames kept time (the control loops' keys: each frame's
    /// read and write, lateness, late frames as `late_cycles`).
    #[serde(flatten)]
    timing: armctl::motion::cycle_stats::CycleSummary,
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &RecordArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    crate::recording::check_timing(args.rate, 1000.0, args.duration, "nothing was recorded")?;
    crate::recording::format_of(&args.file)?;
    let stop = signals::catch()?;
    let (_held, mut arm) = connect::arm(config, target)?;
    if args.limp {
        arm.set_torque(false, None)?;
    }
    let mut names: Vec<String> = arm.servos().iter().map(|s| s.dof_name.clone()).collect();
    if let Some(g) = arm.gripper() {
        names.push(g.name.clone());
    }
    let mut writer = Writer::create(&args.file, &names)?;
    let mut flushed = std::time::Instant::now();
    let recorded = armctl::motion::record::record(
        &mut arm,
        args.rate,
        args.duration.map(Duration::from_secs_f64),
        stop,
        |frame| {
            writer.write(&names, frame, crate::recording::unix_ns())?;
            // Written out every second: a recording cut short keeps all
            // but its last second.
            if flushed.elapsed() >= FLUSH_PERIOD {
                flushed = std::time::Instant::now();
                writer.flush()?;
            }
            Ok(())
        },
    );
    // What was recorded is kept, whatever ended it.
    writer.finish()?;
    let recorded = recorded.map_err(|e| match e {
        armctl::motion::record::RecordError::Arm(e) => crate::exit::CliError::from(e),
        armctl::motion::record::RecordError::Sink(e) => anyhow::anyhow!("{e}").into(),
    })?;
    let frames = recorded.frames;
    let duration_s = recorded.duration_s;
    let report = RecordOut {
        file: args.file.display().to_string(),
        frames,
        duration_s,
        rate_hz: if duration_s > 0.0 {
            (frames.saturating_sub(1)) as f64 / duration_s
        } else {
            0.0
        },
        joints: names,
        timing: recorded.timing,
    };
    if json_out {
        crate::report::json_line(out, &report)?;
    } else {
        let late = match report.timing.late_cycles {
            0 => String::new(),
            n => format!(" ({n} frames late: the bus or the disk could not keep the rate)"),
        };
        writeln!(
            out,
            "recorded {} frames in {:.2} s ({:.1} Hz) to {}{late}",
            report.frames, report.duration_s, report.rate_hz, report.file
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
