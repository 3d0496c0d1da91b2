//! `armctl calibrate zero | range | check | write-limits | show | import`.
//!
//! Every step waits for a line on stdin where a person would press Enter or
//! answer, so the flows run the same from a terminal, a script or a test.
//! Nothing is written until a step completes: end of input or Ctrl-C before
//! then leaves the calibration file as it was.

mod files;

use files::{import, show, write_limits};

use crate::connect::{self, Target};
use crate::exit;
use crate::input::stdin_lines;
use crate::parse::fmt_deg;
use crate::text_table::{Align, TextTable};
use armctl::calibration::steps::{
    self, complete, entry_for, far_from_home, zero_entries, Measured, StepError, ZERO_SURPRISE_DEG,
};
use armctl::calibration::{backup_path, reversed, Calibration};
use armctl::config::ArmConfig;
use armctl::motion::Mover;
use armctl::servo::{Arm, FamilyBus, WaitOutcome};
use armctl::units::rad_to_deg;
use clap::Subcommand;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::Duration;

#[derive(Debug, Subcommand)]
pub(crate) enum Step {
    /// Torque off; put the arm in its reference pose; Enter records every servo's zero offset.
    Zero {
        /// Switch torque off without asking first (for scripts): the arm goes limp at once.
        #[arg(long)]
        yes: bool,
    },
    /// Torque off; move each joint through its whole range; Enter stores the ranges.
    Range {
        /// Switch torque off without asking first (for scripts): the arm goes limp at once.
        #[arg(long)]
        yes: bool,
    },
    /// Move each DOF a few degrees and back, ask whether it went the right way, fix those that did not.
    Check,
    /// Write the calibrated limits into the servos' Min/Max Position Limit.
    WriteLimits,
    /// Print the calibration.
    Show,
    /// Read a LeRobot calibration file (JSON: per motor id, drive_mode, homing_offset, range_min, range_max) into this config's calibration, by motor name.
    Import {
        /// The LeRobot calibration file, e.g. ~/.cache/huggingface/lerobot/calibration/robots/so101_follower/my_arm.json.
        file: std::path::PathBuf,
    },
}

impl Step {
    /// Whether the step measures the servos afresh, so it can start over
    /// from no calibration at all (and a bad file can be set aside).
    pub(crate) fn measures_afresh(&self) -> bool {
        matches!(
            self,
            Step::Zero { .. } | Step::Range { .. } | Step::Check | Step::Import { .. }
        )
    }
}

/// Where a calibration file that cannot be used is kept: `<file>.bad`.
pub(crate) fn bad_path(path: &std::path::Path) -> std::path::PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".bad");
    std::path::PathBuf::from(name)
}

fn interrupted(what: &str) -> ExitCode {
    crate::say::error(&format!(
        "{what} interrupted before it was complete; the calibration file was not touched"
    ));
    exit::Exit::Interrupted.into()
}

/// A step's error as the command line's: the servos' (their exit code),
/// or what cannot be stored (a failure, said with what to do).
fn step_error(e: StepError) -> crate::exit::CliError {
    match e {
        StepError::Arm(e) => e.into(),
        StepError::Unstorable(why) => anyhow::anyhow!("{why}").into(),
    }
}

/// A measuring step's table, as printed.
pub(crate) fn table_of(m: &Measured) -> TextTable {
    let aligns: Vec<(&str, Align)> = m
        .columns
        .iter()
        .enumerate()
        .map(|(i, c)| (*c, if i == 0 { Align::Left } else { Align::Right }))
        .collect();
    let mut t = TextTable::new(&aligns);
    for r in &m.rows {
        t.row(r.clone());
    }
    t
}

fn save(cal: &Calibration, out: &mut dyn Write) -> crate::exit::CliResult<()> {
    let had = cal.path.exists();
    cal.save().map_err(|e| {
        anyhow::anyhow!("{}: cannot write the calibration: {e}", cal.path.display())
    })?;
    if had {
        writeln!(
            out,
            "written to {} (the previous one kept as {})",
            cal.path.display(),
            backup_path(&cal.path).display()
        )?;
    } else {
        writeln!(out, "written to {}", cal.path.display())?;
    }
    Ok(())
}

fn probe(
    config: &ArmConfig,
    target: &Target,
) -> crate::exit::CliResult<(connect::Held, Arm<FamilyBus>)> {
    let connection = connect::open(config, target)?;
    let arm = Arm::probe(connection.bus, config.arm_servos(), config.arm_options())?;
    Ok((connection.held, arm))
}

/// What a step calibrates: the config's arm, at the command line's bus.
#[derive(Clone, Copy)]
struct On<'a> {
    config: &'a ArmConfig,
    target: &'a Target,
}

/// A measuring step's arm once it is limp: the person's answers, the bus
/// (held while it lasts) and the arm.
type Limp = (
    mpsc::Receiver<Option<crate::input::InputLine>>,
    connect::Held,
    Arm<FamilyBus>,
);

