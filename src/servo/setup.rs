//! First set-up of factory-new servos: each answers as id 1 at 57,600 baud
//! until it is given the id, baud and Return Delay Time of its DOF.
//!
//! Servos are connected one at a time, the ones already set up staying on
//! the line: every step scans every baud rate, sets aside the servos set up
//! before, and needs exactly one other servo to answer.

use super::bus::{BusError, BusFailure, ServoBus};
use super::ControlTable;
use super::ServoModel;
use std::fmt;
use std::ops::ControlFlow;

/// What a DOF's servo must become.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetupTarget {
    /// The DOF.
    pub dof: String,
    /// Its id.
    pub id: u8,
    /// Its model.
    pub model: ServoModel,
    /// The bus's baud.
    pub baud: u32,
    /// Return Delay Time, µs.
    pub return_delay_us: u16,
    /// For a doubled joint's shadow: the primary's id it follows, and the
    /// Drive Mode and Operating Mode it follows with (written with its
    /// Secondary ID).
    pub follows: Option<Follows>,
}

/// How a shadow is set up to follow its primary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Follows {
    /// The primary's id: the shadow's Secondary ID.
    pub primary: u8,
    /// Its Drive Mode (the reverse bit when mirrored).
    pub drive_mode: u8,
    /// Its Operating Mode: the primary's.
    pub operating_mode: super::OperatingMode,
}

/// A servo that answered a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Found {
    /// Its id.
    pub id: u8,
    /// The baud it answered at.
    pub baud: u32,
    /// Its model number.
    pub model: u16,
}

impl SetupError {
    /// Whether the step failed before anything was written to a servo (a
    /// refusal or a stop; a bus failure or a failed check may come after
    /// the writes).
    pub fn wrote_nothing(&self) -> bool {
        !matches!(self, SetupError::Bus { .. } | SetupError::Verify { .. })
    }
}

impl fmt::Display for Found {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = ServoModel::ALL
            .iter()
            .find(|m| m.model_number() == self.model)
            .map_or_else(|| format!("model {}", self.model), |m| m.name().to_string());
        write!(f, "id {} at {} baud ({name})", self.id, self.baud)
    }
}

/// Why a step stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// No new servo answers.
    #[error("{dof}: no new servo answers at any baud; connect the servo for {dof} (and power it)")]
    NoServo {
        /// The DOF.
        dof: String,
    },
    /// More than one new servo answers.
    #[error("{dof}: more than one new servo answers ({}); connect one at a time", .found.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("; "))]
    SecondServo {
        /// The DOF.
        dof: String,
        /// What answered.
        found: Vec<Found>,
    },
    /// Two servos share an id at one baud.
    #[error("{dof}: two servos answer as id {id} at {baud} baud: the id is already taken on the line; unplug the new servo and set it up on its own")]
    IdTaken {
        /// The DOF.
        dof: String,
        /// The id.
        id: u8,
        /// The baud.
        baud: u32,
    },
    /// The servo is not the model the config says.
    #[error(
        "{dof}: the new servo is {found}, but the config says {expected}; connect the right servo"
    )]
    WrongModel {
        /// The DOF.
        dof: String,
        /// What the config says.
        expected: String,
        /// What answered.
        found: Found,
    },
    /// A servo set up before no longer answers.
    #[error("{dof}: the servo set up before it ({before}, id {id}) no longer answers; is it still connected?")]
    Lost {
        /// The DOF being set up.
        dof: String,
        /// The DOF set up before.
        before: String,
        /// Its id.
        id: u8,
    },
    /// A bus operation failed.
    #[error("{dof}: {op} failed")]
    Bus {
        /// The DOF.
        dof: String,
        /// The operation.
        op: String,
        /// The bus's error.
        #[source]
        source: BusFailure,
    },
    /// Replies stayed garbled: two servos answering as one id garble each
    /// other (or the cable is bad).
    #[error("{dof}: replies at {baud} baud stayed garbled: two new servos may answer as one id; connect one at a time (and check the cable)")]
    Garbled {
        /// The DOF.
        dof: String,
        /// The baud.
        baud: u32,
    },
    /// The caller stopped the step while it looked for the servo.
    #[error("{dof}: stopped while looking for the new servo")]
    Stopped {
        /// The DOF.
        dof: String,
    },
    /// The servo did not take the settings.
    #[error("{dof}: verification failed: {detail}")]
    Verify {
        /// The DOF.
        dof: String,
        /// What was wrong.
        detail: String,
    },
}

