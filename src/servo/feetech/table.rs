//! The Feetech SMS/STS control table as the controller uses it (Feetech's
//! SMS_STS memory table, as its SDKs define it, cross-checked against
//! LeRobot's): little-endian items, positions and speeds in sign and
//! magnitude (bit 15), Homing Offset's sign at bit 11, and an EEPROM that
//! keeps a write only while Lock reads 0.

use crate::servo::registers::{Access, Area, ByteOrder, Encoding, Register};
use crate::servo::{ControlTable, OperatingMode};

const fn item(name: &'static str, address: u16, size: u16, area: Area, access: Access) -> Register {
    Register {
        name,
        address,
        size,
        area,
        access,
        encoding: Encoding::Unsigned,
        byte_order: ByteOrder::Little,
    }
}

const fn sign_at(mut r: Register, sign_bit: u8) -> Register {
    r.encoding = Encoding::SignMagnitude { sign_bit };
    r
}

use Access::{Read as R, ReadWrite as RW};
use Area::{Eeprom as E, Ram as M};

/// Firmware major version.
pub const FIRMWARE_MAJOR: Register = item("Firmware Major Version", 0, 1, E, R);
/// Firmware minor version.
pub const FIRMWARE_MINOR: Register = item("Firmware Minor Version", 1, 1, E, R);
/// Model Number (777 for the STS3215).
pub const MODEL_NUMBER: Register = item("Model Number", 3, 2, E, R);
/// ID.
pub const ID: Register = item("ID", 5, 1, E, RW);
/// Baud Rate: a code, see [`BAUDS`].
pub const BAUD_RATE: Register = item("Baud Rate", 6, 1, E, RW);
/// Return Delay Time, 2 µs units.
pub const RETURN_DELAY_TIME: Register = item("Return Delay Time", 7, 1, E, RW);
/// Min Position Limit (Feetech: Min Angle Limit), ticks.
pub const MIN_POSITION_LIMIT: Register = item("Min Position Limit", 9, 2, E, RW);
/// Max Position Limit (Feetech: Max Angle Limit), ticks.
pub const MAX_POSITION_LIMIT: Register = item("Max Position Limit", 11, 2, E, RW);
/// Max Temperature Limit, °C (between the limits and the offset: never
/// written by armctl).
pub const MAX_TEMPERATURE_LIMIT: Register = item("Max Temperature Limit", 13, 1, E, RW);
/// Homing Offset (Feetech: Offset), ticks: Present Position = actual −
/// this; the sign at bit 11.
pub const HOMING_OFFSET: Register = sign_at(item("Homing Offset", 31, 2, E, RW), 11);
/// Operating Mode: 0 position, 1 speed, 2 PWM, 3 step.
pub const OPERATING_MODE: Register = item("Operating Mode", 33, 1, E, RW);
/// Torque Enable (0 limp, 1 holding; 128 makes the present position the
/// centre).
pub const TORQUE_ENABLE: Register = item("Torque Enable", 40, 1, M, RW);
/// Acceleration, 100 steps/s² units (0: no ramp).
pub const ACCELERATION: Register = item("Acceleration", 41, 1, M, RW);
/// Goal Position, ticks.
pub const GOAL_POSITION: Register = sign_at(item("Goal Position", 42, 2, M, RW), 15);
/// Goal Time, ms (0: the speed governs).
pub const GOAL_TIME: Register = item("Goal Time", 44, 2, M, RW);
/// Goal Speed, steps/s (0: as fast as it goes).
pub const GOAL_SPEED: Register = sign_at(item("Goal Speed", 46, 2, M, RW), 15);
/// Torque Limit, 0.1 %.
pub const TORQUE_LIMIT: Register = item("Torque Limit", 48, 2, M, RW);
/// Lock: EEPROM writes are kept only while it reads 0.
pub const LOCK: Register = item("Lock", 55, 1, M, RW);
/// Present Position, ticks.
pub const PRESENT_POSITION: Register = sign_at(item("Present Position", 56, 2, M, R), 15);
/// Present Speed, steps/s.
pub const PRESENT_SPEED: Register = sign_at(item("Present Speed", 58, 2, M, R), 15);
/// Present Load, 0.1 %, the sign at bit 10.
pub const PRESENT_LOAD: Register = sign_at(item("Present Load", 60, 2, M, R), 10);
/// Present Voltage, 0.1 V.
pub const PRESENT_VOLTAGE: Register = item("Present Voltage", 62, 1, M, R);
/// Present Temperature, °C.
pub const PRESENT_TEMPERATURE: Register = item("Present Temperature", 63, 1, M, R);
/// Status: the hardware error bits ([`ERROR_BITS`]).
pub const STATUS: Register = item("Status", 65, 1, M, R);
/// Moving (1 while a move runs).
pub const MOVING: Register = item("Moving", 66, 1, M, R);
/// Present Current, 6.5 mA units.
pub const PRESENT_CURRENT: Register = sign_at(item("Present Current", 69, 2, M, R), 15);

