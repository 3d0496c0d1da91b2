//! `armctl servo`: the servo tools of Dynamixel Wizard and Feetech FD, on
//! the bus as it is (no connect: a servo with any settings, offsets or
//! faults answers): list the control table, read and write any item by
//! name or address on one servo or all, change an id or the bus's baud
//! with the config in the same step, and a factory reset. The rules are
//! the library's (`servo::tools`).

mod identity;

use identity::{factory_reset, set_baud, set_id};

use crate::connect::{self, Target};
use crate::exit::{BadInput, CliError, CliResult};
use crate::text_table::{Align, TextTable};
use armctl::config::{ArmConfig, NamedServo};
use armctl::servo::items::{self, Item};
use armctl::servo::registers::Area;
use armctl::servo::tools::{self, WriteError};
use armctl::servo::{FamilyBusError, ServoModel};
use std::io::Write;
use std::process::ExitCode;

#[derive(Debug, clap::Subcommand)]
pub(crate) enum ServoCommand {
    /// Every item of the family's control table: address, size, area, access, unit.
    #[command(
        after_help = "Examples:\n  armctl servo items\n  armctl -c config/so101.toml servo items"
    )]
    Items,
    /// Read items of one servo (an id or a DOF) or `all`, by name or address.
    #[command(
        after_help = "Examples:\n  armctl servo read 3 present_temperature\n  armctl servo read all present_input_voltage present_temperature\n  armctl servo read elbow_flex 146"
    )]
    Read {
        /// An id, a DOF (or `gripper`), or `all` the config's servos.
        servo: String,
        /// Item names (`present_temperature`) or addresses (`146`).
        #[arg(required = true)]
        items: Vec<String>,
    },
    /// Write an item of one servo or `all` (raw units; EEPROM only with torque off).
    #[command(
        after_help = "Examples:\n  armctl servo write 3 led 1\n  armctl servo write all return_delay_time 0\n\n\
                      What moves the arm (goals, profiles, torque) is refused: armctl moves it only through\n\
                      its safe path (`armctl pose`, `armctl torque on`); ids and the baud rate are changed\n\
                      by `servo set-id` and `servo set-baud`, which update the config too."
    )]
    Write {
        /// An id, a DOF (or `gripper`), or `all`.
        servo: String,
        /// The item, by name or address.
        item: String,
        /// The raw value.
        #[arg(allow_negative_numbers = true)]
        value: i64,
    },
    /// Give a configured servo another id, the config updated in the same step.
    #[command(after_help = "Example:\n  armctl servo set-id wrist_roll 12")]
    SetId {
        /// Its id or DOF (or `gripper`).
        servo: String,
        /// The new id.
        new_id: u8,
    },
    /// Give every servo of the bus another baud rate, the config's `[bus] baud` updated in the same step.
    #[command(after_help = "Example:\n  armctl servo set-baud 1000000")]
    SetBaud {
        /// The new rate (one of the family's).
        #[arg(value_name = "BAUD")]
        rate: u32,
    },
    /// Restore a servo's factory settings (Dynamixel's Factory Reset; Feetech's STS has none).
    #[command(
        after_help = "Example:\n  armctl servo factory-reset wrist_roll\n\nBy default it keeps the id and baud, so the servo stays on the bus; the next connect\nwrites the config's settings and limits again."
    )]
    FactoryReset {
        /// Its id or DOF (or `gripper`).
        servo: String,
        /// What the reset keeps.
        #[arg(long, value_enum, default_value_t = Keep::IdAndBaud)]
        keep: Keep,
    },
}

/// What a factory reset keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Keep {
    /// Nothing: it answers as a new servo (id 1, the factory's rate).
    Nothing,
    /// Its id.
    Id,
    /// Its id and baud rate.
    IdAndBaud,
}

/// The servos `which` names: `all`, an id, or a DOF (or the gripper's name).
fn chosen(config: &ArmConfig, which: &str, one: bool) -> Result<Vec<NamedServo>, BadInput> {
    match (which, one) {
        ("all", false) => Ok(config.named_servos()),
        ("all", true) => Err(BadInput(
            "this takes one servo, not `all`; nothing was sent".to_string(),
        )),
        _ => config.named_servo(which).map(|s| vec![s]).ok_or_else(|| {
            let names: Vec<String> = config
                .named_servos()
                .iter()
                .map(|k| format!("{} (id {})", k.name, k.id))
                .collect();
            BadInput(format!(
                "the config has no servo `{which}` (its servos: {}); nothing was sent",
                names.join(", ")
            ))
        }),
    }
}

/// The one servo `which` names (not `all`).
fn one(config: &ArmConfig, which: &str) -> Result<NamedServo, BadInput> {
    chosen(config, which, true)?
        .pop()
        .ok_or_else(|| BadInput("this takes one servo; nothing was sent".to_string()))
}

