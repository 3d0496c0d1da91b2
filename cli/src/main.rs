//! The `armctl` command line: parses, calls the library, prints.
//!
//! `main → run() → ExitCode`: clap's options become checked values before
//! any work; each command is a file of `commands/`, the helpers they share
//! lie beside this one; errors are printed once, here, as `error: …`.

mod baud;
mod commands;
mod connect;
mod exit;
mod input;
mod orientation;
mod parse;
mod recording;
mod refusals;
mod report;
mod say;
mod signals;
mod stream;
mod text;
mod text_table;
mod trace;
mod waiting;

use commands::{
    calibrate, check, export, fk, grip, import, man, panel, ports, pose, reach, record, render,
    replay, scan, serve, servo_tools, servos, setup, sim, solve, teleop,
};

use armctl::config::ArmConfig;
use clap::Parser;
use commands::args::{command_name, Cli, Command, DEFAULT_CONFIG};
use std::io::Write;
use std::process::ExitCode;

fn is_broken_pipe(err: &exit::CliError) -> bool {
    let exit::CliError::Failure(err) = err else {
        return false;
    };
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Parses the command line, runs the command, and returns its exit code.
fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.trace {
        trace::enable();
    }
    if let Some(why) = cli.json.then(|| json_refusal(&cli.command)).flatten() {
        say::error(&format!("--json: {why}"));
        return exit::Exit::BadInput.into();
    }
    if let Some(code) = without_the_config(&cli) {
        return code;
    }
    let config = match load_config(&cli) {
        Ok(c) => c,
        Err(code) => return code,
    };
    // `--baud` is read once, then given to each command as the type it takes.
    let (target, bauds) = match target_of(&cli, &config) {
        Ok(t) => t,
        Err(e) => {
            say::error(&e);
            return exit::Exit::BadInput.into();
        }
    };
    // Every command a message tells a person to run reaches this arm.
    say::reached_with(&target.command(&config, ""));
    if let Some(refusal) = leader_refusal(&config, &cli.command) {
        say::error(&refusal);
        return exit::Exit::BadInput.into();
    }
    let mut out = std::io::stdout().lock();
    let result = run(&cli, &config, &target, bauds.as_ref(), &mut out);
    finish(result.and_then(|code| out.flush().map(|()| code).map_err(Into::into)))
}

/// The commands that need no config (`completions`, `man`, `import`,
/// `ports`, an export of recordings, teleop of `--pair`s, whose configs
/// are their own), run to their end; `None` for the others.
fn without_the_config(cli: &Cli) -> Option<ExitCode> {
    let mut out = std::io::stdout().lock();
    let result = match &cli.command {
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(*shell, &mut cmd, "armctl", &mut out);
            Ok(ExitCode::SUCCESS)
        }
        Command::Man(args) => man::run(<Cli as clap::CommandFactory>::command(), args, &mut out),
        Command::Import(args) => import::run(args, cli.json, &mut out)
            .and_then(|code| written_json(cli.json, code, args.output.as_deref(), &mut out)),
        Command::Export(args) if !args.needs_config() => export::lerobot(args, cli.json, &mut out),
        Command::Teleop(args) if !args.pairs.is_empty() => {
            // Each pair's configs are its own: -c is not read.
            if cli.baud.is_some() {
                say::error("with --pair, each arm's baud rate is its config's; drop --baud");
                return Some(exit::Exit::BadInput.into());
            }
            let target = connect::Target {
                port: cli.port.clone(),
                baud: None,
                dry_run: cli.dry_run,
                fresh: cli.fresh,
                verbose: cli.verbose,
                low_latency: cli.low_latency,
            };
            teleop::run_pairs(&target, args, cli.json, &mut out)
        }
        Command::Ports => ports::run(cli.json, &mut out),
        _ => return None,
    };
    Some(finish(
        result.and_then(|c| out.flush().map(|()| c).map_err(Into::into)),
    ))
}

