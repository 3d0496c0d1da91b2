//! The ROS 2 wire against a serializer armctl did not write: rosbags
//! (PyPI, from the tests' own Python environment, `tests/common/python.rs`;
//! the script is `tests/peers/rosbags_cdr.py`) computes every type's RIHS01 hash,
//! encodes the same messages to CDR byte for byte, and decodes armctl's.

use armctl_ros2::cdr::CdrError;
use armctl_ros2::msg::{
    Header, JointState, Message, Point, PointStamped, Pose, PoseStamped, Quaternion, StringMsg,
    Time,
};
use armctl_ros2::type_hash::{rihs01, TYPES};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

mod common;

/// Sends `requests` to the peer, one a line; its answers, one a line.
fn peer(requests: &[Value]) -> Vec<String> {
    let script = common::repo().join("tests/peers/rosbags_cdr.py");
    let mut child = Command::new(common::python::python3())
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    let mut input = String::new();
    for r in requests {
        input.push_str(&r.to_string());
        input.push('\n');
    }
    if let Some(mut stdin) = child.stdin.take() {
        stdin
            .write_all(input.as_bytes())
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the peer failed: {err}");
    BufReader::new(&out.stdout[..])
        .lines()
        .map(|l| l.unwrap_or_default())
        .collect()
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn header() -> Header {
    Header {
        stamp: Time {
            sec: 1_765_700_000,
            nanosec: 123_456_789,
        },
        frame_id: "base_link".into(),
    }
}

fn header_json() -> Value {
    json!({"stamp": {"sec": 1_765_700_000, "nanosec": 123_456_789}, "frame_id": "base_link"})
}

/// Each message armctl speaks, as armctl holds it and as JSON.
fn samples() -> Vec<(&'static str, Vec<u8>, Value)> {
    let js = JointState {
        header: header(),
        name: vec!["waist".into(), "shoulder".into(), "elbow".into()],
        position: vec![0.25, -1.5, 3.0],
        velocity: vec![0.0, 0.125, -0.5],
        effort: vec![0.1, 0.2, 0.3],
    };
    let empty = JointState {
        header: Header::default(),
        ..JointState::default()
    };
    let ps = PointStamped {
        header: header(),
        point: Point {
            x: 0.3,
            y: -0.1,
            z: 0.2,
        },
    };
    let pose = PoseStamped {
        header: header(),
        pose: Pose {
            position: Point {
                x: 0.3,
                y: 0.0,
                z: 0.15,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.6,
                z: 0.0,
                w: 0.8,
            },
        },
    };
    let text = StringMsg {
        data: "{\"rejected\": 2}".into(),
    };
    vec![
        (
            JointState::TYPE,
            js.to_cdr(),
            json!({"header": header_json(), "name": ["waist", "shoulder", "elbow"],
                   "position": [0.25, -1.5, 3.0], "velocity": [0.0, 0.125, -0.5],
                   "effort": [0.1, 0.2, 0.3]}),
        ),
        (
            JointState::TYPE,
            empty.to_cdr(),
            json!({"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                   "name": [], "position": [], "velocity": [], "effort": []}),
        ),
        (
            PointStamped::TYPE,
            ps.to_cdr(),
            json!({"header": header_json(), "point": {"x": 0.3, "y": -0.1, "z": 0.2}}),
        ),
        (
            PoseStamped::TYPE,
            pose.to_cdr(),
            json!({"header": header_json(), "pose": {
                "position": {"x": 0.3, "y": 0.0, "z": 0.15},
                "orientation": {"x": 0.0, "y": 0.6, "z": 0.0, "w": 0.8}}}),
        ),
        (
            StringMsg::TYPE,
            text.to_cdr(),
            json!({"data": "{\"rejected\": 2}"}),
        ),
    ]
}

#[test]
fn every_type_hash_is_the_one_rosbags_computes() {
    let requests: Vec<Value> = TYPES.iter().map(|t| json!({"hash": t.name})).collect();
    let answers = peer(&requests);
    assert_eq!(answers.len(), TYPES.len());
    for (t, theirs) in TYPES.iter().zip(&answers) {
        assert_eq!(rihs01(t.name).as_deref(), Ok(theirs.as_str()), "{}", t.name);
    }
}

#[test]
fn messages_encode_as_rosbags_encodes_them_and_it_reads_ours() {
    let samples = samples();
    let mut requests = Vec::new();
    for (ty, bytes, value) in &samples {
        requests.push(json!({"encode": ty, "msg": value}));
        requests.push(json!({"decode": ty, "hex": hex(bytes)}));
    }
    let answers = peer(&requests);
    assert_eq!(answers.len(), requests.len(), "{answers:?}");
    for (i, (ty, bytes, value)) in samples.iter().enumerate() {
        assert_eq!(answers[2 * i], hex(bytes), "{ty}: encoded differently");
        let decoded: Value = serde_json::from_str(&answers[2 * i + 1])
            .unwrap_or_else(|e| panic!("{ty}: {e}: {}", answers[2 * i + 1]));
        assert_eq!(&decoded, value, "{ty}: rosbags read ours differently");
    }
}

#[test]
fn payloads_cut_short_or_corrupted_are_refused_by_both() {
    // Every prefix of a JointState: armctl refuses each, never panics; a
    // string's NUL replaced: both refuse it.
    let (_, bytes, _) = &samples()[0];
    for cut in 0..bytes.len() {
        assert!(JointState::from_cdr(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let text = StringMsg { data: "ab".into() }.to_cdr();
    let mut bad = text.clone();
    if let Some(last) = bad.last_mut() {
        *last = b'c';
    }
    assert!(matches!(
        StringMsg::from_cdr(&bad),
        Err(CdrError::BadString { .. })
    ));
    let answers = peer(&[json!({"decode": StringMsg::TYPE, "hex": hex(&bad)})]);
    assert!(answers[0].starts_with("error"), "{answers:?}");
}
