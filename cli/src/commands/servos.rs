//! `armctl status`, `torque` and `reboot`.

use crate::connect::{self, Target};
use crate::exit::CliError;
use crate::parse::fmt_deg;
use crate::text_table::{Align, TextTable};
use armctl::config::ArmConfig;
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

pub(crate) fn status(
    config: &ArmConfig,
    target: &Target,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    let (readings, _sim) = readings(config, target)?;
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
    // did not.
    match readings.into_iter().find_map(|r| r.status.err()) {
        Some(e) => Err(e.into()),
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
    match connect::arm(config, target) {
        Ok((held, mut arm)) => Ok((arm.status_each(), held)),
        Err(e) if crate::is_silent(&e) => {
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
    let (_sim, mut arm) = connect::arm(config, target)?;
    let ids = connect::ids_of(&arm, &args.dofs)?;
    let on = args.state == OnOff::On;
    arm.set_torque(on, ids.as_deref())?;
    let torque = if on { "on" } else { "off" };
    if json_out {
        let dofs = chosen_dofs(config, &args.dofs);
        crate::report::json_line(out, &crate::report::TorqueOut { torque, dofs })?;
    } else {
        writeln!(out, "torque {torque} on {}", which(&args.dofs))?;
    }
    Ok(ExitCode::SUCCESS)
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
            "the {} protocol has no reboot instruction: to clear a hardware error, switch the servos' power off and on (nothing was sent)",
            config.bus.family
        ));
        return Ok(crate::exit::Exit::BadInput.into());
    }
    let connection = connect::open(config, target)?;
    // Rebooting must work while servos report hardware errors, so the arm
    // is not connected (which would refuse nothing, but checks limits).
    let mut arm =
        armctl::servo::Arm::unchecked(connection.bus, config.arm_servos(), config.arm_options());
    let ids = connect::ids_of(&arm, &args.dofs)?;
    let chosen = |id: u8| ids.as_ref().is_none_or(|w| w.contains(&id));
    let mut stderr = std::io::stderr();
    let text = crate::report::text_sink(json_out, out, &mut stderr);
    // What each servo reported before: the reason for the reboot.
    let before = match arm.refresh_faults() {
        Ok(faults) => {
            let faults: Vec<_> = faults.iter().filter(|f| chosen(f.id)).cloned().collect();
            if faults.is_empty() && !json_out {
                writeln!(text, "no hardware error before the reboot")?;
            }
            for f in &faults {
                writeln!(text, "before the reboot: {f}")?;
            }
            Some(faults)
        }
        Err(e) => {
            writeln!(
                text,
                "before the reboot, the errors could not be read: {:#}",
                CliError::from(e)
            )?;
            None
        }
    };
    arm.reboot(ids.as_deref())?;
    let left = arm.faults().to_vec();
    if !json_out {
        writeln!(text, "rebooted {}", which(&args.dofs))?;
    }
    for f in &left {
        writeln!(text, "still faulty after reboot: {f}")?;
    }
    if !left.is_empty() {
        return Err(armctl::servo::ArmError::Hardware(left).into());
    }
    if args.torque_on {
        arm.set_torque(true, ids.as_deref())?;
    }
    if json_out {
        let line = crate::report::RebootOut {
            faults_before: before.map(|f| f.iter().map(crate::report::FaultOut::of).collect()),
            rebooted: chosen_dofs(config, &args.dofs),
            torque: if args.torque_on { "on" } else { "off" },
        };
        crate::report::json_line(out, &line)?;
    } else if args.torque_on {
        writeln!(out, "torque on; each servo holds where it stands")?;
    } else {
        writeln!(
            out,
            "torque is off (`armctl torque on`, or `reboot --torque-on`)"
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
