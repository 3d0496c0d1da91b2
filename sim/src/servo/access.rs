//! Reading and writing the control table as the protocol does: each
//! item's access and range checked, a goal starting a move, the
//! registered write and its action, reboot and factory reset.

use super::{Servo, WriteEffects};
use crate::protocol::errors;
use crate::protocol::ResetKind;
use crate::table::{Access, Area, Item, Range};

impl Servo {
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
    pub(super) fn check_write(
        &self,
        address: u16,
        data: &[u8],
    ) -> Result<Vec<(&'static Item, i64)>, u8> {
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

    pub(super) fn start_move(&mut self, goal: i64) {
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
