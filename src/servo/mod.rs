//! The servos: what each DOF's servo is (id, model, direction, zero offset),
//! the control table, tick conversion and goal clamping, a bus trait with a
//! real backend (dynamixel2) and a scripted fake, and [`Arm`], which drives
//! the configured chain through any bus.

mod arm;
mod backend_error;
mod bus;
pub mod cpu_latency;
pub mod dynamixel;
mod eeprom_lock;
#[cfg(feature = "test-util")]
mod fake;
mod family_bus;
pub mod feetech;
pub mod gripper;
pub mod identity;
pub mod items;
pub mod limits;
mod mode;
mod model;
pub mod port_lock;
pub mod registers;
pub mod scan;
pub mod setup;
pub mod stopping;
pub mod sweep;
pub mod table;
mod ticks;
pub mod tools;

pub use arm::{
    Arm, ArmError, ArmOptions, ArmServo, CommandReport, Halt, HardwareFault, Hint, MotionReading,
    ServoMotionReading, ServoReading, ServoStatus, Vitals, WaitOutcome, WrittenLimits,
    HEALTH_CHECK_PERIOD,
};
pub use backend_error::BackendError;
pub use bus::capability;
pub use bus::{
    motor_error_name, Broadcast, BusError, BusFailure, ErrorKind, PingInfo, ServoBus, Status,
    SyncRead, SyncReplies, SyncWrite,
};
pub use dynamixel::fast_sync::ReplyError as FastSyncReplyError;
pub use dynamixel::{DxlError, Dynamixel2Bus, FactoryReset, What, X_SERIES};
#[cfg(feature = "test-util")]
pub use fake::{Answer, Call, FakeBus, FakeError};
pub use family_bus::{FamilyBus, FamilyBusError, Protocol};
pub use feetech::{FeetechBus, FeetechError, STS_SERIES};
pub use mode::OperatingMode;
pub use model::{ModelInfo, ServoModel};
pub use table::{ControlTable, FaultClearing};

/// Which way the servo turns for a positive DOF angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum Direction {
    /// Positive DOF angle = increasing ticks.
    Normal,
    /// Positive DOF angle = decreasing ticks (servo mounted the other way round).
    Reversed,
}

impl TryFrom<String> for Direction {
    type Error = String;

    fn try_from(name: String) -> Result<Direction, String> {
        [Direction::Normal, Direction::Reversed]
            .into_iter()
            .find(|d| d.name() == name)
            .ok_or_else(|| format!("must be \"normal\" or \"reversed\", got \"{name}\""))
    }
}

impl Direction {
    /// +1 for [`Direction::Normal`], −1 for [`Direction::Reversed`].
    pub fn sign(self) -> f64 {
        match self {
            Direction::Normal => 1.0,
            Direction::Reversed => -1.0,
        }
    }

    /// The name used in config files and output.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Normal => "normal",
            Direction::Reversed => "reversed",
        }
    }
}

/// A doubled joint's second servo: it follows its primary through its
/// Secondary ID (the primary's id), obeying every packet to the primary
/// without answering, and turns the other way when mounted mirrored.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shadow {
    /// Its own bus id (for reads of its health and state).
    pub id: u8,
    /// Its model, checked at connect.
    pub model: ServoModel,
    /// Whether it turns the other way for the same goal (mounted mirrored):
    /// its Drive Mode reverse bit.
    pub reversed: bool,
}

impl Shadow {
    /// The Drive Mode it must have: the reverse bit when mirrored, the
    /// primary's velocity-based profile otherwise.
    pub fn drive_mode(&self) -> u8 {
        u8::from(self.reversed)
    }
}

/// The servo that drives one DOF.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct ServoSpec {
    /// Bus id, 0..=252.
    pub id: u8,
    /// Servo model, checked against the model number it reports.
    pub model: ServoModel,
    /// Mounting direction.
    pub direction: Direction,
    /// Ticks added to the centre (2048) to get the tick value of DOF angle 0.
    pub zero_offset_ticks: i32,
    /// Return Delay Time given by `armctl setup`, microseconds (even, ≤ 508).
    pub return_delay_us: u16,
    /// How it follows its goal; written (torque off) and checked at connect.
    pub mode: OperatingMode,
    /// Homing Offset, ticks (from calibration: it moves the 0/4095 seam out
    /// of a joint's travel); written (torque off) and checked at connect.
    /// Ticks here and everywhere are Present Position's, offset included.
    pub homing_offset_ticks: i32,
    /// The second servo of a doubled joint, if it has one.
    pub shadow: Option<Shadow>,
}

impl ServoSpec {
    /// Goal ticks for a DOF angle (rounded, not clamped: callers clamp the
    /// angle to the DOF's limits first).
    pub fn ticks_for(&self, angle_rad: f64) -> i64 {
        self.table()
            .ticks_for(angle_rad, self.direction, self.zero_offset_ticks)
    }

    /// The DOF angle that `ticks` mean, radians.
    pub fn angle_of(&self, ticks: i64) -> f64 {
        self.table()
            .angle_of(ticks, self.direction, self.zero_offset_ticks)
    }

    /// The control table of its family (its model's).
    pub fn table(&self) -> &'static ControlTable {
        self.model.table()
    }

    /// The Goal Position range the servo takes in its mode, ticks.
    pub fn position_range_ticks(&self) -> (i64, i64) {
        self.table().position_range_ticks(self.mode)
    }
}

/// Serialized by its config name, as the config spells it.
#[cfg(feature = "serde")]
impl serde::Serialize for Direction {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}
