//! The three models' control tables, from the ROBOTIS e-Manual (Protocol
//! 2.0, X series). Items the simulator has no use for (indirect addresses)
//! are left out; their bytes read as zero.

use super::{Access, Area, Item, Range};

const fn item(
    name: &'static str,
    address: u16,
    size: u16,
    area: Area,
    access: Access,
    default: i64,
    range: Range,
) -> Item {
    Item {
        name,
        address,
        size,
        area,
        access,
        default,
        range,
        signed: false,
    }
}

const fn signed(mut i: Item) -> Item {
    i.signed = true;
    i
}

use Access::{Rw, R};
use Area::{Eeprom as E, Ram as M};
use Range::{Any, Between, Fixed, Symmetric};

/// A servo model: its name, number and control table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Model {
    /// The ROBOTIS name.
    pub name: &'static str,
    /// The model number it reports (address 0).
    pub number: u16,
    /// The firmware version the simulator reports.
    pub firmware: u8,
    /// Bytes in the control table.
    pub table_size: usize,
    /// Its items, by address.
    pub items: &'static [Item],
    /// Nominal input voltage, 0.1 V.
    pub nominal_voltage: i64,
    /// Highest baud index (0..=7) the model supports.
    pub max_baud_index: u8,
}

impl Model {
    /// The item at `address`, if one starts there.
    pub fn item_at(&self, address: u16) -> Option<&'static Item> {
        self.items.iter().find(|i| i.address == address)
    }

    /// The items that overlap bytes `span`.
    pub fn items_in(&self, span: std::ops::Range<usize>) -> impl Iterator<Item = &'static Item> {
        self.items
            .iter()
            .filter(move |i| i.span().start < span.end && span.start < i.span().end)
    }

    /// Every model the simulator knows.
    pub const ALL: [Model; 3] = [XL430_W250, XM430_W350, XC330_M288];

    /// The model reporting `number`.
    pub fn by_number(number: u16) -> Option<Model> {
        Self::ALL.into_iter().find(|m| m.number == number)
    }

    /// The model named `name` (case-insensitive).
    pub fn by_name(name: &str) -> Option<Model> {
        Self::ALL
            .into_iter()
            .find(|m| m.name.eq_ignore_ascii_case(name))
    }
}

