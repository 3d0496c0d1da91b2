//! A servo family's control table as the controller uses it: which item
//! holds what, how wide and signed each is, and the units of its values.
//! [`crate::servo::Arm`] reads and writes only through this, so another
//! family on a protocol armctl speaks is a new table and its models'
//! records, not new code; another protocol adds a bus backend too (as the
//! Feetech family's, [`crate::servo::feetech`]). `tests/strange_family.rs`
//! drives a family of its own that way.

use super::registers::{self as reg, Register};

/// The items and units the controller needs of a family.
///
/// ```
/// use armctl::servo::{Direction, STS_SERIES, X_SERIES};
///
/// // 90° from the centre, in each family's ticks.
/// let quarter = std::f64::consts::FRAC_PI_2;
/// assert_eq!(X_SERIES.ticks_for(quarter, Direction::Normal, 0), 3072);
/// assert_eq!(STS_SERIES.ticks_for(quarter, Direction::Normal, 0), 3072);
/// // A stop's one write: the X series' Profile Acceleration … Goal
/// // Position; Feetech's Acceleration … Goal Speed, Goal Time 0 between.
/// let x = X_SERIES.stop_writes(10, 100, 2048);
/// let sts = STS_SERIES.stop_writes(10, 100, 2048);
/// assert_eq!((x.len(), x[0].0, x[0].1.len()), (1, 108, 12));
/// assert_eq!((sts.len(), sts[0].0, sts[0].1.len()), (1, 41, 7));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlTable {
    /// The family's name, e.g. `X series`.
    pub family: &'static str,
    /// The protocol its servos speak (one a bus).
    pub protocol: super::Protocol,
    /// Model Number (EEPROM, read only).
    pub model_number: Register,
    /// Firmware Version (EEPROM, read only).
    pub firmware_version: Register,
    /// ID (EEPROM).
    pub id: Register,
    /// Baud Rate (EEPROM): a code, see `bauds`.
    pub baud_rate: Register,
    /// Return Delay Time (EEPROM), in `return_delay_us_per_unit`.
    pub return_delay_time: Register,
    /// Microseconds per unit of Return Delay Time.
    pub return_delay_us_per_unit: u16,
    /// The longest Return Delay Time the family takes, in its units (254
    /// on both the X series and the STS: 508 µs).
    pub return_delay_max_units: u16,
    /// The baud rates, bits/s, by their Baud Rate code (the index).
    pub bauds: &'static [u32],
    /// The id and baud a factory-new servo answers at.
    pub factory: (u8, u32),
    /// The item that must read 0 for EEPROM writes to be kept (1 locks it
    /// again), where the family has one.
    pub eeprom_lock: Option<Register>,
    /// Drive Mode (EEPROM), where the family has it (armctl keeps it 0;
    /// a shadow's reverse bit is set there).
    pub drive_mode: Option<Register>,
    /// Operating Mode (EEPROM).
    pub operating_mode: Register,
    /// Secondary (Shadow) ID (EEPROM), where the family has it: without
    /// it, a joint cannot be doubled.
    pub secondary_id: Option<Register>,
    /// Secondary IDs from this value up switch the feature off.
    pub secondary_id_off: i64,
    /// Homing Offset (EEPROM), ticks.
    pub homing_offset: Register,
    /// How Homing Offset moves Present Position: +1 where Present =
    /// actual + offset (Dynamixel), −1 where Present = actual − offset
    /// (Feetech).
    pub homing_offset_sign: i64,
    /// The Homing Offset range position control honours, ticks.
    pub homing_offset_max_ticks: i64,
    /// Whether `calibrate zero` sets the servo's own zero (Homing Offset)
    /// rather than armctl's zero offset: where the offset reaches half a
    /// turn either way (Feetech's ±2047, as LeRobot calibrates), every
    /// pose's zero is the servo's centre and the seam lies opposite it; the
    /// X series' ±1024 does not reach every pose, so armctl keeps its own.
    pub zero_by_homing_offset: bool,
    /// Torque Enable (0 limp, 1 holding).
    pub torque_enable: Register,
    /// Hardware Error Status (bits: [`ControlTable::hardware_errors`]).
    pub hardware_error_status: Register,
    /// Max Position Limit, ticks.
    pub max_position_limit: Register,
    /// Min Position Limit, ticks.
    pub min_position_limit: Register,
    /// Goal Current, where the family presses with a current goal
    /// (current-based position mode).
    pub goal_current: Option<Register>,
    /// Profile Acceleration.
    pub profile_acceleration: Register,
    /// Profile Velocity.
    pub profile_velocity: Register,
    /// Goal Position, ticks.
    pub goal_position: Register,
    /// A goal's time, where the family has one beside its speed (Feetech's
    /// Goal Time, 0 = the speed governs): written 0 with every stop, so a
    /// stop's items lie together in one write.
    pub goal_time: Option<Register>,
    /// Moving (1 while a profile runs).
    pub moving: Register,
    /// Present Current or Load.
    pub present_load: Register,
    /// Present Velocity.
    pub present_velocity: Register,
    /// Present Position, ticks.
    pub present_position: Register,
    /// Present Input Voltage.
    pub present_input_voltage: Register,
    /// Present Temperature, °C.
    pub present_temperature: Register,
    /// Volts per unit of Present Input Voltage.
    pub voltage_v_per_unit: f64,
    /// Position ticks per turn of the shaft.
    pub ticks_per_turn: f64,
    /// The tick at the centre of the position range (DOF angle 0 with no
    /// zero offset).
    pub ticks_centre: i64,
    /// The largest Goal Position, either way, in a mode that counts turns.
    pub extended_position_max_ticks: i64,
    /// Revolutions per minute per unit of Present Velocity.
    pub rpm_per_velocity_unit: f64,
    /// Revolutions per minute² per unit of Profile Acceleration.
    pub rev_per_min2_per_acceleration_unit: f64,
    /// The largest Profile Acceleration the family takes, units.
    pub profile_acceleration_max_units: u32,
    /// The largest Profile Velocity the family takes, units.
    pub profile_velocity_max_units: u32,
    /// The modes the family has, with the value each writes to Operating
    /// Mode.
    pub operating_modes: &'static [(super::OperatingMode, u8)],
    /// Hardware Error Status bits and their names.
    pub hardware_errors: &'static [(u8, &'static str)],
    /// The first firmware version that answers Fast Sync Read (0x8A), if
    /// the family has it.
    pub fast_sync_read_firmware: Option<u8>,
    /// What clears a hardware error on the family's servos.
    pub fault_clearing: FaultClearing,
}

