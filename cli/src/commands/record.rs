//! `armctl record FILE`: the arm's joint positions, velocities and
//! currents (the gripper's too), timestamped, at a steady rate, into an
//! MCAP file (ROS 2 bag) or CSV; until a signal or `--duration`.

use crate::connect::{self, Target};
use crate::recording::Writer;
use crate::signals;
use armctl::config::ArmConfig;
use armctl::record::Frame;
use armctl::servo::Motion;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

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
/// How often the servos' health is checked while recording.
const HEALTH_PERIOD: Duration = Duration::from_millis(500);

/// The summary `--json` prints.
#[derive(serde::Serialize)]
struct RecordOut {
    file: String,
    frames: usize,
    duration_s: f64,
    rate_hz: f64,
    joints: Vec<String>,
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &RecordArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    crate::recording::check_timing(args.rate, 1000.0, args.duration, "nothing was recorded")?;
    crate::recording::Format::of(&args.file)?;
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
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let mut motion = Motion::default();
    let mut frame = Frame::default();
    let start = Instant::now();
    let (mut flushed, mut checked) = (start, start);
    let mut frames = 0usize;
    let result = loop {
        if stop.load(Ordering::Relaxed)
            || args
                .duration
                .is_some_and(|d| start.elapsed().as_secs_f64() >= d)
        {
            break Ok(());
        }
        let due = start + period * frames as u32;
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        if let Err(e) = arm.read_motion_into(&mut motion) {
            break Err(crate::exit::CliError::from(arm.halt_for(e)));
        }
        let unix_ns = crate::recording::unix_ns();
        frame.time_s = start.elapsed().as_secs_f64();
        fill(&mut frame, &motion);
        writer.write(&names, &frame, unix_ns)?;
        frames += 1;
        if flushed.elapsed() >= FLUSH_PERIOD {
            flushed = Instant::now();
            writer.flush()?;
        }
        if checked.elapsed() >= HEALTH_PERIOD {
            checked = Instant::now();
            if let Err(e) = arm.check_health() {
                break Err(crate::exit::CliError::from(arm.halt_for(e)));
            }
        }
    };
    // What was recorded is kept, whatever ended it.
    writer.finish()?;
    result?;
    let duration_s = frame.time_s;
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
    };
    if json_out {
        crate::report::json_line(out, &report)?;
    } else {
        writeln!(
            out,
            "recorded {} frames in {:.2} s ({:.1} Hz) to {}",
            report.frames, report.duration_s, report.rate_hz, report.file
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A frame from the servos' motion, the gripper's last.
pub(crate) fn fill(frame: &mut Frame, motion: &Motion) {
    frame.position_rad.clear();
    frame.velocity_rad_s.clear();
    frame.effort_a.clear();
    frame.position_rad.extend(&motion.position_rad);
    frame.velocity_rad_s.extend(&motion.velocity_rad_s);
    frame
        .effort_a
        .extend(motion.current_a.iter().map(|c| c.unwrap_or(f64::NAN)));
    if let Some(g) = &motion.gripper {
        frame.position_rad.push(g.position_rad);
        frame.velocity_rad_s.push(g.velocity_rad_s);
        frame.effort_a.push(g.current_a.unwrap_or(f64::NAN));
    }
}