/// The item `what` names in the config's family, or the error that lists
/// where to look.
fn item_of(config: &ArmConfig, what: &str) -> Result<&'static Item, BadInput> {
    items::find(config.servo_table(), what).ok_or_else(|| {
        BadInput(format!(
            "the {} control table has no item `{what}` (`armctl servo items` lists them); nothing was sent",
            config.servo_table().family
        ))
    })
}

pub(crate) fn run(
    config: &ArmConfig,
    target: &Target,
    command: &ServoCommand,
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    match command {
        ServoCommand::Items => list(config, json_out, out),
        ServoCommand::Read { servo, items } => read(config, target, servo, items, json_out, out),
        ServoCommand::Write { servo, item, value } => {
            write(config, target, servo, item, *value, json_out, out)
        }
        ServoCommand::SetId { servo, new_id } => {
            set_id(config, target, servo, *new_id, json_out, out)
        }
        ServoCommand::SetBaud { rate } => set_baud(config, target, *rate, json_out, out),
        ServoCommand::FactoryReset { servo, keep } => {
            factory_reset(config, target, servo, *keep, json_out, out)
        }
    }
}

fn area_name(area: Area) -> &'static str {
    match area {
        Area::Eeprom => "EEPROM",
        Area::Ram => "RAM",
    }
}

/// The unit an item counts in, in words.
fn unit_text(item: &Item, model: ServoModel) -> String {
    item.in_units(1, model)
        .map_or_else(String::new, |(v, u)| format!("{} {u}", trim(v)))
}

