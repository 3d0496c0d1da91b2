//! Operating modes (Operating Mode, address 11): how a servo follows its
//! Goal Position. Written only with torque off (EEPROM) and verified at
//! connect.

use std::fmt;

/// The position-following modes a DOF's servo may run in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum OperatingMode {
    /// Position control (3): one turn, 0..=4095 ticks, within Min/Max
    /// Position Limit. The default.
    #[default]
    Position,
    /// Extended position control (4): ±256 turns; the servo ignores its
    /// position limits, so armctl's clamps are the only ones.
    ExtendedPosition,
    /// Current-based position control (5): position control whose torque is
    /// bounded by Goal Current (a gripper, a compliant joint).
    CurrentPosition,
}

impl OperatingMode {
    /// Every mode, in the order they are listed to users.
    pub const ALL: [OperatingMode; 3] = [
        OperatingMode::Position,
        OperatingMode::ExtendedPosition,
        OperatingMode::CurrentPosition,
    ];

    /// The name used in config files.
    pub fn name(self) -> &'static str {
        match self {
            OperatingMode::Position => "position",
            OperatingMode::ExtendedPosition => "extended-position",
            OperatingMode::CurrentPosition => "current-position",
        }
    }

    /// The mode of a config name.
    pub fn from_name(name: &str) -> Option<OperatingMode> {
        OperatingMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether Goal Position spans one turn in this mode (it counts turns
    /// in extended position mode).
    pub fn is_one_turn(self) -> bool {
        self != OperatingMode::ExtendedPosition
    }

    /// Whether the servo itself honours Min/Max Position Limit in this mode.
    pub fn honours_position_limits(self) -> bool {
        self != OperatingMode::ExtendedPosition
    }
}

impl TryFrom<String> for OperatingMode {
    type Error = String;

    fn try_from(name: String) -> Result<OperatingMode, String> {
        OperatingMode::from_name(&name).ok_or_else(|| {
            let names: Vec<&str> = OperatingMode::ALL.iter().map(|m| m.name()).collect();
            format!(
                "unknown operating mode \"{name}\" (known: {})",
                names.join(", ")
            )
        })
    }
}

impl fmt::Display for OperatingMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Serialized by its config name, as the config spells it.
#[cfg(feature = "serde")]
impl serde::Serialize for OperatingMode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_register_values_round_trip() {
        let t = crate::servo::X_SERIES;
        for m in OperatingMode::ALL {
            assert_eq!(OperatingMode::from_name(m.name()), Some(m));
            let value = t.mode_value(m).unwrap_or_else(|| panic!("{m}"));
            assert_eq!(t.mode_of(i64::from(value)), Some(m));
        }
        // The e-Manual's numbers.
        assert_eq!(t.mode_value(OperatingMode::Position), Some(3));
        assert_eq!(t.mode_value(OperatingMode::ExtendedPosition), Some(4));
        assert_eq!(t.mode_value(OperatingMode::CurrentPosition), Some(5));
        assert_eq!(t.mode_of(1), None, "velocity control is not ours");
    }
}
