//! What changes a servo's identity on the bus: its id or the bus's baud,
//! the config rewritten in the same step, and a factory reset.

use super::{one, Keep};
use crate::connect::{self, Target};
use crate::exit::{BadInput, CliResult};
use armctl::config::ArmConfig;
use armctl::servo::identity;
use armctl::servo::{FactoryReset, ServoBus};
use std::io::Write;
use std::process::ExitCode;

/// Writes `text` as the config, atomically.
pub(super) fn rewrite_config(config: &ArmConfig, text: &str) -> CliResult<()> {
    armctl::files::write_atomically(&config.path, text.as_bytes()).map_err(|e| {
        anyhow::anyhow!("{}: cannot write the config: {e}", config.path.display()).into()
    })
}

pub(super) fn set_id(
    config: &ArmConfig,
    target: &Target,
    which: &str,
    new_id: u8,
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    let servo = one(config, which)?;
    let table = config.servo_table();
    if let Some(r) = identity::id_refusal(table, servo.id, new_id) {
        return Err(BadInput(r.to_string()).into());
    }
    if let Some(other) = config.named_servos().iter().find(|k| k.id == new_id) {
        return Err(BadInput(format!(
            "id {new_id} is the config's {} already; nothing was sent",
            other.name
        ))
        .into());
    }
    // The config is checked before the servo changes: both change, or neither.
    let text = std::fs::read_to_string(&config.path)?;
    let new_text = armctl::config::edit::with_servo_id(&text, servo.id, new_id)
        .map_err(|e| BadInput(format!("{}: {e}; nothing was sent", config.path.display())))?;
    let mut connection = connect::open(config, target)?;
    identity::change_id(&mut connection.bus, table, servo.id, new_id)
        .map_err(|e| super::write_error(e, Some(&servo)))?;
    rewrite_config(config, &new_text)?;
    if json_out {
        writeln!(
            out,
            "{}",
            serde_json::json!({"id_changed": {"dof": servo.name, "from": servo.id, "to": new_id, "config": config.path}})
        )?;
    } else {
        writeln!(
            out,
            "servo {} ({}) is now id {new_id}, and {} says so",
            servo.id,
            servo.name,
            config.path.display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

pub(super) fn set_baud(
    config: &ArmConfig,
    target: &Target,
    baud: u32,
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    let table = config.servo_table();
    identity::baud_code(table, baud).map_err(|r| BadInput(r.to_string()))?;
    if baud == config.bus.baud {
        return Err(BadInput(format!(
            "the bus is at {baud} baud already ({} says so); nothing was sent",
            config.path.display()
        ))
        .into());
    }
    let text = std::fs::read_to_string(&config.path)?;
    let new_text = armctl::config::edit::with_baud(&text, baud)
        .map_err(|e| BadInput(format!("{}: {e}; nothing was sent", config.path.display())))?;
    let ids: Vec<u8> = config.named_servos().iter().map(|k| k.id).collect();
    let mut connection = connect::open(config, target)?;
    identity::change_baud(&mut connection.bus, table, &ids, baud)
        .map_err(|e| super::write_error(e, None))?;
    rewrite_config(config, &new_text)?;
    if json_out {
        writeln!(
            out,
            "{}",
            serde_json::json!({"baud_changed": {"from": config.bus.baud, "to": baud, "servos": ids, "config": config.path}})
        )?;
    } else {
        writeln!(
            out,
            "{} servos now answer at {baud} baud (were at {}), and {} says so",
            ids.len(),
            config.bus.baud,
            config.path.display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

pub(super) fn factory_reset(
    config: &ArmConfig,
    target: &Target,
    which: &str,
    keep: Keep,
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    let servo = one(config, which)?;
    if config.bus.family == armctl::servo::Protocol::Feetech {
        return Err(BadInput(
            "the Feetech STS protocol has no factory reset instruction (nothing was sent); what it has: `armctl servo write` of each EEPROM item (`armctl servo items` lists them with their factory's meaning), and `armctl setup` for the id and baud".to_string(),
        )
        .into());
    }
    let mut connection = connect::open(config, target)?;
    let bus = &mut connection.bus;
    bus.ping(servo.id)?;
    identity::torque_off_or_refuse(bus, config.servo_table(), &[servo.id])
        .map_err(|e| super::write_error(e, Some(&servo)))?;
    let kind = match keep {
        Keep::Nothing => FactoryReset::All,
        Keep::Id => FactoryReset::KeepId,
        Keep::IdAndBaud => FactoryReset::KeepIdAndBaud,
    };
    bus.factory_reset(servo.id, kind)?;
    // The firmware takes a moment to come back.
    std::thread::sleep(std::time::Duration::from_millis(100));
    let answers_as = match keep {
        Keep::IdAndBaud => format!("id {} at {} baud", servo.id, config.bus.baud),
        Keep::Id => format!(
            "id {} at its factory rate ({} baud)",
            servo.id,
            config.servo_table().factory.1
        ),
        Keep::Nothing => format!(
            "id {} at {} baud, as a new servo (`armctl setup --dof {}` sets it up again)",
            config.servo_table().factory.0,
            config.servo_table().factory.1,
            servo.name
        ),
    };
    if keep == Keep::IdAndBaud {
        bus.ping(servo.id)?;
    }
    if json_out {
        writeln!(
            out,
            "{}",
            serde_json::json!({"factory_reset": {"id": servo.id, "dof": servo.name, "kept": match keep { Keep::Nothing => "nothing", Keep::Id => "id", Keep::IdAndBaud => "id and baud" }}})
        )?;
    } else {
        writeln!(
            out,
            "servo {} ({}): factory settings restored; it answers as {answers_as}; the next connect writes the config's settings and limits again",
            servo.id, servo.name
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
