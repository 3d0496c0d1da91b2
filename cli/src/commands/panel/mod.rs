//! `armctl panel`: the arm in a browser. One page and a WebSocket served
//! from the process that holds the bus (the same port lock, safe start,
//! faults and controlled stop as every command): the arm drawn live, the
//! servos' health, jog, targets and a STOP always in view. It listens on
//! loopback unless told otherwise; control needs the token it prints, one
//! page at a time, and a page that goes while it moves the arm stops it.

mod calibrating;
mod control;
mod hub;
mod protocol;
mod server;
mod setting_up;
mod takes;

use crate::exit::BadInput;
use crate::{connect, signals};
use armctl::config::ArmConfig;
use armctl::motion::Mover;
use protocol::{BoxInfo, DofInfo, Hello, ServoInfo, Zones};
use std::io::Write;
use std::net::SocketAddr;
use std::process::ExitCode;
use std::sync::Arc;

/// The fastest state updates, a second.
const MAX_RATE_HZ: f64 = 200.0;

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
struct Serving<'a> {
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
    let token = hub::token().map_err(|e| anyhow::anyhow!("no random token: {e}"))?;
    let stop = signals::catch()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("the server's runtime: {e}"))?;
    // The address first: one in use leaves the arm as it was.
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(args.listen))
        .map_err(|e| {
            BadInput(format!(
                "cannot listen on {}: {e} (another program there? give --listen 127.0.0.1:PORT); nothing was sent",
                args.listen
            ))
        })?;
    let listen = listener.local_addr()?;
    if !listen.ip().is_loopback() {
        eprintln!(
            "warning: the panel listens on {listen}: any computer that reaches this one sees the arm (controlling it needs the token)"
        );
    }
    let site = Site {
        runtime,
        listener,
        token,
        open: args.open,
        name: config.name.clone(),
    };
    if args.setup {
        // Only the bus: factory-new servos do not answer as the arm's.
        let mut connection = connect::open(config, target)?;
        site.serve(setting_up::hello(config), json_out, out, |hub, orders| {
            let family = config.bus.family;
            let rates = bauds.map_or_else(|| family.bauds().to_vec(), |b| b.rates(family));
            setting_up::run(config, &mut connection.bus, &rates, hub, orders, stop);
            eprintln!("armctl panel: stopped (nothing moved)");
            Ok(())
        })?;
        return Ok(ExitCode::SUCCESS);
    }
    let (_held, arm) = connect::arm(config, target)?;
    // Torque on where the arm stands; every move through the safe path.
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    let hello = serde_json::to_value(hello(config, &mover, args.rate))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    site.serve(hello, json_out, out, |hub, orders| {
        let mut looped = control::Loop::new(config, hub, args.recordings.clone());
        let ran = looped.run(&mut mover, orders, stop, args.rate);
        eprintln!(
            "armctl panel: stopped; {}",
            crate::waiting::stop_text(mover.arm())
        );
        ran
    })?;
    Ok(ExitCode::SUCCESS)
}

/// Where the panel serves, before it does: the runtime, the address bound,
/// the token.
struct Site {
    runtime: tokio::runtime::Runtime,
    listener: tokio::net::TcpListener,
    token: String,
    open: bool,
    name: String,
}

impl Site {
    /// Says where the page is, serves it on a thread of its own while
    /// `work` holds the bus on this one, and stops serving when it ends.
    fn serve(
        self,
        hello: serde_json::Value,
        json_out: bool,
        out: &mut dyn Write,
        work: impl FnOnce(
            &hub::Hub,
            &std::sync::mpsc::Receiver<hub::FromPage>,
        ) -> crate::exit::CliResult<()>,
    ) -> crate::exit::CliResult<()> {
        let Site {
            runtime,
            listener,
            token,
            open,
            name,
        } = self;
        let listen = listener.local_addr()?;
        let (hub, orders) = hub::Hub::new(hello, token.clone());
        let hub = Arc::new(hub);
        let host = if listen.ip().is_unspecified() {
            format!("127.0.0.1:{}", listen.port())
        } else {
            listen.to_string()
        };
        let url = format!("http://{host}/?token={token}");
        eprintln!("armctl panel: serving {name} at {url}");
        eprintln!(
            "armctl panel: the token in that address gives control; Ctrl-C stops the arm and the panel"
        );
        if json_out {
            crate::report::json_line(
                out,
                &Serving {
                    url: &url,
                    listen: listen.to_string(),
                    token: &token,
                },
            )?;
        }
        out.flush()?;
        if open {
            open_browser(&url);
        }
        let (quit, quitting) = tokio::sync::oneshot::channel();
        std::thread::scope(|scope| {
            let server_hub = Arc::clone(&hub);
            let server = scope
                .spawn(move || runtime.block_on(server::serve(listener, server_hub, quitting)));
            let ran = work(&hub, &orders);
            let _ = quit.send(());
            let served = server
                .join()
                .map_err(|_| anyhow::anyhow!("the panel's server failed"))?;
            ran?;
            served.map_err(|e| anyhow::anyhow!("the panel's server: {e}"))?;
            Ok(())
        })
    }
}

/// The arm as the page draws and lists it.
fn hello(config: &ArmConfig, mover: &Mover<'_, armctl::servo::FamilyBus>, rate_hz: f64) -> Hello {
    let arm = mover.arm();
    let home = config.skeleton.home_angles();
    let family = config.bus.family.to_string();
    let dofs = arm
        .servos()
        .iter()
        .map(|s| DofInfo {
            name: s.dof_name.clone(),
            min_deg: s.joint_limits.min_rad.to_degrees(),
            max_deg: s.joint_limits.max_rad.to_degrees(),
            home_deg: home.get(s.dof).to_degrees(),
        })
        .collect();
    let servos = arm
        .servos()
        .iter()
        .map(|s| ServoInfo {
            id: s.spec.id,
            dof: s.dof_name.clone(),
            model: s.spec.model.name().to_string(),
            family: family.clone(),
        })
        .chain(arm.gripper().map(|g| ServoInfo {
            id: g.spec.id,
            dof: g.name.clone(),
            model: g.spec.model.name().to_string(),
            family: family.clone(),
        }))
        .collect();
    let gripper = arm.gripper().map(|g| ServoInfo {
        id: g.spec.id,
        dof: g.name.clone(),
        model: g.spec.model.name().to_string(),
        family: family.clone(),
    });
    let joints = config.skeleton.joints();
    let mut bones: Vec<[usize; 2]> = joints
        .iter()
        .enumerate()
        .filter_map(|(i, j)| j.parent.map(|p| [p.0, i]))
        .collect();
    bones.push([config.ik.effector.0, joints.len()]);
    let zones = Zones {
        floor_z_m: config.workspace.floor_z_m,
        boxes: config
            .workspace
            .boxes
            .iter()
            .map(|b| BoxInfo {
                name: b.name.clone(),
                min: b.min_m.to_array(),
                max: b.max_m.to_array(),
            })
            .collect(),
    };
    Hello {
        kind: "hello",
        arm: config.name.clone(),
        family,
        dofs,
        servos,
        gripper,
        bones,
        zones,
        reach_m: config.chain().map(|c| c.reach_m()).unwrap_or(0.5),
        orientation: match armctl::motion::teleop::OrientationKept::of(config) {
            Ok(armctl::motion::teleop::OrientationKept::Full) => "full",
            Ok(armctl::motion::teleop::OrientationKept::Axis) => "axis",
            _ => "none",
        },
        rate_hz,
        control: false,
        why: None,
    }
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
