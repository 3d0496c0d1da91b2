//! `armctl serve`: the arm as a ROS 2 node over zenoh, with no ROS
//! installation. It publishes `joint_states` at the control rate from one
//! multi-servo read a cycle, takes targets from `armctl/target_point`,
//! `armctl/target_pose` and `armctl/joint_command` through the same IK,
//! clamping and keep-out as the command line (the newest target wins), and
//! says once a second on `armctl/status` what it received and refused.
//! Ctrl-C or SIGTERM stops the arm where it is and leaves the network.

mod inbox;
mod latency;
mod node;
mod session;

use super::exit::BadInput;
use super::{connect, keepout, signals};
use armctl::config::ArmConfig;
use armctl::ik::{Goal, Options, Orientation, PoseGoal, PoseSolver, SolverKind};
use armctl::ros2::msg::{Header, JointState, Time};
use armctl::ros2::names;
use armctl::servo::{Motion, HEALTH_CHECK_PERIOD};
use armctl::skeleton::Pose;
use inbox::{Checker, Inbox, Rejection, Target};
use latency::Latencies;
use node::{Identity, Node};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// The largest control rate, Hz.
const MAX_RATE_HZ: f64 = 1000.0;
/// How often the status is published.
const STATUS_PERIOD: Duration = Duration::from_secs(1);
/// The orientation tolerance of pose targets, radians (the command line's
/// default 0.1°).
const POSE_TOLERANCE_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;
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

/// What the loop counts besides the inbox.
#[derive(Debug, Default, serde::Serialize)]
struct Sent {
    /// Joint states published.
    joint_states: u64,
    /// Targets sent to the servos.
    targets_sent: u64,
    /// Of those, the ones out of reach (the closest pose was sent).
    not_reached: u64,
}

/// The status line published once a second.
#[derive(serde::Serialize)]
struct Status<'a> {
    node: &'a str,
    session: &'a str,
    connections: usize,
    received: u64,
    accepted: u64,
    rejected: u64,
    rejected_by_reason: &'a BTreeMap<&'static str, u64>,
    superseded: u64,
    #[serde(flatten)]
    sent: &'a Sent,
    /// Publish to Sync Write, over the targets that said when they were
    /// published.
    latency: Option<latency::Summary>,
    last_rejection: Option<&'a str>,
}

/// Runs `serve` until a signal.
pub(crate) fn run(
    config: &ArmConfig,
    target: &connect::Target,
    args: &ServeArgs,
) -> anyhow::Result<ExitCode> {
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= MAX_RATE_HZ) {
        return Err(BadInput(format!(
            "--rate must be in (0, {MAX_RATE_HZ}] Hz, got {}; nothing was sent",
            args.rate
        ))
        .into());
    }
    let id = Identity {
        domain: domain(args)?,
        namespace: names::namespace(&args.namespace)
            .map_err(|e| BadInput(format!("--namespace: {e}; nothing was sent")))?,
        name: args.node_name.clone(),
    };
    if args.node_name.contains('/') || names::namespace(&args.node_name).is_err() {
        return Err(BadInput(format!(
            "--node-name `{}` is not a ROS 2 node name; nothing was sent",
            args.node_name
        ))
        .into());
    }
    let zconfig = session::config(args.zenoh_config.as_deref(), &args.connect, &args.listen)?;
    let stop = signals::catch()?;
    // The network first: a session that cannot open leaves the arm as it
    // was. Targets that come in meanwhile wait in the inbox (the newest).
    let inbox = Arc::new((Mutex::new(Inbox::default()), Condvar::new()));
    let node = Node::open(zconfig, &id, Checker::new(config), Arc::clone(&inbox))?;
    let (mut arm, _sim) = connect::arm(config, target)?;
    let chain = config.chain()?;
    let mut current = arm.read_pose(&config.skeleton.home_pose())?;
    arm.set_torque(true, None)?;
    let session = node.session_id();
    let mut connected = node.connections();
    if connected == 0 {
        eprintln!(
            "armctl serve: node `{}` serving (session {session}); no zenoh peer or router yet, waiting for peers",
            id.name
        );
    } else {
        eprintln!(
            "armctl serve: node `{}` serving (session {session}), {connected} zenoh connection(s)",
            id.name
        );
    }
    let mut server = Server {
        config,
        chain: &chain,
        options: Options {
            tolerance_m: config.ik.tolerance_m,
            max_passes: config.ik.max_passes,
            extensions: true,
        },
        point_solver: SolverKind::Improved.build(),
        pose_solver: PoseSolver::new(),
        sent: Sent::default(),
        latency: Latencies::default(),
    };
    let names: Vec<String> = arm.servos().iter().map(|s| s.dof_name.clone()).collect();
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let mut motion = Motion::default();
    let mut node = node;
    let (mut checked, mut reported) = (Instant::now(), Instant::now());
    let mut next = Instant::now();
    let (lock, wake) = &*inbox;
    let ended = loop {
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            break arm.stop().map(|_| ()).map_err(anyhow::Error::from);
        }
        // The control cycle: joint states, health, status.
        if Instant::now() >= next {
            if let Err(e) = arm.read_motion_into(&mut motion) {
                break Err(arm.halt_for(e).into());
            }
            let js = joint_state(config, &names, &motion);
            node.publish_joint_state(&js)?;
            server.sent.joint_states += 1;
            if checked.elapsed() >= HEALTH_CHECK_PERIOD {
                checked = Instant::now();
                if let Err(e) = arm.check_health() {
                    break Err(arm.halt_for(e).into());
                }
            }
            if reported.elapsed() >= STATUS_PERIOD {
                reported = Instant::now();
                let now = node.connections();
                if now != connected {
                    eprintln!("armctl serve: {now} zenoh connection(s)");
                    connected = now;
                }
                let text = {
                    let i = lock.lock().unwrap_or_else(PoisonError::into_inner);
                    serde_json::to_string(&Status {
                        node: &id.name,
                        session: &session,
                        connections: now,
                        received: i.received,
                        accepted: i.accepted,
                        rejected: i.rejected,
                        rejected_by_reason: &i.by_reason,
                        superseded: i.superseded,
                        sent: &server.sent,
                        latency: server.latency.summary(),
                        last_rejection: i.last_rejection.as_deref(),
                    })?
                };
                node.publish_status(text)?;
            }
            next += period;
            // Behind by more than a cycle: start afresh rather than burst.
            next = next.max(Instant::now());
        }
        // Until the next cycle, a target is taken the moment it arrives.
        let taken = {
            let guard = lock.lock().unwrap_or_else(PoisonError::into_inner);
            let wait = next.saturating_duration_since(Instant::now());
            let (mut guard, _) = wake
                .wait_timeout_while(guard, wait, |i| !i.has_target())
                .unwrap_or_else(PoisonError::into_inner);
            guard.take()
        };
        if let Some((t, sent_ns)) = taken {
            match server.pose_for(&t, &current) {
                Ok(pose) => match arm.command(&pose) {
                    Ok(_) => {
                        current = pose;
                        server.sent.targets_sent += 1;
                        if let Some(ns) = sent_ns.filter(|&ns| ns > 0) {
                            server.latency.record((node::now_ns() - ns) as f64 * 1e-6);
                        }
                    }
                    Err(e) => break Err(arm.halt_for(e).into()),
                },
                Err(r) => lock
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .refuse("target", r),
            }
        }
    };
    let closed = node.close();
    ended?;
    closed?;
    eprintln!(
        "armctl serve: stopped by {}; the arm holds where it was, the node left the network",
        signals::name()
    );
    Ok(ExitCode::SUCCESS)
}

