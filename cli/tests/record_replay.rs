//! `armctl record` and `armctl replay` end to end against `armctl sim`: an
//! SO-101 moved by hand (the console's `path`) recorded to MCAP and CSV,
//! the file read back by the `mcap` crate's reader decoding the CDR, and
//! played on another simulated arm, whose servos are watched through the
//! simulator itself; bad files refused before anything moves; Ctrl-C and a
//! fault during a replay stop the arm.

mod common;

use armctl_ros2::bag::read_joint_states;
use common::{code, kill, stderr, stdout, SimProcess};
use std::path::{Path, PathBuf};
use std::time::Duration;

const SO101: &str = "config/so101.toml";

/// A simulated SO-101 of its own (its memory in a folder of its own).
fn so101_sim(dir: &Path) -> SimProcess {
    let mut sim = SimProcess::spawn_remembering(&["-c", SO101, "--no-wire-timing", "--reset"], dir);
    sim.servos = 6;
    sim
}

fn tmp(name: &str) -> PathBuf {
    common::scratch("record-replay", name)
}

/// Records the sim's arm to `file` while a hand moves servo 1 from 2048 up
/// to 2448, holds it there for 0.6 s, then down to 1848; returns when the
/// recorder has ended (by SIGINT), with its output.
fn record_a_hand_move(sim: &mut SimProcess, file: &Path, dir: &Path) -> std::process::Output {
    let recorder = common::spawn_remembering(
        &[
            "-c",
            SO101,
            "--port",
            &sim.device,
            "record",
            &file.display().to_string(),
            "--limp",
            "--rate",
            "50",
        ],
        dir,
    );
    // Recording: the recorder's reads reach the chain.
    let before = sim.packets_received();
    common::wait_until("the recorder's reads", Duration::from_secs(10), || {
        sim.packets_received() > before + 10
    });
    let said = sim.say("path 1 2448 2448 1848 over 1800");
    assert!(said.contains("moving by hand"), "{said}");
    common::wait_until("the hand's move to end", Duration::from_secs(10), || {
        sim.list(6)[0].present_ticks == 1848
    });
    // The arm at rest after it, for some 40 of the recorder's reads (0.8 s
    // at 50 Hz).
    sim.wait_packets(40);
    kill("-INT", recorder.id());
    recorder
        .wait_with_output()
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_hand_move_is_recorded_to_mcap_and_replayed_within_a_tick() {
    let dir = tmp("mcap");
    let file = dir.join("hand.mcap");
    let mut a = so101_sim(&dir.join("a"));
    let out = record_a_hand_move(&mut a, &file, &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stdout(&out).starts_with("recorded "), "{}", stdout(&out));
    let end_ticks = a.list(6)[0].present_ticks;
    assert_eq!(end_ticks, 1848);

    // Read back by the mcap crate's reader, the CDR decoded.
    let bytes = std::fs::read(&file).unwrap_or_else(|e| panic!("{e}"));
    let read = read_joint_states(&bytes).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.cut_short, None);
    let states: Vec<_> = read.on("/joint_states");
    assert!(states.len() > 120, "{} frames", states.len());
    let names = &states[0].state.name;
    assert_eq!(names[0], "shoulder_pan");
    assert_eq!(names.last().map(String::as_str), Some("gripper"));
    let pan: Vec<f64> = states.iter().map(|s| s.state.position[0]).collect();
    let (lo, hi) = pan
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(*p), h.max(*p)));
    // 400 ticks of an STS3215 is 35.2°, 200 ticks 17.6°.
    assert!((hi.to_degrees() - 35.16).abs() < 0.2, "{}", hi.to_degrees());
    assert!((lo.to_degrees() + 17.58).abs() < 0.2, "{}", lo.to_degrees());
    assert!(
        states.iter().any(|s| s.state.velocity[0].abs() > 0.1),
        "velocities recorded"
    );
    let t0 = states[0].log_time_ns;
    let dwell: Vec<f64> = states
        .iter()
        .filter(|s| (s.state.position[0] - hi).abs() < 1e-9)
        .map(|s| (s.log_time_ns - t0) as f64 * 1e-9)
        .collect();
    assert!(dwell.len() > 10, "the dwell at the top is recorded");
    let mid = dwell[dwell.len() / 2];

    // Played up to the middle of the dwell, then to the end, on another arm.
    let mut b = so101_sim(&dir.join("b"));
    let device = b.device.clone();
    let replay = |to: Option<f64>| {
        let mut args = vec![
            "-c".to_string(),
            SO101.to_string(),
            "--port".to_string(),
            device.clone(),
            "--json".to_string(),
            "replay".to_string(),
            file.display().to_string(),
        ];
        if let Some(t) = to {
            args.extend(["--to".to_string(), format!("{t}")]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        common::armctl_remembering(&args, b"", &dir)
    };
    let out = replay(Some(mid));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let listed = b.list(6);
    assert!((listed[0].present_ticks - 2448).abs() <= 1, "{listed:?}");
    let out = replay(None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let json = common::one_json(&out);
    assert_eq!(json["outcome"], "arrived");
    assert_eq!(json["played"].as_u64(), Some(states.len() as u64));
    let listed = b.list(6);
    assert!(
        (listed[0].present_ticks - end_ticks).abs() <= 1,
        "{listed:?}"
    );
    // The replay holds the last pose: torque on, nothing moving.
    assert!(listed[0].torque_on);
    b.assert_still(&[]);
}

/// Foxglove's Python reader, decoding by the definition the file carries.
const FOXGLOVE_READS: &str = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    header = reader.get_header()
    summary = reader.get_summary()
    channel = next(c for c in summary.channels.values() if c.topic == "/joint_states")
    schema = summary.schemas[channel.schema_id]
    print(header.profile, channel.message_encoding, schema.name, schema.encoding,
          "offered_qos_profiles" in channel.metadata)
    n, top = 0, -10.0
    for _, _, message, ros in reader.iter_decoded_messages(topics=["/joint_states"]):
        n += 1
        top = max(top, ros.position[0])
        names = ",".join(ros.name)
    print(n, round(top, 4), names)
"#;

#[test]
fn foxgloves_reader_decodes_a_recording() {
    let dir = tmp("foxglove");
    let file = dir.join("hand.mcap");
    let mut a = so101_sim(&dir.join("a"));
    let out = record_a_hand_move(&mut a, &file, &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = std::process::Command::new(common::python::python3())
        .arg("-c")
        .arg(FOXGLOVE_READS)
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("ros2 cdr sensor_msgs/msg/JointState ros2msg True")
    );
    let last: Vec<&str> = lines.next().unwrap_or("").split(' ').collect();
    let ours = read_joint_states(&std::fs::read(&file).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"))
        .states
        .len();
    assert_eq!(last[0], ours.to_string(), "{text}");
    // The top of the hand's path: 400 ticks of 4096 a turn.
    let top: f64 = last[1].parse().unwrap_or_default();
    assert!(
        (top - 400.0 / 4096.0 * std::f64::consts::TAU).abs() < 1e-4,
        "{text}"
    );
    assert_eq!(
        last[2],
        "shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper"
    );
}

#[test]
fn a_csv_recording_plays_and_a_cut_short_file_plays_up_to_the_cut() {
    let dir = tmp("csv");
    let file = dir.join("hand.csv");
    let mut a = so101_sim(&dir.join("a"));
    let out = record_a_hand_move(&mut a, &file, &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(text.starts_with(
        "time_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper\n"
    ));
    let mut b = so101_sim(&dir.join("b"));
    let out = replay(&b, &file, &["--speed", "2"], &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!((b.list(6)[0].present_ticks - 1848).abs() <= 1);

    // A recording cut short mid-line plays what came before the cut.
    let cut = dir.join("cut.csv");
    std::fs::write(&cut, &text[..text.len() - 7]).unwrap_or_else(|e| panic!("{e}"));
    let out = replay(&b, &cut, &["--speed", "4"], &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("ends early"), "{}", stderr(&out));
}

#[test]
fn a_truncated_mcap_file_plays_up_to_its_last_flushed_second() {
    let dir = tmp("truncated");
    let file = dir.join("hand.mcap");
    let mut a = so101_sim(&dir.join("a"));
    let out = record_a_hand_move(&mut a, &file, &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let bytes = std::fs::read(&file).unwrap_or_else(|e| panic!("{e}"));
    let whole = read_joint_states(&bytes)
        .unwrap_or_else(|e| panic!("{e}"))
        .states
        .len();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap_or_else(|e| panic!("{e}"));
    let read = read_joint_states(&std::fs::read(&cut).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(read.cut_short.is_some());
    assert!(
        read.states.len() > whole / 3,
        "{} of {whole}",
        read.states.len()
    );
    let b = so101_sim(&dir.join("b"));
    let out = common::armctl_remembering(
        &[
            "-c",
            SO101,
            "--port",
            &b.device,
            "--json",
            "replay",
            &cut.display().to_string(),
            "--speed",
            "4",
        ],
        b"",
        &dir,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("ends early"), "{}", stderr(&out));
    assert_eq!(
        common::one_json(&out)["played"].as_u64(),
        Some(read.states.len() as u64)
    );
}

/// A CSV recording of the SO-101 with these lines after the header.
fn csv(dir: &Path, name: &str, lines: &[&str]) -> PathBuf {
    let path = dir.join(name);
    let mut text =
        String::from("time_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll\n");
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    path
}

#[test]
fn bad_recordings_are_refused_before_anything_moves() {
    let dir = tmp("bad");
    let mut sim = so101_sim(&dir.join("a"));
    let before = sim.packets_received();
    let cases = [
        (
            csv(
                &dir,
                "nan.csv",
                &["0,0,0,0,0,0", "0.1,1,0,0,0,0", "0.2,nan,0,0,0,0"],
            ),
            "frame 2: the position of `shoulder_pan` is NaN",
        ),
        (
            csv(
                &dir,
                "back.csv",
                &["0,0,0,0,0,0", "0.2,1,0,0,0,0", "0.1,2,0,0,0,0"],
            ),
            "frame 2: its time 0.1 s is before the frame before",
        ),
        (
            csv(&dir, "zone.csv", &["0,0,0,0,0,0", "0.1,0,80,0,0,0"]),
            "frame 1 enters a keep-out zone",
        ),
        (csv(&dir, "empty.csv", &[]), "the recording has no frames"),
    ];
    for (file, says) in &cases {
        let out = common::armctl_remembering(
            &[
                "-c",
                SO101,
                "--port",
                &sim.device,
                "replay",
                &file.display().to_string(),
            ],
            b"",
            &dir,
        );
        assert_eq!(code(&out), 5, "{}: {}", file.display(), stderr(&out));
        assert!(
            stderr(&out).contains(says),
            "{}: {}",
            file.display(),
            stderr(&out)
        );
        assert!(
            stderr(&out).contains("nothing was sent"),
            "{}",
            stderr(&out)
        );
    }
    // An SO-101 recording on the desk arm: its names are not that arm's.
    let file = csv(&dir, "so101.csv", &["0,0,0,0,0,0"]);
    let out = common::armctl_remembering(
        &["--dry-run", "replay", &file.display().to_string()],
        b"",
        &dir,
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("are not this arm's DOFs"),
        "{}",
        stderr(&out)
    );
    assert!(
        stderr(&out).contains("missing shoulder_yaw"),
        "{}",
        stderr(&out)
    );
    assert!(
        stderr(&out).contains("unknown shoulder_pan"),
        "{}",
        stderr(&out)
    );
    let out = common::armctl_remembering(&["--dry-run", "replay", "no-such.mcap"], b"", &dir);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let out = common::armctl_remembering(&["--dry-run", "replay", "x.txt"], b"", &dir);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    // None of it reached the bus.
    assert_eq!(sim.packets_received(), before);
    // A recording is never written over.
    let out = common::armctl_remembering(
        &[
            "-c",
            SO101,
            "--dry-run",
            "record",
            &cases[0].0.display().to_string(),
            "--duration",
            "0.1",
        ],
        b"",
        &dir,
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(stderr(&out).contains("exists"), "{}", stderr(&out));
}

/// A long sweep of the pan joint, for a replay to be stopped in.
fn sweep(dir: &Path) -> PathBuf {
    let lines: Vec<String> = (0..=300)
        .map(|i| {
            let t = i as f64 * 0.02;
            format!("{t},{},0,0,0,0", (t * 0.8).sin() * 60.0)
        })
        .collect();
    let lines: Vec<&str> = lines.iter().map(String::as_str).collect();
    csv(dir, "sweep.csv", &lines)
}

/// `armctl replay FILE` with `extra` on the sim's port, to its end.
fn replay(sim: &SimProcess, file: &Path, extra: &[&str], dir: &Path) -> std::process::Output {
    let file = file.display().to_string();
    let mut args = vec!["-c", SO101, "--port", &sim.device, "replay", &file];
    args.extend_from_slice(extra);
    common::armctl_remembering(&args, b"", dir)
}

/// `armctl replay FILE` on the sim's port, running.
fn replaying(sim: &SimProcess, file: &Path, dir: &Path) -> std::process::Child {
    common::spawn_remembering(
        &[
            "-c",
            SO101,
            "--port",
            &sim.device,
            "replay",
            &file.display().to_string(),
        ],
        dir,
    )
}

/// Waits (10 s at most) until the replay has taken the pan more than
/// `ticks` from home.
fn pan_away_from_home(sim: &mut SimProcess, ticks: i64) {
    common::wait_until("the replay under way", Duration::from_secs(10), || {
        (sim.list(6)[0].present_ticks - 2048).abs() > ticks
    });
}

#[test]
fn ctrl_c_during_a_replay_stops_the_arm_where_it_is() {
    let dir = tmp("sigint");
    let mut sim = so101_sim(&dir.join("a"));
    let file = sweep(&dir);
    let player = replaying(&sim, &file, &dir);
    pan_away_from_home(&mut sim, 100);
    kill("-INT", player.id());
    let out = player.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 6, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("interrupted by SIGINT"),
        "{}",
        stderr(&out)
    );
    sim.assert_still(&[]);
    let pan = sim.list(6)[0].present_ticks;
    assert!(
        (pan - 2048).abs() > 50,
        "stopped on the way, not back at home: {pan}"
    );
}

#[test]
fn a_fault_during_a_replay_stops_the_arm_and_names_the_servo() {
    let dir = tmp("fault");
    let mut sim = so101_sim(&dir.join("a"));
    let file = sweep(&dir);
    let player = replaying(&sim, &file, &dir);
    pan_away_from_home(&mut sim, 100);
    sim.say("fault 3 overload");
    let out = player.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 3 (elbow_flex)"),
        "{}",
        stderr(&out)
    );
    sim.assert_still(&[3]);
}

#[test]
fn a_recording_of_the_arm_exports_as_a_lerobot_dataset() {
    let dir = tmp("lerobot");
    let file = dir.join("hand.mcap");
    let mut a = so101_sim(&dir.join("a"));
    let out = record_a_hand_move(&mut a, &file, &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let recorded = read_joint_states(&std::fs::read(&file).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let states = recorded.on("/joint_states");
    let span_s = states
        .last()
        .map_or(0, |l| l.log_time_ns - states[0].log_time_ns) as f64
        * 1e-9;
    let ds = dir.join("dataset");
    let out = common::armctl(
        &[
            "export",
            "lerobot",
            &file.display().to_string(),
            "-o",
            &ds.display().to_string(),
            "--task",
            "wave the pan",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let read = common::read_lerobot(&ds);
    let rows = read["rows"].as_array().cloned().unwrap_or_default();
    // 30 frames a second of the recording, and one at its start.
    assert_eq!(
        rows.len(),
        (span_s * 30.0).floor() as usize + 1,
        "{span_s} s"
    );
    let pan: Vec<f64> = rows
        .iter()
        .map(|r| r["observation.state"][0].as_f64().unwrap_or(f64::NAN))
        .collect();
    let top = pan.iter().fold(f64::MIN, |m, p| m.max(*p));
    let bottom = pan.iter().fold(f64::MAX, |m, p| m.min(*p));
    // The hand's path in degrees: 400 ticks up, 200 below the middle.
    assert!((top - 35.16).abs() < 0.2, "{top}");
    assert!((bottom + 17.58).abs() < 0.2, "{bottom}");
    assert_eq!(
        read["info"]["features"]["observation.state"]["names"],
        serde_json::json!(states[0].state.name)
    );
    assert_eq!(read["tasks"][0]["task"], "wave the pan");
}

#[test]
fn a_recording_s_summary_keeps_the_loops_timing() {
    let dir = tmp("timing");
    let file = dir.join("timed.csv");
    let _ = std::fs::remove_file(&file);
    let sim = so101_sim(&dir.join("a"));
    let out = common::armctl_remembering(
        &[
            "-c",
            SO101,
            "--port",
            &sim.device,
            "--json",
            "record",
            &file.display().to_string(),
            "--rate",
            "40",
            "--duration",
            "1",
        ],
        b"",
        &dir,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let json = common::one_json(&out);
    let frames = json["frames"].as_u64().unwrap_or(0);
    // Each frame is one cycle of the loop's pace: 40 a second for 1 s.
    assert!((36..=41).contains(&frames), "{json}");
    assert_eq!(json["cycles"].as_u64(), Some(frames), "{json}");
    let median = json["cycle_median_us"].as_f64().unwrap_or(0.0);
    assert!(median > 0.0 && median < 25_000.0, "{json}");
    assert!(json["late_cycles"].as_u64().is_some(), "{json}");
    // Every frame is in the file (its header, then a line each).
    let lines = std::fs::read_to_string(&file)
        .unwrap_or_default()
        .lines()
        .count();
    assert_eq!(lines as u64, frames + 1, "{json}");
}
