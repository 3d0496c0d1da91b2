//! `armctl status`, `torque` and `reboot`.

use crate::connect::{self, Target};
use crate::exit::CliError;
use crate::parse::fmt_deg;
use crate::text_table::{Align, TextTable};
use armctl::config::ArmConfig;
use armctl::servo::FaultClearing;
use armctl::units::rad_to_deg;
use clap::ValueEnum;
use std::io::Write;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum OnOff {
    On,
    Off,
}

#[derive(Debug, clap::Args)]
pub(crate) struct TorqueArgs {
    /// `on` (hold) or `off` (limp).
    state: OnOff,
    /// DOFs (all if none named).
    dofs: Vec<String>,
}

#[derive(Debug, clap::Args)]
pub(crate) struct RebootArgs {
    /// DOFs (all if none named).
    dofs: Vec<String>,

    /// Switch torque back on afterwards (safe start: each servo holds where
    /// it stands). Without it the servos stay limp, as a reboot leaves them.
    #[arg(long)]
    torque_on: bool,
}

#[derive(Debug, clap::Args)]
pub(crate) struct StatusArgs {
    /// Keep reading: a live table (with --json, an object a reading) until
    /// Ctrl-C, which ends it (exit 0).
    #[arg(long)]
    watch: bool,

    /// With --watch: readings a second.
    #[arg(long, value_name = "HZ", default_value_t = 2.0, requires = "watch")]
    rate: f64,
}

pub(crate) fn status(
    config: &ArmConfig,
    target: &Target,
    args: &StatusArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if args.watch {
        return watch(config, target, args.rate, json_out, out);
    }
    let (readings, _sim) = readings(config, target)?;
    report(readings, json_out, out)
}

