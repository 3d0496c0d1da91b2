//! What changes a servo's identity on the bus: its id, and the baud of the
//! bus. Each is refused before anything is sent where it cannot be done
//! whole (another servo answers as the new id, a torque is on, a rate the
//! family lacks), and checked after: the servo answers as it now is.
//! Keeping the config in step is the caller's (`config::edit`).

use super::bus::ServoBus;
use super::tools::{set_lock, torque_is_off, Refused, WriteError};
use super::ControlTable;
use std::time::Duration;

/// How long servos take to answer at a new baud.
const BAUD_SWITCH: Duration = Duration::from_millis(20);

/// Refuses where a servo of `ids` has its torque on (its EEPROM then
/// takes no write).
pub fn torque_off_or_refuse<B: ServoBus>(
    bus: &mut B,
    table: &ControlTable,
    ids: &[u8],
) -> Result<(), WriteError<B::Error>> {
    for &id in ids {
        if !torque_is_off(bus, table, id).map_err(WriteError::Bus)? {
            return Err(Refused(format!(
                "servo {id}'s torque is on, and its EEPROM takes a write only with torque off: `armctl torque off` first (hold the arm: it goes limp)"
            ))
            .into());
        }
    }
    Ok(())
}

/// Whether `to` may become servo `from`'s id in `table`'s family: another
/// id, within the family's.
pub fn id_refusal(table: &ControlTable, from: u8, to: u8) -> Option<Refused> {
    let max = table.protocol.max_id();
    if to == from {
        return Some(Refused(format!("the servo is id {to} already")));
    }
    (to > max).then(|| {
        Refused(format!(
            "{to} is not a {} servo's id (they take 0 to {max})",
            table.protocol
        ))
    })
}

/// Gives servo `from` the id `to` (torque off, the EEPROM unlocked for the
/// write where the family locks it, locked again after), then pings it
/// there.
pub fn change_id<B: ServoBus>(
    bus: &mut B,
    table: &ControlTable,
    from: u8,
    to: u8,
) -> Result<(), WriteError<B::Error>> {
    if let Some(r) = id_refusal(table, from, to) {
        return Err(r.into());
    }
    if bus.ping(to).is_ok() {
        return Err(Refused(format!("a servo on the bus answers as id {to} already")).into());
    }
    bus.ping(from).map_err(WriteError::Bus)?;
    torque_off_or_refuse(bus, table, &[from])?;
    set_lock(bus, table, &[from], 0).map_err(WriteError::Bus)?;
    let wrote = bus.write(from, table.id.address, &table.id.encode(i64::from(to)));
    // The servo answers as its new id now, if the write took.
    let at = if wrote.is_ok() { to } else { from };
    set_lock(bus, table, &[at], 1).map_err(WriteError::Bus)?;
    wrote.map_err(WriteError::Bus)?;
    bus.ping(to).map_err(WriteError::Bus)?;
    Ok(())
}

/// The Baud Rate value of `baud` in `table`'s family, or why there is none.
pub fn baud_code(table: &ControlTable, baud: u32) -> Result<i64, Refused> {
    table
        .bauds
        .iter()
        .position(|&b| b == baud)
        .map(|code| code as i64)
        .ok_or_else(|| {
            let mut rates: Vec<u32> = table.bauds.to_vec();
            rates.sort_unstable();
            let rates: Vec<String> = rates.iter().map(u32::to_string).collect();
            Refused(format!(
                "{baud} is not a {} servo's rate (its rates: {})",
                table.protocol,
                rates.join(", ")
            ))
        })
}

/// Moves every servo of `ids` and the bus to `baud`: all of them must
/// answer and be limp before any changes (a bus left half at one rate and
/// half at another is the trap this avoids); then each answers at the new
/// rate.
pub fn change_baud<B: ServoBus>(
    bus: &mut B,
    table: &ControlTable,
    ids: &[u8],
    baud: u32,
) -> Result<(), WriteError<B::Error>> {
    let code = baud_code(table, baud)?;
    for &id in ids {
        bus.ping(id).map_err(WriteError::Bus)?;
    }
    torque_off_or_refuse(bus, table, ids)?;
    for &id in ids {
        set_lock(bus, table, &[id], 0).map_err(WriteError::Bus)?;
        bus.write(id, table.baud_rate.address, &table.baud_rate.encode(code))
            .map_err(WriteError::Bus)?;
    }
    // The servos answer at the new rate from here.
    bus.set_baud(baud).map_err(WriteError::Bus)?;
    std::thread::sleep(BAUD_SWITCH);
    for &id in ids {
        set_lock(bus, table, &[id], 1).map_err(WriteError::Bus)?;
        bus.ping(id).map_err(WriteError::Bus)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::ServoModel;

    #[test]
    fn ids_and_rates_are_the_family_s() {
        let sts = ServoModel::ALL
            .iter()
            .find(|m| m.name() == "STS3215")
            .map(|m| m.table())
            .unwrap_or_else(|| panic!("STS3215"));
        let x = ServoModel::ALL[0].table();
        assert_eq!(id_refusal(sts, 1, 253), None);
        assert!(id_refusal(x, 1, 253).is_some(), "Dynamixel's go to 252");
        assert!(id_refusal(x, 4, 4).is_some(), "another id");
        assert_eq!(baud_code(x, 57_600), Ok(1));
        assert_eq!(baud_code(sts, 1_000_000), Ok(0));
        assert!(baud_code(sts, 12_345).is_err());
    }
}
