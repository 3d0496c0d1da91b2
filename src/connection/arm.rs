//! Connecting the arm a config describes, as every front end does it: the
//! baud checked against the family, the bus opened (a serial device locked
//! for this program, or the simulated chain, remembered or not), every
//! servo pinged and checked, limits and profiles written, the gripper
//! attached. Torque stays as it was: the first move takes the arm where it
//! stands.

use super::{open_with, Memory, OpenError, Where};
use crate::config::ArmConfig;
use crate::servo::{Arm, ArmError, FamilyBus};
use std::path::PathBuf;

/// What a connection does with EEPROM settings that differ from the
/// config while a servo's torque is on (they can only be written with it
/// off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Settings {
    /// Refuse the connection, saying which servo and setting.
    #[default]
    Refuse,
    /// Leave them pending (`Arm::pending_settings`): for what must work
    /// whatever the servos hold (a reading, torque off).
    Defer,
}

/// How to connect: where, at what rate, and the simulated chain's memory.
#[derive(Debug, Clone)]
pub struct ConnectOptions {
    /// Which bus.
    pub at: Where,
    /// A rate other than the config's.
    pub baud: Option<u32>,
    /// Where the simulated chain is remembered (a serial device ignores
    /// it).
    pub memory: Memory,
    /// What to do with settings that differ.
    pub settings: Settings,
}

/// The connected arm, and what must live as long as it does.
#[derive(Debug)]
pub struct Connected {
    /// The arm, its gripper attached if the config has one.
    pub arm: Arm<FamilyBus>,
    /// The baud rate the bus was opened at.
    pub baud: u32,
    /// The device, for a serial port; `None` for the simulated chain.
    pub device: Option<PathBuf>,
    /// The simulated chain (drop it after the arm: it then has every byte
    /// the arm sent before it is saved).
    #[cfg(feature = "sim")]
    pub simulator: Option<super::Simulator>,
}

/// Why the arm could not be connected.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The rate asked for is not one of the family's.
    #[error("baud {baud} is not a {family} servo's rate (its rates: {})", rates_text(.rates))]
    Baud {
        /// The rate asked for.
        baud: u32,
        /// The config's family.
        family: crate::servo::Protocol,
        /// The family's rates, lowest first.
        rates: Vec<u32>,
    },
    /// The bus could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// A servo did not answer, or refused its settings.
    #[error(transparent)]
    Arm(#[from] ArmError),
}

fn rates_text(rates: &[u32]) -> String {
    let rates: Vec<String> = rates.iter().map(u32::to_string).collect();
    rates.join(", ")
}

/// Connects `config`'s arm as `options` say.
pub fn connect(config: &ArmConfig, options: &ConnectOptions) -> Result<Connected, ConnectError> {
    if let Some(baud) = options.baud {
        let family = config.bus.family;
        if !family.bauds().contains(&baud) {
            let mut rates = family.bauds().to_vec();
            rates.sort_unstable();
            return Err(ConnectError::Baud {
                baud,
                family,
                rates,
            });
        }
    }
    let connection = open_with(config, &options.at, options.baud, &options.memory)?;
    let (servos, arm_options) = (config.arm_servos(), config.arm_options());
    let mut arm = match options.settings {
        Settings::Refuse => Arm::connect(connection.bus, servos, arm_options)?,
        Settings::Defer => Arm::connect_deferring_settings(connection.bus, servos, arm_options)?,
    };
    if let Some(g) = &config.gripper {
        arm.attach_gripper(g.servo.clone())?;
    }
    Ok(Connected {
        arm,
        baud: connection.baud,
        device: connection.device,
        #[cfg(feature = "sim")]
        simulator: connection.simulator,
    })
}
