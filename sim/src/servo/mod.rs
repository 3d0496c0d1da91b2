//! One simulated servo: its control table, the rules for reading and
//! writing it, its motion and its faults.

mod access;
mod faults;
mod hand;
pub mod motion;

use crate::protocol::errors;
use crate::table::{hardware_error, Item, Model};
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