/// What clears a hardware error on a family's servos, once its cause is
/// gone ([`Arm::clear_faults`](crate::servo::Arm::clear_faults) does it).
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultClearing {
    /// The Reboot instruction (Dynamixel): the firmware restarts with
    /// Hardware Error Status 0 and torque off; an error whose cause is
    /// still there comes back.
    Reboot,
    /// Torque switched on again (Feetech STS: its protection released the
    /// torque, and the servo checks again when it is asked to hold; the
    /// Status clears for the causes that are gone, as LeRobot re-enables
    /// torque after an overload). There is no reboot instruction: a cause
    /// that stays (a supply out of range, a servo still too hot) needs
    /// the cause removed, time to cool, or the power switched off and on.
    TorqueReenable,
}

impl FaultClearing {
    /// What clears it, in a person's words.
    pub fn describe(self) -> &'static str {
        match self {
            FaultClearing::Reboot => "a reboot of the servo (its torque then off)",
            FaultClearing::TorqueReenable => {
                "torque switched on again once the cause is gone (this family has no reboot; a cause that stays needs the power switched off and on)"
            }
        }
    }
}

impl ControlTable {
    /// Two items read in one transfer: the lowest address of the two and
    /// the length that covers both, in whichever order the table has them.
    pub fn span(first: Register, last: Register) -> (u16, u16) {
        ControlTable::covering(&[first, last])
    }

