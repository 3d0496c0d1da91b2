//! The control loop of `serve`: a cycle at the control rate (one read of
//! every servo, joint states out, the health check, once a second the
//! status), and between cycles each target taken the moment it arrives,
//! solved and sent. Any servo fault stops every servo and ends the loop.

use super::gripper::GripperJoint;
use super::inbox::{Inbox, Target};
use super::latency;
use super::node::{self, Node};
use super::{Sent, Server};
use crate::exit::CliError;
use armctl::motion::Mover;
use armctl::servo::{FamilyBus, MotionReading, HEALTH_CHECK_PERIOD};
use armctl_ros2::msg::{Header, JointState, Time};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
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
    #[serde(flatten)]
    sent: &'a Sent,
    /// Publish to Sync Write, over the targets that said when they were
    /// published.
    latency: Option<latency::Summary>,
    last_rejection: Option<&'a str>,
}

/// The arm (moved through the library's safe path), the node and the
/// loop's clocks.
pub(super) struct Control<'a> {
    mover: Mover<'a, FamilyBus>,
    node: Node,
    inbox: Arc<(Mutex<Inbox>, Condvar)>,
    server: Server<'a>,
    /// The node's name, for the status.
    name: String,
    /// The joint state published each cycle, kept between cycles: its
    /// frame and names (the servo-driven DOFs in the order of the arm's
    /// servos, then the gripper) are set once, the rest from each read.
    state: JointState,
    /// The gripper's joint, if the arm has one.
    gripper: Option<GripperJoint>,
    motion: MotionReading,
    period: Duration,
    /// When the next cycle is due.
    next: Instant,
    /// When the health was last checked, and the status last published.
    checked: Instant,
    reported: Instant,
    /// zenoh connections when last reported.
    connected: usize,
}

impl<'a> Control<'a> {
    /// A loop over the arm of `mover` (torque on) and `node`, whose
    /// subscriptions file targets in `inbox`; a cycle each `period`.
    pub(super) fn new(
        mover: Mover<'a, FamilyBus>,
        node: Node,
        inbox: Arc<(Mutex<Inbox>, Condvar)>,
        server: Server<'a>,
        period: Duration,
        name: String,
    ) -> Control<'a> {
        let gripper = GripperJoint::of(server.config);
        let state = JointState {
            header: Header {
                frame_id: server.config.ros_base_frame.clone(),
                ..Header::default()
            },
            name: mover
                .arm()
                .servos()
                .iter()
                .map(|s| s.dof_name.clone())
                .chain(gripper.iter().map(|g| g.name().to_string()))
                .collect(),
            ..JointState::default()
        };
        let connected = node.connections();
        let now = Instant::now();
        Control {
            mover,
            node,
            inbox,
            server,
            name,
            state,
            gripper,
            motion: MotionReading::default(),
            period,
            next: now,
            checked: now,
            reported: now,
            connected,
        }
    }

    /// Runs until `stop` is set (then brings the arm to a controlled stop) or a
    /// fault (then every servo has been stopped, and the fault is the
    /// error).
    pub(super) fn until(&mut self, stop: &AtomicBool) -> crate::exit::CliResult<()> {
        loop {
            if stop.load(Ordering::SeqCst) {
                return Ok(self.mover.stop().map(|_| ())?);
            }
            if Instant::now() >= self.next {
                self.cycle()?;
            }
            if let Some((target, sent_ns)) = self.wait_for_target() {
                self.send(&target, sent_ns)?;
            }
        }
    }

    /// Leaves the network: the node's tokens go.
    pub(super) fn close(self) -> crate::exit::CliResult<()> {
        self.node.close()
    }

    /// One control cycle: joint states, health, status.
    fn cycle(&mut self) -> crate::exit::CliResult<()> {
        self.mover.read_motion_into(&mut self.motion)?;
        fill(&mut self.state, &self.motion, self.gripper.as_ref());
        self.node
            .publish_joint_state(&self.state)
            .map_err(|e| self.stopped(e))?;
        self.server.sent.joint_states += 1;
        if self.checked.elapsed() >= HEALTH_CHECK_PERIOD {
            self.checked = Instant::now();
            self.mover.check_health()?;
        }
        if self.reported.elapsed() >= STATUS_PERIOD {
            self.reported = Instant::now();
            self.report().map_err(|e| self.stopped(e))?;
        }
        self.next += self.period;
        // Behind by more than a cycle: start afresh rather than burst.
        self.next = self.next.max(Instant::now());
        Ok(())
    }

    /// Publishes the status, and says on stderr when the number of zenoh
    /// connections changed.
    fn report(&mut self) -> crate::exit::CliResult<()> {
        let now = self.node.connections();
        if now != self.connected {
            eprintln!("armctl serve: {now} zenoh connection(s)");
            self.connected = now;
        }
        let session = self.node.session_id();
        let text = {
            let i = self.inbox.0.lock().unwrap_or_else(PoisonError::into_inner);
            serde_json::to_string(&Status {
                node: &self.name,
                session: &session,
                connections: now,
                received: i.received,
                accepted: i.accepted,
                rejected: i.rejected,
                rejected_by_reason: &i.by_reason,
                superseded: i.superseded,
                sent: &self.server.sent,
                latency: self.server.latency.summary(),
                last_rejection: i.last_rejection.as_deref(),
            })?
        };
        self.node.publish_status(text)
    }

    /// The newest target, as soon as one arrives before the next cycle is
    /// due; `None` when the cycle is due first.
    fn wait_for_target(&mut self) -> Option<(Target, Option<i64>)> {
        let (lock, wake) = &*self.inbox;
        let guard = lock.lock().unwrap_or_else(PoisonError::into_inner);
        let wait = self.next.saturating_duration_since(Instant::now());
        let (mut guard, _) = wake
            .wait_timeout_while(guard, wait, |i| !i.has_target())
            .unwrap_or_else(PoisonError::into_inner);
        guard.take()
    }

    /// Solves `target` and sends it, or files why not; `sent_ns`, when the
    /// sender said, is when it was published.
    fn send(&mut self, target: &Target, sent_ns: Option<i64>) -> crate::exit::CliResult<()> {
        match self.server.send(&mut self.mover, target)? {
            Ok(()) => {
                if let Target::Joints(_, Some(ticks)) = target {
                    self.mover
                        .grip(*ticks)
                        .map_err(crate::refusals::move_error)?;
                }
                self.server.sent.targets_sent += 1;
                if let Some(ns) = sent_ns.filter(|&ns| ns > 0) {
                    self.server
                        .latency
                        .record((node::now_ns() - ns) as f64 * 1e-6);
                }
            }
            Err(r) => self
                .inbox
                .0
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .refuse("target", r),
        }
        Ok(())
    }

    /// What the last stop did, for a message.
    pub(super) fn stop_text(&self) -> String {
        crate::waiting::stop_text(self.mover.arm())
    }

    /// A failure that is not a servo's (the network, the output): the arm
    /// is brought to a controlled stop before `serve` ends with `e`.
    fn stopped(&mut self, e: CliError) -> CliError {
        match self.mover.stop() {
            Ok(_) => e,
            Err(s) => CliError::Failure(anyhow::anyhow!("{e}: and stopping the arm failed: {s}")),
        }
    }
}

/// The joint state of one read, into `js` (its names and frame already
/// set): positions, velocities, and efforts as Present Current in amperes
/// (NaN for a servo that does not sense current; none at all when no servo
/// does); the gripper last, in its joint's unit.
fn fill(js: &mut JointState, m: &MotionReading, gripper: Option<&GripperJoint>) {
    js.header.stamp = Time::from_nanos(node::now_ns());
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