fn trim(v: f64) -> String {
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn list(config: &ArmConfig, json_out: bool, out: &mut dyn Write) -> CliResult<ExitCode> {
    let table = config.servo_table();
    let model = config.named_servos().first().map(|k| k.model);
    if json_out {
        let rows: Vec<serde_json::Value> = items::items_of(table)
            .iter()
            .map(|i| {
                serde_json::json!({
                    "key": i.key(),
                    "name": i.register.name,
                    "address": i.register.address,
                    "size": i.register.size,
                    "area": area_name(i.register.area),
                    "writable": i.register.access == armctl::servo::registers::Access::ReadWrite,
                    "unit": model.map(|m| unit_text(i, m)).unwrap_or_default(),
                })
            })
            .collect();
        writeln!(
            out,
            "{}",
            serde_json::json!({ "family": table.family, "items": rows })
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut t = TextTable::new(&[
        ("address", Align::Right),
        ("size", Align::Right),
        ("item", Align::Left),
        ("name", Align::Left),
        ("area", Align::Left),
        ("access", Align::Left),
        ("unit", Align::Left),
    ]);
    for i in items::items_of(table) {
        t.row(vec![
            i.register.address.to_string(),
            i.register.size.to_string(),
            i.key(),
            i.register.name.to_string(),
            area_name(i.register.area).to_string(),
            if i.register.access == armctl::servo::registers::Access::Read {
                "read".to_string()
            } else {
                "read/write".to_string()
            },
            model.map(|m| unit_text(i, m)).unwrap_or_default(),
        ]);
    }
    writeln!(out, "{} control table:", table.family)?;
    write!(out, "{}", t.render())?;
    Ok(ExitCode::SUCCESS)
}

/// One item read from one servo.
struct Reading {
    servo: NamedServo,
    item: &'static Item,
    raw: Result<i64, String>,
}

fn read(
    config: &ArmConfig,
    target: &Target,
    which: &str,
    names: &[String],
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    let servos = chosen(config, which, false)?;
    let wanted: Vec<&'static Item> = names
        .iter()
        .map(|n| item_of(config, n))
        .collect::<Result<_, _>>()?;
    let mut connection = connect::open(config, target)?;
    let mut readings = Vec::new();
    for s in &servos {
        for item in &wanted {
            let raw = tools::read(&mut connection.bus, s.id, item).map_err(|e| e.to_string());
            readings.push(Reading {
                servo: s.clone(),
                item,
                raw,
            });
        }
    }
    print_readings(&readings, json_out, out)?;
    Ok(if readings.iter().any(|r| r.raw.is_err()) {
        crate::exit::Exit::Servo.into()
    } else {
        ExitCode::SUCCESS
    })
}

#[allow(clippy::too_many_arguments)]
fn write(
    config: &ArmConfig,
    target: &Target,
    which: &str,
    what: &str,
    value: i64,
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<ExitCode> {
    let servos = chosen(config, which, false)?;
    let item = item_of(config, what)?;
    // Every rule checked for every servo before anything is sent.
    for s in &servos {
        if let Some(r) = tools::refusal(config.servo_table(), item, value, Some(s.limits_ticks)) {
            return Err(BadInput(format!("servo {} ({}): {r}", s.id, s.name)).into());
        }
    }
    let mut connection = connect::open(config, target)?;
    let mut written = Vec::new();
    for s in &servos {
        match tools::write(
            &mut connection.bus,
            config.servo_table(),
            s.id,
            item,
            value,
            Some(s.limits_ticks),
        ) {
            Ok(w) => written.push((s.clone(), w)),
            Err(e) => return Err(write_error(e, Some(s))),
        }
    }
    print_written(config, item, &written, json_out, out)?;
    Ok(ExitCode::SUCCESS)
}

/// A write's error as the command line says it: a refusal is bad input
/// (nothing was sent), the bus's error the bus's; `servo` named where one
/// is to blame.
fn write_error(e: WriteError<FamilyBusError>, servo: Option<&NamedServo>) -> CliError {
    let who = servo.map_or_else(String::new, |s| format!("servo {} ({}): ", s.id, s.name));
    match e {
        WriteError::Refused(r) => BadInput(format!("{who}{r}")).into(),
        WriteError::Bus(e) => e.into(),
        e @ WriteError::NotTaken { .. } => anyhow::anyhow!("{who}{e}").into(),
    }
}

/// What a write did to each servo: before and after, in the item's unit,
/// and where it lives (EEPROM or RAM).
fn print_written(
    config: &ArmConfig,
    item: &Item,
    written: &[(NamedServo, tools::Written)],
    json_out: bool,
    out: &mut dyn Write,
) -> CliResult<()> {
    let area = item.register.area;
    if json_out {
        let rows: Vec<serde_json::Value> = written
            .iter()
            .map(|(s, w)| {
                serde_json::json!({
                    "id": s.id,
                    "dof": s.name,
                    "item": item.register.name,
                    "address": item.register.address,
                    "area": area_name(area),
                    "before": w.before,
                    "after": w.after,
                })
            })
            .collect();
        writeln!(out, "{}", serde_json::json!({ "written": rows }))?;
    } else {
        for (s, w) in written {
            writeln!(
                out,
                "servo {} ({}): {} {} → {}{}",
                s.id,
                s.name,
                item.register.name,
                w.before,
                w.after,
                item.in_units(w.after, s.model)
                    .map_or_else(String::new, |(v, u)| format!(" ({} {u})", trim(v)))
            )?;
        }
        writeln!(
            out,
            "{}",
            match area {
                Area::Eeprom =>
                    "EEPROM: kept across power cycles (written with torque off, read back)",
                Area::Ram => "RAM: until the servo is switched off or rebooted",
            }
        )?;
        if config
            .servo_table()
            .written_at_connect(item.register.address)
        {
            writeln!(
                out,
                "note: armctl writes {} from the config at every connect; change the config to keep another value",
                item.register.name
            )?;
        }
    }
    Ok(())
}

/// The readings: one JSON line, or a table (a servo that did not answer
/// said in its row).
fn print_readings(readings: &[Reading], json_out: bool, out: &mut dyn Write) -> CliResult<()> {
    if json_out {
        let rows: Vec<serde_json::Value> = readings
            .iter()
            .map(|r| {
                let mut row = serde_json::json!({
                    "id": r.servo.id,
                    "dof": r.servo.name,
                    "item": r.item.register.name,
                    "address": r.item.register.address,
                });
                match &r.raw {
                    Ok(raw) => {
                        row["raw"] = (*raw).into();
                        if let Some((v, u)) = r.item.in_units(*raw, r.servo.model) {
                            row["value"] = v.into();
                            row["unit"] = u.into();
                        }
                    }
                    Err(e) => row["error"] = e.clone().into(),
                }
                row
            })
            .collect();
        writeln!(out, "{}", serde_json::json!({ "reads": rows }))?;
    } else {
        let mut t = TextTable::new(&[
            ("id", Align::Right),
            ("DOF", Align::Left),
            ("item", Align::Left),
            ("raw", Align::Right),
            ("value", Align::Right),
        ]);
        for r in readings {
            let (raw, value) = match &r.raw {
                Ok(raw) => (
                    raw.to_string(),
                    r.item
                        .in_units(*raw, r.servo.model)
                        .map_or_else(String::new, |(v, u)| format!("{} {u}", trim(v))),
                ),
                Err(e) => ("NO REPLY".to_string(), e.clone()),
            };
            t.row(vec![
                r.servo.id.to_string(),
                r.servo.name.clone(),
                r.item.key(),
                raw,
                value,
            ]);
        }
        write!(out, "{}", t.render())?;
    }
    Ok(())
}
