//! One simulated servo: its control table, the rules for reading and
//! writing it, its motion and its faults.

pub mod motion;

use crate::protocol::errors;
use crate::protocol::ResetKind;
use crate::table::{hardware_error, Access, Area, Item, Model, Range};
use motion::MotionReading;
use std::time::Duration;

/// A fault to inject.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Persistent load beyond the maximum output (Hardware Error bit 5).
    Overload,
    /// Temperature above the Temperature Limit (bit 2).
    Overheating,
    /// Input voltage outside the Min/Max Voltage Limit (bit 0).
    InputVoltage,
}

impl Fault {
    /// The Hardware Error Status bit.
    pub fn bit(self) -> u8 {
        match self {
            Fault::Overload => hardware_error::OVERLOAD,
            Fault::Overheating => hardware_error::OVERHEATING,
            Fault::InputVoltage => hardware_error::INPUT_VOLTAGE,
        }
    }
}

/// What happens to the servo's next replies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReplyFaults {
    /// Replies still to drop (the instruction is carried out, nothing comes back).
    pub drop: u32,
    /// Replies still to send with a wrong CRC.
    pub corrupt: u32,
    /// Replies still to send late, and by how much.
    pub delay: (u32, Duration),
    /// Not on the bus at all: executes nothing, answers nothing.
    pub absent: bool,
}

/// Timed waypoints of a hand on a limp shaft (servo clock, actual ticks).
#[derive(Debug, Clone, PartialEq)]
struct HandPath {
    points: Vec<(Duration, f64)>,
}

/// A simulated X-series servo.
#[derive(Debug, Clone)]
pub struct Servo {
    model: Model,
    memory: Vec<u8>,
    motion: MotionReading,
    registered: Option<(u16, Vec<u8>)>,
    /// Faults on the servo's replies.
    pub reply_faults: ReplyFaults,
    temperature_c: i64,
    voltage_dv: i64,
    load: i64,
    clock: Duration,
    /// An object in the shaft's way: where (actual ticks) and on which side
    /// of it the shaft is (+1 above, −1 below).
    obstruction: Option<(f64, f64)>,
    /// A scripted path for a hand turning the limp shaft: timed waypoints
    /// (from the servo's clock, actual ticks), followed as time passes.
    hand_path: Option<HandPath>,
    /// Where the last goal asked the shaft to go, actual ticks (an
    /// obstruction may stop it short).
    wanted_ticks: f64,
}

/// A servo's lasting state: see [`Servo::snapshot`].
#[derive(Debug, Clone, PartialEq)]
pub struct ServoSnapshot {
    /// Its Model Number.
    pub model_number: u16,
    /// Where its shaft rests, actual ticks.
    pub position_ticks: f64,
    /// Its control table, EEPROM and RAM.
    pub memory: Vec<u8>,
}

/// What a successful write changed that the chain must act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteEffects {
    /// The id was changed (effective for the next packet).
    pub id_changed: bool,
    /// The baud rate was changed (effective after the reply).
    pub baud_changed: bool,
}

impl Servo {
    /// A servo in factory state (id 1, at its family's factory baud:
    /// 57,600 for the X series, 1,000,000 for the STS) with its shaft at
    /// `position_ticks`.
    pub fn factory(model: Model, position_ticks: i64) -> Servo {
        let mut s = Servo {
            model,
            memory: vec![0; model.table_size],
            motion: MotionReading::at_rest(position_ticks as f64),
            registered: None,
            reply_faults: ReplyFaults::default(),
            temperature_c: 30,
            voltage_dv: model.nominal_voltage,
            load: 0,
            clock: Duration::ZERO,
            obstruction: None,
            hand_path: None,
            wanted_ticks: position_ticks as f64,
        };
        for item in model.items {
            s.set_item(item, item.default);
        }
        s.poke(model.layout.firmware_version, i64::from(model.firmware));
        s
    }

