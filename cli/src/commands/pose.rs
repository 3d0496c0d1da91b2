//! `armctl pose`: DOFs to angles (the others stay) or home, refused if the
//! pose enters a keep-out zone, clamped, one Sync Write.

use crate::connect::{self, Target};
use crate::exit::{self, BadInput};
use crate::report::{self, PoseOut};
use crate::waiting::{check_svg_path, finish_move, print_goals, timeout_of, DEFAULT_TIMEOUT_S};
use crate::{parse, signals};
use armctl::config::ArmConfig;
use armctl::motion::Mover;
use armctl::servo::WaitOutcome;
use std::io::Write;
use std::process::ExitCode;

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

/// `pose`.
pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &PoseArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if !args.home && args.angles.is_empty() {
        return Err(BadInput("name DOFs to move (NAME=DEG ...) or give --home".into()).into());
    }
    let timeout = timeout_of(args.timeout, args.wait, DEFAULT_TIMEOUT_S)?;
    check_svg_path(args.svg.as_deref())?;
    // The angles are checked against the names and limits before the bus
    // is opened.
    let mut named = config.skeleton.home_angles();
    for a in &args.angles {
        parse::assignment(&config.skeleton, &mut named, a)
            .map_err(|e| BadInput(format!("{e}; nothing sent")))?;
    }
    let stop = signals::catch()?;
    let (_sim, mut arm) = connect::arm(config, target)?;
    let mut pose = if args.home {
        config.skeleton.home_angles()
    } else {
        arm.read_angles(&config.skeleton.home_angles())?
    };
    for a in &args.angles {
        parse::assignment(&config.skeleton, &mut pose, a)
            .map_err(|e| BadInput(format!("{e}; nothing sent")))?;
    }
    // Refused before torque goes on; the move checks it again.
    armctl::motion::check_joints(config, &pose).map_err(crate::refusals::refused)?;
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    let present = mover.current().clone();
    let servos = match mover.move_joints(&pose) {
        Ok(r) => report::goals(config, &r),
        Err(e) => return Err(crate::refusals::move_error(e)),
    };
    if let Some(path) = &args.svg {
        crate::commands::render::write_svg(
            config,
            path,
            Some(&present),
            &pose,
            None,
            format!("{}: pose, from the present pose", config.name),
        )?;
    }
    let measured = if args.wait {
        Some(mover.wait(timeout, stop)?)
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
            writeln!(out, "after the move: {}", crate::waiting::outcome_name(m))?;
        }
    }
    let code = if measured == Some(WaitOutcome::TimedOut) {
        exit::Exit::TimedOut.into()
    } else {
        ExitCode::SUCCESS
    };
    finish_move(&mut mover, measured, timeout, code)
}
