//! `armctl sim`: serve the configured chain on a pseudo-terminal.

use armctl::config::ArmConfig;
use armctl::connection::remembered::RememberedArm;
use armctl::connection::simulated::{simulated_chain, simulated_servos};
use armctl_sim::console::{self, Command};
use armctl_sim::serve::{Clock, Server};
use armctl_sim::{Chain, Servo};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(crate) struct SimArgs {
    /// Also make PATH a symlink to the pty (removed again on exit).
    #[arg(long, value_name = "PATH")]
    link: Option<PathBuf>,

    /// Start with no servo plugged in; `next` plugs in the next configured
    /// servo in factory state (id 1, at 57,600 baud for Dynamixel, 1,000,000
    /// for Feetech), as for first set-up.
    #[arg(long)]
    factory: bool,

    /// Answer as fast as possible instead of modelling the time bytes take
    /// on the wire and each servo's Return Delay Time.
    #[arg(long)]
    no_wire_timing: bool,

    /// Print every packet received.
    #[arg(long)]
    trace: bool,

    /// Start a new chain (every servo at home, set up) instead of the one
    /// dry runs of this config remember; it is remembered from then on.
    #[arg(long)]
    reset: bool,
}

/// `--link PATH` while this simulator serves: the symlink, and a lock file
/// beside it (`PATH.lock`, holding our pid) whose `flock` says that a live
/// simulator serves the link. The kernel drops the lock when the process
/// dies, however it dies, so a stale link is taken over, a live one never.
struct LinkClaim {
    link: PathBuf,
    lock_path: PathBuf,
    /// Held open: the lock lasts as long as the file is open.
    _lock: std::fs::File,
}

fn lock_path_of(link: &Path) -> PathBuf {
    let mut name = link.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

fn claim_link(link: &Path, device: &Path) -> crate::exit::CliResult<LinkClaim> {
    use std::io::{Read, Seek};
    use std::os::unix::io::AsRawFd;
    let lock_path = lock_path_of(link);
    let mut lock = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&lock_path)
        .map_err(|e| {
            anyhow::anyhow!(
                "--link {}: cannot create {}: {e}",
                link.display(),
                lock_path.display()
            )
        })?;
    // SAFETY: flock on a descriptor this function owns.
    if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        let mut pid = String::new();
        let _ = lock.read_to_string(&mut pid);
        let pid = pid.trim();
        return Err(crate::exit::PortError {
            path: link.display().to_string(),
            reason: format!(
                "a live simulator already serves it{}",
                if pid.is_empty() {
                    String::new()
                } else {
                    format!(" (pid {pid})")
                }
            ),
            hint: "stop that simulator, or give this one another --link".to_string(),
        }
        .into());
    }
    lock.set_len(0)?;
    lock.rewind()?;
    writeln!(lock, "{}", std::process::id())?;
    if let Ok(meta) = std::fs::symlink_metadata(link) {
        if !meta.file_type().is_symlink() {
            crate::exit::fail!(
                "--link {}: exists and is not a symlink; not replacing it",
                link.display()
            );
        }
        // A link left by a simulator that is gone.
        std::fs::remove_file(link)?;
    }
    std::os::unix::fs::symlink(device, link).map_err(|e| {
        anyhow::anyhow!("--link {}: cannot create the symlink: {e}", link.display())
    })?;
    Ok(LinkClaim {
        link: link.to_path_buf(),
        lock_path,
        _lock: lock,
    })
}

impl Drop for LinkClaim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.link);
        let _ = std::fs::remove_file(&self.lock_path);
    }
}

