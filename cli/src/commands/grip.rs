//! `armctl grip open|close|POSITION`: the gripper, with its current limit.

use crate::connect::{self, Target};
use crate::exit::{self, BadInput};
use crate::signals;
use armctl::config::ArmConfig;
use armctl::servo::gripper::GripOutcome;
use std::io::Write;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct GripArgs {
    /// `open`, `close`, or a position: metres of opening for a gripper with
    /// an `opening` map, degrees of its servo otherwise.
    #[arg(value_name = "open|close|POSITION", allow_negative_numbers = true)]
    goal: String,

    /// Grip with this current, mA (default: the config's `current_limit_ma`).
    #[arg(long, value_name = "MA", allow_negative_numbers = true)]
    current_ma: Option<f64>,

    /// Follow the gripper until it is open, closed, or holding an object.
    #[arg(long)]
    wait: bool,

    /// With --wait: give up after this many seconds (default 5).
    #[arg(long, value_name = "S")]
    timeout: Option<f64>,
}

/// How long `grip --wait` follows the gripper unless told.
const DEFAULT_TIMEOUT_S: f64 = 5.0;

/// One grip, as `--json` prints it.
#[derive(serde::Serialize)]
struct GripOut {
    goal: String,
    goal_ticks: i64,
    /// The goal in the config's units (`unit`).
    goal_position: f64,
    unit: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    current_ma: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    outcome: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    position_ticks: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    holding_current_ma: Option<f64>,
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    args: &GripArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    // Everything is checked before the bus is opened.
    let g = config.gripper.as_ref().ok_or_else(|| {
        BadInput(format!(
            "{}: the config has no [gripper]; nothing was sent",
            config.path.display()
        ))
    })?;
    let position = g
        .position_for(&args.goal)
        .map_err(|e| BadInput(format!("grip: {e}; nothing was sent")))?;
    let model = g.servo.spec.model;
    let current_units = args
        .current_ma
        .map(|ma| g.current_units_for(ma))
        .transpose()
        .map_err(|e| BadInput(format!("--current-ma: {e}; nothing was sent")))?;
    let timeout = crate::waiting::timeout_of(args.timeout, args.wait, DEFAULT_TIMEOUT_S)?;
    let stop = signals::catch()?;
    let (_sim, mut arm) = connect::arm(config, target)?;
    arm.set_torque(true, Some(&[g.servo.spec.id]))?;
    let ticks = g.servo.spec.ticks_for(g.angle_rad(position));
    let sent = match arm.grip(ticks, current_units) {
        Ok(t) => t,
        Err(e) => return Err(arm.halt_for(e).into()),
    };
    let ma_of = |units: i64| model.current_ma_per_unit().map(|u| units as f64 * u);
    let outcome = if args.wait {
        Some(arm.wait_grip(timeout, stop)?)
    } else {
        None
    };
    let report = GripOut {
        goal: args.goal.clone(),
        goal_ticks: sent,
        goal_position: position,
        unit: g.unit(),
        current_ma: current_units
            .or(g.servo.current_limit_units)
            .and_then(ma_of),
        outcome: outcome.map(GripOutcome::name),
        position_ticks: match outcome {
            Some(GripOutcome::Holding { position_ticks, .. }) => Some(position_ticks),
            _ => None,
        },
        holding_current_ma: match outcome {
            Some(GripOutcome::Holding { current_units, .. }) => ma_of(current_units.abs()),
            _ => None,
        },
    };
    if json_out {
        crate::report::json_line(out, &report)?;
    } else {
        print_text(g, &report, outcome, out)?;
    }
    Ok(ended(outcome, timeout, &arm))
}

/// The grip in words: the goal, and how it ended when followed.
fn print_text(
    g: &armctl::config::GripperConfig,
    report: &GripOut,
    outcome: Option<GripOutcome>,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    writeln!(
        out,
        "{}: {} ({} {}, {} ticks){}",
        g.servo.name,
        report.goal,
        report.goal_position,
        report.unit,
        report.goal_ticks,
        report
            .current_ma
            .map_or_else(String::new, |ma| format!(", gripping with {ma:.0} mA"))
    )?;
    if let Some(o) = outcome {
        match o {
            GripOutcome::Holding { position_ticks, .. } => writeln!(
                out,
                "holding an object at {position_ticks} ticks ({:.4} {}){}",
                g.position(g.servo.spec.angle_of(position_ticks)),
                g.unit(),
                report
                    .holding_current_ma
                    .map_or_else(String::new, |ma| format!(", pressing with {ma:.0} mA"))
            )?,
            other => writeln!(out, "{}", other.name())?,
        }
    }
    Ok(())
}

/// The exit code of a grip followed to its end: a signal or a timeout said
/// (the arm stopped).
fn ended<B: armctl::servo::ServoBus>(
    outcome: Option<GripOutcome>,
    timeout: std::time::Duration,
    arm: &armctl::servo::Arm<B>,
) -> ExitCode {
    match outcome {
        Some(GripOutcome::Interrupted) => {
            crate::say::error(&format!(
                "interrupted by {}; {}",
                signals::name(),
                crate::waiting::stop_text(arm)
            ));
            exit::Exit::Interrupted.into()
        }
        Some(GripOutcome::TimedOut) => {
            crate::say::error(&format!(
                "the gripper had not arrived after {} s; {}",
                timeout.as_secs_f64(),
                crate::waiting::stop_text(arm)
            ));
            exit::Exit::TimedOut.into()
        }
        _ => ExitCode::SUCCESS,
    }
}