/// How a measuring step starts: the arm probed (nothing written), the
/// person told that it goes limp and asked (unless `yes`), torque off.
/// `None` when they did not go on.
fn go_limp(
    on: On<'_>,
    step: &str,
    yes: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<Option<Limp>> {
    let lines = stdin_lines();
    let (_sim, mut arm) = probe(on.config, on.target)?;
    if !limp_now_ok(step, yes, &lines, out)? {
        return Ok(None);
    }
    arm.set_torque(false, None)?;
    Ok(Some((lines, _sim, arm)))
}

/// Says that torque is about to go off and waits for Enter (unless `yes`):
/// a limp arm drops. Whether to go on.
fn limp_now_ok(
    step: &str,
    yes: bool,
    lines: &mpsc::Receiver<Option<crate::input::InputLine>>,
    out: &mut dyn Write,
) -> crate::exit::CliResult<bool> {
    if yes {
        return Ok(true);
    }
    writeln!(
        out,
        "`calibrate {step}` switches torque off on every servo: the arm goes limp at once and falls where gravity takes it. Hold the arm, then press Enter (`--yes` skips this question)."
    )?;
    out.flush()?;
    Ok(matches!(lines.recv(), Ok(Some(_))))
}

fn zero(on: On<'_>, yes: bool, out: &mut dyn Write) -> crate::exit::CliResult<ExitCode> {
    let config = on.config;
    let Some((lines, _sim, mut arm)) = go_limp(on, "zero", yes, out)? else {
        return Ok(interrupted("calibrate zero"));
    };
    writeln!(
        out,
        "Torque is off. Put the arm in its reference pose, the home pose of {}:",
        config.path.display()
    )?;
    let mut t = TextTable::new(&[("DOF", Align::Left), ("angle°", Align::Right)]);
    for s in arm.servos() {
        t.row(vec![
            s.dof_name.clone(),
            fmt_deg(rad_to_deg(config.skeleton.dof(s.dof).home_rad)),
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(
        out,
        "(`armctl render -o home.svg` draws it.) Then press Enter."
    )?;
    out.flush()?;
    if !matches!(lines.recv(), Ok(Some(_))) {
        return Ok(interrupted("calibrate zero"));
    }
    let mut ticks = arm.present_ticks()?;
    // Far from what the config expects: most likely not the home pose.
    // Ask again until the offsets look right or the person says `yes`.
    loop {
        let far = far_from_home(&config.skeleton, arm.servos(), &ticks, ZERO_SURPRISE_DEG);
        if far.is_empty() {
            break;
        }
        for (dof, deg) in &far {
            writeln!(
                out,
                "warning: {dof} is {deg:.0}° from where the config expects it at home (over {ZERO_SURPRISE_DEG:.0}°)"
            )?;
        }
        if yes {
            break;
        }
        writeln!(
            out,
            "Is the arm in its home pose? Put it there and press Enter to measure again, or type `yes` and Enter to record these offsets."
        )?;
        out.flush()?;
        match lines.recv() {
            Ok(Some(l)) if l.text.as_deref().map(str::trim) == Ok("yes") => break,
            Ok(Some(_)) => ticks = arm.present_ticks()?,
            _ => return Ok(interrupted("calibrate zero")),
        }
    }
    // The zero is in Present Position's ticks, which count the Homing
    // Offset the servo runs with: recorded with it, or (where the family
    // calibrates its own zero) made the Homing Offset, written at the
    // next connect.
    let homing = arm.homing_offsets()?;
    let measured = zero_entries(
        &config.skeleton,
        config.calibration_to_edit(),
        arm.servos(),
        &ticks,
        &homing,
    );
    write!(out, "{}", table_of(&measured).render())?;
    save(&measured.calibration, out)?;
    Ok(ExitCode::SUCCESS)
}

fn range(on: On<'_>, yes: bool, out: &mut dyn Write) -> crate::exit::CliResult<ExitCode> {
    let config = on.config;
    let Some((lines, _sim, mut arm)) = go_limp(on, "range", yes, out)? else {
        return Ok(interrupted("calibrate range"));
    };
    let servos = arm.servos().to_vec();
    let mut trackers = steps::start_sweep(&mut arm).map_err(step_error)?;
    writeln!(
        out,
        "Torque is off. Move each joint through its whole range, then press Enter."
    )?;
    out.flush()?;
    let live = std::io::stderr().is_terminal();
    let mut drawn = 0;
    let ended = loop {
        match lines.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(_)) => break true,
            Ok(None) | Err(mpsc::RecvTimeoutError::Disconnected) => break false,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        steps::track(&mut trackers, &mut arm).map_err(step_error)?;
        if live {
            // A live table on the terminal, redrawn in place.
            let mut table = TextTable::new(&[
                ("DOF", Align::Left),
                ("now", Align::Right),
                ("min", Align::Right),
                ("max", Align::Right),
            ]);
            for (s, t) in servos.iter().zip(&trackers) {
                let (lo, hi) = t.range();
                table.row(vec![
                    s.dof_name.clone(),
                    t.current().to_string(),
                    lo.to_string(),
                    hi.to_string(),
                ]);
            }
            let text = table.render();
            if drawn > 0 {
                eprint!("\x1b[{drawn}A");
            }
            eprint!("{text}");
            drawn = text.lines().count();
        }
    };
    if !ended {
        return Ok(interrupted("calibrate range"));
    }
    let measured = steps::finish_sweep(
        &config.skeleton,
        config.calibration_to_edit(),
        &mut trackers,
        &mut arm,
    )
    .map_err(step_error)?;
    write!(out, "{}", table_of(&measured).render())?;
    for line in &measured.notes {
        writeln!(out, "{line}")?;
    }
    save(&measured.calibration, out)?;
    Ok(ExitCode::SUCCESS)
}

fn check(
    config: &ArmConfig,
    target: &Target,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let lines = stdin_lines();
    let stop = crate::signals::catch()?;
    let (_sim, arm) = probe(config, target)?;
    // The moves go through the safe path (the keep-out zones, the limits),
    // and a signal stops them, as every move of armctl.
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    let start = mover.current().clone();
    let step = 5f64.to_radians();
    let mut cal = config.calibration_to_edit();
    let mut fixed = Vec::new();
    for s in mover.arm().servos().to_vec() {
        let limits = config.skeleton.dof(s.dof).limits;
        let here = start.get(s.dof);
        let delta = if here + step <= limits.max_rad {
            step
        } else {
            -step
        };
        let mut pose = start.clone();
        pose.set(s.dof, here + delta);
        writeln!(
            out,
            "{}: moving {}{}° and back — it should move {}. Did it? [y/n]",
            s.dof_name,
            if delta > 0.0 { "+" } else { "" },
            fmt_deg(rad_to_deg(delta)),
            config.hand_moves(&start, s.dof, delta)
        )?;
        out.flush()?;
        for goal in [&pose, &start] {
            mover
                .move_joints(goal)
                .map_err(crate::refusals::move_error)?;
            if mover.wait(Duration::from_secs(3), stop)? == WaitOutcome::Interrupted {
                return Ok(crate::waiting::stopped_by_signal(mover.arm()));
            }
        }
        let answer = match lines.recv() {
            Ok(Some(a)) => a
                .text
                .unwrap_or_else(|e| format!("({e})"))
                .trim()
                .to_lowercase(),
            _ => return Ok(interrupted("calibrate check")),
        };
        match answer.as_str() {
            "y" | "yes" => {}
            "n" | "no" => {
                let home_rad = config.skeleton.dof(s.dof).home_rad;
                let e = reversed(s.spec.table(), &entry_for(&cal, &s), home_rad);
                fixed.push(s.dof_name.clone());
                cal.set(e);
            }
            other => {
                return Err(crate::exit::BadInput(format!(
                    "{}: answer `y` or `n`, got `{}`; nothing was written",
                    s.dof_name,
                    crate::text::quoted(other)
                ))
                .into())
            }
        }
    }
    if fixed.is_empty() {
        writeln!(out, "every DOF moved the right way")?;
        return Ok(ExitCode::SUCCESS);
    }
    writeln!(out, "direction reversed for: {}", fixed.join(", "))?;
    complete(&mut cal, mover.arm().servos());
    save(&cal, out)?;
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    step: &Step,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let path = &config.calibration_path;
    match step {
        Step::WriteLimits => return write_limits(config, target, json_out, out),
        Step::Show if json_out => {
            let line = crate::report::CalibrationOut::of(path, config.calibration.as_ref(), false);
            crate::report::json_line(out, &line)?;
            return Ok(ExitCode::SUCCESS);
        }
        _ => {}
    }
    // With --json the steps talk to the person on stderr; stdout gets the
    // calibration as the step left it.
    let before = std::fs::read(path).ok();
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    let code = match step {
        Step::Zero { yes } => zero(On { config, target }, *yes, text)?,
        Step::Range { yes } => range(On { config, target }, *yes, text)?,
        Step::Check => check(config, target, text)?,
        Step::Import { file } => import(config, file, text)?,
        Step::Show | Step::WriteLimits => show(config, text)?,
    };
    if json_out && code == ExitCode::SUCCESS {
        let after = std::fs::read(path).ok();
        let cal = Calibration::load(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read it back: {e}", path.display()))?;
        let line = crate::report::CalibrationOut::of(path, cal.as_ref(), before != after);
        crate::report::json_line(out, &line)?;
    }
    Ok(code)
}