pub(crate) fn run(
    config: &ArmConfig,
    args: &SimArgs,
    target: &crate::connect::Target,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    // The simulator's replies are as punctual as its thread's wake-ups.
    let _cpu = crate::connect::hold_cpus_awake(target)?;
    // Ctrl-C is caught before the path is printed: whoever reads the path
    // may press it at once.
    let stop = crate::signals::catch()?;
    // A rehearsal's `next` plugs servos in in the order setup asks for them.
    let servos = if args.factory {
        armctl::connection::simulated::in_setup_order(config)
    } else {
        simulated_servos(config)
    };
    let baud = config.bus.baud;
    // The chain dry runs of this config remember (not for a factory
    // rehearsal, which starts from nothing and is not kept): `armctl sim`
    // and `--dry-run` show one arm, and take turns with it.
    let remembered = match (args.factory, armctl::connection::remembered::state_dir()) {
        (false, Some(dir)) => {
            Some(RememberedArm::acquire(config, &dir).map_err(crate::connect::open_error)?)
        }
        _ => None,
    };
    let mut chain = start_chain(config, args, remembered.as_ref());
    chain.set_wire_timing(!args.no_wire_timing);
    let server = Server::pty(chain, Clock::RealTime)?;
    let device = server
        .device()
        .cloned()
        .ok_or_else(|| anyhow::anyhow!("the pty has no device path"))?;
    let _claim = args
        .link
        .as_deref()
        .map(|link| claim_link(link, &device))
        .transpose()?;
    writeln!(out, "{}", device.display())?;
    out.flush()?;
    say_serving(&servos, args.factory, baud);
    eprintln!("armctl sim: type `help` for commands; end of input or Ctrl-C stops");

    let mut tracing = args.trace;
    let result = console(&server, &servos, stop, &mut tracing, out)?;
    finish(server, remembered.as_ref(), tracing, out)?;
    Ok(result.map(|()| ExitCode::SUCCESS)?)
}

/// The console, a line of stdin at a time, until its end, a `quit`, a
/// signal or the pty fails (the error, inside); what arrives on the wire
/// traced as it goes when `tracing`.
fn console(
    server: &Server,
    servos: &[armctl::connection::simulated::SimulatedServo],
    stop: &AtomicBool,
    tracing: &mut bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<anyhow::Result<()>> {
    let lines = crate::input::stdin_lines();
    let mut next_factory = 0;
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        // The log is drained as it goes, so a long session does not grow it.
        for entry in server.chain().take_log() {
            if *tracing {
                writeln!(out, "{entry}")?;
            }
        }
        if !server.is_running() {
            break Err(anyhow::anyhow!("the pty stopped working"));
        }
        let line = match lines.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(l)) => match l.text {
                Ok(text) => text,
                Err(e) => {
                    crate::say::error_to(out, &format!("line {}: {e}", l.number))?;
                    out.flush()?;
                    continue;
                }
            },
            Ok(None) => break Ok(()),
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break Ok(()),
        };
        if line.trim() == "next" {
            plug_in_next(server, servos, &mut next_factory, out)?;
        } else if obey(&line, server, tracing, out)? {
            break Ok(());
        }
        out.flush()?;
    };
    Ok(result)
}

/// The console's commands: the chain's own, and `next`, which `armctl sim`
/// adds (it knows the config's servos).
pub(crate) fn console_help() -> String {
    format!(
        "{}\n  next                         plug in the next configured servo, factory-new",
        console::HELP
    )
}

/// `armctl sim --help`'s text after the options: examples, then every
/// console command, from the console's own list.
pub(crate) fn after_help() -> String {
    format!(
        "Examples:\n  armctl sim --link /tmp/arm-port\n  armctl sim --factory    # first set-up rehearsal\n  armctl sim --reset      # a new chain, not the one dry runs left\n\nThe console reads commands on stdin; its answers go to stdout.\n{}",
        console_help()
    )
}

