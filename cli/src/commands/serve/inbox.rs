//! What arrives from the network for `serve`: each sample decoded and
//! checked (valid CDR for its type, finite numbers, the arm's base frame,
//! a recent stamp, known joints within their limits). A good target
//! replaces any older one not yet taken, so the newest wins and nothing
//! queues up; a bad one is counted by reason, said on stderr, and dropped.

use super::gripper::GripperJoint;
use armctl::config::ArmConfig;
use armctl::skeleton::DofId;
use armctl_ros2::cdr::CdrError;
use armctl_ros2::msg::{Header, JointState, Message, PointStamped, PoseStamped};
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// A stamp older than this is refused: a target that old is not what the
/// sender wants now.
pub(crate) const MAX_AGE: Duration = Duration::from_secs(2);

/// A checked target.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Target {
    /// Reach this point, base frame, metres.
    Point(DVec3),
    /// Reach this pose, base frame.
    Pose(DVec3, DQuat),
    /// Move these DOFs to these angles, radians (the others stay), and
    /// the gripper to this Goal Position (ticks) if named.
    Joints(Vec<(DofId, f64)>, Option<i64>),
}

/// Why a sample was refused.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rejection {
    /// The reason's key in the status counts.
    pub(crate) reason: &'static str,
    /// What was wrong, for people.
    pub(crate) text: String,
}

fn reject(reason: &'static str, text: impl Into<String>) -> Rejection {
    Rejection {
        reason,
        text: text.into(),
    }
}

/// The three target topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Topic {
    /// `armctl/target_point`, `geometry_msgs/msg/PointStamped`.
    Point,
    /// `armctl/target_pose`, `geometry_msgs/msg/PoseStamped`.
    Pose,
    /// `armctl/joint_command`, `sensor_msgs/msg/JointState`.
    Joints,
}

impl Topic {
    /// The topic's name, relative to the namespace.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Topic::Point => "armctl/target_point",
            Topic::Pose => "armctl/target_pose",
            Topic::Joints => "armctl/joint_command",
        }
    }

    /// Its ROS type.
    pub(crate) fn ros_type(self) -> &'static str {
        match self {
            Topic::Point => PointStamped::TYPE,
            Topic::Pose => PoseStamped::TYPE,
            Topic::Joints => JointState::TYPE,
        }
    }
}

/// The checks, from the config.
#[derive(Debug, Clone)]
pub(crate) struct Checker {
    base_frame: String,
    /// Each movable DOF by name, with its limits.
    dofs: BTreeMap<String, (DofId, f64, f64)>,
    /// The gripper's joint, if the arm has one.
    gripper: Option<GripperJoint>,
}

impl Checker {
    pub(crate) fn new(config: &ArmConfig) -> Checker {
        let dofs = config
            .skeleton
            .dofs()
            .iter()
            .enumerate()
            .filter(|(_, d)| d.movable)
            .map(|(i, d)| {
                (
                    d.name.clone(),
                    (DofId(i), d.limits.min_rad, d.limits.max_rad),
                )
            })
            .collect();
        Checker {
            base_frame: config.ros_base_frame.clone(),
            dofs,
            gripper: GripperJoint::of(config),
        }
    }

