//! Where a family keeps the items the simulator gives meaning to, and the
//! units and rules that differ between families: the X series (ROBOTIS
//! e-Manual) and Feetech's SMS/STS (Feetech's memory table).

use super::addr;

/// The protocol a servo speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Dynamixel Protocol 2.0 (the X series).
    Dynamixel,
    /// Feetech's SCS/STS protocol (the STS3215).
    Feetech,
}

impl Family {
    /// Its name, as `[bus] family` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Family::Dynamixel => "dynamixel",
            Family::Feetech => "feetech",
        }
    }
}

/// A family's addresses and units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// The protocol.
    pub family: Family,
    /// Model Number (2 bytes).
    pub model_number: u16,
    /// Firmware Version (Feetech: the major version).
    pub firmware_version: u16,
    /// ID.
    pub id: u16,
    /// Baud Rate (a code: see `bauds`).
    pub baud_rate: u16,
    /// The baud rates by code.
    pub bauds: &'static [u32],
    /// Return Delay Time, 2 µs units.
    pub return_delay_time: u16,
    /// Status Return Level (X: 0 ping only, 1 reads, 2 all) or Feetech's
    /// Response Status Level (0 reads and pings, 1 all).
    pub status_return_level: u16,
    /// What Status Return Level's value 0 means in X-series terms (Feetech
    /// answers reads at 0: one level up).
    pub status_return_level_base: u8,
    /// Operating Mode.
    pub operating_mode: u16,
    /// Operating Mode values of one-turn position control (X: 3, and 5
    /// current-based; Feetech: 0).
    pub one_turn_modes: &'static [i64],
    /// The value of plain position control, whose Goal Position the
    /// position limits bound.
    pub position_mode: i64,
    /// The value of current-based position control, if the family has it.
    pub current_position_mode: Option<i64>,
    /// Drive Mode, if the family has it.
    pub drive_mode: Option<u16>,
    /// Secondary ID, if the family has it.
    pub secondary_id: Option<u16>,
    /// Homing Offset.
    pub homing_offset: u16,
    /// +1: Present = actual + offset (Dynamixel); −1: actual − offset
    /// (Feetech).
    pub homing_offset_sign: i64,
    /// The Homing Offset one-turn modes honour, either way.
    pub homing_offset_max: i64,
    /// Moving Threshold (velocity units), if the family has it.
    pub moving_threshold: Option<u16>,
    /// Temperature Limit.
    pub temperature_limit: u16,
    /// Max Voltage Limit (0.1 V).
    pub max_voltage_limit: u16,
    /// Current Limit, where the model senses current and has one.
    pub current_limit: Option<u16>,
    /// Goal Current, if the family has it.
    pub goal_current: Option<u16>,
    /// Velocity Limit, if the family has it (else `max_velocity` governs).
    pub velocity_limit: Option<u16>,
    /// The velocity of a Profile Velocity of 0 where the family has no
    /// Velocity Limit item, its units.
    pub max_velocity: i64,
    /// Max Position Limit.
    pub max_position_limit: u16,
    /// Min Position Limit.
    pub min_position_limit: u16,
    /// Shutdown (which errors switch torque off), if the family has it.
    pub shutdown: Option<u16>,
    /// Torque Enable.
    pub torque_enable: u16,
    /// Registered Instruction, if the family has it.
    pub registered_instruction: Option<u16>,
    /// Hardware Error Status (Feetech: Status).
    pub hardware_error_status: u16,
    /// Profile Acceleration (Feetech: Acceleration).
    pub profile_acceleration: u16,
    /// Profile Velocity (Feetech: Goal Speed).
    pub profile_velocity: u16,
    /// Goal Position.
    pub goal_position: u16,
    /// Realtime Tick, if the family has it.
    pub realtime_tick: Option<u16>,
    /// Moving.
    pub moving: u16,
    /// Moving Status, if the family has it.
    pub moving_status: Option<u16>,
    /// Present Current (or Load, on models without current sensing).
    pub present_current: u16,
    /// Present Velocity.
    pub present_velocity: u16,
    /// Present Position.
    pub present_position: u16,
    /// Velocity Trajectory, if the family has it.
    pub velocity_trajectory: Option<u16>,
    /// Position Trajectory, if the family has it.
    pub position_trajectory: Option<u16>,
    /// Present Input Voltage (0.1 V).
    pub present_input_voltage: u16,
    /// Present Temperature.
    pub present_temperature: u16,
    /// The lock that must read 0 for an EEPROM write to be kept, if the
    /// family has one.
    pub lock: Option<u16>,
    /// Whether EEPROM takes no write while torque is on (the X series).
    pub eeprom_needs_torque_off: bool,
    /// Ticks a second in one velocity unit.
    pub ticks_per_s_per_velocity_unit: f64,
    /// Ticks a second² in one acceleration unit.
    pub ticks_per_s2_per_acceleration_unit: f64,
}