/// Every item above, by address.
pub const ALL: [Register; 26] = [
    FIRMWARE_MAJOR,
    FIRMWARE_MINOR,
    MODEL_NUMBER,
    ID,
    BAUD_RATE,
    RETURN_DELAY_TIME,
    MIN_POSITION_LIMIT,
    MAX_POSITION_LIMIT,
    MAX_TEMPERATURE_LIMIT,
    HOMING_OFFSET,
    OPERATING_MODE,
    TORQUE_ENABLE,
    ACCELERATION,
    GOAL_POSITION,
    GOAL_TIME,
    GOAL_SPEED,
    TORQUE_LIMIT,
    LOCK,
    PRESENT_POSITION,
    PRESENT_SPEED,
    PRESENT_LOAD,
    PRESENT_VOLTAGE,
    PRESENT_TEMPERATURE,
    STATUS,
    MOVING,
    PRESENT_CURRENT,
];

/// The baud rates by Baud Rate code (Feetech: 0 = 1 Mbps … 7 = 38,400).
pub const BAUDS: [u32; 8] = [
    1_000_000, 500_000, 250_000, 128_000, 115_200, 76_800, 57_600, 38_400,
];

/// The Status bits (and a status packet's error byte) and their names.
pub const ERROR_BITS: [(u8, &str); 5] = [
    (0x01, "input voltage"),
    (0x02, "angle sensor"),
    (0x04, "overheating"),
    (0x08, "overcurrent"),
    (0x20, "overload"),
];

/// The Feetech SMS/STS series (the STS3215 of the SO-100 and SO-101).
pub const STS_SERIES: ControlTable = ControlTable {
    family: "Feetech STS series",
    protocol: crate::servo::Protocol::Feetech,
    model_number: MODEL_NUMBER,
    firmware_version: FIRMWARE_MAJOR,
    id: ID,
    baud_rate: BAUD_RATE,
    return_delay_time: RETURN_DELAY_TIME,
    return_delay_us_per_unit: 2,
    return_delay_max_units: 254,
    bauds: &BAUDS,
    factory: (1, 1_000_000),
    eeprom_lock: Some(LOCK),
    drive_mode: None,
    operating_mode: OPERATING_MODE,
    secondary_id: None,
    secondary_id_off: 253,
    homing_offset: HOMING_OFFSET,
    homing_offset_sign: -1,
    homing_offset_max_ticks: 2047,
    zero_by_homing_offset: true,
    torque_enable: TORQUE_ENABLE,
    hardware_error_status: STATUS,
    max_position_limit: MAX_POSITION_LIMIT,
    min_position_limit: MIN_POSITION_LIMIT,
    goal_current: None,
    profile_acceleration: ACCELERATION,
    profile_velocity: GOAL_SPEED,
    goal_position: GOAL_POSITION,
    goal_time: Some(GOAL_TIME),
    moving: MOVING,
    // Load, as the X series' models without current sensing report it:
    // what a gripper pressing on an object shows (1000 is full torque).
    present_load: PRESENT_LOAD,
    present_velocity: PRESENT_SPEED,
    present_position: PRESENT_POSITION,
    present_input_voltage: PRESENT_VOLTAGE,
    present_temperature: PRESENT_TEMPERATURE,
    voltage_v_per_unit: 0.1,
    ticks_per_turn: 4096.0,
    ticks_centre: 2048,
    extended_position_max_ticks: 32_767,
    // One step a second: 60 / 4096 rev/min.
    rpm_per_velocity_unit: 60.0 / 4096.0,
    // 100 steps/s²: 100 / 4096 rev/s², × 3600 for rev/min².
    rev_per_min2_per_acceleration_unit: 100.0 * 3600.0 / 4096.0,
    profile_acceleration_max_units: 254,
    profile_velocity_max_units: 32_767,
    operating_modes: &[(OperatingMode::Position, 0)],
    hardware_errors: &ERROR_BITS,
    fast_sync_read_firmware: None,
    fault_clearing: crate::servo::FaultClearing::TorqueReenable,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blocks_hold_their_items_and_write_nothing_else() {
        let t = STS_SERIES;
        // The stop: Acceleration, Goal Position, Goal Time 0, Goal Speed
        // in one write of 7 bytes, as Feetech's WritePosEx sends it.
        let stop = t.stop_writes(50, 3400, -300);
        assert_eq!(stop, [(41, vec![50, 0x2C, 0x81, 0, 0, 0x48, 0x0D])]);
        // The profile never touches Goal Position (42) between them.
        assert_eq!(
            t.profile_writes(50, 3400),
            [(41, vec![50]), (46, vec![0x48, 0x0D])]
        );
        // The limits: Min 9 then Max 11, one write of four bytes, the
        // temperature and voltage limits after them untouched.
        assert_eq!(
            t.limits_writes((750, 3300)),
            [(9, vec![0xEE, 0x02, 0xE4, 0x0C])]
        );
        let (start, bytes) = &t.limits_writes((750, 3300))[0];
        assert!(usize::from(*start) + bytes.len() <= usize::from(MAX_TEMPERATURE_LIMIT.address));
        assert_eq!(t.status_block(), (56, 11));
        assert_eq!(t.health_block(), (40, 26));
        assert_eq!(t.identity_block(), (0, 34));
        assert_eq!(t.baud_code(1_000_000), Some(0));
        assert_eq!(t.baud_code(38_400), Some(7));
        assert_eq!(
            t.hardware_error_names(0x21),
            vec!["input voltage", "overload"]
        );
        // Homing Offset's sign: Present = actual − offset.
        assert_eq!(t.homing_offset_shifted(-12, 100), -112);
        assert_eq!(HOMING_OFFSET.encode(-12), vec![12, 0x08]);
    }
}