    /// The one transfer that covers every one of `items`, in whatever
    /// order they lie: the lowest address and the length to the end of the
    /// last. `(0, 0)` for none.
    pub fn covering(items: &[Register]) -> (u16, u16) {
        let start = items.iter().map(|i| i.address).min().unwrap_or(0);
        let end = items.iter().map(|i| i.address + i.size).max().unwrap_or(0);
        (start, end.saturating_sub(start))
    }

    /// The identity block, read first at connect: who each servo is (Model
    /// Number, Firmware Version) and the settings armctl keeps that lie
    /// near (Drive Mode, Operating Mode, Secondary ID, Homing Offset), in one
    /// transfer. In the X series, 0..24: the few bytes between cost less
    /// than a second instruction and its status header.
    pub fn identity_block(&self) -> (u16, u16) {
        let items = [
            Some(self.model_number),
            Some(self.firmware_version),
            self.drive_mode,
            Some(self.operating_mode),
            self.secondary_id,
            Some(self.homing_offset),
        ];
        ControlTable::covering(&items.into_iter().flatten().collect::<Vec<_>>())
    }

    /// The EEPROM settings connect keeps, in one transfer: Drive Mode,
    /// Operating Mode, Secondary ID, Homing Offset and the position limits
    /// (what attaching a gripper, a single servo, reads).
    pub fn eeprom_block(&self) -> (u16, u16) {
        let items = [
            self.drive_mode,
            Some(self.operating_mode),
            self.secondary_id,
            Some(self.homing_offset),
            Some(self.min_position_limit),
            Some(self.max_position_limit),
        ];
        ControlTable::covering(&items.into_iter().flatten().collect::<Vec<_>>())
    }

    /// The writes that set `values` and no other byte: items that lie
    /// together (in whatever order) in one write, a gap between two items
    /// splitting them, so that what lies between (in some tables another
    /// EEPROM setting) is never written. In address order, each as
    /// (address, bytes).
    pub fn writes_of(values: &[(Register, i64)]) -> Vec<(u16, Vec<u8>)> {
        let mut sorted = values.to_vec();
        sorted.sort_by_key(|(item, _)| item.address);
        let mut out: Vec<(u16, Vec<u8>)> = Vec::new();
        for (item, value) in sorted {
            let bytes = item.encode(value);
            match out.last_mut() {
                Some((start, run)) if *start + run.len() as u16 == item.address => {
                    run.extend_from_slice(&bytes);
                }
                _ => out.push((item.address, bytes)),
            }
        }
        out
    }

    /// The position limits' writes ([`ControlTable::writes_of`]): one in
    /// the X series, where Max and Min Position Limit lie together.
    pub fn limits_writes(&self, (min, max): (i64, i64)) -> Vec<(u16, Vec<u8>)> {
        ControlTable::writes_of(&[
            (self.min_position_limit, min),
            (self.max_position_limit, max),
        ])
    }

    /// The value of `item` inside a block read from `start`, if the block
    /// covers it.
    pub fn value_in(item: Register, start: u16, block: &[u8]) -> Option<i64> {
        let from = usize::from(item.address.checked_sub(start)?);
        item.decode(block.get(from..from + usize::from(item.size))?)
    }

    /// The settings block: Drive Mode (where the family has it),
    /// Operating Mode and Homing Offset, read in one.
    pub fn settings_block(&self) -> (u16, u16) {
        let items = [
            self.drive_mode,
            Some(self.operating_mode),
            Some(self.homing_offset),
        ];
        ControlTable::covering(&items.into_iter().flatten().collect::<Vec<_>>())
    }

    /// The settings connect keeps on every servo, with the value each
    /// must hold: Drive Mode 0 (where the family has it: armctl reverses
    /// in software and uses velocity-based profiles), `mode`'s Operating
    /// Mode value and the Homing Offset.
    pub fn kept_settings(&self, mode_value: i64, homing_offset: i64) -> Vec<(Register, i64)> {
        let mut out = Vec::with_capacity(3);
        out.extend(self.drive_mode.map(|d| (d, 0)));
        out.push((self.operating_mode, mode_value));
        out.push((self.homing_offset, homing_offset));
        out
    }