    /// Decodes and checks one sample of `topic`, received at `now`.
    pub(crate) fn check(
        &self,
        topic: Topic,
        payload: &[u8],
        now: SystemTime,
    ) -> Result<Target, Rejection> {
        let cdr = |e: CdrError| reject("cdr", format!("not a valid {}: {e}", topic.ros_type()));
        match topic {
            Topic::Point => {
                let m = PointStamped::from_cdr(payload).map_err(cdr)?;
                self.header(&m.header, now)?;
                let p = DVec3::new(m.point.x, m.point.y, m.point.z);
                finite(p.to_array().as_slice(), "point")?;
                Ok(Target::Point(p))
            }
            Topic::Pose => {
                let m = PoseStamped::from_cdr(payload).map_err(cdr)?;
                self.header(&m.header, now)?;
                let p = m.pose.position;
                let o = m.pose.orientation;
                finite(&[p.x, p.y, p.z], "pose.position")?;
                finite(&[o.x, o.y, o.z, o.w], "pose.orientation")?;
                let q = DQuat::from_xyzw(o.x, o.y, o.z, o.w);
                let len = q.length();
                if !(len.is_finite() && len > 1e-9) {
                    return Err(reject(
                        "bad_orientation",
                        "pose.orientation is a zero quaternion",
                    ));
                }
                Ok(Target::Pose(DVec3::new(p.x, p.y, p.z), q / len))
            }
            Topic::Joints => {
                let m = JointState::from_cdr(payload).map_err(cdr)?;
                self.stamp(&m.header, now)?;
                if m.name.len() != m.position.len() {
                    return Err(reject(
                        "bad_joint_command",
                        format!("{} names but {} positions", m.name.len(), m.position.len()),
                    ));
                }
                finite(&m.position, "position")?;
                let mut out = Vec::with_capacity(m.name.len());
                let mut grip = None;
                for (name, &angle) in m.name.iter().zip(&m.position) {
                    if let Some(g) = self.gripper.as_ref().filter(|g| g.name() == name) {
                        grip = Some(gripper_goal(g, angle)?);
                        continue;
                    }
                    let Some(&(id, lo, hi)) = self.dofs.get(name) else {
                        return Err(reject(
                            "unknown_joint",
                            format!("no movable DOF named `{name}`"),
                        ));
                    };
                    if !(lo..=hi).contains(&angle) {
                        return Err(reject(
                            "outside_limits",
                            format!(
                                "{name}: {:.2}° is outside its limits [{:.2}, {:.2}]°",
                                angle.to_degrees(),
                                lo.to_degrees(),
                                hi.to_degrees()
                            ),
                        ));
                    }
                    out.push((id, angle));
                }
                Ok(Target::Joints(out, grip))
            }
        }
    }

    /// The frame must be the base frame, the stamp recent.
    fn header(&self, h: &Header, now: SystemTime) -> Result<(), Rejection> {
        if h.frame_id != self.base_frame {
            return Err(reject(
                "wrong_frame",
                format!(
                    "frame_id `{}` is not the arm's base frame `{}`",
                    h.frame_id, self.base_frame
                ),
            ));
        }
        self.stamp(h, now)
    }

    /// A stamp of zero is "not stamped" and taken as now; any other must be
    /// no older than [`MAX_AGE`].
    fn stamp(&self, h: &Header, now: SystemTime) -> Result<(), Rejection> {
        if h.stamp.sec == 0 && h.stamp.nanosec == 0 {
            return Ok(());
        }
        let now_ns = now
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
        let age_ns = now_ns.saturating_sub(h.stamp.as_nanos());
        let max_ns = i64::try_from(MAX_AGE.as_nanos()).unwrap_or(i64::MAX);
        if age_ns > max_ns {
            return Err(reject(
                "stale",
                format!(
                    "stamped {:.3} s ago (more than {} s)",
                    age_ns as f64 * 1e-9,
                    MAX_AGE.as_secs()
                ),
            ));
        }
        Ok(())
    }
}

/// The gripper's Goal Position for a commanded `position` in its joint's
/// unit, refused outside its range.
fn gripper_goal(g: &GripperJoint, position: f64) -> Result<i64, Rejection> {
    let (lo, hi) = g.range();
    if !(lo..=hi).contains(&position) {
        return Err(reject(
            "outside_limits",
            format!(
                "{}: {position} {unit} is outside its range [{lo}, {hi}] {unit}",
                g.name(),
                unit = g.unit()
            ),
        ));
    }
    Ok(g.goal_ticks(position))
}

fn finite(values: &[f64], what: &str) -> Result<(), Rejection> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(reject(
            "not_finite",
            format!("{what} has a NaN or infinite value"),
        ))
    }
}

/// Targets waiting and what became of the samples, shared between the
/// network's threads and the control loop.
#[derive(Debug, Default)]
pub(crate) struct Inbox {
    /// The newest target, with when its sender published it (the
    /// attachment's source timestamp, ns since the epoch), if it said.
    newest: Option<(Target, Option<i64>)>,
    /// Samples received, accepted as targets, and refused.
    pub(crate) received: u64,
    pub(crate) accepted: u64,
    pub(crate) rejected: u64,
    /// Refusals by reason.
    pub(crate) by_reason: BTreeMap<&'static str, u64>,
    /// The last refusal, for the status.
    pub(crate) last_rejection: Option<String>,
    /// Targets replaced before the control loop took them.
    pub(crate) superseded: u64,
}

