//! Opening the bus the command line asks for: the in-process simulated
//! chain (`--dry-run`, or a config whose port is `sim`), or a serial device.

use super::exit::CliError;
use armctl::config::ArmConfig;
use armctl::connection::{
    advise, ConnectError, ConnectOptions, Memory, OpenError, Settings, Simulator, Started, Where,
};
use armctl::servo::cpu_latency::{CpuLatencyError, CpuLatencyRequest};
use armctl::servo::{Arm, FamilyBus};
use std::path::PathBuf;

/// Where to connect, from the global options.
#[derive(Debug, Clone, Default)]
pub(crate) struct Target {
    pub(crate) port: Option<PathBuf>,
    pub(crate) baud: Option<u32>,
    pub(crate) dry_run: bool,
    pub(crate) verbose: bool,
    /// Hold CPUs awake (PM QoS bound of 0 µs) while the bus is open.
    pub(crate) low_latency: bool,
    /// On the simulated bus: start a new chain, not the remembered one.
    pub(crate) fresh: bool,
}

impl Target {
    /// `armctl` with the options that reach this arm again (the config, the
    /// port, `--dry-run`), then `rest`: a command a message tells a person
    /// to run, that works as printed.
    pub(crate) fn command(&self, config: &ArmConfig, rest: &str) -> String {
        let mut line = format!("armctl -c {}", config.path.display());
        if let Some(port) = &self.port {
            line.push_str(&format!(" --port {}", port.display()));
        }
        if self.dry_run {
            line.push_str(" --dry-run");
        }
        format!("{line} {rest}")
    }
}

/// A bus that could not be opened, said with what to do: a port's error,
/// or another program holding the config's simulated arm (both exit 8).
pub(crate) fn open_error(e: OpenError) -> CliError {
    match advise(&e, &super::ports::paths()) {
        Some(advice) => CliError::Port(advice),
        None => CliError::Failure(e.into()),
    }
}

/// What must stay alive as long as the bus is used (only held: dropping it
/// stops the simulated chain and withdraws the latency request).
pub(crate) struct Held {
    /// The simulated chain, for the simulated bus.
    _sim: Option<Simulator>,
    /// The CPU wake-up latency request, for `--low-latency`.
    _cpu: Option<CpuLatencyRequest>,
}

impl Drop for Held {
    fn drop(&mut self) {
        // The simulated arm is saved for the next command; say so if not.
        if let Some(sim) = self._sim.take() {
            if let Err(e) = sim.finish() {
                eprintln!("warning: the simulated arm could not be remembered: {e}");
            }
        }
    }
}

/// The bus and what must outlive it.
pub(crate) struct Connection {
    pub(crate) bus: FamilyBus,
    pub(crate) held: Held,
}

/// With `--low-latency`: asks that CPUs wake at once (0 µs) while the
/// command runs, or says why it cannot.
pub(crate) fn hold_cpus_awake(
    target: &Target,
) -> Result<Option<CpuLatencyRequest>, CpuLatencyError> {
    if !target.low_latency {
        return Ok(None);
    }
    let request = CpuLatencyRequest::hold(0)?;
    if target.verbose {
        eprintln!(
            "armctl: holding CPU wake-up latency at {} µs through {}",
            request.max_us(),
            request.path().display()
        );
    }
    Ok(Some(request))
}

/// Where `target` says to connect: the simulated chain, its `--port`, or
/// the config's.
fn where_of(target: &Target) -> Where {
    match &target.port {
        _ if target.dry_run => Where::Simulated,
        Some(p) => Where::Device(p.clone()),
        None => Where::Config,
    }
}

/// Opens the bus.
pub(crate) fn open(config: &ArmConfig, target: &Target) -> crate::exit::CliResult<Connection> {
    let cpu = hold_cpus_awake(target)?;
    let connection = armctl::connection::open_with(
        config,
        &where_of(target),
        target.baud,
        &Memory::in_state_dir(target.fresh),
    )
    .map_err(open_error)?;
    say_opened(
        target,
        connection.simulator.as_ref(),
        connection.device.as_ref(),
        connection.baud,
    );
    Ok(Connection {
        bus: connection.bus,
        held: Held {
            _sim: connection.simulator,
            _cpu: cpu,
        },
    })
}

