//! `armctl panel`: the arm in a browser (`armctl-panel`). It listens on
//! loopback unless told otherwise; control needs the token it prints, one
//! page at a time, and a page that goes while it moves the arm stops it.
//! This shell checks the arguments, binds the address before the arm is
//! touched, connects the arm as every command does, and says where the
//! page is.

use crate::exit::BadInput;
use crate::{connect, signals};
use armctl::config::ArmConfig;
use armctl::motion::Mover;
use armctl_panel::{PanelError, Serving, Site, MAX_RATE_HZ};
use std::io::Write;
use std::net::SocketAddr;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct PanelArgs {
    /// Where to listen: loopback unless told (any other address lets the
    /// network see the page: a warning says so).
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8080")]
    listen: SocketAddr,

    /// Open the page in the desktop's browser.
    #[arg(long)]
    open: bool,

    /// State updates a second (each one sync read of the servos).
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    rate: f64,

    /// The folder the page records into and replays from (it names files
    /// there, never a path).
    #[arg(long, value_name = "DIR", default_value = ".")]
    recordings: std::path::PathBuf,

    /// Set up factory-new servos from the page (their ids, baud and Return
    /// Delay Time, one at a time, as `armctl setup`) instead of driving
    /// the arm: only the bus is opened.
    #[arg(long)]
    pub(crate) setup: bool,
}

/// What `--json` says once the panel serves.
#[derive(serde::Serialize)]
struct ServingLine<'a> {
    url: &'a str,
    listen: String,
    token: &'a str,
}

/// `bauds`: with `--setup`, the global `--baud LIST|all` to scan (default
/// all the family's).
pub(crate) fn run(
    config: &ArmConfig,
    target: &connect::Target,
    bauds: Option<&crate::baud::Bauds>,
    args: &PanelArgs,
    json_out: bool,
    out: &mut dyn Write,
) -> crate::exit::CliResult<ExitCode> {
    if !(args.rate.is_finite() && args.rate >= 1.0 && args.rate <= MAX_RATE_HZ) {
        return Err(BadInput(format!(
            "--rate must be 1 to {MAX_RATE_HZ} Hz, got {}; nothing was sent",
            args.rate
        ))
        .into());
    }
    if !args.recordings.is_dir() {
        return Err(BadInput(format!(
            "--recordings {}: not a folder; nothing was sent",
            args.recordings.display()
        ))
        .into());
    }
    let stop = signals::catch()?;
    if let (true, Some(b)) = (args.setup, bauds) {
        b.check_for(&[config.bus.family]).map_err(BadInput)?;
    }
    // The address first: one in use leaves the arm as it was.
    let site = Site::bind(args.listen).map_err(|e| match e {
        PanelError::Listen { .. } => BadInput(format!(
            "{e} (another program there? give --listen 127.0.0.1:PORT); nothing was sent"
        ))
        .into(),
        other => panel_error(other),
    })?;
    let listen = site.serving().map_err(panel_error)?.listen;
    if !listen.ip().is_loopback() {
        eprintln!(
            "warning: the panel listens on {listen}: any computer that reaches this one sees the arm (controlling it needs the token)"
        );
    }
    let ready =
        |serving: &Serving| say_where(&config.name, serving, args.setup, args.open, json_out, out);
    if args.setup {
        // Only the bus: factory-new servos do not answer as the arm's.
        let mut connection = connect::open(config, target)?;
        let family = config.bus.family;
        let rates = bauds.map_or_else(|| family.bauds().to_vec(), |b| b.rates(family));
        let served = site.serve_setup(config, &mut connection.bus, &rates, stop, ready);
        eprintln!("armctl panel: stopped (nothing moved)");
        served.map_err(panel_error)?;
        return Ok(ExitCode::SUCCESS);
    }
    let (_held, arm) = connect::arm(config, target)?;
    // Torque on where the arm stands; every move through the safe path.
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    let served = site.serve_arm(
        config,
        &mut mover,
        args.recordings.clone(),
        args.rate,
        stop,
        ready,
    );
    eprintln!(
        "armctl panel: stopped; {}",
        crate::waiting::stop_text(mover.arm())
    );
    served.map_err(panel_error)?;
    Ok(ExitCode::SUCCESS)
}

/// The panel's error as the command line's: the arm's cycle's through the
/// exit-code table, the rest a failure.
fn panel_error(e: PanelError) -> crate::exit::CliError {
    match e {
        PanelError::Move(e) => crate::refusals::move_error(e),
        other => crate::exit::CliError::Failure(other.into()),
    }
}

/// Says where the page is (and, with `--json`, a line of it), and opens it
/// with `--open`.
fn say_where(
    name: &str,
    serving: &Serving,
    setting_up: bool,
    open: bool,
    json_out: bool,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    eprintln!("armctl panel: serving {name} at {}", serving.url);
    let stops = if setting_up {
        "the panel"
    } else {
        "the arm and the panel"
    };
    eprintln!("armctl panel: the token in that address gives control; Ctrl-C stops {stops}");
    if json_out {
        let line = ServingLine {
            url: &serving.url,
            listen: serving.listen.to_string(),
            token: &serving.token,
        };
        serde_json::to_writer(&mut *out, &line)?;
        writeln!(out)?;
    }
    out.flush()?;
    if open {
        open_browser(&serving.url);
    }
    Ok(())
}

/// Opens `url` in the desktop's browser, if there is one.
fn open_browser(url: &str) {
    let opened = std::process::Command::new("xdg-open")
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = opened {
        eprintln!("warning: --open: no browser started ({e}); open {url} by hand");
    }
}
