//! What arrives from the network for `serve`: each sample decoded and
//! checked (valid CDR for its type, the arm's base frame, a recent stamp,
//! then the library's checks of a target). The library's mailbox keeps
//! the newest; a bad one is counted by reason, said on stderr, and dropped.

use armctl::config::ArmConfig;
use armctl::motion::targets::{Rejection, Target, TargetChecks};
use armctl_ros2::cdr::CdrError;
use armctl_ros2::msg::{Header, JointState, Message, PointStamped, PoseStamped};
use glam::DVec3;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// A stamp older than this is refused: a target that old is not what the
/// sender wants now.
pub const MAX_AGE: Duration = Duration::from_secs(2);

/// The three target topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// `armctl/target_point`, `geometry_msgs/msg/PointStamped`.
    Point,
    /// `armctl/target_pose`, `geometry_msgs/msg/PoseStamped`.
    Pose,
    /// `armctl/joint_command`, `sensor_msgs/msg/JointState`.
    Joints,
}

impl Topic {
    /// The topic's name, relative to the namespace.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Point => "armctl/target_point",
            Topic::Pose => "armctl/target_pose",
            Topic::Joints => "armctl/joint_command",
        }
    }

    /// Its ROS type.
    pub fn ros_type(self) -> &'static str {
        match self {
            Topic::Point => PointStamped::TYPE,
            Topic::Pose => PoseStamped::TYPE,
            Topic::Joints => JointState::TYPE,
        }
    }
}

/// The checks, from the config: the library's (finite, known joints
/// within their limits, the gripper in its range) after the message's
/// own (valid CDR for its type, the arm's base frame, a recent stamp).
#[derive(Debug, Clone)]
pub struct Checker {
    base_frame: String,
    targets: TargetChecks,
}

impl Checker {
    pub fn new(config: &ArmConfig) -> Checker {
        Checker {
            base_frame: config.ros_base_frame.clone(),
            targets: TargetChecks::new(config),
        }
    }

    /// Decodes and checks one sample of `topic`, received at `now`.
    pub fn check(
        &self,
        topic: Topic,
        payload: &[u8],
        now: SystemTime,
    ) -> Result<Target, Rejection> {
        let cdr =
            |e: CdrError| Rejection::new("cdr", format!("not a valid {}: {e}", topic.ros_type()));
        match topic {
            Topic::Point => {
                let m = PointStamped::from_cdr(payload).map_err(cdr)?;
                self.header(&m.header, now)?;
                self.targets
                    .point(DVec3::new(m.point.x, m.point.y, m.point.z))
            }
            Topic::Pose => {
                let m = PoseStamped::from_cdr(payload).map_err(cdr)?;
                self.header(&m.header, now)?;
                let (p, o) = (m.pose.position, m.pose.orientation);
                self.targets
                    .pose(DVec3::new(p.x, p.y, p.z), [o.x, o.y, o.z, o.w])
            }
            Topic::Joints => {
                let m = JointState::from_cdr(payload).map_err(cdr)?;
                self.stamp(&m.header, now)?;
                self.targets.joints(&m.name, &m.position)
            }
        }
    }

    /// The frame must be the base frame, the stamp recent.
    fn header(&self, h: &Header, now: SystemTime) -> Result<(), Rejection> {
        if h.frame_id != self.base_frame {
            return Err(Rejection::new(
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
            return Err(Rejection::new(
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

#[cfg(test)]
mod tests {
    use super::*;
    use armctl::motion::targets::GripperJoint;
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
            Ok(Target::Joints {
                gripper_ticks: None,
                ..
            })
        ));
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
            Ok(Target::Joints {
                angles: Vec::new(),
                gripper_ticks: Some(g.goal_ticks(0.3))
            })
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
                    Ok(Target::Joints { angles, .. }) => {
                        for (id, a) in angles {
                            let (lo, hi) = c.targets.limits_rad(id).unwrap_or((f64::NAN, f64::NAN));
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
