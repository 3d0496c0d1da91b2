//! Faults a servo reports: injected by a test, or its own protections
//! (temperature, voltage), and the torque they shut down.

use super::{Fault, Servo};
use crate::table::hardware_error;

impl Servo {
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
    pub(super) fn recheck_protections(&mut self) {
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

    pub(super) fn shut_down(&self) -> bool {
        self.hardware_error() & self.shutdown_bits() != 0
    }
}
