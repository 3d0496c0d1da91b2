//! The X-series Protocol 2.0 control table, as far as the controller uses
//! it: address, size, area and access of each item (ROBOTIS e-Manual; the
//! same addresses on the XL430-W250, XM430-W350 and XC330-M288).

use crate::servo::registers::{Access, Area, ByteOrder, Encoding, Register};

const fn reg(name: &'static str, address: u16, size: u16, area: Area, access: Access) -> Register {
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

const fn signed(mut r: Register) -> Register {
    r.encoding = Encoding::TwosComplement;
    r
}

use Access::{Read as R, ReadWrite as RW};
use Area::{Eeprom as E, Ram as M};

/// Model Number.
pub const MODEL_NUMBER: Register = reg("Model Number", 0, 2, E, R);
/// Firmware Version.
pub const FIRMWARE_VERSION: Register = reg("Firmware Version", 6, 1, E, R);
/// ID.
pub const ID: Register = reg("ID", 7, 1, E, RW);
/// Baud Rate (an index, see [`baud_index`]).
pub const BAUD_RATE: Register = reg("Baud Rate", 8, 1, E, RW);
/// Return Delay Time, 2 µs units.
pub const RETURN_DELAY_TIME: Register = reg("Return Delay Time", 9, 1, E, RW);
/// Drive Mode: bit 0 reverses the direction, bit 2 makes profiles
/// time-based. armctl reverses in software and uses velocity-based
/// profiles, so it keeps this 0 on every servo it drives; a doubled
/// joint's mirrored shadow, which follows its primary's goals, is given
/// the reverse bit by `setup`.
pub const DRIVE_MODE: Register = reg("Drive Mode", 10, 1, E, RW);
/// Operating Mode (3 = position control).
pub const OPERATING_MODE: Register = reg("Operating Mode", 11, 1, E, RW);
/// Secondary (Shadow) ID: a servo obeys packets to this id too (RAM only)
/// and never answers them; 253 and above switch it off. A doubled joint's
/// second servo has its primary's id here.
pub const SECONDARY_ID: Register = reg("Secondary ID", 12, 1, E, RW);
/// Homing Offset, ticks: Present Position = actual position + this
/// (±1,024 in position control, where it moves the 0/4095 seam).
pub const HOMING_OFFSET: Register = signed(reg("Homing Offset", 20, 4, E, RW));
/// Temperature Limit, °C.
pub const TEMPERATURE_LIMIT: Register = reg("Temperature Limit", 31, 1, E, RW);
/// Max Voltage Limit, 0.1 V.
pub const MAX_VOLTAGE_LIMIT: Register = reg("Max Voltage Limit", 32, 2, E, RW);
/// Min Voltage Limit, 0.1 V.
pub const MIN_VOLTAGE_LIMIT: Register = reg("Min Voltage Limit", 34, 2, E, RW);
/// Max Position Limit, ticks.
pub const MAX_POSITION_LIMIT: Register = reg("Max Position Limit", 48, 4, E, RW);
/// Min Position Limit, ticks.
pub const MIN_POSITION_LIMIT: Register = reg("Min Position Limit", 52, 4, E, RW);
/// Shutdown: which hardware errors switch torque off.
pub const SHUTDOWN: Register = reg("Shutdown", 63, 1, E, RW);
/// Torque Enable.
pub const TORQUE_ENABLE: Register = reg("Torque Enable", 64, 1, M, RW);
/// LED.
pub const LED: Register = reg("LED", 65, 1, M, RW);
/// Status Return Level.
pub const STATUS_RETURN_LEVEL: Register = reg("Status Return Level", 68, 1, M, RW);
/// Hardware Error Status.
pub const HARDWARE_ERROR_STATUS: Register = reg("Hardware Error Status", 70, 1, M, R);
/// Goal Current (models that sense current): the limit current-based
/// position control presses with, the model's current units.
pub const GOAL_CURRENT: Register = signed(reg("Goal Current", 102, 2, M, RW));
/// Profile Acceleration, 214.577 rev/min² units.
pub const PROFILE_ACCELERATION: Register = reg("Profile Acceleration", 108, 4, M, RW);
/// Profile Velocity, 0.229 rev/min units.
pub const PROFILE_VELOCITY: Register = reg("Profile Velocity", 112, 4, M, RW);
/// Goal Position, ticks.
pub const GOAL_POSITION: Register = signed(reg("Goal Position", 116, 4, M, RW));
/// Moving.
pub const MOVING: Register = reg("Moving", 122, 1, M, R);
/// Present Current (XM430: 2.69 mA units; XC330: 1 mA) or Present Load
/// (XL430: 0.1 %).
pub const PRESENT_LOAD: Register = signed(reg("Present Current/Load", 126, 2, M, R));
/// Present Velocity, 0.229 rev/min units.
pub const PRESENT_VELOCITY: Register = signed(reg("Present Velocity", 128, 4, M, R));
/// Present Position, ticks.
pub const PRESENT_POSITION: Register = signed(reg("Present Position", 132, 4, M, R));
/// Present Input Voltage, 0.1 V.
pub const PRESENT_INPUT_VOLTAGE: Register = reg("Present Input Voltage", 144, 2, M, R);
/// Present Temperature, °C.
pub const PRESENT_TEMPERATURE: Register = reg("Present Temperature", 146, 1, M, R);

/// Every item above, by address.
pub const ALL: [Register; 29] = [
    MODEL_NUMBER,
    FIRMWARE_VERSION,
    ID,
    BAUD_RATE,
    RETURN_DELAY_TIME,
    DRIVE_MODE,
    OPERATING_MODE,
    SECONDARY_ID,
    HOMING_OFFSET,
    TEMPERATURE_LIMIT,
    MAX_VOLTAGE_LIMIT,
    MIN_VOLTAGE_LIMIT,
    MAX_POSITION_LIMIT,
    MIN_POSITION_LIMIT,
    SHUTDOWN,
    TORQUE_ENABLE,
    LED,
    STATUS_RETURN_LEVEL,
    HARDWARE_ERROR_STATUS,
    GOAL_CURRENT,
    PROFILE_ACCELERATION,
    PROFILE_VELOCITY,
    GOAL_POSITION,
    MOVING,
    PRESENT_LOAD,
    PRESENT_VELOCITY,
    PRESENT_POSITION,
    PRESENT_INPUT_VOLTAGE,
    PRESENT_TEMPERATURE,
];

/// The baud rates of the X series, by Baud Rate index: the one list of them.
pub const BAUDS: [u32; 8] = [
    9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000,
];

/// Baud Rate index → bits per second.
pub fn baud_from_index(index: u8) -> Option<u32> {
    BAUDS.get(usize::from(index)).copied()
}

/// Bits per second → Baud Rate index.
pub fn baud_index(baud: u32) -> Option<u8> {
    BAUDS.iter().position(|&b| b == baud).map(|i| i as u8)
}

/// Hardware Error Status bits and their names.
pub const HARDWARE_ERROR_BITS: [(u8, &str); 5] = [
    (1 << 0, "input voltage"),
    (1 << 2, "overheating"),
    (1 << 3, "motor encoder"),
    (1 << 4, "electrical shock"),
    (1 << 5, "overload"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_do_not_overlap() {
        for w in ALL.windows(2) {
            assert!(
                w[0].address + w[0].size <= w[1].address,
                "{} / {}",
                w[0].name,
                w[1].name
            );
        }
    }

    #[test]
    fn baud_indices_round_trip() {
        for i in 0..8 {
            assert_eq!(baud_from_index(i).and_then(baud_index), Some(i));
        }
        assert_eq!(baud_index(1234), None);
    }

    #[test]
    fn values_round_trip_with_their_sign() {
        for v in [-1_048_575i64, -1, 0, 2048, 1_048_575] {
            let bytes = PRESENT_POSITION.encode(v);
            assert_eq!(bytes.len(), 4);
            assert_eq!(PRESENT_POSITION.decode(&bytes), Some(v));
        }
        assert_eq!(PRESENT_LOAD.decode(&[0xFF, 0xFF]), Some(-1));
        assert_eq!(PRESENT_INPUT_VOLTAGE.decode(&[0xFF, 0xFF]), Some(65_535));
        assert_eq!(PRESENT_POSITION.decode(&[1, 2]), None, "a short reply");
    }

    #[test]
    fn every_encoding_and_byte_order_round_trips() {
        let at = |size, encoding, byte_order| Register {
            size,
            encoding,
            byte_order,
            ..GOAL_POSITION
        };
        // Feetech's positions: sign and magnitude, bit 15, little-endian.
        let sts = at(
            2,
            Encoding::SignMagnitude { sign_bit: 15 },
            ByteOrder::Little,
        );
        assert_eq!(sts.encode(-300), vec![0x2C, 0x81]);
        assert_eq!(sts.decode(&[0x2C, 0x81]), Some(-300));
        assert_eq!(sts.decode(&[0x2C, 0x01]), Some(300));
        // Homing Offset's sign at bit 11: the bits above are not magnitude.
        let offset = at(
            2,
            Encoding::SignMagnitude { sign_bit: 11 },
            ByteOrder::Little,
        );
        assert_eq!(offset.encode(-5), vec![5, 0x08]);
        assert_eq!(offset.decode(&[5, 0x08]), Some(-5));
        // Big-endian, as Feetech's SCS series.
        let scs = at(2, Encoding::Unsigned, ByteOrder::Big);
        assert_eq!(scs.encode(0x1234), vec![0x12, 0x34]);
        assert_eq!(scs.decode(&[0x12, 0x34]), Some(0x1234));
        let twos_be = at(4, Encoding::TwosComplement, ByteOrder::Big);
        assert_eq!(twos_be.encode(-2), vec![0xFF, 0xFF, 0xFF, 0xFE]);
        assert_eq!(twos_be.decode(&[0xFF, 0xFF, 0xFF, 0xFE]), Some(-2));
        for item in [sts, offset, scs, twos_be, GOAL_POSITION, HOMING_OFFSET] {
            let max = match item.encoding {
                Encoding::SignMagnitude { sign_bit } => (1i64 << sign_bit) - 1,
                Encoding::TwosComplement => (1i64 << (8 * item.size - 1)) - 1,
                Encoding::Unsigned => (1i64 << (8 * item.size)) - 1,
            };
            let min = if item.is_signed() { -max } else { 0 };
            for v in [min, min / 3, -1, 0, 1, max / 7, max] {
                if v < min {
                    continue;
                }
                assert_eq!(item.decode(&item.encode(v)), Some(v), "{item:?} {v}");
            }
        }
    }

    #[test]
    fn error_names() {
        let t = crate::servo::X_SERIES;
        assert_eq!(
            t.hardware_error_names(0x24),
            vec!["overheating", "overload"]
        );
        assert!(t.hardware_error_names(0).is_empty());
    }
}
