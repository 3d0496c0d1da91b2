//! One bus type for either protocol, chosen by the config's `[bus]
//! family`: programs (and the command line) drive an arm of Dynamixel or
//! Feetech servos through the same [`super::Arm`] without being generic.

use super::bus::{Broadcast, PingInfo, ServoBus, Status, SyncReplies};
use super::{Dynamixel2Bus, FeetechBus};
use crate::servo::bus::{SyncRead, SyncWrite};
use crate::servo::capability::{FastSyncRead, Reboot};
use serial2::SerialPort;
use std::fmt;
use std::path::Path;

/// The protocol a bus speaks: one family a bus.
///
/// ```
/// use armctl::servo::Protocol;
///
/// let feetech = Protocol::from_name("feetech");
/// assert_eq!(feetech, Some(Protocol::Feetech));
/// // Feetech's Baud Rate code 0 is 1 Mbps; Dynamixel's is 9,600.
/// assert_eq!(Protocol::Feetech.bauds()[0], 1_000_000);
/// assert_eq!(Protocol::Dynamixel.bauds()[0], 9_600);
/// assert!(!Protocol::Feetech.has_reboot());
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum Protocol {
    /// Dynamixel Protocol 2.0 (ROBOTIS X series).
    #[default]
    Dynamixel,
    /// Feetech's SCS/STS protocol (STS3215).
    Feetech,
}

impl Protocol {
    /// Both, in the order a scan tries them.
    pub const ALL: [Protocol; 2] = [Protocol::Dynamixel, Protocol::Feetech];

    /// Its name as `[bus] family` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Dynamixel => "dynamixel",
            Protocol::Feetech => "feetech",
        }
    }

    /// The protocol named `name`.
    pub fn from_name(name: &str) -> Option<Protocol> {
        Protocol::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Whether the protocol has a reboot instruction (Dynamixel's clears a
    /// hardware error; Feetech's servos are power-cycled instead).
    pub fn has_reboot(self) -> bool {
        self == Protocol::Dynamixel
    }

    /// Whether every servo answers one broadcast ping (Dynamixel's, each in
    /// its turn); Feetech's answer only alone on the line, so a scan asks
    /// each id.
    pub fn has_broadcast_ping(self) -> bool {
        self == Protocol::Dynamixel
    }

    /// The baud rates its servos take, by Baud Rate code.
    pub fn bauds(self) -> &'static [u32] {
        self.table().bauds
    }

    /// The family's control table (what a config of no servos, or a bus
    /// before any servo is known, speaks).
    pub fn table(self) -> &'static super::ControlTable {
        match self {
            Protocol::Dynamixel => &super::X_SERIES,
            Protocol::Feetech => &super::STS_SERIES,
        }
    }

    /// The highest id a servo of the family takes (Dynamixel keeps 253
    /// reserved; both broadcast on 254).
    pub fn max_id(self) -> u8 {
        match self {
            Protocol::Dynamixel => 252,
            Protocol::Feetech => 253,
        }
    }
}

impl fmt::Display for Protocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A bus of either protocol.
#[derive(Debug)]
pub enum FamilyBus {
    /// Dynamixel Protocol 2.0.
    Dynamixel(Dynamixel2Bus),
    /// Feetech SCS/STS.
    Feetech(FeetechBus),
}

/// An error of either backend: both backends' errors are one type.
pub type FamilyBusError = super::BackendError;

impl FamilyBus {
    /// A factory reset of servo `id`, keeping what `kind` says: Protocol
    /// 2.0's Factory Reset instruction; Feetech's STS protocol has none
    /// (refused: its EEPROM items are written one by one instead).
    pub fn factory_reset(
        &mut self,
        id: u8,
        kind: super::FactoryReset,
    ) -> Result<Status<()>, FamilyBusError> {
        match self {
            FamilyBus::Dynamixel(b) => b.factory_reset(id, kind),
            FamilyBus::Feetech(_) => Err(super::BackendError::refused(
                "factory reset",
                Some(id),
                "the Feetech STS protocol has no factory reset instruction",
            )),
        }
    }

    /// Opens a serial device at `baud` for `protocol`, locked for this
    /// program alone.
    pub fn open(protocol: Protocol, path: &Path, baud: u32) -> std::io::Result<FamilyBus> {
        Ok(match protocol {
            Protocol::Dynamixel => FamilyBus::Dynamixel(Dynamixel2Bus::open(path, baud)?),
            Protocol::Feetech => FamilyBus::Feetech(FeetechBus::open(path, baud)?),
        })
    }

    /// Wraps an open port (e.g. one end of `SerialPort::pair()`).
    pub fn from_port(
        protocol: Protocol,
        port: SerialPort,
        baud: u32,
    ) -> std::io::Result<FamilyBus> {
        Ok(match protocol {
            Protocol::Dynamixel => FamilyBus::Dynamixel(Dynamixel2Bus::from_port(port, baud)?),
            Protocol::Feetech => FamilyBus::Feetech(FeetechBus::from_port(port, baud)?),
        })
    }

    /// A bus speaking `protocol` on the same port (a second handle to it,
    /// at this bus's baud): for a scan that looks for servos of both
    /// families on one line. Use one at a time: they share the wire.
    pub fn speaking(&self, protocol: Protocol) -> std::io::Result<FamilyBus> {
        let port = match self {
            FamilyBus::Dynamixel(b) => b.port().try_clone()?,
            FamilyBus::Feetech(b) => b.port().try_clone()?,
        };
        FamilyBus::from_port(protocol, port, self.baud())
    }

    /// The protocol it speaks.
    pub fn protocol(&self) -> Protocol {
        match self {
            FamilyBus::Dynamixel(_) => Protocol::Dynamixel,
            FamilyBus::Feetech(_) => Protocol::Feetech,
        }
    }
}

/// Calls the same method on whichever backend it is.
macro_rules! each {
    ($self:ident, $bus:ident => $call:expr) => {
        match $self {
            FamilyBus::Dynamixel($bus) => $call,
            FamilyBus::Feetech($bus) => $call,
        }
    };
}

impl ServoBus for FamilyBus {
    type Error = FamilyBusError;

    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, FamilyBusError> {
        each!(self, b => b.ping(id))
    }

    fn broadcast_ping(&mut self) -> Result<Broadcast<FamilyBusError>, FamilyBusError> {
        each!(self, b => b.broadcast_ping())
    }

    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        each!(self, b => b.read(id, address, length))
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, FamilyBusError> {
        each!(self, b => b.write(id, address, data))
    }

    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        each!(self, b => b.sync_write(write))
    }

    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        each!(self, b => b.sync_read(read, out))
    }

    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        each!(self, b => b.as_fast_sync_read())
    }

    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        each!(self, b => b.as_reboot())
    }

    fn baud(&self) -> u32 {
        each!(self, b => b.baud())
    }

    fn set_baud(&mut self, baud: u32) -> Result<(), FamilyBusError> {
        each!(self, b => b.set_baud(baud))
    }

    fn settle(&mut self) -> Result<(), FamilyBusError> {
        each!(self, b => b.settle())
    }

    fn answers_to(&mut self, id: u8) -> Result<usize, FamilyBusError> {
        each!(self, b => b.answers_to(id))
    }
}