/// What a step did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetupReport {
    /// The servo as found.
    pub found: Found,
    /// What it is now.
    pub target: SetupTarget,
}

/// The Operating Mode value a shadow is given: its primary's mode, in the
/// numbers of the shadow's family.
fn follow_mode(target: &SetupTarget, f: Follows, dof: &str) -> Result<u8, SetupError> {
    let table = target.model.table();
    table
        .mode_value(f.operating_mode)
        .ok_or_else(|| SetupError::Verify {
            dof: dof.into(),
            detail: format!("the {} has no {} mode", table.family, f.operating_mode),
        })
}

/// Writes the family's EEPROM lock of servo `id` (none in the X series).
fn set_lock<B: ServoBus>(
    bus: &mut B,
    table: &ControlTable,
    id: u8,
    value: i64,
    dof: &str,
) -> Result<(), SetupError> {
    let Some(lock) = table.eeprom_lock else {
        return Ok(());
    };
    let what = if value == 0 {
        "open the EEPROM lock"
    } else {
        "close the EEPROM lock"
    };
    super::eeprom_lock::write_lock(bus, lock, &[id], value).map_err(bus_err(dof, what))
}

/// Drive Mode and Secondary ID, which a shadow is set up with; refused
/// for a family without them.
fn shadow_items(
    table: &ControlTable,
    dof: &str,
) -> Result<(super::registers::Register, super::registers::Register), SetupError> {
    match (table.drive_mode, table.secondary_id) {
        (Some(d), Some(s)) => Ok((d, s)),
        _ => Err(SetupError::Verify {
            dof: dof.into(),
            detail: format!(
                "the {} has no Secondary ID: a joint cannot be doubled",
                table.family
            ),
        }),
    }
}

fn bus_err<E: BusError>(dof: &str, op: &str) -> impl FnOnce(E) -> SetupError {
    let dof = dof.to_string();
    let op = op.to_string();
    move |e| SetupError::Bus {
        dof,
        op,
        source: BusFailure::new(e),
    }
}

/// Broadcast pings per baud when replies come garbled.
const SCAN_ATTEMPTS: u32 = 3;

/// Whether `t` becomes what a factory-new servo answers as (id 1 at
/// 1 Mbps, for Feetech's).
pub fn as_factory(t: &SetupTarget) -> bool {
    (t.id, t.baud) == t.model.table().factory
}

/// `todo` with the servos that become what a factory-new one answers as
/// last: set up earlier, they would answer with every new servo plugged in
/// after them.
pub fn factory_last(mut todo: Vec<SetupTarget>) -> Vec<SetupTarget> {
    todo.sort_by_key(as_factory);
    todo
}

/// Every servo on the line at these baud rates (one broadcast ping each).
pub fn scan_all<B: ServoBus>(bus: &mut B, bauds: &[u32]) -> Result<Vec<Found>, B::Error> {
    let mut found = Vec::new();
    for &baud in bauds {
        found.extend(scan_at(bus, baud)?);
    }
    Ok(found)
}

/// Every servo on the line at `baud`.
fn scan_at<B: ServoBus>(bus: &mut B, baud: u32) -> Result<Vec<Found>, B::Error> {
    scan_heard(bus, baud).map(|(found, _)| found)
}

/// Every servo on the line at `baud`, and whether replies stayed garbled
/// (two servos answering as one id garble each other).
fn scan_heard<B: ServoBus>(bus: &mut B, baud: u32) -> Result<(Vec<Found>, bool), B::Error> {
    bus.set_baud(baud)?;
    bus.settle()?;
    let mut found = Vec::new();
    // A garbled reply is tried again, so a new servo is not missed.
    let heard = super::scan::broadcast(bus, SCAN_ATTEMPTS)?;
    let garbled = !heard.unreadable.is_empty();
    for (id, servos) in heard.found {
        for p in servos {
            found.push(Found {
                id,
                baud,
                model: p.model,
            });
        }
    }
    Ok((found, garbled))
}

