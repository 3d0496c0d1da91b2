//! What the node does each cycle of the library's target loop
//! ([`armctl::motion::targets::serve`]): joint states out from the cycle's
//! read, once a second the status; targets arrive through the node's
//! subscriptions and the loop sends each the moment it arrives. A failure
//! of the network stops the arm and ends the loop with the error.

use crate::node::Node;
use crate::NodeError;
use armctl::config::ArmConfig;
use armctl::motion::targets::{unix_now_ns, GripperJoint, LatencySummary, Mailbox};
use armctl::motion::Flow;
use armctl::servo::MotionReading;
use armctl_ros2::msg::{Header, JointState, Time};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often the status is published.
const STATUS_PERIOD: Duration = Duration::from_secs(1);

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
    joint_states: u64,
    targets_sent: u64,
    not_reached: u64,
    /// Publish to Sync Write, over the targets that said when they were
    /// published.
    latency: Option<Latency>,
    last_rejection: Option<&'a str>,
}

/// The latency figures, as the status says them.
#[derive(serde::Serialize)]
struct Latency {
    count: usize,
    median_ms: f64,
    p99_ms: f64,
}

impl From<LatencySummary> for Latency {
    fn from(s: LatencySummary) -> Latency {
        Latency {
            count: s.count,
            median_ms: s.median_ms,
            p99_ms: s.p99_ms,
        }
    }
}

/// The node, and what it publishes each cycle.
pub struct Publishing {
    node: Node,
    mailbox: Arc<Mailbox>,
    /// The node's name, for the status.
    name: String,
    /// The joint state published each cycle, kept between cycles: its
    /// frame and names (the servo-driven DOFs in the order of the arm's
    /// servos, then the gripper) are set once, the rest from each read.
    state: JointState,
    /// The gripper's joint, if the arm has one.
    gripper: Option<GripperJoint>,
    joint_states: u64,
    /// When the status was last published.
    reported: Instant,
    /// zenoh connections when last reported.
    connected: usize,
    /// The network's failure that ended the loop.
    pub failure: Option<NodeError>,
}

impl Publishing {
    /// Publishes for `config`'s arm on `node`, whose targets `mailbox` files.
    pub fn new(
        config: &ArmConfig,
        servo_dofs: Vec<String>,
        node: Node,
        mailbox: Arc<Mailbox>,
        name: String,
    ) -> Publishing {
        let gripper = GripperJoint::of(config);
        let state = JointState {
            header: Header {
                frame_id: config.ros_base_frame.clone(),
                ..Header::default()
            },
            name: servo_dofs
                .into_iter()
                .chain(gripper.iter().map(|g| g.name().to_string()))
                .collect(),
            ..JointState::default()
        };
        let connected = node.connections();
        Publishing {
            node,
            mailbox,
            name,
            state,
            gripper,
            joint_states: 0,
            reported: Instant::now(),
            connected,
            failure: None,
        }
    }

    /// Leaves the network: the node's tokens go.
    pub fn close(self) -> Result<(), NodeError> {
        self.node.close()
    }

    fn publish(&mut self, reading: &MotionReading) -> Result<(), NodeError> {
        fill(&mut self.state, reading, self.gripper.as_ref());
        self.node.publish_joint_state(&self.state)?;
        self.joint_states += 1;
        if self.reported.elapsed() >= STATUS_PERIOD {
            self.reported = Instant::now();
            self.report()?;
        }
        Ok(())
    }

    /// Publishes the status, and says on stderr when the number of zenoh
    /// connections changed.
    fn report(&mut self) -> Result<(), NodeError> {
        let now = self.node.connections();
        if now != self.connected {
            eprintln!("armctl serve: {now} zenoh connection(s)");
            self.connected = now;
        }
        let session = self.node.session_id();
        let text = {
            let inbox = self.mailbox.lock();
            let c = &inbox.counts;
            serde_json::to_string(&Status {
                node: &self.name,
                session: &session,
                connections: now,
                received: c.received,
                accepted: c.accepted,
                rejected: c.rejected,
                rejected_by_reason: &c.by_reason,
                superseded: c.superseded,
                joint_states: self.joint_states,
                targets_sent: c.targets_sent,
                not_reached: c.not_reached,
                latency: inbox.latency.summary().map(Latency::from),
                last_rejection: c.last_rejection.as_deref(),
            })?
        };
        self.node.publish_status(text)
    }
}

impl armctl::motion::targets::Outlet for Publishing {
    fn cycle(&mut self, reading: &MotionReading) -> Flow {
        match self.publish(reading) {
            Ok(()) => Flow::Continue,
            Err(e) => {
                self.failure = Some(e);
                Flow::Stop
            }
        }
    }

    fn refused(&mut self, text: &str) {
        eprintln!("armctl serve: rejected {text}");
    }
}

/// The joint state of one read, into `js` (its names and frame already
/// set): positions, velocities, and efforts as Present Current in amperes
/// (NaN for a servo that does not sense current; none at all when no servo
/// does); the gripper last, in its joint's unit.
fn fill(js: &mut JointState, m: &MotionReading, gripper: Option<&GripperJoint>) {
    js.header.stamp = Time::from_nanos(unix_now_ns());
    js.position.clone_from(&m.position_rad);
    js.velocity.clone_from(&m.velocity_rad_s);
    js.effort.clear();
    let grip = gripper.map(|g| {
        // Named, so always a value: NaN had the read not included it.
        let (p, v) = m
            .gripper
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |s| g.state(s));
        (p, v, m.gripper.and_then(|s| s.current_a))
    });
    if let Some((p, v, _)) = grip {
        js.position.push(p);
        js.velocity.push(v);
    }
    let currents = m.current_a.iter().copied().chain(grip.map(|(_, _, c)| c));
    if currents.clone().any(|c| c.is_some()) {
        js.effort.extend(currents.map(|c| c.unwrap_or(f64::NAN)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armctl::config::ArmConfig;
    use armctl::servo::ServoMotionReading;

    #[test]
    fn a_joint_state_is_filled_again_each_cycle_the_gripper_last() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/wx250s.toml");
        let config = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let gripper = GripperJoint::of(&config);
        let m = MotionReading {
            position_rad: vec![0.1, 0.2],
            velocity_rad_s: vec![1.0, 2.0],
            current_a: vec![Some(0.5), None],
            gripper: Some(ServoMotionReading {
                position_rad: 0.3,
                velocity_rad_s: 3.0,
                current_a: None,
            }),
        };
        let mut js = JointState::default();
        for _ in 0..3 {
            fill(&mut js, &m, gripper.as_ref());
        }
        assert_eq!(js.position, [0.1, 0.2, 0.3]);
        assert_eq!(js.velocity, [1.0, 2.0, 3.0]);
        assert_eq!(js.effort.len(), 3);
        assert_eq!(js.effort[0], 0.5);
        assert!(js.effort[1].is_nan() && js.effort[2].is_nan());
        assert!(js.header.stamp.sec > 0);
        // No servo senses current: no efforts at all.
        let quiet = MotionReading {
            current_a: vec![None, None],
            ..m
        };
        fill(&mut js, &quiet, gripper.as_ref());
        assert!(js.effort.is_empty());
        assert_eq!(js.position.len(), 3);
    }
}
