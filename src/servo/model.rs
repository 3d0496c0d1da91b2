//! Servo models the controller knows, with the model numbers they report.

use std::fmt;
use std::str::FromStr;

/// A Dynamixel X-series model (Protocol 2.0). Read from a config by its
/// ROBOTIS name, in any case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum ServoModel {
    /// XL430-W250, model number 1060.
    Xl430W250,
    /// XM430-W350, model number 1020.
    Xm430W350,
    /// XC330-M288, model number 1240.
    Xc330M288,
}

impl ServoModel {
    /// Every known model, in the order they are listed to users.
    pub const ALL: [ServoModel; 3] = [
        ServoModel::Xl430W250,
        ServoModel::Xm430W350,
        ServoModel::Xc330M288,
    ];

    /// The name as ROBOTIS writes it, e.g. `XM430-W350`.
    pub fn name(self) -> &'static str {
        match self {
            ServoModel::Xl430W250 => "XL430-W250",
            ServoModel::Xm430W350 => "XM430-W350",
            ServoModel::Xc330M288 => "XC330-M288",
        }
    }

    /// The control table of the model's family.
    pub fn table(self) -> &'static super::ControlTable {
        // Every model known so far is of the X series.
        &super::X_SERIES
    }

    /// The number the servo reports at control-table address 0.
    pub fn model_number(self) -> u16 {
        match self {
            ServoModel::Xl430W250 => 1060,
            ServoModel::Xm430W350 => 1020,
            ServoModel::Xc330M288 => 1240,
        }
    }
}

impl fmt::Display for ServoModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl TryFrom<String> for ServoModel {
    type Error = String;

    fn try_from(name: String) -> Result<ServoModel, String> {
        name.parse()
    }
}

impl FromStr for ServoModel {
    type Err = String;

    /// Accepts the ROBOTIS name, case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ServoModel::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                let known: Vec<&str> = ServoModel::ALL.iter().map(|m| m.name()).collect();
                format!("unknown servo model `{s}` (known: {})", known.join(", "))
            })
    }
}

/// Serialized by its config name, as the config spells it.
#[cfg(feature = "serde")]
impl serde::Serialize for ServoModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for m in ServoModel::ALL {
            assert_eq!(m.name().parse::<ServoModel>(), Ok(m));
            assert_eq!(m.name().to_lowercase().parse::<ServoModel>(), Ok(m));
        }
        assert!("XM999".parse::<ServoModel>().is_err());
    }
}
