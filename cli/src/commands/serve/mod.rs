//! `armctl serve`: the arm as a ROS 2 node over zenoh, with no ROS
//! installation. It publishes `joint_states` at the control rate from one
//! multi-servo read a cycle, takes targets from `armctl/target_point`,
//! `armctl/target_pose` and `armctl/joint_command` through the same IK,
//! clamping and keep-out as the command line (the newest target wins), and
//! says once a second on `armctl/status` what it received and refused.
//! Ctrl-C or SIGTERM stops the arm where it is and leaves the network.

use crate::exit::BadInput;
use crate::{connect, signals};
use armctl::config::ArmConfig;
use armctl::motion::targets::{self, Mailbox};
use armctl::motion::{Cycle, Mover};
use armctl_node::{session, Checker, Identity, Node, Publishing};
use armctl_ros2::names;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

/// The largest control rate, Hz.
const MAX_RATE_HZ: f64 = 1000.0;
/// The highest ROS domain id.
const MAX_DOMAIN: u32 = 232;

/// `serve`'s options.
#[derive(clap::Args, Debug)]
pub(crate) struct ServeArgs {
    /// Joint states published (and targets taken) per second.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    rate: f64,
    /// ROS domain id, 0-232 (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "N")]
    domain: Option<u32>,
    /// The namespace of the node and its topics.
    #[arg(long, value_name = "NS", default_value = "/")]
    namespace: String,
    /// The node's name.
    #[arg(long, value_name = "NAME", default_value = "armctl")]
    node_name: String,
    /// A zenoh endpoint to connect to, e.g. tcp/192.168.1.5:7447 (repeatable;
    /// default: a router at tcp/localhost:7447, as rmw_zenoh's).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// A zenoh endpoint to listen on, e.g. tcp/0.0.0.0:7448 (repeatable;
    /// default: tcp/localhost:0).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// zenoh's own JSON5 configuration, read before the flags above.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
}

/// The domain: the flag, else `ROS_DOMAIN_ID`, else 0.
fn domain(args: &ServeArgs) -> Result<u32, BadInput> {
    let d = match args.domain {
        Some(d) => d,
        None => match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v.trim().parse().map_err(|_| {
                BadInput(format!(
                    "ROS_DOMAIN_ID={v:?} is not a domain id (0-{MAX_DOMAIN}); nothing was sent"
                ))
            })?,
            _ => 0,
        },
    };
    if d > MAX_DOMAIN {
        return Err(BadInput(format!(
            "domain {d} is above {MAX_DOMAIN}; nothing was sent"
        )));
    }
    Ok(d)
}

/// Runs `serve` until a signal.
pub(crate) fn run(
    config: &ArmConfig,
    target: &connect::Target,
    args: &ServeArgs,
) -> crate::exit::CliResult<ExitCode> {
    let rate_hz = rate(args)?;
    let id = identity(args)?;
    let zconfig = session::config(args.zenoh_config.as_deref(), &args.connect, &args.listen)?;
    let stop = signals::catch()?;
    // The network first: a session that cannot open leaves the arm as it
    // was. Targets that come in meanwhile wait in the mailbox (the newest).
    let mailbox = Mailbox::new();
    let node = Node::open(zconfig, &id, Checker::new(config), Arc::clone(&mailbox))?;
    let (_sim, arm) = connect::arm(config, target)?;
    // Torque on where the arm stands; every target goes through the
    // library's safe path from here.
    let mut mover = Mover::new(config, arm).map_err(crate::refusals::move_error)?;
    announce(&id, &node);
    let dofs = mover
        .arm()
        .servos()
        .iter()
        .map(|s| s.dof_name.clone())
        .collect();
    let mut publishing = Publishing::new(config, dofs, node, Arc::clone(&mailbox), id.name);
    let mut cycle = Cycle::paced(rate_hz).woken_by(mailbox.wake());
    let ended = targets::serve(&mut cycle, &mut mover, &mailbox, stop, &mut publishing);
    let stopped = crate::waiting::stop_text(mover.arm());
    let failure = publishing.failure.take();
    let closed = publishing.close();
    ended.map_err(|e| crate::refusals::move_error(e.error))?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    closed?;
    eprintln!(
        "armctl serve: stopped by {}; {stopped}, the node left the network",
        signals::name()
    );
    Ok(ExitCode::SUCCESS)
}

/// The control rate `--rate` asks for, Hz.
fn rate(args: &ServeArgs) -> Result<f64, BadInput> {
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= MAX_RATE_HZ) {
        return Err(BadInput(format!(
            "--rate must be in (0, {MAX_RATE_HZ}] Hz, got {}; nothing was sent",
            args.rate
        )));
    }
    Ok(args.rate)
}

/// Where and as what the node appears: domain, namespace, name, checked.
fn identity(args: &ServeArgs) -> Result<Identity, BadInput> {
    if args.node_name.contains('/') || names::namespace(&args.node_name).is_err() {
        return Err(BadInput(format!(
            "--node-name `{}` is not a ROS 2 node name; nothing was sent",
            args.node_name
        )));
    }
    Ok(Identity {
        domain: domain(args)?,
        namespace: names::namespace(&args.namespace)
            .map_err(|e| BadInput(format!("--namespace: {e}; nothing was sent")))?,
        name: args.node_name.clone(),
    })
}

/// Says that the node serves, and whether anyone is there yet.
fn announce(id: &Identity, node: &Node) {
    let session = node.session_id();
    match node.connections() {
        0 => eprintln!(
            "armctl serve: node `{}` serving (session {session}); no zenoh peer or router yet, waiting for peers",
            id.name
        ),
        n => eprintln!(
            "armctl serve: node `{}` serving (session {session}), {n} zenoh connection(s)",
            id.name
        ),
    }
}