/// Sets up the new servo for `target`, looking for it at `bauds`; `done`
/// are the DOFs set up before, still on the line.
pub fn setup_one<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    done: &[SetupTarget],
    bauds: &[u32],
) -> Result<SetupReport, SetupError> {
    setup_one_watched(bus, target, done, bauds, &mut |_| ControlFlow::Continue(()))
}

/// [`setup_one`], with `watch` told each baud before it is scanned (a scan
/// of every baud takes seconds): it may show where the step stands, and
/// [`ControlFlow::Break`] ends the step before anything is written
/// ([`SetupError::Stopped`]).
pub fn setup_one_watched<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    done: &[SetupTarget],
    bauds: &[u32],
    watch: &mut dyn FnMut(u32) -> ControlFlow<()>,
) -> Result<SetupReport, SetupError> {
    let new = find_new(bus, target, done, bauds, watch)?;
    let delay_units = write_settings(bus, target, new)?;
    verify(bus, target, delay_units)?;
    Ok(SetupReport {
        found: new,
        target: target.clone(),
    })
}

/// The one new servo on the line for `target`: every servo found at
/// `bauds` but those of `done` (each still there), refused where an id is
/// shared, where there is none or more than one, or where it is not the
/// model `target` wants.
fn find_new<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    done: &[SetupTarget],
    bauds: &[u32],
    watch: &mut dyn FnMut(u32) -> ControlFlow<()>,
) -> Result<Found, SetupError> {
    let dof = target.dof.as_str();
    let mut found = Vec::new();
    for &baud in bauds {
        if watch(baud).is_break() {
            return Err(SetupError::Stopped { dof: dof.into() });
        }
        let (here, garbled) = scan_heard(bus, baud).map_err(bus_err(dof, "scan"))?;
        if garbled {
            return Err(SetupError::Garbled {
                dof: dof.into(),
                baud,
            });
        }
        found.extend(here);
    }
    for (i, a) in found.iter().enumerate() {
        if found[i + 1..]
            .iter()
            .any(|b| b.id == a.id && b.baud == a.baud)
        {
            return Err(SetupError::IdTaken {
                dof: dof.into(),
                id: a.id,
                baud: a.baud,
            });
        }
    }
    for d in done {
        match found.iter().position(|f| f.id == d.id && f.baud == d.baud) {
            Some(i) => {
                found.remove(i);
            }
            None => {
                return Err(SetupError::Lost {
                    dof: dof.into(),
                    before: d.dof.clone(),
                    id: d.id,
                })
            }
        }
    }
    let new = match found.as_slice() {
        [] => return Err(SetupError::NoServo { dof: dof.into() }),
        [one] => *one,
        more => {
            return Err(SetupError::SecondServo {
                dof: dof.into(),
                found: more.to_vec(),
            })
        }
    };
    check_alone(bus, target, new)?;
    if new.model != target.model.model_number() {
        return Err(SetupError::WrongModel {
            dof: dof.into(),
            expected: target.model.name().into(),
            found: new,
        });
    }
    Ok(new)
}

/// Refuses `new` where another servo answers as its id. Without a
/// broadcast ping, two new servos sharing an id were asked one ping and may
/// have been heard as one: every reply to a ping is counted before anything
/// is written.
fn check_alone<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    new: Found,
) -> Result<(), SetupError> {
    let dof = target.dof.as_str();
    if target.model.table().protocol.has_broadcast_ping() {
        return Ok(());
    }
    bus.set_baud(new.baud).map_err(bus_err(dof, "set baud"))?;
    let answers = bus.answers_to(new.id).map_err(bus_err(dof, "ping"))?;
    if answers > 1 {
        return Err(SetupError::IdTaken {
            dof: dof.into(),
            id: new.id,
            baud: new.baud,
        });
    }
    Ok(())
}