/// The chain to serve: a factory rehearsal's empty one, the remembered arm
/// (power-cycled, as switching a real arm on), or a new one.
fn start_chain(config: &ArmConfig, args: &SimArgs, remembered: Option<&RememberedArm>) -> Chain {
    let baud = config.bus.baud;
    match remembered {
        _ if args.factory => Chain::for_family(armctl::connection::simulated::simulated_family(
            config.bus.family,
        )),
        Some(r) => {
            if let Some(note) = r.note() {
                eprintln!("armctl sim: {note}");
            }
            let (mut chain, started) = r.start(config, baud, args.reset);
            if let Some(w) = started.warning() {
                eprintln!("warning: {w}");
            }
            // Starting a simulator is switching the arm's power on: what
            // the servos keep (positions, EEPROM) stays, the rest (torque,
            // hardware errors, goals) starts as at power-on. Dry runs in
            // between are the same powered arm and keep it all.
            if started == armctl::connection::Started::Continued {
                chain.power_cycle();
            }
            chain
        }
        None => simulated_chain(config, baud),
    }
}

/// Says what is served: the servos and their ids, or the factory-new ones
/// to plug in.
fn say_serving(servos: &[armctl::connection::simulated::SimulatedServo], factory: bool, baud: u32) {
    if factory {
        let first = servos
            .first()
            .map(|s| Servo::factory(s.model, 0))
            .map_or_else(String::new, |s| {
                format!(", factory state: id {} at {} baud", s.id(), s.baud())
            });
        eprintln!(
            "armctl sim: {} servos to plug in one at a time (`next`){first}",
            servos.len()
        );
    } else {
        let ids: Vec<String> = servos.iter().map(|s| s.id.to_string()).collect();
        eprintln!(
            "armctl sim: serving {} servos (ids {}) at {baud} baud",
            servos.len(),
            ids.join(", ")
        );
    }
}

/// `next`: the next configured servo plugged in, factory-new.
fn plug_in_next(
    server: &Server,
    servos: &[armctl::connection::simulated::SimulatedServo],
    next: &mut usize,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    match servos.get(*next) {
        Some(s) => {
            let servo = Servo::factory(s.model, s.home_ticks);
            let (id, baud) = (servo.id(), servo.baud());
            server.chain().attach(servo);
            writeln!(
                out,
                "plugged in a factory-new {} for {} (id {id}, {baud} baud)",
                s.model.name, s.dof
            )?;
            *next += 1;
        }
        None => crate::say::error_to(out, "every configured servo is plugged in")?,
    }
    Ok(())
}

/// Carries out one console line; true when it asks to quit.
fn obey(
    line: &str,
    server: &Server,
    tracing: &mut bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<bool> {
    match console::parse(line) {
        Ok(None) => {}
        Ok(Some(Command::Quit)) => return Ok(true),
        Ok(Some(Command::Help)) => writeln!(out, "{}", console_help())?,
        Ok(Some(Command::Trace(on))) => {
            *tracing = on;
            writeln!(out, "trace {}", if on { "on" } else { "off" })?;
        }
        Ok(Some(cmd)) => match console::apply(&mut server.chain(), &cmd) {
            Ok(text) => write!(
                out,
                "{}{}",
                text,
                if text.ends_with('\n') { "" } else { "\n" }
            )?,
            Err(e) => crate::say::error_to(out, &e.to_string())?,
        },
        Err(e) => crate::say::error_to(out, &e.to_string())?,
    }
    Ok(false)
}

/// Ends serving: what arrived since the last look traced (when tracing),
/// the chain stopped and remembered.
fn finish(
    server: Server,
    remembered: Option<&RememberedArm>,
    tracing: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<()> {
    // What arrived since the last look is traced too, before it stops.
    if tracing {
        for entry in server.chain().take_log() {
            writeln!(out, "{entry}")?;
        }
        out.flush()?;
    }
    let (chain, served) = server.finish();
    if let Some(r) = remembered {
        r.save(&chain).map_err(|e| {
            anyhow::anyhow!(
                "{}: the simulated arm could not be remembered: {e}",
                r.path().display()
            )
        })?;
    }
    served?;
    Ok(())
}