/// Where to connect, from the global options, with `--baud` read once: one
/// rate of the config's family for the commands that open the bus at the
/// arm's baud, the list for those that look for servos at several.
fn target_of(
    cli: &Cli,
    config: &ArmConfig,
) -> Result<(connect::Target, Option<baud::Bauds>), String> {
    let bauds = cli
        .baud
        .as_deref()
        .map(str::parse::<baud::Bauds>)
        .transpose()
        .map_err(|e| e.to_string())?;
    let scanning = match &cli.command {
        Command::Scan(_) | Command::Setup(_) => true,
        Command::Panel(args) => args.setup,
        _ => false,
    };
    let baud = match (&bauds, scanning) {
        (Some(b), false) => {
            let v = b
                .one(command_name(&cli.command))
                .map_err(|e| e.to_string())?;
            if !config.bus.family.bauds().contains(&v) {
                return Err(format!(
                    "--baud: {v} is not a rate of the {} servos ({})",
                    config.bus.family,
                    baud::rates_text(config.bus.family)
                ));
            }
            Some(v)
        }
        _ => None,
    };
    let target = connect::Target {
        port: cli.port.clone(),
        baud,
        dry_run: cli.dry_run,
        fresh: cli.fresh,
        verbose: cli.verbose,
        low_latency: cli.low_latency || config.bus.low_latency,
    };
    Ok((target, bauds))
}

/// Runs the command on the config's arm.
fn run(
    cli: &Cli,
    config: &ArmConfig,
    target: &connect::Target,
    bauds: Option<&baud::Bauds>,
    out: &mut dyn Write,
) -> exit::CliResult<ExitCode> {
    let json = cli.json;
    match &cli.command {
        Command::Check => check::run(config, json, out),
        Command::Fk(args) => fk::run(config, args, json, out),
        Command::Solve(args) => solve::run(config, args, json, out),
        Command::Sim(args) => sim::run(config, args, target, out),
        Command::Reach(args) => reach::run_reach(config, target, args, false, json, out),
        Command::Point(args) => {
            let args = reach::ReachArgs::aiming(args);
            reach::run_reach(config, target, &args, true, json, out)
        }
        Command::Pose(args) => pose::run(config, target, args, json, out),
        Command::Grip(args) => grip::run(config, target, args, json, out),
        Command::Record(args) => record::run(config, target, args, json, out),
        Command::Replay(args) => replay::run(config, target, args, json, out),
        Command::Teleop(args) => teleop::run(config, target, args, json, out),
        Command::Serve(args) => serve::run(config, target, args),
        Command::Panel(args) => panel::run(config, target, bauds, args, json, out),
        Command::Status(args) => servos::status(config, target, args, json, out),
        Command::Servo(command) => servo_tools::run(config, target, command, json, out),
        Command::Scan(args) => scan::run(config, target, bauds, args, json, out),
        Command::Torque(args) => servos::torque(config, target, args, json, out),
        Command::Reboot(args) => servos::reboot(config, target, args, json, out),
        Command::ClearFault(args) => servos::clear_fault(config, target, args, json, out),
        Command::Render(args) => render::run(config, args, out)
            .and_then(|code| written_json(json, code, args.output.as_deref(), out)),
        Command::Calibrate(step) => calibrate::run(config, target, step, json, out),
        Command::Setup(args) => setup::run(config, target, bauds, args, json, out),
        Command::Export(args) => export::urdf(config, args, out)
            .and_then(|code| written_json(json, code, args.output.as_deref(), out)),
        Command::Ports | Command::Completions { .. } | Command::Man(_) | Command::Import(_) => {
            handled_before_the_config()
        }
    }
}

/// Why a command that drives the arm refuses a leader arm (moved by hand,
/// its servos kept limp): nothing is sent.
fn leader_refusal(config: &armctl::config::ArmConfig, command: &Command) -> Option<String> {
    if config.role != armctl::config::Role::Leader {
        return None;
    }
    let drives = matches!(
        command,
        Command::Reach(_)
            | Command::Point(_)
            | Command::Pose(_)
            | Command::Grip(_)
            | Command::Replay(_)
            | Command::Teleop(_)
            | Command::Panel(_)
            | Command::Serve(_)
            | Command::Calibrate(calibrate::Step::Check)
    );
    drives.then(|| {
        format!(
            "{} is a leader arm (role = \"leader\"): it is moved by hand and its servos stay limp, so `armctl {}` does not drive it (nothing was sent). Read it with `armctl status`; `armctl torque on` makes it hold where it stands.",
            config.path.display(),
            command_name(command)
        )
    })
}

/// Why a command cannot keep `--json`'s promise (stdout carries only JSON):
/// it prints a document or a console there.
fn json_refusal(command: &Command) -> Option<String> {
    let to_stdout = |name: &str, what: &str| {
        format!("`armctl {name}` without -o prints {what} on stdout; give -o FILE, and --json prints where it went")
    };
    match command {
        Command::Completions { .. } => Some(
            "`armctl completions` prints a shell script, not JSON; drop --json".to_string(),
        ),
        Command::Man(_) => Some("`armctl man` prints a manual page, not JSON; drop --json".to_string()),
        Command::Sim(_) => Some(
            "`armctl sim`'s stdout is its console (the port on the first line, then the console's text); drop --json"
                .to_string(),
        ),
        Command::Render(args) if args.output.is_none() => Some(to_stdout("render", "the SVG")),
        Command::Export(args) if args.output.is_none() && args.needs_config() => {
            Some(to_stdout("export", "the file"))
        }
        Command::Import(args) if args.output.is_none() => {
            Some(to_stdout("import", "the config"))
        }
        _ => None,
    }
}