/// Writes `target`'s settings to the servo found as `new` (torque off, the
/// EEPROM unlocked: Return Delay Time, ID, a shadow's items, Baud Rate);
/// the Return Delay Time written, in the family's units.
fn write_settings<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    new: Found,
) -> Result<u8, SetupError> {
    let dof = target.dof.as_str();
    // Every item through the servo's family's table.
    let t = target.model.table();
    let index = t.baud_code(target.baud).ok_or_else(|| SetupError::Verify {
        dof: dof.into(),
        detail: format!("{} is not a baud rate of the {}", target.baud, t.family),
    })?;
    let delay_units =
        u8::try_from(target.return_delay_us / t.return_delay_us_per_unit.max(1)).unwrap_or(u8::MAX);
    bus.set_baud(new.baud).map_err(bus_err(dof, "set baud"))?;
    // EEPROM items: torque off first (a factory servo has it off anyway),
    // and the family's EEPROM lock opened, closed again at the end at the
    // servo's new id and baud.
    bus.write(new.id, t.torque_enable.address, &[0])
        .map_err(bus_err(dof, "torque off"))?;
    set_lock(bus, t, new.id, 0, dof)?;
    bus.write(new.id, t.return_delay_time.address, &[delay_units])
        .map_err(bus_err(dof, "write Return Delay Time"))?;
    if new.id != target.id {
        bus.write(new.id, t.id.address, &[target.id])
            .map_err(bus_err(dof, "write ID"))?;
    }
    if let Some(f) = target.follows {
        let mode = follow_mode(target, f, dof)?;
        let (drive_mode, secondary_id) = shadow_items(t, dof)?;
        for (item, value, what) in [
            (drive_mode, f.drive_mode, "write Drive Mode"),
            (t.operating_mode, mode, "write Operating Mode"),
            (secondary_id, f.primary, "write Secondary ID"),
        ] {
            bus.write(target.id, item.address, &[value])
                .map_err(bus_err(dof, what))?;
        }
    }
    if new.baud != target.baud {
        bus.write(target.id, t.baud_rate.address, &[index])
            .map_err(bus_err(dof, "write Baud Rate"))?;
    }
    Ok(delay_units)
}

/// Reads back at `target`'s id and baud (the EEPROM locked again): the
/// model, the Return Delay Time written (`delay_units`), a shadow's items.
fn verify<B: ServoBus>(
    bus: &mut B,
    target: &SetupTarget,
    delay_units: u8,
) -> Result<(), SetupError> {
    let dof = target.dof.as_str();
    let t = target.model.table();
    bus.set_baud(target.baud)
        .map_err(bus_err(dof, "set baud"))?;
    set_lock(bus, t, target.id, 1, dof)?;
    let ping = bus.ping(target.id).map_err(|e| SetupError::Verify {
        dof: dof.into(),
        detail: format!("no answer as id {} at {} baud: {e}", target.id, target.baud),
    })?;
    if ping.data.model != target.model.model_number() {
        return Err(SetupError::Verify {
            dof: dof.into(),
            detail: format!("id {} answers as model {}", target.id, ping.data.model),
        });
    }
    let delay = bus
        .read(target.id, t.return_delay_time.address, 1)
        .map_err(bus_err(dof, "read Return Delay Time"))?;
    if delay.data.first() != Some(&delay_units) {
        return Err(SetupError::Verify {
            dof: dof.into(),
            detail: format!(
                "Return Delay Time reads {:?}, wrote {delay_units}",
                delay.data
            ),
        });
    }
    if let Some(f) = target.follows {
        // Drive Mode, Operating Mode and Secondary ID, in one read that
        // covers them (adjacent in the X series, 10..=12).
        let (drive_mode, secondary_id) = shadow_items(t, dof)?;
        let items = [drive_mode, t.operating_mode, secondary_id];
        let (start, length) = ControlTable::covering(&items);
        let got = bus
            .read(target.id, start, length)
            .map_err(bus_err(dof, "read Drive Mode … Secondary ID"))?;
        let wanted = [f.drive_mode, follow_mode(target, f, dof)?, f.primary];
        let read: Vec<Option<i64>> = items
            .iter()
            .map(|item| ControlTable::value_in(*item, start, &got.data))
            .collect();
        if read != wanted.map(|v| Some(i64::from(v))) {
            return Err(SetupError::Verify {
                dof: dof.into(),
                detail: format!(
                    "Drive Mode, Operating Mode, Secondary ID read {:?}, wrote {wanted:?}",
                    got.data
                ),
            });
        }
    }
    Ok(())
}
