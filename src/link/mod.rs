//! Opening the bus a config names: a serial device (locked for this program
//! alone), or — with the `sim` feature — the configured servos as a
//! simulated chain in this process, which sees the very bytes a real arm
//! would (`port = "sim"`, or a dry run whatever the config says).
//!
//! ```
//! use armctl::config::ArmConfig;
//! use armctl::link::{open, Where};
//! use armctl::servo::Arm;
//!
//! let config = ArmConfig::load("config/arm.toml".as_ref())?;
//! // The simulated chain, as `armctl --dry-run` uses it.
//! let link = open(&config, &Where::Simulated, None)?;
//! let mut arm = Arm::connect(link.bus, config.arm_servos(), config.arm_options())?;
//! let pose = arm.read_pose(&config.skeleton.home_pose())?;
//! arm.set_torque(true, None)?;
//! let sent = arm.command(&pose)?;
//! assert_eq!(sent.goals().len(), 7);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[cfg(feature = "sim")]
pub mod simulated;

use crate::config::{ArmConfig, Port};
use crate::servo::Dynamixel2Bus;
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

/// Log entries the in-process simulated chain keeps: nobody reads its log,
/// and a stream of millions of targets must run in flat memory.
#[cfg(feature = "sim")]
const SIMULATED_LOG_ENTRIES: usize = 64;

/// An open bus, and what must live as long as it is used.
#[derive(Debug)]
pub struct Link {
    /// The bus.
    pub bus: Dynamixel2Bus,
    /// The baud rate it was opened at.
    pub baud: u32,
    /// The device, for a serial port; `None` for the simulated chain.
    pub device: Option<PathBuf>,
    /// The simulated chain's server (dropping it stops the chain).
    #[cfg(feature = "sim")]
    pub simulator: Option<armctl_sim::serve::Server>,
}

/// Why a bus could not be opened.
#[derive(Debug, thiserror::Error)]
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
}

/// Opens the bus `at` names, at `baud` (the config's if `None`).
pub fn open(config: &ArmConfig, at: &Where, baud: Option<u32>) -> Result<Link, OpenError> {
    let baud = baud.unwrap_or(config.bus.baud);
    let device = match (at, &config.bus.port) {
        (Where::Simulated, _) | (Where::Config, Port::Simulated) => None,
        (Where::Device(p), _) => Some(p.clone()),
        (Where::Config, Port::Device(p)) => Some(PathBuf::from(p)),
    };
    match device {
        Some(path) => open_device(&path, baud),
        None => open_simulated(config, baud),
    }
}

fn open_device(path: &Path, baud: u32) -> Result<Link, OpenError> {
    let bus = Dynamixel2Bus::open(path, baud).map_err(|source| OpenError::Port {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Link {
        bus,
        baud,
        device: Some(path.to_path_buf()),
        #[cfg(feature = "sim")]
        simulator: None,
    })
}

#[cfg(feature = "sim")]
fn open_simulated(config: &ArmConfig, baud: u32) -> Result<Link, OpenError> {
    use armctl_sim::serve::{Clock, Server};
    let mut chain = simulated::simulated_chain(config, baud);
    // Wire timing on: a dry run takes the time a real bus would.
    chain.set_wire_timing(true);
    chain.set_log_limit(SIMULATED_LOG_ENTRIES);
    let (port, server) = Server::pair(chain, Clock::RealTime).map_err(OpenError::Simulator)?;
    let bus = Dynamixel2Bus::from_port(port, baud).map_err(OpenError::Simulator)?;
    Ok(Link {
        bus,
        baud,
        device: None,
        simulator: Some(server),
    })
}

#[cfg(not(feature = "sim"))]
fn open_simulated(_config: &ArmConfig, _baud: u32) -> Result<Link, OpenError> {
    Err(OpenError::NoSimulator)
}
