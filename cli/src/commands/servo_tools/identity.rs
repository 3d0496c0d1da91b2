//! What changes a servo's identity on the bus: its id or the bus's baud,
//! the config rewritten in the same step, and a factory reset.

use super::{one, Keep};
use crate::connect::{self, Target};
use crate::exit::{BadInput, CliResult};
use armctl::config::ArmConfig;
use armctl::servo::tools::{self};
use armctl::servo::{FactoryReset, FamilyBus, ServoBus};
use std::io::Write;
use std::process::ExitCode;

/// Reads Torque Enable of each of `ids`; refuses where it is on.
pub(super) fn torque_off_or_refuse(
    config: &ArmConfig,
    bus: &mut FamilyBus,
    ids: &[u8],
) -> CliResult<()> {
    for &id in ids {
        if !tools::torque_is_off(bus, config.servo_table(), id)? {
            return Err(BadInput(format!(
                "servo {id}'s torque is on, and its EEPROM takes a write only with torque off: `armctl torque off` first (hold the arm: it goes limp); nothing was written"
            ))
            .into());
        }
    }
    Ok(())
}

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
    if new_id > 252 || new_id == servo.id {
        return Err(BadInput(format!(
            "the new id must be another id from 0 to 252, got {new_id}; nothing was sent"
        ))
        .into());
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
    let bus = &mut connection.bus;
    if bus.ping(new_id).is_ok() {
        return Err(BadInput(format!(
            "a servo on the bus answers as id {new_id} already; nothing was sent"
        ))
        .into());
    }
    bus.ping(servo.id)?;
    torque_off_or_refuse(config, bus, &[servo.id])?;
    tools::set_lock(bus, table, &[servo.id], 0)?;
    let wrote = bus.write(
        servo.id,
        table.id.address,
        &table.id.encode(i64::from(new_id)),
    );
    // The servo answers as its new id now, if the write took.
    let at = if wrote.is_ok() { new_id } else { servo.id };
    tools::set_lock(bus, table, &[at], 1)?;
    wrote?;
    bus.ping(new_id)?;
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
    let family = config.bus.family;
    let Some(code) = table.bauds.iter().position(|&b| b == baud) else {
        return Err(BadInput(format!(
            "{baud} is not a {family} servo's rate (its rates: {}); nothing was sent",
            crate::baud::rates_text(family)
        ))
        .into());
    };
    let text = std::fs::read_to_string(&config.path)?;
    let new_text = armctl::config::edit::with_baud(&text, baud)
        .map_err(|e| BadInput(format!("{}: {e}; nothing was sent", config.path.display())))?;
    let ids: Vec<u8> = config.named_servos().iter().map(|k| k.id).collect();
    let mut connection = connect::open(config, target)?;
    let bus = &mut connection.bus;
    // Every servo answers and is limp before any changes: a bus left half
    // at one rate and half at another is the trap this avoids.
    for &id in &ids {
        bus.ping(id)?;
    }
    torque_off_or_refuse(config, bus, &ids)?;
    for &id in &ids {
        tools::set_lock(bus, table, &[id], 0)?;
        bus.write(
            id,
            table.baud_rate.address,
            &table.baud_rate.encode(code as i64),
        )?;
    }
    // The servos answer at the new rate from here.
    bus.set_baud(baud)?;
    std::thread::sleep(std::time::Duration::from_millis(20));
    for &id in &ids {
        tools::set_lock(bus, table, &[id], 1)?;
        bus.ping(id)?;
    }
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
    torque_off_or_refuse(config, bus, &[servo.id])?;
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