    /// A servo set up with `id` and `baud` (bits/s), shaft at `position_ticks`.
    pub fn new(model: Model, id: u8, baud: u32, position_ticks: i64) -> Servo {
        let mut s = Servo::factory(model, position_ticks);
        s.poke(model.layout.id, i64::from(id));
        if let Some(i) = model.layout.bauds.iter().position(|&b| b == baud) {
            s.poke(model.layout.baud_rate, i as i64);
        }
        s
    }

    /// What lasts of the servo between two programs that use it: its model,
    /// its whole control table, and where its shaft comes to rest (a move
    /// under way with torque on ends at its goal, as a powered servo's
    /// would; a limp shaft stays where it is).
    pub fn snapshot(&self) -> ServoSnapshot {
        let position_ticks = if self.torque_on() && self.motion.in_profile() {
            self.motion.target_ticks()
        } else {
            self.motion.position_ticks
        };
        ServoSnapshot {
            model_number: self.model.number,
            position_ticks,
            memory: self.memory.clone(),
        }
    }

    /// The servo a [`Servo::snapshot`] was taken of, at rest; `None` for a
    /// model the simulator does not know or a table of the wrong size.
    pub fn from_snapshot(snapshot: &ServoSnapshot) -> Option<Servo> {
        let model = Model::by_number(snapshot.model_number)?;
        if snapshot.memory.len() != model.table_size || !snapshot.position_ticks.is_finite() {
            return None;
        }
        let mut s = Servo::factory(model, 0);
        s.memory.clone_from(&snapshot.memory);
        s.motion = MotionReading::at_rest(snapshot.position_ticks);
        s.wanted_ticks = snapshot.position_ticks;
        Some(s)
    }

    /// Firmware Version (6): the model's by default; an older one can be
    /// set to rehearse a servo without Fast Sync Read.
    pub fn firmware(&self) -> u8 {
        self.peek(self.model.layout.firmware_version) as u8
    }

    /// Sets Firmware Version (6), as a servo flashed with another firmware.
    pub fn set_firmware(&mut self, version: u8) {
        self.poke(self.model.layout.firmware_version, i64::from(version));
    }

    /// Secondary (Shadow) ID (12), when it is in use (0..=252).
    pub fn secondary_id(&self) -> Option<u8> {
        u8::try_from(self.peek(self.model.layout.secondary_id?))
            .ok()
            .filter(|&id| id <= 252)
    }

    /// Whether a write of `len` bytes at `address` touches only RAM: all a
    /// packet to the Secondary ID may change (the e-Manual).
    pub fn in_ram(&self, address: u16, len: usize) -> bool {
        let span = usize::from(address)..usize::from(address) + len;
        self.model()
            .items_in(span)
            .all(|i| i.area == crate::table::Area::Ram)
    }

    /// The model.
    pub fn model(&self) -> Model {
        self.model
    }

