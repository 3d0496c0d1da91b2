//! The arm in a browser: one page and a WebSocket served from the process
//! that holds the bus (the same port lock, safe start, faults and
//! controlled stop as every front end): the arm drawn live, the servos'
//! health, jog, targets, recording and replay, calibration, and a STOP
//! always in view. Control needs the token of the page's address, one page
//! at a time, and a page that goes while it moves the arm stops it.
//!
//! A front end binds a [`Site`] first (an address in use leaves the arm as
//! it was), then connects the arm and hands it, in its [`Mover`], to
//! [`Site::serve_arm`] (or the bus alone to [`Site::serve_setup`], for
//! factory-new servos); this crate runs the control cycle
//! ([`armctl::motion::Cycle`]) on the caller's thread and the server on one
//! of its own.

mod calibrating;
mod control;
mod hub;
mod protocol;
mod server;
mod setting_up;
mod takes;

use armctl::config::ArmConfig;
use armctl::motion::{MoveError, Mover};
use armctl::servo::FamilyBus;
use protocol::{BoxInfo, DofInfo, Hello, ServoInfo, Zones};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The fastest state updates, a second (each one sync read of the servos).
pub const MAX_RATE_HZ: f64 = 200.0;

/// Why the panel could not serve, or stopped serving.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PanelError {
    /// The address could not be listened on (nothing was opened).
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// No token could be drawn, or no runtime made, for the server.
    #[error("the panel could not start: {0}")]
    Start(String),
    /// The server failed while it served.
    #[error("the panel's server: {0}")]
    Server(String),
    /// The arm's cycle failed: the arm was brought to a controlled stop.
    #[error(transparent)]
    Move(#[from] MoveError),
    /// What the front end does when the panel is ready failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Where the panel serves, for the front end to say.
#[derive(Debug, Clone)]
pub struct Serving {
    /// The page's address with the token that gives control.
    pub url: String,
    /// The address listened on.
    pub listen: SocketAddr,
    /// The token.
    pub token: String,
}

/// Where the panel serves, before it does: the runtime, the address
/// bound, the token.
pub struct Site {
    runtime: tokio::runtime::Runtime,
    listener: tokio::net::TcpListener,
    token: String,
}

impl Site {
    /// Listens on `listen` (port 0: one the system picks) with a fresh
    /// token; nothing else is opened.
    pub fn bind(listen: SocketAddr) -> Result<Site, PanelError> {
        let token = hub::token().map_err(|e| PanelError::Start(format!("no random token: {e}")))?;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| PanelError::Start(format!("the server's runtime: {e}")))?;
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind(listen))
            .map_err(|source| PanelError::Listen {
                addr: listen,
                source,
            })?;
        Ok(Site {
            runtime,
            listener,
            token,
        })
    }

    /// Where the page is: its address with the token, the address bound.
    pub fn serving(&self) -> Result<Serving, PanelError> {
        let listen = self.listener.local_addr()?;
        let host = if listen.ip().is_unspecified() {
            format!("127.0.0.1:{}", listen.port())
        } else {
            listen.to_string()
        };
        Ok(Serving {
            url: format!("http://{host}/?token={}", self.token),
            listen,
            token: self.token.clone(),
        })
    }

    /// Serves the arm held by `mover` at `rate_hz` state updates a second
    /// (1 to [`MAX_RATE_HZ`]), recording into and replaying from the
    /// folder `recordings` (the page names files there, never a path),
    /// until `stop`; `ready` is told where once the page can be opened.
    /// The arm comes to rest (a controlled stop) whatever ends it.
    pub fn serve_arm<'c>(
        self,
        config: &'c ArmConfig,
        mover: &mut Mover<'c, FamilyBus>,
        recordings: PathBuf,
        rate_hz: f64,
        stop: &AtomicBool,
        ready: impl FnOnce(&Serving) -> std::io::Result<()>,
    ) -> Result<(), PanelError> {
        let hello = serde_json::to_value(hello(config, mover, rate_hz))
            .map_err(|e| PanelError::Start(e.to_string()))?;
        self.serve(hello, ready, |hub, orders| {
            Ok(control::Loop::new(config, hub, recordings).run(mover, orders, stop, rate_hz)?)
        })
    }

    /// Serves the bus alone, for setting up factory-new servos one at a
    /// time (their ids, baud and Return Delay Time, as `armctl setup`),
    /// looking for each at `bauds`, until `stop`; nothing moves.
    pub fn serve_setup(
        self,
        config: &ArmConfig,
        bus: &mut FamilyBus,
        bauds: &[u32],
        stop: &AtomicBool,
        ready: impl FnOnce(&Serving) -> std::io::Result<()>,
    ) -> Result<(), PanelError> {
        self.serve(setting_up::hello(config), ready, |hub, orders| {
            setting_up::run(config, bus, bauds, hub, orders, stop);
            Ok(())
        })
    }

    /// Says where the page is, serves it on a thread of its own while
    /// `work` holds the bus on this one, and stops serving when it ends.
    fn serve(
        self,
        hello: serde_json::Value,
        ready: impl FnOnce(&Serving) -> std::io::Result<()>,
        work: impl FnOnce(
            &hub::Hub,
            &std::sync::mpsc::Receiver<hub::FromPage>,
        ) -> Result<(), PanelError>,
    ) -> Result<(), PanelError> {
        let serving = self.serving()?;
        let Site {
            runtime,
            listener,
            token,
        } = self;
        let (hub, orders) = hub::Hub::new(hello, token);
        let hub = Arc::new(hub);
        ready(&serving)?;
        let (quit, quitting) = tokio::sync::oneshot::channel();
        std::thread::scope(|scope| {
            let server_hub = Arc::clone(&hub);
            let server = scope
                .spawn(move || runtime.block_on(server::serve(listener, server_hub, quitting)));
            let ran = work(&hub, &orders);
            let _ = quit.send(());
            let served = server
                .join()
                .map_err(|_| PanelError::Server("its thread panicked".to_string()))?;
            ran?;
            served.map_err(|e| PanelError::Server(e.to_string()))
        })
    }
}

/// The arm as the page draws and lists it.
fn hello(config: &ArmConfig, mover: &Mover<'_, FamilyBus>, rate_hz: f64) -> Hello {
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