/// The XM430-W350.
pub const XM430_W350: Model = Model {
    name: "XM430-W350",
    number: 1020,
    firmware: 48,
    table_size: 662,
    items: &[
        item("Model Number", 0, 2, E, R, 1020, Any),
        item("Model Information", 2, 4, E, R, 0, Any),
        item("Firmware Version", 6, 1, E, R, 48, Any),
        item("ID", 7, 1, E, Rw, 1, Fixed(0, 252)),
        item("Baud Rate", 8, 1, E, Rw, 1, Fixed(0, 7)),
        item("Return Delay Time", 9, 1, E, Rw, 250, Fixed(0, 254)),
        item("Drive Mode", 10, 1, E, Rw, 0, Fixed(0, 13)),
        item("Operating Mode", 11, 1, E, Rw, 3, Fixed(0, 16)),
        item("Secondary(Shadow) ID", 12, 1, E, Rw, 255, Fixed(0, 255)),
        item("Protocol Type", 13, 1, E, Rw, 2, Fixed(1, 2)),
        signed(item(
            "Homing Offset",
            20,
            4,
            E,
            Rw,
            0,
            Fixed(-1_044_479, 1_044_479),
        )),
        item("Moving Threshold", 24, 4, E, Rw, 10, Fixed(0, 1023)),
        item("Temperature Limit", 31, 1, E, Rw, 80, Fixed(0, 100)),
        item("Max Voltage Limit", 32, 2, E, Rw, 160, Fixed(95, 160)),
        item("Min Voltage Limit", 34, 2, E, Rw, 95, Fixed(95, 160)),
        item("PWM Limit", 36, 2, E, Rw, 885, Fixed(0, 885)),
        item("Current Limit", 38, 2, E, Rw, 1193, Fixed(0, 1193)),
        item("Velocity Limit", 44, 4, E, Rw, 350, Fixed(0, 1023)),
        item("Max Position Limit", 48, 4, E, Rw, 4095, Fixed(0, 4095)),
        item("Min Position Limit", 52, 4, E, Rw, 0, Fixed(0, 4095)),
        item("Startup Configuration", 60, 1, E, Rw, 0, Fixed(0, 3)),
        item("Shutdown", 63, 1, E, Rw, 52, Fixed(0, 255)),
        item("Torque Enable", 64, 1, M, Rw, 0, Fixed(0, 1)),
        item("LED", 65, 1, M, Rw, 0, Fixed(0, 1)),
        item("Status Return Level", 68, 1, M, Rw, 2, Fixed(0, 2)),
        item("Registered Instruction", 69, 1, M, R, 0, Any),
        item("Hardware Error Status", 70, 1, M, R, 0, Any),
        item("Velocity I Gain", 76, 2, M, Rw, 1920, Fixed(0, 16383)),
        item("Velocity P Gain", 78, 2, M, Rw, 100, Fixed(0, 16383)),
        item("Position D Gain", 80, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Position I Gain", 82, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Position P Gain", 84, 2, M, Rw, 800, Fixed(0, 16383)),
        item("Feedforward 2nd Gain", 88, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Feedforward 1st Gain", 90, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Bus Watchdog", 98, 1, M, Rw, 0, Fixed(0, 127)),
        signed(item("Goal PWM", 100, 2, M, Rw, 0, Symmetric(36))),
        signed(item("Goal Current", 102, 2, M, Rw, 0, Symmetric(38))),
        signed(item("Goal Velocity", 104, 4, M, Rw, 0, Symmetric(44))),
        item("Profile Acceleration", 108, 4, M, Rw, 0, Fixed(0, 32767)),
        item("Profile Velocity", 112, 4, M, Rw, 0, Fixed(0, 32767)),
        signed(item("Goal Position", 116, 4, M, Rw, 0, Between(52, 48))),
        item("Realtime Tick", 120, 2, M, R, 0, Any),
        item("Moving", 122, 1, M, R, 0, Any),
        item("Moving Status", 123, 1, M, R, 0, Any),
        signed(item("Present PWM", 124, 2, M, R, 0, Any)),
        signed(item("Present Current", 126, 2, M, R, 0, Any)),
        signed(item("Present Velocity", 128, 4, M, R, 0, Any)),
        signed(item("Present Position", 132, 4, M, R, 0, Any)),
        signed(item("Velocity Trajectory", 136, 4, M, R, 0, Any)),
        signed(item("Position Trajectory", 140, 4, M, R, 0, Any)),
        item("Present Input Voltage", 144, 2, M, R, 0, Any),
        item("Present Temperature", 146, 1, M, R, 0, Any),
        item("Backup Ready", 147, 1, M, R, 0, Any),
    ],
    nominal_voltage: 120,
    max_baud_index: 7,
};