impl Inbox {
    /// Files the outcome of one sample, published at `sent_ns` (from its
    /// attachment).
    pub(crate) fn file(
        &mut self,
        topic: Topic,
        outcome: Result<Target, Rejection>,
        sent_ns: Option<i64>,
    ) {
        self.received += 1;
        match outcome {
            Ok(t) => {
                self.accepted += 1;
                if self.newest.replace((t, sent_ns)).is_some() {
                    self.superseded += 1;
                }
            }
            Err(r) => self.refuse(topic.name(), r),
        }
    }

    /// Counts and says a refusal (of a sample, or of a target the arm could
    /// not take).
    pub(crate) fn refuse(&mut self, what: &str, r: Rejection) {
        self.rejected += 1;
        *self.by_reason.entry(r.reason).or_default() += 1;
        let text = format!("{what}: {}", r.text);
        eprintln!("armctl serve: rejected {text}");
        self.last_rejection = Some(text);
    }

    /// The newest target and when it was published, if one came since
    /// the last call.
    pub(crate) fn take(&mut self) -> Option<(Target, Option<i64>)> {
        self.newest.take()
    }

    /// Whether a target waits.
    pub(crate) fn has_target(&self) -> bool {
        self.newest.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armctl_ros2::msg::{Point, Time};

    fn checker() -> Checker {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/arm.toml");
        let config = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        Checker::new(&config)
    }

    fn point(frame: &str, stamp: Time, x: f64) -> Vec<u8> {
        PointStamped {
            header: Header {
                stamp,
                frame_id: frame.into(),
            },
            point: Point { x, y: 0.0, z: 0.2 },
        }
        .to_cdr()
    }

    #[test]
    fn each_kind_of_bad_sample_has_its_reason() {
        let c = checker();
        let now = SystemTime::now();
        let fresh = Time::from_nanos(
            i64::try_from(now.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos())).unwrap_or(0),
        );
        let reason = |t: Topic, b: &[u8]| c.check(t, b, now).err().map(|r| r.reason);
        assert_eq!(
            c.check(Topic::Point, &point("base_link", fresh, 0.2), now),
            Ok(Target::Point(DVec3::new(0.2, 0.0, 0.2)))
        );
        assert_eq!(
            reason(Topic::Point, &point("world", fresh, 0.2)),
            Some("wrong_frame")
        );
        assert_eq!(
            reason(Topic::Point, &point("base_link", fresh, f64::NAN)),
            Some("not_finite")
        );
        let old = Time {
            sec: fresh.sec - 60,
            nanosec: 0,
        };
        assert_eq!(
            reason(Topic::Point, &point("base_link", old, 0.2)),
            Some("stale")
        );
        assert_eq!(reason(Topic::Point, &[0, 1, 0, 0, 1]), Some("cdr"));
        let js = |name: &str, a: f64| {
            JointState {
                name: vec![name.into()],
                position: vec![a],
                ..JointState::default()
            }
            .to_cdr()
        };
        assert_eq!(
            reason(Topic::Joints, &js("nope", 0.0)),
            Some("unknown_joint")
        );
        assert_eq!(
            reason(Topic::Joints, &js("elbow_flex", 9.0)),
            Some("outside_limits")
        );
        assert!(matches!(
            c.check(Topic::Joints, &js("elbow_flex", 0.5), now),
            Ok(Target::Joints(_, None))
        ));
    }

    #[test]
    fn the_newest_target_wins() {
        let mut inbox = Inbox::default();
        inbox.file(Topic::Point, Ok(Target::Point(DVec3::X)), None);
        inbox.file(Topic::Point, Ok(Target::Point(DVec3::Y)), Some(5));
        inbox.file(
            Topic::Point,
            Err(Rejection {
                reason: "stale",
                text: "old".into(),
            }),
            None,
        );
        assert_eq!(inbox.take(), Some((Target::Point(DVec3::Y), Some(5))));
        assert_eq!(inbox.take(), None);
        assert_eq!(
            (
                inbox.received,
                inbox.accepted,
                inbox.rejected,
                inbox.superseded
            ),
            (3, 2, 1, 1)
        );
    }