/// The X series (ROBOTIS e-Manual).
pub const X_SERIES: Layout = Layout {
    family: Family::Dynamixel,
    model_number: addr::MODEL_NUMBER,
    firmware_version: addr::FIRMWARE_VERSION,
    id: addr::ID,
    baud_rate: addr::BAUD_RATE,
    bauds: &[
        9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000,
    ],
    return_delay_time: addr::RETURN_DELAY_TIME,
    status_return_level: addr::STATUS_RETURN_LEVEL,
    status_return_level_base: 0,
    operating_mode: addr::OPERATING_MODE,
    one_turn_modes: &[3, 5],
    position_mode: 3,
    current_position_mode: Some(5),
    drive_mode: Some(addr::DRIVE_MODE),
    secondary_id: Some(addr::SECONDARY_ID),
    homing_offset: addr::HOMING_OFFSET,
    homing_offset_sign: 1,
    homing_offset_max: 1024,
    moving_threshold: Some(addr::MOVING_THRESHOLD),
    temperature_limit: addr::TEMPERATURE_LIMIT,
    max_voltage_limit: addr::MAX_VOLTAGE_LIMIT,
    current_limit: Some(addr::CURRENT_LIMIT),
    goal_current: Some(addr::GOAL_CURRENT),
    velocity_limit: Some(addr::VELOCITY_LIMIT),
    max_velocity: 1,
    max_position_limit: addr::MAX_POSITION_LIMIT,
    min_position_limit: addr::MIN_POSITION_LIMIT,
    shutdown: Some(addr::SHUTDOWN),
    torque_enable: addr::TORQUE_ENABLE,
    registered_instruction: Some(addr::REGISTERED_INSTRUCTION),
    hardware_error_status: addr::HARDWARE_ERROR_STATUS,
    profile_acceleration: addr::PROFILE_ACCELERATION,
    profile_velocity: addr::PROFILE_VELOCITY,
    goal_position: addr::GOAL_POSITION,
    realtime_tick: Some(addr::REALTIME_TICK),
    moving: addr::MOVING,
    moving_status: Some(addr::MOVING_STATUS),
    present_current: addr::PRESENT_CURRENT,
    present_velocity: addr::PRESENT_VELOCITY,
    present_position: addr::PRESENT_POSITION,
    velocity_trajectory: Some(addr::VELOCITY_TRAJECTORY),
    position_trajectory: Some(addr::POSITION_TRAJECTORY),
    present_input_voltage: addr::PRESENT_INPUT_VOLTAGE,
    present_temperature: addr::PRESENT_TEMPERATURE,
    lock: None,
    eeprom_needs_torque_off: true,
    // 0.229 rev/min, 4096 ticks a turn.
    ticks_per_s_per_velocity_unit: 0.229 * 4096.0 / 60.0,
    // 214.577 rev/min².
    ticks_per_s2_per_acceleration_unit: 214.577 * 4096.0 / 3600.0,
};

