//! Property tests of the ROS 2 messages' CDR: whatever bytes come off the
//! network, decoding returns a message or an error, never a panic; a
//! sequence count the payload cannot hold is refused; what armctl writes
//! reads back equal; every strict prefix of a payload is refused.

use armctl_ros2::msg::{
    Header, JointState, Message, Point, PointStamped, Pose, PoseStamped, Quaternion, StringMsg,
    Time,
};
use proptest::prelude::*;

/// Decodes `bytes` as every message type; true if any decoded.
fn decode_all(bytes: &[u8]) -> bool {
    let js = JointState::from_cdr(bytes).is_ok();
    let pt = PointStamped::from_cdr(bytes).is_ok();
    let ps = PoseStamped::from_cdr(bytes).is_ok();
    let st = StringMsg::from_cdr(bytes).is_ok();
    js || pt || ps || st
}

fn text() -> impl Strategy<Value = String> {
    // ROS 2 strings carry no NUL; any other character, multi-byte included.
    "[^\u{0}]{0,12}"
}

fn header() -> impl Strategy<Value = Header> {
    (any::<i32>(), 0u32..1_000_000_000, text()).prop_map(|(sec, nanosec, frame_id)| Header {
        stamp: Time { sec, nanosec },
        frame_id,
    })
}

fn joint_state() -> impl Strategy<Value = JointState> {
    (0usize..6).prop_flat_map(|n| {
        (
            header(),
            prop::collection::vec(text(), n),
            prop::collection::vec(-10.0f64..10.0, n),
            prop::collection::vec(-10.0f64..10.0, 0..=n),
            prop::collection::vec(-10.0f64..10.0, 0..=n),
        )
            .prop_map(|(header, name, position, velocity, effort)| JointState {
                header,
                name,
                position,
                velocity,
                effort,
            })
    })
}

fn pose_stamped() -> impl Strategy<Value = PoseStamped> {
    (header(), prop::array::uniform7(-2.0f64..2.0)).prop_map(|(header, v)| PoseStamped {
        header,
        pose: Pose {
            position: Point {
                x: v[0],
                y: v[1],
                z: v[2],
            },
            orientation: Quaternion {
                x: v[3],
                y: v[4],
                z: v[5],
                w: v[6],
            },
        },
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn any_bytes_decode_or_are_refused(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        decode_all(&bytes);
    }

    #[test]
    fn any_bytes_after_a_good_header_decode_or_are_refused(
        body in prop::collection::vec(any::<u8>(), 0..200),
        big_endian in any::<bool>(),
    ) {
        // Past the encapsulation check, so the readers themselves are tried.
        let mut bytes = vec![0, u8::from(!big_endian), 0, 0];
        bytes.extend_from_slice(&body);
        decode_all(&bytes);
    }

    #[test]
    fn a_count_the_payload_cannot_hold_is_refused(count in 1u32 << 20.., at in 0usize..3) {
        // A JointState whose name, position or velocity sequence claims
        // `count` elements in a payload of a few dozen bytes.
        let mut js = JointState {
            name: vec!["a".into()],
            position: vec![0.5],
            velocity: vec![0.25],
            ..JointState::default()
        }
        .to_cdr();
        // Offsets in the payload: the 4-byte encapsulation, the stamp (8),
        // the empty frame_id (4 + its NUL) to 17; the name count aligned to
        // 20, "a" (4 + 2) to 30; the position count aligned to 32, its
        // 8-aligned f64 at 36; the velocity count at 44. Each holds 1.
        let offset = [20, 32, 44][at];
        prop_assert_eq!(&js[offset..offset + 4], &1u32.to_le_bytes());
        js[offset..offset + 4].copy_from_slice(&count.to_le_bytes());
        prop_assert!(JointState::from_cdr(&js).is_err());
    }

    #[test]
    fn joint_states_read_back_equal(js in joint_state()) {
        prop_assert_eq!(JointState::from_cdr(&js.to_cdr()), Ok(js));
    }

    #[test]
    fn poses_read_back_equal(p in pose_stamped()) {
        prop_assert_eq!(PoseStamped::from_cdr(&p.to_cdr()), Ok(p));
    }

    #[test]
    fn every_strict_prefix_is_refused(js in joint_state(), p in pose_stamped()) {
        let payloads = [
            (js.to_cdr(), "JointState"),
            (p.to_cdr(), "PoseStamped"),
            (PointStamped { header: p.header.clone(), point: p.pose.position }.to_cdr(), "PointStamped"),
        ];
        for (bytes, ty) in payloads {
            for cut in 0..bytes.len() {
                let prefix = &bytes[..cut];
                let ok = match ty {
                    "JointState" => JointState::from_cdr(prefix).is_ok(),
                    "PoseStamped" => PoseStamped::from_cdr(prefix).is_ok(),
                    _ => PointStamped::from_cdr(prefix).is_ok(),
                };
                prop_assert!(!ok, "{} decoded from {} of its {} bytes", ty, cut, bytes.len());
            }
        }
    }
}