/// `status --watch`: the table again every 1/`rate` s on one connection,
/// drawn over the last on a terminal, until a signal.
fn watch(
    config: &ArmConfig,
    target: &Target,
    rate: f64,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    use std::io::IsTerminal;
    if !(rate.is_finite() && rate > 0.0 && rate <= 50.0) {
        return Err(crate::exit::BadInput(format!(
            "--rate must be above 0 and at most 50 readings a second, got {rate}; nothing was sent"
        ))
        .into());
    }
    let stop = crate::signals::catch()?;
    let connection = connect::open(config, target)?;
    let mut arm =
        armctl::servo::Arm::unchecked(connection.bus, config.arm_servos(), config.arm_options());
    if let Some(g) = &config.gripper {
        // A gripper that does not answer is shown as silent in its row.
        let _ = arm.attach_gripper(g.servo.clone());
    }
    let redraw = !json_out && std::io::stdout().is_terminal();
    let period = std::time::Duration::from_secs_f64(1.0 / rate);
    let start = std::time::Instant::now();
    let mut n: u32 = 0;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let readings = arm.status_each();
        if redraw {
            // Home and clear: the table in place of the last.
            write!(out, "\x1b[H\x1b[2J")?;
        }
        if !json_out {
            writeln!(
                out,
                "{} — every {:.1} s, Ctrl-C ends",
                config.path.display(),
                period.as_secs_f64()
            )?;
        }
        // A fault or a silent servo is shown, not an end: the watch goes on.
        if let Err(e) = report(readings, json_out, out) {
            if !json_out {
                writeln!(out, "{:#}", e)?;
            }
        }
        out.flush()?;
        n = n.saturating_add(1);
        let next = start + period * n;
        while std::time::Instant::now() < next && !stop.load(std::sync::atomic::Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
    drop(arm);
    drop(connection.held);
    Ok(ExitCode::SUCCESS)
}

/// One status: the table or JSON, and the exit code the readings give.
fn report(
    readings: Vec<armctl::servo::ServoReading>,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let rows: Vec<_> = readings
        .iter()
        .filter_map(|r| r.status.as_ref().ok())
        .collect();
    let silent: Vec<_> = readings
        .iter()
        .filter_map(|r| r.status.as_ref().err().map(|e| (r, with_causes(e))))
        .collect();
    if json_out {
        let report = crate::report::StatusReport {
            servos: rows
                .iter()
                .copied()
                .map(crate::report::StatusOut::of)
                .collect(),
            silent: silent
                .iter()
                .map(|(r, e)| crate::report::SilentOut {
                    id: r.id,
                    dof: r.dof_name.clone(),
                    model: r.model.name(),
                    error: e.clone(),
                })
                .collect(),
        };
        crate::report::json_line(out, &report)?;
    } else {
        table(&readings, out)?;
    }
    // The table shows who answered; the exit code and the message say who
    // did not, and which report a hardware error (the table's code for a
    // fault: a script that checks `status` sees it).
    let faults: Vec<_> = rows.iter().filter_map(|r| r.fault()).collect();
    match readings.into_iter().find_map(|r| r.status.err()) {
        Some(e) => Err(e.into()),
        None if !faults.is_empty() => Err(armctl::servo::ArmError::Hardware(faults).into()),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// An error and its causes, as `error:` lines print them.
fn with_causes(e: &dyn std::error::Error) -> String {
    std::iter::successors(Some(e), |e| e.source())
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(": ")
}

/// Every servo's reading. A full connect checks the whole arm; when a
/// servo is silent, the others are read one by one all the same.
fn readings(
    config: &ArmConfig,
    target: &Target,
) -> crate::exit::CliResult<(Vec<armctl::servo::ServoReading>, connect::Held)> {
    match connect::arm_deferring_settings(config, target) {
        Ok((held, mut arm)) => {
            // A reading works whatever the servos hold; what the config
            // would change is said, with the command that lets it.
            for p in arm.pending_settings() {
                eprintln!(
                    "note: {} differs from the config; it is written once torque is off (`armctl torque off`, holding the arm)",
                    pending_text(p)
                );
            }
            Ok((arm.status_each(), held))
        }
        Err(e) if crate::say::is_silent(&e) => {
            let connection = connect::open(config, target)?;
            let mut arm = armctl::servo::Arm::unchecked(
                connection.bus,
                config.arm_servos(),
                config.arm_options(),
            );
            // Attaching reads the gripper: it may be the silent one, and is
            // then reported in its place after the others.
            let gripper_silent = config.gripper.as_ref().and_then(|g| {
                arm.attach_gripper(g.servo.clone())
                    .err()
                    .map(|e| armctl::servo::ServoReading {
                        id: g.servo.spec.id,
                        dof_name: g.servo.name.clone(),
                        model: g.servo.spec.model,
                        status: Err(e),
                    })
            });
            let mut readings = arm.status_each();
            readings.extend(gripper_silent);
            Ok((readings, connection.held))
        }
        Err(e) => Err(e),
    }
}

/// The status table: every servo that answered, and a row for each that
/// did not.
fn table(
    readings: &[armctl::servo::ServoReading],
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    let mut t = TextTable::new(&[
        ("id", Align::Right),
        ("DOF", Align::Left),
        ("model", Align::Left),
        ("position°", Align::Right),
        ("ticks", Align::Right),
        ("temp °C", Align::Right),
        ("volts", Align::Right),
        ("load", Align::Right),
        ("torque", Align::Left),
        ("hardware error", Align::Left),
    ]);
    for reading in readings {
        let r = match &reading.status {
            Ok(r) => r,
            Err(_) => {
                let mut row = vec![
                    reading.id.to_string(),
                    reading.dof_name.clone(),
                    reading.model.name().to_string(),
                ];
                row.extend(std::iter::repeat_n("—".to_string(), 6));
                row.push("NO REPLY".to_string());
                t.row(row);
                continue;
            }
        };
        let names = r.model.table().hardware_error_names(r.hardware_error);
        let dof = if r.shadow_of.is_some() {
            format!("{} (shadow)", r.dof_name)
        } else {
            r.dof_name.clone()
        };
        let model = r.model;
        t.row(vec![
            r.id.to_string(),
            dof,
            model.name().to_string(),
            fmt_deg(rad_to_deg(r.position_rad)),
            r.position_ticks.to_string(),
            r.temperature_c.to_string(),
            format!("{:.1}", r.voltage_v),
            r.load.to_string(),
            if r.torque_on { "on" } else { "off" }.to_string(),
            if names.is_empty() {
                "—".to_string()
            } else {
                names.join(", ")
            },
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(())
}

pub(crate) fn torque(
    config: &ArmConfig,
    target: &Target,
    args: &TorqueArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let on = args.state == OnOff::On;
    // Torque off works whatever the servos hold (a new calibration's
    // offsets, say): it is what lets them be written, and it writes them.
    let ids = connect::ids_of(config, &args.dofs)?;
    let (_sim, mut arm) = if on {
        connect::arm(config, target)?
    } else {
        connect::arm_deferring_settings(config, target)?
    };
    arm.set_torque(on, ids.as_deref())?;
    let written = if on {
        Vec::new()
    } else {
        arm.write_pending_settings()?
    };
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    for w in &written {
        writeln!(
            text,
            "wrote the config's setting now that torque is off: {}",
            pending_text(w)
        )?;
    }
    for p in arm.pending_settings() {
        writeln!(
            text,
            "still to write (its torque is on): {}",
            pending_text(p)
        )?;
    }
    let torque = if on { "on" } else { "off" };
    if json_out {
        let dofs = chosen_dofs(config, &args.dofs);
        crate::report::json_line(out, &crate::report::TorqueOut { torque, dofs })?;
    } else {
        writeln!(out, "torque {torque} on {}", which(&args.dofs))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A pending EEPROM setting in a person's words: which servo, what it
/// holds, what the config wants.
fn pending_text(p: &armctl::servo::ArmError) -> String {
    use armctl::servo::ArmError;
    match p {
        ArmError::SettingNeedsTorqueOff {
            id,
            dof,
            setting,
            found,
            wanted,
        } => format!("servo {id} ({dof}): {setting} {found} → {wanted}"),
        ArmError::LimitsNeedTorqueOff {
            id,
            dof,
            found,
            wanted,
        } => format!(
            "servo {id} ({dof}): Min/Max Position Limit {}–{} → {}–{}",
            found.0, found.1, wanted.0, wanted.1
        ),
        other => other.to_string(),
    }
}

/// The DOFs a command names, or every servo's.
fn chosen_dofs(config: &ArmConfig, dofs: &[String]) -> Vec<String> {
    if dofs.is_empty() {
        config
            .arm_servos()
            .into_iter()
            .map(|s| s.dof_name)
            .collect()
    } else {
        dofs.to_vec()
    }
}

/// "every servo", or the DOFs named.
fn which(dofs: &[String]) -> String {
    if dofs.is_empty() {
        "every servo".to_string()
    } else {
        dofs.join(", ")
    }
}

pub(crate) fn reboot(
    config: &ArmConfig,
    target: &Target,
    args: &RebootArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if !config.bus.family.has_reboot() {
        crate::say::error(&format!(
            "the {} protocol has no reboot instruction (nothing was sent): `armctl clear-fault` clears a hardware error on these servos, by {}",
            config.bus.family,
            config.servo_table().fault_clearing.describe()
        ));
        return Ok(crate::exit::Exit::BadInput.into());
    }
    clear(config, target, args, Clear::Reboot, json_out, out)
}

/// `armctl clear-fault`: the family's way of clearing a hardware error (a
/// reboot on Dynamixel, torque switched on again on Feetech).
pub(crate) fn clear_fault(
    config: &ArmConfig,
    target: &Target,
    args: &RebootArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    clear(config, target, args, Clear::FamilysWay, json_out, out)
}

/// Which command clears.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Clear {
    /// `reboot`: the Reboot instruction.
    Reboot,
    /// `clear-fault`: whatever the family does.
    FamilysWay,
}

fn clear(
    config: &ArmConfig,
    target: &Target,
    args: &RebootArgs,
    how: Clear,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let clearing = config.servo_table().fault_clearing;
    let ids = connect::ids_of(config, &args.dofs)?;
    let connection = connect::open(config, target)?;
    // Clearing must work while servos report hardware errors, so the arm
    // is not connected (which would refuse nothing, but checks limits).
    let mut arm =
        armctl::servo::Arm::unchecked(connection.bus, config.arm_servos(), config.arm_options());
    let chosen = |id: u8| ids.as_ref().is_none_or(|w| w.contains(&id));
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    let (before_word, after_word, done) = words(how, clearing);
    // What each servo reported before: the reason it is cleared.
    let before = match arm.refresh_faults() {
        Ok(faults) => {
            let faults: Vec<_> = faults.iter().filter(|f| chosen(f.id)).cloned().collect();
            if faults.is_empty() && !json_out {
                writeln!(text, "no hardware error {before_word}")?;
            }
            for f in &faults {
                writeln!(text, "{before_word}: {f}")?;
            }
            Some(faults)
        }
        Err(e) => {
            writeln!(
                text,
                "{before_word}, the errors could not be read: {:#}",
                CliError::from(e)
            )?;
            None
        }
    };
    match how {
        Clear::Reboot => arm.reboot(ids.as_deref())?,
        Clear::FamilysWay => arm.clear_faults(ids.as_deref())?,
    }
    let left: Vec<_> = arm
        .faults()
        .iter()
        .filter(|f| chosen(f.id))
        .cloned()
        .collect();
    if !json_out {
        writeln!(text, "{done} {}", which(&args.dofs))?;
    }
    for f in &left {
        writeln!(text, "{after_word}: {f}")?;
    }
    if !left.is_empty() {
        return Err(armctl::servo::ArmError::Hardware(left).into());
    }
    if args.torque_on {
        arm.set_torque(true, ids.as_deref())?;
    }
    say_cleared(config, args, how, before, json_out, out)?;
    Ok(ExitCode::SUCCESS)
}

/// The words of a clearing: before it, a fault still there after it, and
/// what was done.
fn words(how: Clear, clearing: FaultClearing) -> (&'static str, &'static str, &'static str) {
    match (how, clearing) {
        (Clear::Reboot, _) | (Clear::FamilysWay, FaultClearing::Reboot) => (
            "before the reboot",
            "still faulty after the reboot",
            "rebooted",
        ),
        (Clear::FamilysWay, FaultClearing::TorqueReenable) => (
            "before clearing",
            "still faulty after torque was switched on again",
            "switched torque on again to clear the errors of",
        ),
    }
}

/// What a clearing that worked says: its JSON line, or where torque is.
fn say_cleared(
    config: &ArmConfig,
    args: &RebootArgs,
    how: Clear,
    before: Option<Vec<armctl::servo::HardwareFault>>,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    let clearing = config.servo_table().fault_clearing;
    if json_out {
        let line = crate::report::RebootOut {
            faults_before: before.map(|f| f.iter().map(crate::report::FaultOut::of).collect()),
            rebooted: (how == Clear::Reboot || clearing == FaultClearing::Reboot)
                .then(|| chosen_dofs(config, &args.dofs)),
            cleared: chosen_dofs(config, &args.dofs),
            how: match (how, clearing) {
                (Clear::Reboot, _) | (_, FaultClearing::Reboot) => "reboot",
                (_, FaultClearing::TorqueReenable) => "torque_reenable",
            },
            torque: if args.torque_on { "on" } else { "off" },
        };
        crate::report::json_line(out, &line)?;
    } else if args.torque_on {
        writeln!(out, "torque on; each servo holds where it stands")?;
    } else {
        writeln!(
            out,
            "torque is off (`armctl torque on`, or `{} --torque-on`)",
            if how == Clear::Reboot {
                "reboot"
            } else {
                "clear-fault"
            }
        )?;
    }
    Ok(())
}
