//! Opening the bus a config names: a serial device (locked for this program
//! alone), or — with the `sim` feature — the configured servos as a
//! simulated chain in this process, which sees the very bytes a real arm
//! would (`port = "sim"`, or a dry run whatever the config says).
//!
//! ```
//! use armctl::config::ArmConfig;
//! use armctl::connection::{open, Where};
//! use armctl::servo::Arm;
//!
//! let config = ArmConfig::load("config/arm.toml".as_ref())?;
//! // The simulated chain, as `armctl --dry-run` uses it.
//! let connection = open(&config, &Where::Simulated, None)?;
//! let mut arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
//! let pose = arm.read_angles(&config.skeleton.home_angles())?;
//! arm.set_torque(true, None)?;
//! let sent = arm.command(&pose)?;
//! assert_eq!(sent.goals().len(), 7);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod advice;
mod arm;
#[cfg(feature = "sim")]
pub mod remembered;
#[cfg(feature = "sim")]
pub mod simulated;

use crate::config::{ArmConfig, Port};
use crate::servo::FamilyBus;
use std::path::{Path, PathBuf};

/// Which bus to open.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Where {
    /// The config's `[bus] port`.
    Config,
    /// This serial device, whatever the config says.
    Device(PathBuf),
    /// The simulated chain built from the config, whatever it says.
    Simulated,
}

impl Where {
    /// This device if one is given (a program's first argument, say),
    /// else the simulated chain: a program that runs on hardware when told
    /// and dry otherwise.
    pub fn device_or_simulated(device: Option<impl Into<PathBuf>>) -> Where {
        device.map_or(Where::Simulated, |d| Where::Device(d.into()))
    }
}

/// Log entries the in-process simulated chain keeps: nobody reads its log,
/// and a stream of millions of targets must run in flat memory.
#[cfg(feature = "sim")]
const SIMULATED_LOG_ENTRIES: usize = 64;

/// An open bus, and what must live as long as it is used.
#[derive(Debug)]
pub struct Connection {
    /// The bus, speaking the config's `[bus] family`.
    pub bus: FamilyBus,
    /// The baud rate it was opened at.
    pub baud: u32,
    /// The device, for a serial port; `None` for the simulated chain.
    pub device: Option<PathBuf>,
    /// The simulated chain (dropping it stops the chain, and saves it
    /// where it is remembered).
    #[cfg(feature = "sim")]
    pub simulator: Option<Simulator>,
}

pub use advice::{advise, PortAdvice};
pub use arm::{connect, ConnectError, ConnectOptions, Connected, Settings};
#[cfg(feature = "sim")]
pub use remembered::Started;

/// The in-process simulated chain: its server, and where it is remembered
/// between commands.
#[cfg(feature = "sim")]
#[derive(Debug)]
pub struct Simulator {
    server: Option<armctl_sim::serve::Server>,
    remembered: Option<(remembered::RememberedArm, Started)>,
}

#[cfg(feature = "sim")]
impl Simulator {
    /// Where the chain is remembered, and how it started; `None` when it is
    /// not remembered.
    pub fn remembered(&self) -> Option<(&Path, &Started)> {
        self.remembered.as_ref().map(|(r, s)| (r.path(), s))
    }

    /// The one line to tell a person when this is not the config's first
    /// remembered arm (another program holds that one): see
    /// [`RememberedArm::note`](remembered::RememberedArm::note).
    pub fn note(&self) -> Option<String> {
        self.remembered.as_ref().and_then(|(r, _)| r.note())
    }

    /// Stops the chain and saves it where it is remembered; the error, if
    /// it could not be saved (dropping does the same, silently). Drop the
    /// bus first: the chain then stops as soon as it has taken every byte
    /// sent (otherwise it waits for the line to be quiet for 10 ms).
    pub fn finish(mut self) -> std::io::Result<()> {
        self.stop_and_save()
    }

    fn stop_and_save(&mut self) -> std::io::Result<()> {
        let Some(server) = self.server.take() else {
            return Ok(());
        };
        // The serving ends with an error when the bus closed first (the
        // usual end of a command): the chain is saved all the same.
        let (chain, _served) = server.finish();
        match &self.remembered {
            Some((r, _)) => r.save(&chain),
            None => Ok(()),
        }
    }
}

#[cfg(feature = "sim")]
impl Drop for Simulator {
    fn drop(&mut self) {
        // A program that wants to hear of a failed save calls `finish`.
        let _ = self.stop_and_save();
    }
}

