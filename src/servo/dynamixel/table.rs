//! The X series' control table as data: what armctl drives a Dynamixel
//! arm with.

use super::registers as reg;
use crate::servo::table::{ControlTable, FaultClearing};
use crate::servo::{OperatingMode, Protocol};

/// The Dynamixel X series (Protocol 2.0): XL430, XM430, XC330 and the rest
/// share these addresses (ROBOTIS e-Manual).
pub const X_SERIES: ControlTable = ControlTable {
    family: "X series",
    protocol: Protocol::Dynamixel,
    model_number: reg::MODEL_NUMBER,
    firmware_version: reg::FIRMWARE_VERSION,
    id: reg::ID,
    baud_rate: reg::BAUD_RATE,
    return_delay_time: reg::RETURN_DELAY_TIME,
    return_delay_us_per_unit: 2,
    return_delay_max_units: 254,
    bauds: &reg::BAUDS,
    factory: (1, 57_600),
    eeprom_lock: None,
    drive_mode: Some(reg::DRIVE_MODE),
    operating_mode: reg::OPERATING_MODE,
    secondary_id: Some(reg::SECONDARY_ID),
    secondary_id_off: 253,
    homing_offset: reg::HOMING_OFFSET,
    homing_offset_sign: 1,
    homing_offset_max_ticks: 1024,
    zero_by_homing_offset: false,
    torque_enable: reg::TORQUE_ENABLE,
    hardware_error_status: reg::HARDWARE_ERROR_STATUS,
    max_position_limit: reg::MAX_POSITION_LIMIT,
    min_position_limit: reg::MIN_POSITION_LIMIT,
    goal_current: Some(reg::GOAL_CURRENT),
    profile_acceleration: reg::PROFILE_ACCELERATION,
    profile_velocity: reg::PROFILE_VELOCITY,
    goal_position: reg::GOAL_POSITION,
    goal_time: None,
    moving: reg::MOVING,
    present_load: reg::PRESENT_LOAD,
    present_velocity: reg::PRESENT_VELOCITY,
    present_position: reg::PRESENT_POSITION,
    present_input_voltage: reg::PRESENT_INPUT_VOLTAGE,
    present_temperature: reg::PRESENT_TEMPERATURE,
    voltage_v_per_unit: 0.1,
    ticks_per_turn: 4096.0,
    ticks_centre: 2048,
    extended_position_max_ticks: 1_048_575,
    rpm_per_velocity_unit: 0.229,
    rev_per_min2_per_acceleration_unit: 214.577,
    profile_acceleration_max_units: 32_767,
    profile_velocity_max_units: 32_767,
    operating_modes: &[
        (OperatingMode::Position, 3),
        (OperatingMode::ExtendedPosition, 4),
        (OperatingMode::CurrentPosition, 5),
    ],
    hardware_errors: &reg::HARDWARE_ERROR_BITS,
    fast_sync_read_firmware: Some(45),
    fault_clearing: FaultClearing::Reboot,
};