    /// Whether connect writes the item at `address` from the config, on
    /// every servo at every connect ([`ControlTable::kept_settings`] and
    /// the Min/Max Position Limit the DOF's limits make): another value
    /// written by hand lasts until the next connect.
    pub fn written_at_connect(&self, address: u16) -> bool {
        self.kept_settings(0, 0)
            .iter()
            .map(|(r, _)| *r)
            .chain([self.min_position_limit, self.max_position_limit])
            .any(|r| r.address == address)
    }

    /// The health block: Torque Enable through Hardware Error Status.
    pub fn health_block(&self) -> (u16, u16) {
        ControlTable::span(self.torque_enable, self.hardware_error_status)
    }

    /// The status block `status` reads: Moving, Present Current or Load,
    /// Velocity, Position, Input Voltage and Temperature, in one transfer
    /// (in the X series, Moving through Present Temperature).
    pub fn status_block(&self) -> (u16, u16) {
        ControlTable::covering(&[
            self.moving,
            self.present_load,
            self.present_velocity,
            self.present_position,
            self.present_input_voltage,
            self.present_temperature,
        ])
    }

    /// The position limits in one transfer (Max then Min Position Limit in
    /// the X series).
    pub fn limits_block(&self) -> (u16, u16) {
        ControlTable::covering(&[self.max_position_limit, self.min_position_limit])
    }

    /// The motion profile's writes ([`ControlTable::writes_of`]): one in
    /// the X series (Profile Acceleration then Velocity), two in a table
    /// where Goal Position lies between them (Feetech's Acceleration 41,
    /// Goal Speed 46), so a profile never writes a goal.
    pub fn profile_writes(&self, acceleration: i64, velocity: i64) -> Vec<(u16, Vec<u8>)> {
        ControlTable::writes_of(&[
            (self.profile_acceleration, acceleration),
            (self.profile_velocity, velocity),
        ])
    }

    /// A controlled stop's items with their values: the deceleration, the
    /// speed, the goal where the servo comes to rest, and the family's
    /// goal time at 0 (so the speed governs, and the items lie together).
    pub fn stop_items(&self, acceleration: i64, velocity: i64, goal: i64) -> Vec<(Register, i64)> {
        let mut items = vec![
            (self.profile_acceleration, acceleration),
            (self.profile_velocity, velocity),
            (self.goal_position, goal),
        ];
        items.extend(self.goal_time.map(|t| (t, 0)));
        items
    }

    /// Ticks per second in one unit of Present (and Profile) Velocity.
    pub fn ticks_per_s_per_velocity_unit(&self) -> f64 {
        self.rpm_per_velocity_unit * self.ticks_per_turn / 60.0
    }

    /// Ticks per second² in one unit of Profile Acceleration.
    pub fn ticks_per_s2_per_acceleration_unit(&self) -> f64 {
        self.rev_per_min2_per_acceleration_unit * self.ticks_per_turn / 3600.0
    }

    /// Degrees per second² of the shaft in one unit of Profile Acceleration.
    pub fn dps2_per_acceleration_unit(&self) -> f64 {
        self.rev_per_min2_per_acceleration_unit * 360.0 / 3600.0
    }

    /// Degrees per second of the shaft in one unit of Profile Velocity.
    pub fn dps_per_velocity_unit(&self) -> f64 {
        self.rpm_per_velocity_unit * 360.0 / 60.0
    }

    /// The stop's writes ([`ControlTable::stop_items`] through
    /// [`ControlTable::writes_of`]): one in the X series (Profile
    /// Acceleration … Goal Position) and in Feetech's (Acceleration …
    /// Goal Speed).
    pub fn stop_writes(&self, acceleration: i64, velocity: i64, goal: i64) -> Vec<(u16, Vec<u8>)> {
        ControlTable::writes_of(&self.stop_items(acceleration, velocity, goal))
    }

