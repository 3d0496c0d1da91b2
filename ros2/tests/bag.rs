//! MCAP recordings of joint states: written, read back decoding the CDR
//! through the `mcap` crate's own reader, and a file cut short read up to
//! its last flushed chunk.

use armctl_ros2::bag::{read_joint_states, BagWriter, JOINT_STATE_DEFINITION};
use armctl_ros2::msg::{Header, JointState, Time};
use std::io::Cursor;

fn state(i: usize) -> JointState {
    let t = i as f64 * 0.01;
    JointState {
        header: Header {
            stamp: Time::from_nanos(1_700_000_000_000_000_000 + i as i64 * 10_000_000),
            frame_id: String::new(),
        },
        name: vec!["shoulder".into(), "elbow".into()],
        position: vec![t.sin(), t.cos()],
        velocity: vec![t.cos(), -t.sin()],
        effort: vec![0.1, 0.2],
    }
}

/// 200 states on /joint_states and 200 on /leader/joint_states, a chunk
/// flushed every 50 cycles; the finished file's bytes.
fn recording() -> Vec<u8> {
    let mut bag = BagWriter::create(Cursor::new(Vec::new())).unwrap_or_else(|e| panic!("{e}"));
    for i in 0..200 {
        let ns = 1_700_000_000_000_000_000u64 + i as u64 * 10_000_000;
        bag.write_joint_state("/joint_states", &state(i), ns)
            .unwrap_or_else(|e| panic!("{e}"));
        bag.write_joint_state("/leader/joint_states", &state(i + 1), ns)
            .unwrap_or_else(|e| panic!("{e}"));
        if i % 50 == 49 {
            bag.flush().unwrap_or_else(|e| panic!("{e}"));
        }
    }
    bag.finish().unwrap_or_else(|e| panic!("{e}")).into_inner()
}

#[test]
fn a_recording_reads_back_as_it_was_written() {
    let bytes = recording();
    let n = 200;
    let read = read_joint_states(&bytes).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.cut_short, None);
    let follower: Vec<_> = read.on("/joint_states");
    let leader: Vec<_> = read.on("/leader/joint_states");
    assert_eq!((follower.len(), leader.len()), (n, n));
    for (i, s) in follower.iter().enumerate() {
        assert_eq!(s.state, state(i));
        assert_eq!(
            s.log_time_ns,
            1_700_000_000_000_000_000 + i as u64 * 10_000_000
        );
    }
    assert_eq!(leader[0].state, state(1));
    // The schema the file carries is the definition, as ros2msg.
    let summary = mcap::Summary::read(&bytes).unwrap_or_else(|e| panic!("{e}"));
    let summary = summary.unwrap_or_else(|| panic!("no summary"));
    let channel = summary
        .channels
        .values()
        .find(|c| c.topic == "/joint_states")
        .unwrap_or_else(|| panic!("no channel"));
    let schema = channel
        .schema
        .as_ref()
        .unwrap_or_else(|| panic!("no schema"));
    assert_eq!(
        (schema.name.as_str(), schema.encoding.as_str()),
        ("sensor_msgs/msg/JointState", "ros2msg")
    );
    assert_eq!(&schema.data[..], JOINT_STATE_DEFINITION.as_bytes());
    assert_eq!(channel.message_encoding, "cdr");
    assert!(channel.metadata["offered_qos_profiles"].contains("reliability: 1"));
}

#[test]
fn a_recording_cut_short_reads_up_to_the_cut() {
    let bytes = recording();
    // Cut inside the last part of the file: the summary and footer lost,
    // and some of the data before them.
    for cut in [bytes.len() - 30, bytes.len() * 3 / 4, bytes.len() / 2] {
        let read = read_joint_states(&bytes[..cut]).unwrap_or_else(|e| panic!("{e}"));
        assert!(read.cut_short.is_some(), "a cut at {cut} was not noticed");
        let follower: Vec<_> = read.on("/joint_states");
        // Every chunk before the cut is read: a chunk holds 50 cycles.
        assert!(
            follower.len() >= cut * 200 / bytes.len() - 60,
            "{} at {cut}",
            follower.len()
        );
        for (i, s) in follower.iter().enumerate() {
            assert_eq!(s.state, state(i), "message {i} after a cut at {cut}");
        }
    }
    assert!(read_joint_states(b"not an mcap file").is_err());
}