/// Feetech's SMS/STS series addresses (Feetech's memory table).
pub mod sts {
    /// Firmware major version.
    pub const FIRMWARE_MAJOR: u16 = 0;
    /// Firmware minor version.
    pub const FIRMWARE_MINOR: u16 = 1;
    /// Model Number (2 bytes).
    pub const MODEL_NUMBER: u16 = 3;
    /// ID.
    pub const ID: u16 = 5;
    /// Baud Rate code.
    pub const BAUD_RATE: u16 = 6;
    /// Return Delay Time, 2 µs.
    pub const RETURN_DELAY_TIME: u16 = 7;
    /// Response Status Level.
    pub const RESPONSE_STATUS_LEVEL: u16 = 8;
    /// Min Angle Limit.
    pub const MIN_ANGLE_LIMIT: u16 = 9;
    /// Max Angle Limit.
    pub const MAX_ANGLE_LIMIT: u16 = 11;
    /// Max Temperature Limit.
    pub const MAX_TEMPERATURE_LIMIT: u16 = 13;
    /// Max Input Voltage, 0.1 V.
    pub const MAX_INPUT_VOLTAGE: u16 = 14;
    /// Min Input Voltage, 0.1 V.
    pub const MIN_INPUT_VOLTAGE: u16 = 15;
    /// Max Torque.
    pub const MAX_TORQUE: u16 = 16;
    /// Offset (Homing Offset), sign at bit 11.
    pub const OFFSET: u16 = 31;
    /// Mode: 0 position.
    pub const MODE: u16 = 33;
    /// Torque Enable.
    pub const TORQUE_ENABLE: u16 = 40;
    /// Acceleration, 100 steps/s².
    pub const ACCELERATION: u16 = 41;
    /// Goal Position.
    pub const GOAL_POSITION: u16 = 42;
    /// Goal Time.
    pub const GOAL_TIME: u16 = 44;
    /// Goal Speed, steps/s.
    pub const GOAL_SPEED: u16 = 46;
    /// Torque Limit.
    pub const TORQUE_LIMIT: u16 = 48;
    /// Lock.
    pub const LOCK: u16 = 55;
    /// Present Position.
    pub const PRESENT_POSITION: u16 = 56;
    /// Present Speed.
    pub const PRESENT_SPEED: u16 = 58;
    /// Present Load, sign at bit 10.
    pub const PRESENT_LOAD: u16 = 60;
    /// Present Voltage.
    pub const PRESENT_VOLTAGE: u16 = 62;
    /// Present Temperature.
    pub const PRESENT_TEMPERATURE: u16 = 63;
    /// Unloading Condition: the errors that switch torque off (Feetech's
    /// counterpart of Shutdown).
    pub const UNLOADING_CONDITION: u16 = 19;
    /// Status (error bits).
    pub const STATUS: u16 = 65;
    /// Moving.
    pub const MOVING: u16 = 66;
    /// Present Current, 6.5 mA.
    pub const PRESENT_CURRENT: u16 = 69;
}

/// Feetech's SMS/STS series.
pub const STS_SERIES: Layout = Layout {
    family: Family::Feetech,
    model_number: sts::MODEL_NUMBER,
    firmware_version: sts::FIRMWARE_MAJOR,
    id: sts::ID,
    baud_rate: sts::BAUD_RATE,
    bauds: &[
        1_000_000, 500_000, 250_000, 128_000, 115_200, 76_800, 57_600, 38_400,
    ],
    return_delay_time: sts::RETURN_DELAY_TIME,
    status_return_level: sts::RESPONSE_STATUS_LEVEL,
    status_return_level_base: 1,
    operating_mode: sts::MODE,
    one_turn_modes: &[0],
    position_mode: 0,
    current_position_mode: None,
    drive_mode: None,
    secondary_id: None,
    homing_offset: sts::OFFSET,
    homing_offset_sign: -1,
    homing_offset_max: 2047,
    moving_threshold: None,
    temperature_limit: sts::MAX_TEMPERATURE_LIMIT,
    max_voltage_limit: sts::MAX_INPUT_VOLTAGE,
    current_limit: None,
    goal_current: None,
    velocity_limit: None,
    // The STS3215's no-load speed at 12 V, about 0.222 s per 60°.
    max_velocity: 3_073,
    max_position_limit: sts::MAX_ANGLE_LIMIT,
    min_position_limit: sts::MIN_ANGLE_LIMIT,
    shutdown: Some(sts::UNLOADING_CONDITION),
    torque_enable: sts::TORQUE_ENABLE,
    registered_instruction: None,
    hardware_error_status: sts::STATUS,
    profile_acceleration: sts::ACCELERATION,
    profile_velocity: sts::GOAL_SPEED,
    goal_position: sts::GOAL_POSITION,
    realtime_tick: None,
    moving: sts::MOVING,
    moving_status: None,
    // The load the simulator computes is Present Load's (0.1 %); Present
    // Current (69) is not modelled and reads 0.
    present_current: sts::PRESENT_LOAD,
    present_velocity: sts::PRESENT_SPEED,
    present_position: sts::PRESENT_POSITION,
    velocity_trajectory: None,
    position_trajectory: None,
    present_input_voltage: sts::PRESENT_VOLTAGE,
    present_temperature: sts::PRESENT_TEMPERATURE,
    lock: Some(sts::LOCK),
    eeprom_needs_torque_off: false,
    ticks_per_s_per_velocity_unit: 1.0,
    ticks_per_s2_per_acceleration_unit: 100.0,
};