/// Why a bus could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpenError {
    /// The serial device could not be opened: missing, not permitted, or
    /// busy (then `source` carries a
    /// [`PortBusy`](crate::servo::port_lock::PortBusy) naming the holder).
    #[error("{}: {source}", .path.display())]
    Port {
        /// The device.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The simulated chain could not be set up (no pseudo-terminal).
    #[error("the simulated bus could not be set up: {0}")]
    Simulator(#[source] std::io::Error),
    /// The config asks for the simulated bus, and this build has none.
    #[error("the config's port is \"sim\", but this build of armctl has no simulated bus (feature `sim`)")]
    NoSimulator,
    /// Another program has this config's simulated arm (a dry run, or
    /// `armctl sim`).
    #[error("the simulated arm of {} is in use by another program{}", .config.display(), .holder_pid.map_or_else(String::new, |p| format!(" (pid {p})")))]
    SimulatorBusy {
        /// The config.
        config: PathBuf,
        /// Who holds it, where the system says.
        holder_pid: Option<u32>,
    },
    /// The place the simulated arm is remembered could not be used.
    #[error("{}: {source}", .path.display())]
    State {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
}

/// Opens the bus `at` names, at `baud` (the config's if `None`); a
/// simulated chain is new and forgotten when the connection is dropped.
pub fn open(config: &ArmConfig, at: &Where, baud: Option<u32>) -> Result<Connection, OpenError> {
    open_with(config, at, baud, &Memory::Forget)
}

/// What a simulated chain remembers between programs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Memory {
    /// Nothing: a new chain, forgotten at the end.
    Forget,
    /// The config's remembered arm in this state directory: continued
    /// where the last program left it, saved at the end, held for this
    /// program alone while the connection lives.
    Remember(PathBuf),
    /// As `Remember`, starting from a new chain.
    Fresh(PathBuf),
}

impl Memory {
    /// The config's arm remembered in the state folder (`ARMCTL_STATE_DIR`,
    /// else the user's state folder), as the command line and the Python
    /// package remember it; started anew when `fresh`; forgotten where
    /// there is no such folder.
    #[cfg(feature = "sim")]
    pub fn in_state_dir(fresh: bool) -> Memory {
        match remembered::state_dir() {
            Some(dir) if fresh => Memory::Fresh(dir),
            Some(dir) => Memory::Remember(dir),
            None => Memory::Forget,
        }
    }
}

/// As [`open`], a simulated chain remembered as `memory` says (a serial
/// device ignores it).
pub fn open_with(
    config: &ArmConfig,
    at: &Where,
    baud: Option<u32>,
    memory: &Memory,
) -> Result<Connection, OpenError> {
    let baud = baud.unwrap_or(config.bus.baud);
    let device = match (at, &config.bus.port) {
        (Where::Simulated, _) | (Where::Config, Port::Simulated) => None,
        (Where::Device(p), _) => Some(p.clone()),
        (Where::Config, Port::Device(p)) => Some(PathBuf::from(p)),
    };
    match device {
        Some(path) => open_device(config, &path, baud),
        None => open_simulated(config, baud, memory),
    }
}

fn open_device(config: &ArmConfig, path: &Path, baud: u32) -> Result<Connection, OpenError> {
    let bus = FamilyBus::open(config.bus.family, path, baud).map_err(|source| OpenError::Port {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Connection {
        bus,
        baud,
        device: Some(path.to_path_buf()),
        #[cfg(feature = "sim")]
        simulator: None,
    })
}

#[cfg(feature = "sim")]
fn open_simulated(config: &ArmConfig, baud: u32, memory: &Memory) -> Result<Connection, OpenError> {
    use armctl_sim::serve::{Clock, Server};
    let (mut chain, remembered) = match memory {
        Memory::Forget => (simulated::simulated_chain(config, baud), None),
        Memory::Remember(dir) | Memory::Fresh(dir) => {
            let arm = remembered::RememberedArm::acquire(config, dir)?;
            let fresh = matches!(memory, Memory::Fresh(_));
            let (chain, started) = arm.start(config, baud, fresh);
            (chain, Some((arm, started)))
        }
    };
    // Wire timing on: a dry run takes the time a real bus would.
    chain.set_wire_timing(true);
    chain.set_log_limit(SIMULATED_LOG_ENTRIES);
    let (port, server) = Server::pair(chain, Clock::RealTime).map_err(OpenError::Simulator)?;
    let bus = FamilyBus::from_port(config.bus.family, port, baud).map_err(OpenError::Simulator)?;
    Ok(Connection {
        bus,
        baud,
        device: None,
        simulator: Some(Simulator {
            server: Some(server),
            remembered,
        }),
    })
}

#[cfg(not(feature = "sim"))]
fn open_simulated(
    _config: &ArmConfig,
    _baud: u32,
    _memory: &Memory,
) -> Result<Connection, OpenError> {
    Err(OpenError::NoSimulator)
}