/// A joint state from one read: DOF names, positions, velocities, and
/// efforts as Present Current in amperes (NaN for a servo that does not
/// sense current; none at all when no servo does).
fn joint_state(config: &ArmConfig, names: &[String], m: &Motion) -> JointState {
    let effort = if m.current_a.iter().any(Option::is_some) {
        m.current_a.iter().map(|c| c.unwrap_or(f64::NAN)).collect()
    } else {
        Vec::new()
    };
    JointState {
        header: Header {
            stamp: Time::from_nanos(node::now_ns()),
            frame_id: config.ros_base_frame.clone(),
        },
        name: names.to_vec(),
        position: m.position_rad.clone(),
        velocity: m.velocity_rad_s.clone(),
        effort,
    }
}

/// The solvers and what the loop counts.
struct Server<'a> {
    config: &'a ArmConfig,
    chain: &'a armctl::ik::Chain,
    options: Options,
    point_solver: Box<dyn armctl::ik::Solver>,
    pose_solver: PoseSolver,
    sent: Sent,
    latency: Latencies,
}

fn refusal(reason: &'static str, text: String) -> Rejection {
    Rejection { reason, text }
}

impl Server<'_> {
    /// The pose to send for `t`, from `current`: solved (IK, keep-out) or
    /// set (joints), or why not.
    fn pose_for(&mut self, t: &Target, current: &Pose) -> Result<Pose, Rejection> {
        let config = self.config;
        let admits = |p: &Pose| config.keeps_out(p);
        let solution = match t {
            Target::Point(p) | Target::Pose(p, _) => {
                if let Err(e) = keepout::check_target(config, *p) {
                    return Err(refusal("in_keep_out_zone", e.0));
                }
                let found = match t {
                    Target::Pose(_, q) => self
                        .pose_solver
                        .solve_admitting(
                            self.chain,
                            &PoseGoal {
                                position: *p,
                                orientation: Orientation::Full(*q),
                            },
                            current,
                            &self.options,
                            POSE_TOLERANCE_RAD,
                            &admits,
                        )
                        .map(|f| f.solution),
                    _ => self.point_solver.solve_admitting(
                        self.chain,
                        Goal::Reach(*p),
                        current,
                        &self.options,
                        &admits,
                    ),
                };
                found.map_err(|e| refusal("no_answer", e.to_string()))?
            }
            Target::Joints(angles) => {
                let mut pose = current.clone();
                for &(id, a) in angles {
                    pose.set(id, a);
                }
                return match config.intrusion(&pose) {
                    Some(i) => Err(refusal("keep_out", format!("the pose enters a zone: {i}"))),
                    None => Ok(pose),
                };
            }
        };
        if let Some(i) = config.intrusion(&solution.pose) {
            return Err(refusal(
                "keep_out",
                format!("every answer found enters a keep-out zone ({i})"),
            ));
        }
        if !solution.reached {
            self.sent.not_reached += 1;
        }
        Ok(solution.pose)
    }
}