    /// The Homing Offset that moves Present Position by `shift` ticks from
    /// where `offset` has it, in the family's sign.
    pub fn homing_offset_shifted(&self, offset: i64, shift: i64) -> i64 {
        offset + self.homing_offset_sign * shift
    }

    /// The Baud Rate code of `baud` bits/s; `None` for a rate the family
    /// does not have.
    pub fn baud_code(&self, baud: u32) -> Option<u8> {
        self.bauds
            .iter()
            .position(|&b| b == baud)
            .and_then(|i| u8::try_from(i).ok())
    }

    /// The value of Operating Mode for `mode`; `None` for a mode the family
    /// does not have.
    pub fn mode_value(&self, mode: super::OperatingMode) -> Option<u8> {
        self.operating_modes
            .iter()
            .find(|(m, _)| *m == mode)
            .map(|(_, v)| *v)
    }

    /// The mode an Operating Mode value means, if it is one of the
    /// family's.
    pub fn mode_of(&self, value: i64) -> Option<super::OperatingMode> {
        self.operating_modes
            .iter()
            .find(|(_, v)| i64::from(*v) == value)
            .map(|(m, _)| *m)
    }

    /// The names of the bits set in a Hardware Error Status value.
    pub fn hardware_error_names(&self, flags: u8) -> Vec<&'static str> {
        reg::names_of(self.hardware_errors, flags)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::X_SERIES;

    #[test]
    fn writes_set_the_items_and_nothing_between() {
        let at = |address: u16, size: u16| Register {
            address,
            size,
            ..X_SERIES.min_position_limit
        };
        // Feetech's order (Min before Max), adjacent: one write.
        let (min, max) = (at(9, 2), at(11, 2));
        assert_eq!(
            ControlTable::writes_of(&[(max, 4000), (min, 100)]),
            [(9, vec![100, 0, 0xa0, 0x0f])]
        );
        // A gap (another setting between): two writes, the gap untouched.
        let far = at(15, 2);
        assert_eq!(
            ControlTable::writes_of(&[(min, 1), (far, 2)]),
            [(9, vec![1, 0]), (15, vec![2, 0])]
        );
        assert!(ControlTable::writes_of(&[]).is_empty());
    }

    #[test]
    fn the_x_series_blocks_are_the_e_manuals() {
        assert_eq!(X_SERIES.health_block(), (64, 7));
        assert_eq!(X_SERIES.status_block(), (122, 25));
        assert_eq!(X_SERIES.limits_block(), (48, 8));
        assert_eq!(
            X_SERIES.profile_writes(3, 70),
            [(108, vec![3, 0, 0, 0, 70, 0, 0, 0])]
        );
        assert_eq!(X_SERIES.identity_block(), (0, 24));
        assert_eq!(X_SERIES.eeprom_block(), (10, 46));
        assert_eq!(
            X_SERIES.limits_writes((114, 3982)),
            [(48, [3982u32.to_le_bytes(), 114u32.to_le_bytes()].concat())]
        );
        // A controlled stop writes these three back to back.
        let stop = X_SERIES.stop_writes(1, 2, 3);
        assert_eq!(stop.len(), 1);
        assert_eq!((stop[0].0, stop[0].1.len()), (108, 12));
        let t = X_SERIES;
        assert_eq!(
            t.profile_acceleration.size + t.profile_velocity.size + t.goal_position.size,
            12
        );
        assert_eq!(t.profile_velocity.address, 112);
        let mut block = vec![0u8; 25];
        block[132 - 122..136 - 122].copy_from_slice(&(-5i32).to_le_bytes());
        assert_eq!(
            ControlTable::value_in(X_SERIES.present_position, 122, &block),
            Some(-5)
        );
        assert_eq!(
            ControlTable::value_in(X_SERIES.present_position, 130, &block[..4]),
            None
        );
    }
}