    fn item(&self, address: u16) -> Option<&'static Item> {
        self.model.item_at(address)
    }

    fn get_item(&self, item: &Item) -> i64 {
        item.decode(&self.memory[item.span()])
    }

    fn set_item(&mut self, item: &Item, value: i64) {
        let bytes = item.encode(value);
        self.memory[item.span()].copy_from_slice(&bytes);
    }

    /// The value of the item at `address` (0 if the model has none there).
    pub fn peek(&self, address: u16) -> i64 {
        self.item(address).map_or(0, |i| self.get_item(i))
    }

    /// Sets an item directly, bypassing access rules (for set-up and tests).
    pub fn poke(&mut self, address: u16, value: i64) {
        if let Some(i) = self.item(address) {
            self.set_item(i, value);
        }
    }

    /// The bus id.
    pub fn id(&self) -> u8 {
        self.peek(self.model.layout.id) as u8
    }

    /// The baud rate it listens at, bits/s.
    pub fn baud(&self) -> u32 {
        self.model
            .layout
            .bauds
            .get(self.peek(self.model.layout.baud_rate) as usize)
            .copied()
            .unwrap_or(57_600)
    }

    /// Return Delay Time.
    pub fn return_delay(&self) -> Duration {
        Duration::from_micros(2 * self.peek(self.model.layout.return_delay_time) as u64)
    }

    /// Status Return Level: 0 Ping only, 1 Ping and reads, 2 everything.
    pub fn status_return_level(&self) -> u8 {
        (self.peek(self.model.layout.status_return_level) as u8)
            .saturating_add(self.model.layout.status_return_level_base)
    }

    /// Whether torque is on.
    pub fn torque_on(&self) -> bool {
        self.peek(self.model.layout.torque_enable) == 1
    }

    /// Hardware Error Status.
    pub fn hardware_error(&self) -> u8 {
        self.peek(self.model.layout.hardware_error_status) as u8
    }

    /// The Alert bit for status packets.
    pub fn alert(&self) -> u8 {
        if self.hardware_error() != 0 {
            errors::ALERT
        } else {
            0
        }
    }

    /// Drive Mode, 0 where the family has none.
    fn drive_mode(&self) -> i64 {
        self.model.layout.drive_mode.map_or(0, |a| self.peek(a))
    }

    /// The errors that switch torque off (Shutdown, Feetech's Unloading
    /// Condition); none where the family has no such item.
    fn shutdown_bits(&self) -> u8 {
        self.model.layout.shutdown.map_or(0, |a| self.peek(a) as u8)
    }

    /// Pokes an item the family may not have.
    fn poke_some(&mut self, address: Option<u16>, value: i64) {
        if let Some(a) = address {
            self.poke(a, value);
        }
    }

    /// Present position, ticks (rounded).
    pub fn present_position(&self) -> i64 {
        self.reported(self.motion.position_ticks).round() as i64
    }

    /// The shaft's actual position, ticks: what Present Position reads
    /// before Drive Mode's direction and the Homing Offset.
    pub fn actual_position(&self) -> i64 {
        self.motion.position_ticks.round() as i64
    }

    /// Whether the position wraps within one turn (position control and
    /// current-based position control) rather than counting turns.
    fn one_turn(&self) -> bool {
        self.model
            .layout
            .one_turn_modes
            .contains(&self.peek(self.model.layout.operating_mode))
    }

    /// +1, or −1 when Drive Mode's reverse bit is set.
    fn sign(&self) -> f64 {
        if self.drive_mode() & 1 != 0 {
            -1.0
        } else {
            1.0
        }
    }

    /// The Homing Offset in force: in one-turn modes only −1024..=1024
    /// counts (the e-Manual: an invalid value is ignored).
    fn homing_offset(&self) -> f64 {
        let l = self.model.layout;
        let h = self.peek(l.homing_offset);
        if self.one_turn() && h.abs() > l.homing_offset_max {
            0.0
        } else {
            (l.homing_offset_sign * h) as f64
        }
    }

    /// Present Position for an actual position: Present Position = Actual
    /// Position + Homing Offset (e-Manual), the direction reversed by Drive
    /// Mode's bit 0; one turn wraps into 0..4096 in position modes, which is
    /// how a Homing Offset moves the 0/4095 seam.
    fn reported(&self, actual: f64) -> f64 {
        let v = self.sign() * actual + self.homing_offset();
        if self.one_turn() {
            v.rem_euclid(4096.0)
        } else {
            v
        }
    }

    /// The goal position last accepted, ticks.
    pub fn goal_position(&self) -> i64 {
        self.peek(self.model.layout.goal_position)
    }

    /// Whether a move is under way.
    pub fn moving(&self) -> bool {
        self.motion.in_profile()
            || self.motion.velocity_ticks_s.abs() / self.model.layout.ticks_per_s_per_velocity_unit
                > self
                    .model
                    .layout
                    .moving_threshold
                    .map_or(0, |a| self.peek(a)) as f64
    }

    /// Lets `dt` pass: the shaft moves along its profile.
    pub fn advance(&mut self, dt: Duration) {
        self.clock += dt;
        if self.hand_path.is_some() && self.yields_to_hand() {
            self.follow_hand_path();
            if self.torque_on() && self.hand_path.is_none() {
                // Let go: a servo with torque on goes back to its goal.
                let goal = self.goal_position();
                self.start_move(goal);
            }
            return;
        }
        if self.torque_on() {
            self.motion.advance(dt.as_secs_f64());
            // An object in the way stops the shaft where it touches it.
            if let Some((at, side)) = self.obstruction {
                if (self.motion.position_ticks - at) * side < 0.0 {
                    self.motion.place(at);
                }
            }
        }
    }

    /// Puts an object in the shaft's way at `actual_ticks` (what Present
    /// Position reads with no Homing Offset and Drive Mode 0): a move
    /// toward it stops there, and the servo presses on it, its current at
    /// the limit (Goal Current in current-based position control, Current
    /// Limit otherwise).
    pub fn obstruct(&mut self, actual_ticks: i64) {
        let at = actual_ticks as f64;
        let side = if self.motion.position_ticks >= at {
            1.0
        } else {
            -1.0
        };
        self.obstruction = Some((at, side));
    }

    /// Takes the object away: a goal beyond it is reached again.
    pub fn clear_obstruction(&mut self) {
        self.obstruction = None;
        if self.torque_on() {
            let goal = self.peek(self.model.layout.goal_position);
            self.start_move(goal);
        }
    }

    /// Whether the shaft presses on an object: stopped at it, its goal past it.
    pub fn pressing(&self) -> bool {
        self.obstruction.is_some_and(|(at, side)| {
            self.torque_on()
                && (self.motion.position_ticks - at).abs() < 0.5
                && (self.wanted_ticks - at) * side < 0.0
        })
    }

    /// Present Current (units of the model): pressing on an object, the
    /// limit in force, toward the goal; otherwise the load set by a fault.
    fn present_current(&self) -> i64 {
        if !self.pressing() {
            return self.load;
        }
        let toward = self.obstruction.map_or(1.0, |(_, side)| -side) * self.sign();
        let l = self.model.layout;
        let Some(limit_at) = l.current_limit.filter(|&a| self.model.item_at(a).is_some()) else {
            // No current sensing: Present Load, 0.1 % units, at full load.
            return (toward * 1000.0) as i64;
        };
        let limit = self.peek(limit_at);
        let mode = self.peek(l.operating_mode);
        let magnitude = match l.goal_current {
            Some(goal) if l.current_position_mode == Some(mode) => self.peek(goal).abs().min(limit),
            _ => limit,
        };
        (toward * magnitude as f64) as i64
    }

    /// Whether a hand can turn the shaft: limp, or holding in current-based
    /// position control with a Goal Current under half its Current Limit
    /// (a leader arm held at a small current, which a hand overpowers).
    pub fn yields_to_hand(&self) -> bool {
        if !self.torque_on() {
            return true;
        }
        let l = self.model.layout;
        match (l.current_position_mode, l.goal_current, l.current_limit) {
            (Some(mode), Some(goal), Some(limit)) => {
                self.peek(l.operating_mode) == mode && 2 * self.peek(goal).abs() < self.peek(limit)
            }
            _ => false,
        }
    }

    /// Moves the shaft by hand to the actual position `position_ticks` (what
    /// Present Position reads with no Homing Offset and Drive Mode 0), as a
    /// person turns a limp servo. Refused
    /// (returns false) while torque is on: the servo holds its position.
    pub fn turn_by_hand(&mut self, position_ticks: i64) -> bool {
        if self.torque_on() {
            return false;
        }
        self.motion.place(position_ticks as f64);
        true
    }

    /// Turns the limp shaft by hand along `waypoints`: each an offset from
    /// now and an actual position (ticks), passed through in order at a
    /// steady pace between them, as a person moves a leader arm. The shaft
    /// reads where the hand has it, with the hand's speed; torque on stops
    /// the hand (the servo holds). Refused (false) while torque is on,
    /// unless the servo yields to a hand ([`Servo::yields_to_hand`]): then
    /// the hand has the shaft until the path ends, and the servo goes back
    /// to its goal.
    pub fn follow_by_hand(&mut self, waypoints: &[(Duration, i64)]) -> bool {
        if !self.yields_to_hand() {
            return false;
        }
        let start = self.clock;
        let mut points = vec![(start, self.motion.position_ticks)];
        points.extend(waypoints.iter().map(|(at, t)| (start + *at, *t as f64)));
        self.hand_path = Some(HandPath { points });
        true
    }

    /// Where the hand has the shaft now, if it is moving it.
    fn follow_hand_path(&mut self) {
        let Some(path) = &self.hand_path else {
            return;
        };
        let now = self.clock;
        let Some(last) = path.points.last().copied() else {
            self.hand_path = None;
            return;
        };
        if now >= last.0 {
            self.motion.place(last.1);
            self.hand_path = None;
            return;
        }
        let next = path.points.iter().position(|p| p.0 > now).unwrap_or(0);
        let (t0, p0) = path.points[next.saturating_sub(1)];
        let (t1, p1) = path.points[next];
        let span = (t1 - t0).as_secs_f64();
        let f = if span > 0.0 {
            (now - t0).as_secs_f64() / span
        } else {
            1.0
        };
        self.motion.place(p0 + (p1 - p0) * f);
        self.motion.velocity_ticks_s = if span > 0.0 { (p1 - p0) / span } else { 0.0 };
    }

    /// Sets a hardware fault, as the firmware does when it detects one: the
    /// Hardware Error Status bit, the Alert bit on every reply, and torque
    /// off if Shutdown (63) lists the fault.
    pub fn inject(&mut self, fault: Fault) {
        match fault {
            Fault::Overheating => {
                self.temperature_c = self.peek(self.model.layout.temperature_limit) + 3
            }
            Fault::InputVoltage => {
                self.voltage_dv = self.peek(self.model.layout.max_voltage_limit) + 10
            }
            Fault::Overload => self.load = 1000,
        }
        let bits = self.hardware_error() | fault.bit();
        self.poke(self.model.layout.hardware_error_status, i64::from(bits));
        if self.shutdown_bits() & fault.bit() != 0 {
            self.poke(self.model.layout.torque_enable, 0);
            self.motion.halt();
        }
    }

    /// Feetech's protections, checked again when torque is asked for: the
    /// Status clears for the causes that are gone. An overload's cause went
    /// with the torque the protection released (the motor pushes afresh);
    /// a temperature above its limit or a supply out of range stays until
    /// it cools or the power is cycled. Dynamixel's errors wait for a
    /// reboot instead.
    fn recheck_protections(&mut self) {
        let l = self.model.layout;
        let mut bits = self.hardware_error() & !hardware_error::OVERLOAD;
        if self.temperature_c <= self.peek(l.temperature_limit) {
            bits &= !hardware_error::OVERHEATING;
        }
        if self.voltage_dv <= self.peek(l.max_voltage_limit) {
            bits &= !hardware_error::INPUT_VOLTAGE;
        }
        if bits & hardware_error::OVERLOAD == 0 {
            self.load = 0;
        }
        self.poke(l.hardware_error_status, i64::from(bits));
    }

    fn shut_down(&self) -> bool {
        self.hardware_error() & self.shutdown_bits() != 0
    }

    /// Writes the derived, read-only items from the servo's state.
    fn refresh(&mut self) {
        let m = &self.motion;
        let vel_units = (self.sign() * m.velocity_ticks_s
            / self.model.layout.ticks_per_s_per_velocity_unit)
            .round() as i64;
        let position = self.reported(m.position_ticks).round() as i64;
        let in_position = (m.target_ticks() - m.position_ticks).abs() < 1.0 && !m.in_profile();
        let moving = self.moving();
        let status =
            u8::from(in_position) | (u8::from(m.in_profile()) << 1) | (m.kind().bits() << 4);
        let trajectory = if m.in_profile() {
            position
        } else {
            self.reported(m.target_ticks()).round() as i64
        };
        let l = self.model.layout;
        self.poke(l.present_position, position);
        self.poke(l.present_velocity, vel_units);
        self.poke_some(l.velocity_trajectory, vel_units);
        self.poke_some(l.position_trajectory, trajectory);
        self.poke(l.moving, i64::from(moving));
        self.poke_some(l.moving_status, i64::from(status));
        self.poke_some(l.realtime_tick, (self.clock.as_millis() % 32_768) as i64);
        self.poke(l.present_input_voltage, self.voltage_dv);
        self.poke(l.present_temperature, self.temperature_c);
        let current = self.present_current();
        self.poke(l.present_current, current);
        self.poke_some(
            l.registered_instruction,
            i64::from(self.registered.is_some()),
        );
    }

    /// Reads `length` bytes from `address`.
    pub fn read(&mut self, address: u16, length: u16) -> Result<Vec<u8>, u8> {
        let span = usize::from(address)..usize::from(address) + usize::from(length);
        if length == 0 || span.end > self.memory.len() {
            return Err(errors::DATA_RANGE);
        }
        self.refresh();
        Ok(self.memory[span].to_vec())
    }

    /// Checks a write without doing it; returns the items it sets.
    fn check_write(&self, address: u16, data: &[u8]) -> Result<Vec<(&'static Item, i64)>, u8> {
        let span = usize::from(address)..usize::from(address) + data.len();
        if data.is_empty() || span.end > self.memory.len() {
            return Err(errors::DATA_RANGE);
        }
        let mut sets = Vec::new();
        for item in self.model.items_in(span.clone()) {
            let s = item.span();
            if s.start < span.start || s.end > span.end {
                return Err(errors::DATA_LENGTH);
            }
            if item.access == Access::R {
                return Err(errors::ACCESS);
            }
            if item.area == Area::Eeprom
                && self.torque_on()
                && self.model.layout.eeprom_needs_torque_off
            {
                return Err(errors::ACCESS);
            }
            let value = item.decode(&data[s.start - span.start..s.end - span.start]);
            match item.range {
                Range::Any => {}
                Range::Fixed(lo, hi) => {
                    let hi = if item.address == self.model.layout.baud_rate {
                        i64::from(self.model.max_baud_index)
                    } else {
                        hi
                    };
                    if !(lo..=hi).contains(&value) {
                        return Err(errors::DATA_RANGE);
                    }
                }
                Range::Symmetric(limit) => {
                    let limit = self.peek(limit);
                    if value.abs() > limit {
                        return Err(errors::DATA_LIMIT);
                    }
                }
                Range::Between(min, max) => {
                    // Position mode honours the position limits; extended
                    // position mode allows ±256 turns.
                    let l = self.model.layout;
                    let (lo, hi) = if self.peek(l.operating_mode) == l.position_mode {
                        (self.peek(min), self.peek(max))
                    } else {
                        (-1_048_575, 1_048_575)
                    };
                    if !(lo..=hi).contains(&value) {
                        return Err(errors::DATA_LIMIT);
                    }
                }
            }
            sets.push((item, value));
        }
        if sets.is_empty() {
            // Only reserved bytes: nothing there to write.
            return Err(errors::ACCESS);
        }
        Ok(sets)
    }

    /// Writes `data` at `address`, all or nothing.
    pub fn write(&mut self, address: u16, data: &[u8]) -> Result<WriteEffects, u8> {
        let l = self.model.layout;
        let mut sets = self.check_write(address, data)?;
        // Where the family locks its EEPROM, a write to it while the lock
        // is on is answered and not kept.
        if l.lock.is_some_and(|lock| self.peek(lock) != 0) {
            sets.retain(|(item, _)| item.area != Area::Eeprom);
        }
        let torque_on_asked = sets
            .iter()
            .any(|(i, v)| i.address == l.torque_enable && *v == 1);
        if torque_on_asked && l.family == crate::table::Family::Feetech {
            self.recheck_protections();
        }
        if torque_on_asked && self.shut_down() {
            return Err(errors::RESULT_FAIL);
        }
        let mut effects = WriteEffects::default();
        for (item, value) in sets {
            let before = self.get_item(item);
            self.set_item(item, value);
            let at = item.address;
            if at == l.id {
                effects.id_changed |= before != value;
            } else if at == l.baud_rate {
                effects.baud_changed |= before != value;
            } else if at == l.torque_enable && value == 1 && before == 0 {
                // Torque on holds the shaft where it is.
                let here = self.present_position();
                self.poke(l.goal_position, here);
                self.motion.halt();
            } else if at == l.torque_enable && value == 0 {
                self.motion.halt();
            } else if at == l.goal_position && self.torque_on() {
                self.start_move(value);
            }
        }
        Ok(effects)
    }

    fn start_move(&mut self, goal: i64) {
        let l = self.model.layout;
        let pv = self.peek(l.profile_velocity);
        let pa = self.peek(l.profile_acceleration);
        // The goal is in Present Position's terms: the shaft goes as far as
        // the goal is from where Present Position stands.
        let from = self.reported(self.motion.position_ticks);
        let target = self.motion.position_ticks + self.sign() * (goal as f64 - from);
        if self.drive_mode() & 0b100 != 0 && pv > 0 {
            // Time-based profile (Drive Mode bit 2): Profile Velocity is the
            // move's whole time and Profile Acceleration its accelerating
            // time, ms (at most half of it).
            let total_s = pv as f64 / 1000.0;
            let ramp_s = (pa as f64 / 1000.0).min(total_s / 2.0);
            let distance = (target - self.motion.position_ticks).abs();
            self.wanted_ticks = target;
            let v = distance / (total_s - ramp_s).max(1e-9);
            let a = if ramp_s > 0.0 {
                v / ramp_s
            } else {
                f64::INFINITY
            };
            self.motion.start(target, v.max(1e-9), a);
            return;
        }
        // Profile Velocity 0 means no limit: the servo's Velocity Limit.
        let v_units = if pv == 0 {
            l.velocity_limit
                .map_or(l.max_velocity, |a| self.peek(a))
                .max(1)
        } else {
            pv
        };
        let a = if pa == 0 {
            f64::INFINITY
        } else {
            pa as f64 * self.model.layout.ticks_per_s2_per_acceleration_unit
        };
        // The goal is in Present Position's terms: the shaft goes as far as
        // the goal is from where Present Position stands.
        let from = self.reported(self.motion.position_ticks);
        let target = self.motion.position_ticks + self.sign() * (goal as f64 - from);
        self.wanted_ticks = target;
        self.motion.start(
            target,
            v_units as f64 * self.model.layout.ticks_per_s_per_velocity_unit,
            a,
        );
    }

    /// Registers a write for a later Action (checked now).
    pub fn reg_write(&mut self, address: u16, data: &[u8]) -> Result<(), u8> {
        self.check_write(address, data)?;
        self.registered = Some((address, data.to_vec()));
        Ok(())
    }

    /// Carries out the registered write; `Err(INSTRUCTION)` if none.
    pub fn action(&mut self) -> Result<WriteEffects, u8> {
        let (address, data) = self.registered.take().ok_or(errors::INSTRUCTION)?;
        self.write(address, &data)
    }

    /// Restarts the firmware: RAM back to factory values, torque off,
    /// hardware errors cleared; EEPROM and the shaft stay.
    pub fn reboot(&mut self) {
        for item in self.model.items {
            if item.area == Area::Ram {
                self.set_item(item, item.default);
            }
        }
        self.registered = None;
        self.temperature_c = 30;
        self.voltage_dv = self.model.nominal_voltage;
        self.load = 0;
        self.motion.halt();
    }

    /// Restores factory settings (keeping the id, or id and baud, if asked).
    pub fn factory_reset(&mut self, kind: ResetKind) {
        let l = self.model.layout;
        let (id, baud) = (self.peek(l.id), self.peek(l.baud_rate));
        // A reset restores the control table, not the firmware.
        let firmware = self.peek(l.firmware_version);
        for item in self.model.items {
            self.set_item(item, item.default);
        }
        self.poke(l.firmware_version, firmware);
        match kind {
            ResetKind::All => {}
            ResetKind::KeepId => self.poke(l.id, id),
            ResetKind::KeepIdAndBaud => {
                self.poke(l.id, id);
                self.poke(l.baud_rate, baud);
            }
        }
        self.reboot();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{addr, XM430_W350};

    #[test]
    fn a_hand_overpowers_a_servo_held_at_a_small_current_then_it_goes_back() {
        let mut s = Servo::new(XM430_W350, 3, 1_000_000, 2048);
        let ms = Duration::from_millis;
        // Position control: the servo holds, the hand cannot turn it.
        s.write(addr::TORQUE_ENABLE, &[1]).unwrap_or_default();
        assert!(!s.yields_to_hand());
        assert!(!s.follow_by_hand(&[(ms(100), 2300)]));
        s.write(addr::TORQUE_ENABLE, &[0]).unwrap_or_default();
        // Current-based position control at 20 units of a 1193 limit.
        s.write(addr::OPERATING_MODE, &[5]).unwrap_or_default();
        s.write(addr::GOAL_CURRENT, &20u16.to_le_bytes())
            .unwrap_or_default();
        s.write(addr::TORQUE_ENABLE, &[1]).unwrap_or_default();
        assert!(s.yields_to_hand());
        assert!(s.follow_by_hand(&[(ms(100), 2300)]));
        s.advance(ms(50));
        assert_eq!(s.present_position(), 2174);
        s.advance(ms(50));
        assert_eq!(s.present_position(), 2300);
        // Let go, its goal still 2048: it goes back there.
        for _ in 0..100 {
            s.advance(ms(10));
        }
        assert_eq!(s.present_position(), 2048);
        // Its goal moved to where the hand leaves it: it stays.
        assert!(s.follow_by_hand(&[(ms(100), 2300)]));
        s.advance(ms(100));
        s.write(addr::GOAL_POSITION, &2300u32.to_le_bytes())
            .unwrap_or_default();
        for _ in 0..100 {
            s.advance(ms(10));
        }
        assert_eq!(s.present_position(), 2300);
        // At its full current, it holds against the hand.
        s.write(addr::GOAL_CURRENT, &1193u16.to_le_bytes())
            .unwrap_or_default();
        assert!(!s.yields_to_hand());
    }

    #[test]
    fn eeprom_is_locked_while_torque_is_on() {
        let mut s = Servo::new(XM430_W350, 3, 1_000_000, 2048);
        assert_eq!(
            s.write(addr::RETURN_DELAY_TIME, &[0]),
            Ok(WriteEffects::default())
        );
        s.write(addr::TORQUE_ENABLE, &[1]).unwrap_or_default();
        assert_eq!(s.write(addr::RETURN_DELAY_TIME, &[10]), Err(errors::ACCESS));
        assert_eq!(
            s.write(addr::PRESENT_POSITION, &[0, 0, 0, 0]),
            Err(errors::ACCESS)
        );
    }

    #[test]
    fn goal_position_honours_the_position_limits() {
        let mut s = Servo::new(XM430_W350, 3, 1_000_000, 2048);
        s.write(addr::MAX_POSITION_LIMIT, &3000u32.to_le_bytes())
            .unwrap_or_default();
        assert_eq!(
            s.write(addr::GOAL_POSITION, &3001u32.to_le_bytes()),
            Err(errors::DATA_LIMIT)
        );
        assert!(s.write(addr::GOAL_POSITION, &3000u32.to_le_bytes()).is_ok());
        assert_eq!(
            s.write(addr::GOAL_POSITION, &[0, 0]),
            Err(errors::DATA_LENGTH)
        );
    }
}