/// With `--json`, after a command that wrote a file: the line saying where.
fn written_json(
    json: bool,
    code: ExitCode,
    output: Option<&std::path::Path>,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if let (true, true, Some(path)) = (json, code == ExitCode::SUCCESS, output) {
        let line = report::WrittenOut {
            written: path.display().to_string(),
        };
        report::json_line(out, &line)?;
    }
    Ok(code)
}

/// For a config file that is not there: where armctl looked (a relative
/// path is taken from the working directory, so the default works only in
/// a checkout's top folder) and how to point it at one.
fn missing_config_hint(
    path: &std::path::Path,
    err: &armctl::config::ConfigError,
) -> Option<String> {
    let armctl::config::ConfigError::Read { source, .. } = err else {
        return None;
    };
    if source.kind() != std::io::ErrorKind::NotFound {
        return None;
    }
    let here =
        std::env::current_dir().map_or_else(|_| ".".to_string(), |d| d.display().to_string());
    let which = if path == std::path::Path::new(DEFAULT_CONFIG) {
        "the default config"
    } else {
        "the config"
    };
    Some(if path.is_relative() {
        format!(
            "{which} `{}` is looked for from the working directory, {here}; run armctl from the folder that holds `config/`, or give the file with -c (`armctl -c /path/to/arm.toml check`)",
            path.display()
        )
    } else {
        "give an existing config with -c (the shipped ones are in the checkout's `config/`; `armctl import urdf` makes one from a URDF)".to_string()
    })
}

/// Loads the config. A bad calibration file is no dead end: a calibration
/// step that measures afresh (`zero`, `range`, `check`) keeps it as `.bad`
/// and starts over; `calibrate show` shows it; every other command says how
/// to get out.
fn load_config(cli: &Cli) -> Result<ArmConfig, ExitCode> {
    let err = match ArmConfig::load(&cli.config) {
        Ok(c) => return Ok(c),
        Err(e) => e,
    };
    let (armctl::config::ConfigError::Calibration(bad), Command::Calibrate(step)) =
        (&err, &cli.command)
    else {
        say::error(&err.to_string());
        if let Some(hint) = missing_config_hint(&cli.config, &err) {
            eprintln!("  hint: {hint}");
        }
        if let armctl::config::ConfigError::Calibration(bad) = &err {
            eprintln!(
                "  hint: `armctl calibrate zero` (or `range`, `check`) starts over, keeping {} as {}",
                bad.file.display(),
                calibrate::bad_path(&bad.file).display()
            );
        }
        return Err(exit::Exit::Config.into());
    };
    if !step.measures_afresh() {
        say::error(&err.to_string());
        // The file as it is, for a person (not with --json: stdout is JSON).
        if matches!(step, calibrate::Step::Show) && !cli.json {
            let text = std::fs::read_to_string(&bad.file).unwrap_or_default();
            println!("{}: (not usable)\n{text}", bad.file.display());
        }
        eprintln!(
            "  hint: `armctl calibrate zero` (or `range`, `check`) starts over, keeping {} as {}",
            bad.file.display(),
            calibrate::bad_path(&bad.file).display()
        );
        return Err(exit::Exit::Config.into());
    }
    let kept = calibrate::bad_path(&bad.file);
    if let Err(e) = std::fs::rename(&bad.file, &kept) {
        say::error(&format!(
            "{err}\n  and it cannot be moved aside to {}: {e}",
            kept.display()
        ));
        return Err(exit::Exit::Config.into());
    }
    eprintln!(
        "warning: {err}\n  the calibration file was kept as {} and calibration starts over",
        kept.display()
    );
    ArmConfig::load(&cli.config).map_err(|e| {
        say::error(&e.to_string());
        exit::Exit::Config.into()
    })
}

/// `ports`, `completions` and `man` need no config and are handled first.
fn handled_before_the_config() -> crate::exit::CliResult<ExitCode> {
    exit::fail!("internal: this command is handled before the config is loaded")
}

/// Prints an error once and picks the exit code.
fn finish(result: crate::exit::CliResult<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        // A reader that went away (`armctl ... | head`) is not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            say::report(&e);
            e.exit().into()
        }
    }
}
