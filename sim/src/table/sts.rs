//! The STS3215's memory table (Feetech's SMS/STS series): little-endian,
//! positions and speeds in sign and magnitude (bit 15), the Offset's sign
//! at bit 11 and Present Load's at bit 10. Written from Feetech's table,
//! apart from armctl's own; the tests tie the two together.

use super::layout::sts as a;
use super::{item, Access, Area, Item, Model, Range};

const fn sign_at(mut i: Item, bit: u8) -> Item {
    i.sign_bit = Some(bit);
    i
}

use Access::{Rw, R};
use Area::{Eeprom as E, Ram as M};
use Range::{Any, Between, Fixed};

const STS3215_ITEMS: [Item; 47] = [
    item("Firmware Major Version", a::FIRMWARE_MAJOR, 1, E, R, 3, Any),
    item(
        "Firmware Minor Version",
        a::FIRMWARE_MINOR,
        1,
        E,
        R,
        10,
        Any,
    ),
    item("Model Number", a::MODEL_NUMBER, 2, E, R, 777, Any),
    item("ID", a::ID, 1, E, Rw, 1, Fixed(0, 253)),
    item("Baud Rate", a::BAUD_RATE, 1, E, Rw, 0, Fixed(0, 7)),
    item(
        "Return Delay Time",
        a::RETURN_DELAY_TIME,
        1,
        E,
        Rw,
        0,
        Fixed(0, 254),
    ),
    item(
        "Response Status Level",
        a::RESPONSE_STATUS_LEVEL,
        1,
        E,
        Rw,
        1,
        Fixed(0, 1),
    ),
    item(
        "Min Angle Limit",
        a::MIN_ANGLE_LIMIT,
        2,
        E,
        Rw,
        0,
        Fixed(0, 4095),
    ),
    item(
        "Max Angle Limit",
        a::MAX_ANGLE_LIMIT,
        2,
        E,
        Rw,
        4095,
        Fixed(0, 4095),
    ),
    item(
        "Max Temperature Limit",
        a::MAX_TEMPERATURE_LIMIT,
        1,
        E,
        Rw,
        70,
        Fixed(0, 100),
    ),
    item(
        "Max Input Voltage",
        a::MAX_INPUT_VOLTAGE,
        1,
        E,
        Rw,
        140,
        Fixed(0, 254),
    ),
    item(
        "Min Input Voltage",
        a::MIN_INPUT_VOLTAGE,
        1,
        E,
        Rw,
        40,
        Fixed(0, 254),
    ),
    item("Max Torque", a::MAX_TORQUE, 2, E, Rw, 1000, Fixed(0, 1000)),
    item("Phase", 18, 1, E, Rw, 12, Fixed(0, 254)),
    // Which errors switch torque off: overheat, overcurrent, overload.
    item(
        "Unloading Condition",
        a::UNLOADING_CONDITION,
        1,
        E,
        Rw,
        44,
        Fixed(0, 254),
    ),
    item("LED Alarm Condition", 20, 1, E, Rw, 47, Fixed(0, 254)),
    item("P Coefficient", 21, 1, E, Rw, 32, Fixed(0, 254)),
    item("D Coefficient", 22, 1, E, Rw, 32, Fixed(0, 254)),
    item("I Coefficient", 23, 1, E, Rw, 0, Fixed(0, 254)),
    item("Minimum Startup Force", 24, 2, E, Rw, 16, Fixed(0, 1000)),
    item("CW Dead Zone", 26, 1, E, Rw, 1, Fixed(0, 32)),
    item("CCW Dead Zone", 27, 1, E, Rw, 1, Fixed(0, 32)),
    item("Protection Current", 28, 2, E, Rw, 500, Fixed(0, 511)),
    item("Angular Resolution", 30, 1, E, Rw, 1, Fixed(1, 100)),
    sign_at(
        item("Offset", a::OFFSET, 2, E, Rw, 0, Fixed(-2047, 2047)),
        11,
    ),
    item("Mode", a::MODE, 1, E, Rw, 0, Fixed(0, 3)),
    item("Protective Torque", 34, 1, E, Rw, 20, Fixed(0, 100)),
    item("Protection Time", 35, 1, E, Rw, 200, Fixed(0, 254)),
    item("Overload Torque", 36, 1, E, Rw, 80, Fixed(0, 100)),
    item("Speed P Coefficient", 37, 1, E, Rw, 10, Fixed(0, 100)),
    item(
        "Over Current Protection Time",
        38,
        1,
        E,
        Rw,
        200,
        Fixed(0, 254),
    ),
    item("Speed I Coefficient", 39, 1, E, Rw, 10, Fixed(0, 100)),
    item(
        "Torque Enable",
        a::TORQUE_ENABLE,
        1,
        M,
        Rw,
        0,
        Fixed(0, 128),
    ),
    item("Acceleration", a::ACCELERATION, 1, M, Rw, 0, Fixed(0, 254)),
    sign_at(
        item(
            "Goal Position",
            a::GOAL_POSITION,
            2,
            M,
            Rw,
            0,
            Between(a::MIN_ANGLE_LIMIT, a::MAX_ANGLE_LIMIT),
        ),
        15,
    ),
    item("Goal Time", a::GOAL_TIME, 2, M, Rw, 0, Fixed(0, 65_535)),
    sign_at(
        item("Goal Speed", a::GOAL_SPEED, 2, M, Rw, 0, Fixed(0, 32_767)),
        15,
    ),
    item(
        "Torque Limit",
        a::TORQUE_LIMIT,
        2,
        M,
        Rw,
        1000,
        Fixed(0, 1000),
    ),
    item("Lock", a::LOCK, 1, M, Rw, 1, Fixed(0, 1)),
    sign_at(
        item("Present Position", a::PRESENT_POSITION, 2, M, R, 0, Any),
        15,
    ),
    sign_at(item("Present Speed", a::PRESENT_SPEED, 2, M, R, 0, Any), 15),
    sign_at(item("Present Load", a::PRESENT_LOAD, 2, M, R, 0, Any), 10),
    item("Present Voltage", a::PRESENT_VOLTAGE, 1, M, R, 120, Any),
    item(
        "Present Temperature",
        a::PRESENT_TEMPERATURE,
        1,
        M,
        R,
        30,
        Any,
    ),
    item("Status", a::STATUS, 1, M, R, 0, Any),
    item("Moving", a::MOVING, 1, M, R, 0, Any),
    sign_at(
        item("Present Current", a::PRESENT_CURRENT, 2, M, R, 0, Any),
        15,
    ),
];

/// The Feetech STS3215 (the SO-100 and SO-101's servo), 12 V.
pub const STS3215: Model = Model {
    name: "STS3215",
    number: 777,
    firmware: 3,
    table_size: 87,
    items: &STS3215_ITEMS,
    nominal_voltage: 120,
    max_baud_index: 7,
    layout: &super::STS_SERIES,
};