/// Says what was opened: the simulated bus (once a program) and its
/// memory's notes; with `--verbose`, the device or chain and its rate.
fn say_opened(target: &Target, simulator: Option<&Simulator>, device: Option<&PathBuf>, baud: u32) {
    if let Some(sim) = simulator {
        // Once a program, on stderr (stdout may be JSON): nothing real
        // moves (a teleop of several pairs opens several simulated buses).
        static SAID: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        if !SAID.swap(true, std::sync::atomic::Ordering::Relaxed) {
            eprintln!("armctl: simulated bus: no hardware is moving");
        }
        if let Some(note) = sim.note() {
            eprintln!("armctl: {note}");
        }
        if let Some((path, started)) = sim.remembered() {
            if let Some(w) = started.warning() {
                eprintln!("warning: {w}");
            } else if target.verbose {
                let how = if *started == Started::Continued {
                    "continues from"
                } else {
                    "starts new, remembered in"
                };
                eprintln!("armctl: the simulated arm {how} {}", path.display());
            }
        }
    }
    if target.verbose {
        match device {
            Some(path) => eprintln!("armctl: opened {} at {} baud", path.display(), baud),
            None => eprintln!("armctl: using the simulated bus at {} baud", baud),
        }
    }
}

/// Opens the bus and connects the arm (ping, models, limits, profiles),
/// and its gripper if the config has one. What is held comes first, so that
/// `let (_held, arm) = …` drops the arm (closing the bus) before it: the
/// simulated chain then has every byte the arm sent before it is saved.
pub(crate) fn arm(
    config: &ArmConfig,
    target: &Target,
) -> crate::exit::CliResult<(Held, Arm<FamilyBus>)> {
    arm_with(config, target, false)
}

/// As [`arm`], except that EEPROM settings that differ from the config
/// while torque is on are left pending (`Arm::pending_settings`), not
/// refused: for the commands that must work whatever the servos hold (a
/// reading, torque off).
pub(crate) fn arm_deferring_settings(
    config: &ArmConfig,
    target: &Target,
) -> crate::exit::CliResult<(Held, Arm<FamilyBus>)> {
    arm_with(config, target, true)
}

fn arm_with(
    config: &ArmConfig,
    target: &Target,
    defer: bool,
) -> crate::exit::CliResult<(Held, Arm<FamilyBus>)> {
    let cpu = hold_cpus_awake(target)?;
    let options = ConnectOptions {
        at: where_of(target),
        baud: target.baud,
        memory: Memory::in_state_dir(target.fresh),
        settings: if defer {
            Settings::Defer
        } else {
            Settings::Refuse
        },
    };
    let connected = armctl::connection::connect(config, &options).map_err(|e| match e {
        ConnectError::Open(e) => open_error(e),
        ConnectError::Arm(e) => e.into(),
        baud @ ConnectError::Baud { .. } => {
            super::exit::BadInput(format!("{baud}; nothing was sent")).into()
        }
    })?;
    say_opened(
        target,
        connected.simulator.as_ref(),
        connected.device.as_ref(),
        connected.baud,
    );
    if target.verbose {
        eprintln!(
            "armctl: {} servos answered; position limits and motion profile set",
            connected.arm.servos().len()
        );
    }
    let held = Held {
        _sim: connected.simulator,
        _cpu: cpu,
    };
    Ok((held, connected.arm))
}

/// Ids of the servos driving these DOFs, or the gripper by its name (all
/// if the list is empty).
pub(crate) fn ids_of(
    config: &ArmConfig,
    dofs: &[String],
) -> Result<Option<Vec<u8>>, super::exit::BadInput> {
    if dofs.is_empty() {
        return Ok(None);
    }
    config
        .servo_ids_of(dofs)
        .map(Some)
        .map_err(|e| super::exit::BadInput(format!("{e}; nothing was sent")))
}