    #[test]
    fn the_gripper_is_a_joint_by_its_name_inside_its_range() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/wx250s.toml");
        let config = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let c = Checker::new(&config);
        let command = |position: f64| {
            JointState {
                name: vec!["gripper".into()],
                position: vec![position],
                ..JointState::default()
            }
            .to_cdr()
        };
        let now = SystemTime::now();
        let g = GripperJoint::of(&config).unwrap_or_else(|| panic!("a gripper"));
        assert_eq!(
            c.check(Topic::Joints, &command(0.3), now),
            Ok(Target::Joints(Vec::new(), Some(g.goal_ticks(0.3))))
        );
        // open_deg = 45, closed_deg = -45: 1 rad is past open.
        let refused = c.check(Topic::Joints, &command(1.0), now).err();
        assert_eq!(refused.as_ref().map(|r| r.reason), Some("outside_limits"));
        assert!(refused.is_some_and(|r| r.text.contains("gripper") && r.text.contains("rad")));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]

        /// Whatever a peer sends, on any topic: a refusal with a reason,
        /// or a target that is finite, in the base frame's terms, and (for
        /// joints) names only movable DOFs at angles inside their limits.
        #[test]
        fn whatever_arrives_is_refused_or_safe(
            names in proptest::collection::vec(
                proptest::sample::select(vec!["shoulder_yaw", "elbow_flex", "wrist_flex", "nope", ""]),
                0..4,
            ),
            angles in proptest::collection::vec(
                proptest::prop_oneof![
                    -4.0f64..4.0,
                    proptest::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300]),
                ],
                0..4,
            ),
            frame in proptest::sample::select(vec!["base_link", "", "world"]),
            stamp_s in proptest::prop_oneof![proptest::strategy::Just(0i32), -5i32..5, 1_000_000_000i32..2_000_000_000],
            junk in proptest::collection::vec(proptest::arbitrary::any::<u8>(), 0..64),
        ) {
            let c = checker();
            let now = SystemTime::now();
            let stamp = Time { sec: stamp_s, nanosec: 0 };
            let header = Header { stamp, frame_id: frame.into() };
            let v = |i: usize| angles.get(i).copied().unwrap_or(0.1);
            let payloads = [
                (Topic::Joints, JointState {
                    header: header.clone(),
                    name: names.iter().map(|n| n.to_string()).collect(),
                    position: angles.clone(),
                    ..JointState::default()
                }.to_cdr()),
                (Topic::Point, PointStamped {
                    header: header.clone(),
                    point: Point { x: v(0), y: v(1), z: v(2) },
                }.to_cdr()),
                (Topic::Pose, PoseStamped {
                    header,
                    pose: armctl_ros2::msg::Pose {
                        position: Point { x: v(0), y: v(1), z: v(2) },
                        orientation: armctl_ros2::msg::Quaternion { x: v(3), y: v(0), z: v(1), w: v(2) },
                    },
                }.to_cdr()),
                (Topic::Joints, junk.clone()),
                (Topic::Point, junk.clone()),
                (Topic::Pose, junk),
            ];
            for (topic, bytes) in payloads {
                match c.check(topic, &bytes, now) {
                    Err(r) => proptest::prop_assert!(!r.reason.is_empty() && !r.text.is_empty()),
                    Ok(Target::Point(p)) => proptest::prop_assert!(p.is_finite()),
                    Ok(Target::Pose(p, q)) => {
                        proptest::prop_assert!(p.is_finite() && q.is_finite());
                        proptest::prop_assert!((q.length() - 1.0).abs() < 1e-9);
                    }
                    Ok(Target::Joints(js, _)) => {
                        for (id, a) in js {
                            let (_, lo, hi) = c.dofs.values().find(|d| d.0 == id).copied()
                                .unwrap_or((id, f64::NAN, f64::NAN));
                            proptest::prop_assert!(a.is_finite() && lo <= a && a <= hi, "{a} outside [{lo}, {hi}]");
                        }
                    }
                }
                // Accepted only in the arm's base frame (or, for joints, any).
                if topic != Topic::Joints && frame != "base_link" {
                    proptest::prop_assert!(c.check(topic, &bytes, now).is_err());
                }
            }
        }
    }
}