/// The XL430-W250: no current sensing (Present Load at 126), lower voltage
/// and temperature limits.
pub const XL430_W250: Model = Model {
    name: "XL430-W250",
    number: 1060,
    firmware: 46,
    table_size: 662,
    items: &[
        item("Model Number", 0, 2, E, R, 1060, Any),
        item("Model Information", 2, 4, E, R, 0, Any),
        item("Firmware Version", 6, 1, E, R, 46, Any),
        item("ID", 7, 1, E, Rw, 1, Fixed(0, 252)),
        item("Baud Rate", 8, 1, E, Rw, 1, Fixed(0, 7)),
        item("Return Delay Time", 9, 1, E, Rw, 250, Fixed(0, 254)),
        item("Drive Mode", 10, 1, E, Rw, 0, Fixed(0, 13)),
        item("Operating Mode", 11, 1, E, Rw, 3, Fixed(0, 16)),
        item("Secondary(Shadow) ID", 12, 1, E, Rw, 255, Fixed(0, 255)),
        item("Protocol Type", 13, 1, E, Rw, 2, Fixed(1, 2)),
        signed(item(
            "Homing Offset",
            20,
            4,
            E,
            Rw,
            0,
            Fixed(-1_044_479, 1_044_479),
        )),
        item("Moving Threshold", 24, 4, E, Rw, 10, Fixed(0, 1023)),
        item("Temperature Limit", 31, 1, E, Rw, 72, Fixed(0, 100)),
        item("Max Voltage Limit", 32, 2, E, Rw, 140, Fixed(60, 140)),
        item("Min Voltage Limit", 34, 2, E, Rw, 60, Fixed(60, 140)),
        item("PWM Limit", 36, 2, E, Rw, 885, Fixed(0, 885)),
        item("Velocity Limit", 44, 4, E, Rw, 265, Fixed(0, 1023)),
        item("Max Position Limit", 48, 4, E, Rw, 4095, Fixed(0, 4095)),
        item("Min Position Limit", 52, 4, E, Rw, 0, Fixed(0, 4095)),
        item("Startup Configuration", 60, 1, E, Rw, 0, Fixed(0, 3)),
        item("Shutdown", 63, 1, E, Rw, 52, Fixed(0, 255)),
        item("Torque Enable", 64, 1, M, Rw, 0, Fixed(0, 1)),
        item("LED", 65, 1, M, Rw, 0, Fixed(0, 1)),
        item("Status Return Level", 68, 1, M, Rw, 2, Fixed(0, 2)),
        item("Registered Instruction", 69, 1, M, R, 0, Any),
        item("Hardware Error Status", 70, 1, M, R, 0, Any),
        item("Velocity I Gain", 76, 2, M, Rw, 1000, Fixed(0, 16383)),
        item("Velocity P Gain", 78, 2, M, Rw, 100, Fixed(0, 16383)),
        item("Position D Gain", 80, 2, M, Rw, 4000, Fixed(0, 16383)),
        item("Position I Gain", 82, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Position P Gain", 84, 2, M, Rw, 640, Fixed(0, 16383)),
        item("Feedforward 2nd Gain", 88, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Feedforward 1st Gain", 90, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Bus Watchdog", 98, 1, M, Rw, 0, Fixed(0, 127)),
        signed(item("Goal PWM", 100, 2, M, Rw, 0, Symmetric(36))),
        signed(item("Goal Velocity", 104, 4, M, Rw, 0, Symmetric(44))),
        item("Profile Acceleration", 108, 4, M, Rw, 0, Fixed(0, 32767)),
        item("Profile Velocity", 112, 4, M, Rw, 0, Fixed(0, 32767)),
        signed(item("Goal Position", 116, 4, M, Rw, 0, Between(52, 48))),
        item("Realtime Tick", 120, 2, M, R, 0, Any),
        item("Moving", 122, 1, M, R, 0, Any),
        item("Moving Status", 123, 1, M, R, 0, Any),
        signed(item("Present PWM", 124, 2, M, R, 0, Any)),
        signed(item("Present Load", 126, 2, M, R, 0, Any)),
        signed(item("Present Velocity", 128, 4, M, R, 0, Any)),
        signed(item("Present Position", 132, 4, M, R, 0, Any)),
        signed(item("Velocity Trajectory", 136, 4, M, R, 0, Any)),
        signed(item("Position Trajectory", 140, 4, M, R, 0, Any)),
        item("Present Input Voltage", 144, 2, M, R, 0, Any),
        item("Present Temperature", 146, 1, M, R, 0, Any),
        item("Backup Ready", 147, 1, M, R, 0, Any),
    ],
    nominal_voltage: 111,
    max_baud_index: 7,
};

/// The XC330-M288: a 5 V servo, baud up to 4 Mbps (index 6), a shorter
/// table.
pub const XC330_M288: Model = Model {
    name: "XC330-M288",
    number: 1240,
    firmware: 49,
    table_size: 228,
    items: &[
        item("Model Number", 0, 2, E, R, 1240, Any),
        item("Model Information", 2, 4, E, R, 0, Any),
        item("Firmware Version", 6, 1, E, R, 49, Any),
        item("ID", 7, 1, E, Rw, 1, Fixed(0, 252)),
        item("Baud Rate", 8, 1, E, Rw, 1, Fixed(0, 6)),
        item("Return Delay Time", 9, 1, E, Rw, 250, Fixed(0, 254)),
        item("Drive Mode", 10, 1, E, Rw, 0, Fixed(0, 5)),
        item("Operating Mode", 11, 1, E, Rw, 3, Fixed(0, 16)),
        item("Secondary(Shadow) ID", 12, 1, E, Rw, 255, Fixed(0, 255)),
        item("Protocol Type", 13, 1, E, Rw, 2, Fixed(2, 22)),
        signed(item(
            "Homing Offset",
            20,
            4,
            E,
            Rw,
            0,
            Fixed(-1_044_479, 1_044_479),
        )),
        item("Moving Threshold", 24, 4, E, Rw, 10, Fixed(0, 1023)),
        item("Temperature Limit", 31, 1, E, Rw, 70, Fixed(0, 100)),
        item("Max Voltage Limit", 32, 2, E, Rw, 70, Fixed(31, 70)),
        item("Min Voltage Limit", 34, 2, E, Rw, 35, Fixed(31, 70)),
        item("PWM Limit", 36, 2, E, Rw, 885, Fixed(0, 885)),
        item("Current Limit", 38, 2, E, Rw, 2352, Fixed(0, 2352)),
        item("Velocity Limit", 44, 4, E, Rw, 350, Fixed(0, 2047)),
        item("Max Position Limit", 48, 4, E, Rw, 4095, Fixed(0, 4095)),
        item("Min Position Limit", 52, 4, E, Rw, 0, Fixed(0, 4095)),
        item("Startup Configuration", 60, 1, E, Rw, 0, Fixed(0, 3)),
        item("PWM Slope", 62, 1, E, Rw, 140, Fixed(1, 255)),
        item("Shutdown", 63, 1, E, Rw, 52, Fixed(0, 255)),
        item("Torque Enable", 64, 1, M, Rw, 0, Fixed(0, 1)),
        item("LED", 65, 1, M, Rw, 0, Fixed(0, 1)),
        item("Status Return Level", 68, 1, M, Rw, 2, Fixed(0, 2)),
        item("Registered Instruction", 69, 1, M, R, 0, Any),
        item("Hardware Error Status", 70, 1, M, R, 0, Any),
        item("Velocity I Gain", 76, 2, M, Rw, 1600, Fixed(0, 16383)),
        item("Velocity P Gain", 78, 2, M, Rw, 50, Fixed(0, 16383)),
        item("Position D Gain", 80, 2, M, Rw, 500, Fixed(0, 16383)),
        item("Position I Gain", 82, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Position P Gain", 84, 2, M, Rw, 1100, Fixed(0, 16383)),
        item("Feedforward 2nd Gain", 88, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Feedforward 1st Gain", 90, 2, M, Rw, 0, Fixed(0, 16383)),
        item("Bus Watchdog", 98, 1, M, Rw, 0, Fixed(0, 127)),
        signed(item("Goal PWM", 100, 2, M, Rw, 0, Symmetric(36))),
        signed(item("Goal Current", 102, 2, M, Rw, 0, Symmetric(38))),
        signed(item("Goal Velocity", 104, 4, M, Rw, 0, Symmetric(44))),
        item("Profile Acceleration", 108, 4, M, Rw, 0, Fixed(0, 32767)),
        item("Profile Velocity", 112, 4, M, Rw, 0, Fixed(0, 32767)),
        signed(item("Goal Position", 116, 4, M, Rw, 0, Between(52, 48))),
        item("Realtime Tick", 120, 2, M, R, 0, Any),
        item("Moving", 122, 1, M, R, 0, Any),
        item("Moving Status", 123, 1, M, R, 0, Any),
        signed(item("Present PWM", 124, 2, M, R, 0, Any)),
        signed(item("Present Current", 126, 2, M, R, 0, Any)),
        signed(item("Present Velocity", 128, 4, M, R, 0, Any)),
        signed(item("Present Position", 132, 4, M, R, 0, Any)),
        signed(item("Velocity Trajectory", 136, 4, M, R, 0, Any)),
        signed(item("Position Trajectory", 140, 4, M, R, 0, Any)),
        item("Present Input Voltage", 144, 2, M, R, 0, Any),
        item("Present Temperature", 146, 1, M, R, 0, Any),
        item("Backup Ready", 147, 1, M, R, 0, Any),
    ],
    nominal_voltage: 50,
    max_baud_index: 6,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_are_sorted_disjoint_and_inside_the_table() {
        for m in Model::ALL {
            for w in m.items.windows(2) {
                assert!(
                    w[0].span().end <= w[1].span().start,
                    "{}: {} overlaps {}",
                    m.name,
                    w[0].name,
                    w[1].name
                );
            }
            for i in m.items {
                assert!(i.span().end <= m.table_size, "{}: {}", m.name, i.name);
                assert!(matches!(i.size, 1 | 2 | 4));
            }
            assert_eq!(m.item_at(0).map(|i| i.default), Some(i64::from(m.number)));
        }
    }
}
