//! Every item of a family's control table, by name, with its unit: what
//! the servo tools (`armctl servo read|write`) read and write, as Dynamixel
//! Wizard and Feetech's FD show them. The X series' from the ROBOTIS
//! e-Manual (the XM430-W350's table; the XL430 names the item at 126
//! Present Load), the STS series' from Feetech's SMS/STS memory table.
//! The items armctl drives the arm with are [`super::ControlTable`]'s; these
//! are the same registers (`tests/control_tables.rs` ties them, and both to
//! the simulator's tables).

use super::registers::{Access, Area, ByteOrder, Encoding, Register};
use super::{ControlTable, ServoModel};

/// What one unit of an item is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unit {
    /// A number without a unit (a code, flags, a gain).
    Raw,
    /// Position ticks (the family's ticks a turn).
    Ticks,
    /// The family's velocity unit (its `rpm_per_velocity_unit`).
    Velocity,
    /// The family's acceleration unit.
    Acceleration,
    /// The family's voltage unit (its `voltage_v_per_unit`).
    Voltage,
    /// The model's current unit, mA (none where the model senses none).
    Current,
    /// A fixed scale: `per_unit` of `unit`.
    Scaled {
        /// How much one unit is.
        per_unit: f64,
        /// In what.
        unit: &'static str,
    },
}

/// An item of a control table and its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Item {
    /// Where it lies and how its bytes hold a number.
    pub register: Register,
    /// What one unit of it is.
    pub unit: Unit,
}

impl Item {
    /// Its name as a command line takes it: lower case, words joined by
    /// `_` (`Present Temperature` is `present_temperature`,
    /// `Secondary(Shadow) ID` is `secondary_shadow_id`).
    pub fn key(&self) -> String {
        key_of(self.register.name)
    }

    /// A raw value in its unit on `model`, with the unit's name; `None`
    /// where it has no unit (or the model no current unit).
    pub fn in_units(&self, raw: i64, model: ServoModel) -> Option<(f64, &'static str)> {
        let t = model.table();
        let v = raw as f64;
        match self.unit {
            Unit::Raw => None,
            Unit::Ticks => Some((v * 360.0 / t.ticks_per_turn, "°")),
            Unit::Velocity => Some((v * t.rpm_per_velocity_unit * 6.0, "°/s")),
            Unit::Acceleration => Some((v * t.rev_per_min2_per_acceleration_unit / 10.0, "°/s²")),
            Unit::Voltage => Some((v * t.voltage_v_per_unit, "V")),
            Unit::Current => model.current_ma_per_unit().map(|ma| (v * ma, "mA")),
            Unit::Scaled { per_unit, unit } => Some((v * per_unit, unit)),
        }
    }
}

/// `name` as a key: lower case, every run of other characters one `_`.
fn key_of(name: &str) -> String {
    let mut key = String::with_capacity(name.len());
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            key.push(c.to_ascii_lowercase());
        } else if !key.is_empty() && !key.ends_with('_') {
            key.push('_');
        }
    }
    key.trim_end_matches('_').to_string()
}

/// The items of `table`'s family, by address.
pub fn items_of(table: &ControlTable) -> &'static [Item] {
    match table.protocol {
        super::Protocol::Dynamixel => &super::dynamixel::items::X_SERIES_ITEMS,
        super::Protocol::Feetech => &super::feetech::items::STS_ITEMS,
    }
}

/// The item of `table`'s family that `what` names: its key or name
/// (`present_temperature`, `Present Temperature`), an address where one
/// starts (`146`), or `present_load` for the X series' item at 126; `None`
/// for none.
pub fn find(table: &ControlTable, what: &str) -> Option<&'static Item> {
    let items = items_of(table);
    if let Ok(address) = what.trim().parse::<u16>() {
        return items.iter().find(|i| i.register.address == address);
    }
    let key = key_of(what);
    let key = match (table.protocol, key.as_str()) {
        (super::Protocol::Dynamixel, "present_load") => "present_current".to_string(),
        _ => key,
    };
    items.iter().find(|i| i.key() == key)
}

pub(crate) const fn item(
    name: &'static str,
    address: u16,
    size: u16,
    area: Area,
    access: Access,
    encoding: Encoding,
    unit: Unit,
) -> Item {
    Item {
        register: Register {
            name,
            address,
            size,
            area,
            access,
            encoding,
            byte_order: ByteOrder::Little,
        },
        unit,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::{STS_SERIES, X_SERIES};

    #[test]
    fn items_are_found_by_key_name_and_address() {
        let t = find(&X_SERIES, "present_temperature").map(|i| i.register.address);
        assert_eq!(t, Some(146));
        assert_eq!(
            find(&X_SERIES, "Present Temperature").map(|i| i.register.address),
            Some(146)
        );
        assert_eq!(find(&X_SERIES, "65").map(|i| i.register.name), Some("LED"));
        assert_eq!(
            find(&X_SERIES, "secondary_shadow_id").map(|i| i.register.address),
            Some(12)
        );
        assert_eq!(
            find(&X_SERIES, "present_load").map(|i| i.register.address),
            Some(126)
        );
        assert_eq!(
            find(&STS_SERIES, "lock").map(|i| i.register.address),
            Some(55)
        );
        assert!(find(&STS_SERIES, "led").is_none());
        assert!(find(&X_SERIES, "67").is_none());
    }

    #[test]
    fn the_tables_agree_with_the_items_armctl_drives_by() {
        for table in [&X_SERIES, &STS_SERIES] {
            for r in [
                table.id,
                table.baud_rate,
                table.return_delay_time,
                table.operating_mode,
                table.homing_offset,
                table.torque_enable,
                table.hardware_error_status,
                table.max_position_limit,
                table.min_position_limit,
                table.profile_acceleration,
                table.profile_velocity,
                table.goal_position,
                table.moving,
                table.present_load,
                table.present_velocity,
                table.present_position,
                table.present_input_voltage,
                table.present_temperature,
            ] {
                let found = items_of(table)
                    .iter()
                    .find(|i| i.register.address == r.address)
                    .map(|i| i.register);
                let found = found.map(|f| (f.address, f.size, f.area, f.access, f.encoding));
                assert_eq!(
                    found,
                    Some((r.address, r.size, r.area, r.access, r.encoding)),
                    "{}: {}",
                    table.family,
                    r.name
                );
            }
        }
    }

    #[test]
    fn units_are_the_family_s() {
        let xm = ServoModel::from_model_number(1020).unwrap_or_else(|| panic!("XM430"));
        let temp = find(&X_SERIES, "present_temperature").unwrap_or_else(|| panic!("item"));
        assert_eq!(temp.in_units(41, xm), Some((41.0, "°C")));
        let v = find(&X_SERIES, "present_input_voltage").unwrap_or_else(|| panic!("item"));
        assert_eq!(
            v.in_units(120, xm).map(|(x, u)| ((x * 10.0).round(), u)),
            Some((120.0, "V"))
        );
        let p = find(&X_SERIES, "goal_position").unwrap_or_else(|| panic!("item"));
        assert_eq!(p.in_units(1024, xm), Some((90.0, "°")));
        assert_eq!(find(&X_SERIES, "led").and_then(|i| i.in_units(1, xm)), None);
    }
}
