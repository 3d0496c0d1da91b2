//! `armctl export lerobot`: recordings (ROS 2 bags as `armctl record` and
//! `armctl teleop --record` write them, and CSV) as one LeRobot dataset,
//! read back by Apache Arrow's own reader (pyarrow); recordings that do
//! not make one dataset refused with nothing written.

mod common;

use armctl_ros2::bag::BagWriter;
use armctl_ros2::msg::{Header, JointState, Time};
use common::{code, stderr};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    common::scratch("export-lerobot", name)
}

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|n| n.to_string()).collect()
}

/// Joint states of `names`, the first at `degrees_per_s`·t plus
/// `offset_deg`, the others still.
fn state(names: &[String], t_s: f64, degrees_per_s: f64, offset_deg: f64, ns: u64) -> JointState {
    let mut position = vec![0.2; names.len()];
    position[0] = (degrees_per_s * t_s + offset_deg).to_radians();
    JointState {
        header: Header {
            stamp: Time::from_nanos(i64::try_from(ns).unwrap_or(i64::MAX)),
            frame_id: String::new(),
        },
        name: names.to_vec(),
        position,
        velocity: vec![0.0; names.len()],
        effort: vec![0.0; names.len()],
    }
}

/// A bag of `seconds` at 50 Hz: the arm's joints on /joint_states, its
/// first moving at 10°/s, and with `leader` its joints on
/// /leader/joint_states 5 ms after each of the arm's, 1° ahead.
fn bag(path: &Path, arm: &[String], leader: Option<&[String]>, seconds: f64) {
    let file = std::fs::File::create(path).unwrap_or_else(|e| panic!("{e}"));
    let mut bag =
        BagWriter::create(std::io::BufWriter::new(file)).unwrap_or_else(|e| panic!("{e}"));
    let t0_ns: u64 = 1_760_000_000_000_000_000;
    let frames = (seconds * 50.0).round() as u64;
    for k in 0..=frames {
        let t = k as f64 / 50.0;
        let ns = t0_ns + k * 20_000_000;
        bag.write_joint_state("/joint_states", &state(arm, t, 10.0, 0.0, ns), ns)
            .unwrap_or_else(|e| panic!("{e}"));
        if let Some(l) = leader {
            let ns = ns + 5_000_000;
            bag.write_joint_state(
                "/leader/joint_states",
                &state(l, t + 0.005, 10.0, 1.0, ns),
                ns,
            )
            .unwrap_or_else(|e| panic!("{e}"));
        }
    }
    use std::io::Write;
    bag.finish()
        .unwrap_or_else(|e| panic!("{e}"))
        .flush()
        .unwrap_or_else(|e| panic!("{e}"));
}

fn export(files: &[&Path], out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "--json".to_string(),
        "export".to_string(),
        "lerobot".to_string(),
    ];
    args.extend(files.iter().map(|f| f.display().to_string()));
    args.extend(["-o".to_string(), out.display().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    common::armctl(&args, None)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

#[test]
fn teleoperated_recordings_make_one_dataset_pyarrow_reads() {
    let dir = tmp("teleop");
    let arm = names(&["pan", "lift", "elbow"]);
    let leader = names(&["l_pan", "l_lift"]);
    let (one, two) = (dir.join("one.mcap"), dir.join("two.mcap"));
    bag(&one, &arm, Some(&leader), 2.0);
    bag(&two, &arm, Some(&leader), 1.0);
    let ds = dir.join("pick");
    let out = export(
        &[&one, &two],
        &ds,
        &[
            "--fps",
            "10",
            "--task",
            "pick up the cube",
            "--robot-type",
            "so101_follower",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let said = common::one_json(&out);
    assert_eq!(said["episodes"], 2);
    // Both arms were recorded from 5 ms to 2.0 s (1.0 s): 20 and 10
    // frames at 10 fps.
    assert_eq!(said["frames"], 30);
    assert_eq!(said["action"], "leader");
    assert!(stderr(&out).contains("30 frames at 10 fps; action: the leader's joints"));

    let read = common::read_lerobot(&ds);
    let info = &read["info"];
    assert_eq!(info["codebase_version"], "v3.0");
    assert_eq!(info["robot_type"], "so101_follower");
    assert_eq!(
        (
            &info["total_episodes"],
            &info["total_frames"],
            &info["total_tasks"],
            &info["fps"]
        ),
        (
            &Value::from(2),
            &Value::from(30),
            &Value::from(1),
            &Value::from(10)
        )
    );
    assert_eq!(info["splits"]["train"], "0:2");
    let features = &info["features"];
    assert_eq!(features["observation.state"]["dtype"], "float32");
    assert_eq!(
        features["observation.state"]["names"],
        serde_json::json!(arm)
    );
    assert_eq!(features["action"]["names"], serde_json::json!(leader));
    assert_eq!(features["action"]["shape"], serde_json::json!([2]));
    for name in [
        "timestamp",
        "frame_index",
        "episode_index",
        "index",
        "task_index",
    ] {
        assert_eq!(features[name]["shape"], serde_json::json!([1]), "{name}");
    }
    let types = &read["types"];
    assert_eq!(
        types["observation.state"],
        "fixed_size_list<item: float>[3]"
    );
    assert_eq!(types["action"], "fixed_size_list<item: float>[2]");
    assert_eq!(types["timestamp"], "float");
    for name in ["frame_index", "episode_index", "index", "task_index"] {
        assert_eq!(types[name], "int64", "{name}");
    }

    let rows = read["rows"].as_array().cloned().unwrap_or_default();
    assert_eq!(rows.len(), 30);
    for (i, row) in rows.iter().enumerate() {
        let (episode, k) = if i < 20 { (0, i) } else { (1, i - 20) };
        assert_eq!(row["index"], i, "{row}");
        assert_eq!(row["episode_index"], episode, "{row}");
        assert_eq!(row["frame_index"], k, "{row}");
        assert_eq!(row["task_index"], 0, "{row}");
        assert!(
            (f(&row["timestamp"]) - 0.1 * k as f64).abs() < 1e-6,
            "{row}"
        );
        // Resampled from the recorded times: 10°/s from 5 ms on, in
        // degrees; the leader 1° ahead.
        let pan = f(&row["observation.state"][0]);
        assert!((pan - (0.05 + k as f64)).abs() < 1e-3, "{row}");
        assert!((f(&row["observation.state"][1]) - 0.2f64.to_degrees()).abs() < 1e-3);
        assert!((f(&row["action"][0]) - (pan + 1.0)).abs() < 1e-3, "{row}");
    }

    let episodes = read["episodes"].as_array().cloned().unwrap_or_default();
    assert_eq!(episodes.len(), 2);
    for (e, (from, to)) in episodes.iter().zip([(0, 20), (20, 30)]) {
        assert_eq!(e["dataset_from_index"], from, "{e}");
        assert_eq!(e["dataset_to_index"], to, "{e}");
        assert_eq!(e["length"], to - from, "{e}");
        assert_eq!(e["tasks"], serde_json::json!(["pick up the cube"]), "{e}");
        assert_eq!(e["data/chunk_index"], 0, "{e}");
        assert_eq!(e["data/file_index"], 0, "{e}");
    }
    let episode_stats = read["episode_stats"].to_string();
    for column in [
        "stats/observation.state/mean",
        "stats/action/q99",
        "stats/index/count",
    ] {
        assert!(episode_stats.contains(column), "{column}: {episode_stats}");
    }
    assert_eq!(
        read["tasks"],
        serde_json::json!([{"task_index": 0, "task": "pick up the cube"}])
    );
    // As pandas writes it: the task is the frame's index.
    assert_eq!(read["task_index"], serde_json::json!(["task"]));

    let stats = &read["stats"]["observation.state"];
    assert_eq!(stats["count"], serde_json::json!([30]));
    assert!(
        (f(&stats["mean"][0]) - f(&read["state0_mean"])).abs() < 1e-4,
        "{stats}"
    );
    assert!(
        (f(&stats["std"][0]) - f(&read["state0_std"])).abs() < 1e-4,
        "{stats}"
    );
    assert!(
        (f(&stats["min"][0]) - 0.05).abs() < 1e-3 && (f(&stats["max"][0]) - 19.05).abs() < 1e-3
    );
    // The pans sorted: 0.05, 0.05, 1.05, 1.05, … 9.05, 9.05, 10.05, … 19.05;
    // quantiles linear between neighbours (at 14.5 and 28.71 of 29).
    assert!((f(&stats["q50"][0]) - 7.05).abs() < 1e-3, "{stats}");
    assert!((f(&stats["q99"][0]) - 18.76).abs() < 1e-3, "{stats}");
    assert_eq!(read["stats"]["index"]["max"], serde_json::json!([29.0]));
}

#[test]
fn a_recording_with_no_leader_takes_its_actions_from_the_next_frame() {
    let dir = tmp("plain");
    let csv = dir.join("take.csv");
    std::fs::write(
        &csv,
        "time_s,pan,lift\n0.0,0,5\n0.5,10,5\n1.0,20,5\n1.5,30,5\n2.0,40,5\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let ds = dir.join("ds");
    let out = export(&[&csv], &ds, &["--fps", "4"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let said = common::one_json(&out);
    assert_eq!(
        (&said["frames"], &said["action"]),
        (&Value::from(9), &Value::from("next_state"))
    );
    let read = common::read_lerobot(&ds);
    assert_eq!(read["info"]["robot_type"], Value::Null);
    assert_eq!(read["tasks"][0]["task"], "armctl recording");
    let rows = read["rows"].as_array().cloned().unwrap_or_default();
    for (k, row) in rows.iter().enumerate() {
        assert!(
            (f(&row["observation.state"][0]) - 5.0 * k as f64).abs() < 1e-3,
            "{row}"
        );
        let next = (5.0 * (k + 1) as f64).min(40.0);
        assert!((f(&row["action"][0]) - next).abs() < 1e-3, "{row}");
    }
}

#[test]
fn recordings_that_do_not_make_one_dataset_are_refused_with_nothing_written() {
    let dir = tmp("refused");
    let (a, b, t) = (dir.join("a.mcap"), dir.join("b.mcap"), dir.join("t.mcap"));
    bag(&a, &names(&["pan", "lift", "elbow"]), None, 0.5);
    bag(&b, &names(&["pan", "lift", "wrist"]), None, 0.5);
    bag(
        &t,
        &names(&["pan", "lift", "elbow"]),
        Some(&names(&["l"])),
        0.5,
    );
    let ds = dir.join("ds");
    let refused = |files: &[&Path], extra: &[&str], says: &str| {
        let out = export(files, &ds, extra);
        assert_eq!(code(&out), 5, "{}", stderr(&out));
        assert!(stderr(&out).contains(says), "{}", stderr(&out));
        assert!(
            stderr(&out).contains("nothing was written"),
            "{}",
            stderr(&out)
        );
        assert!(!ds.exists() && !dir.join(".ds.partial").exists());
    };
    refused(
        &[&a, &b],
        &[],
        &format!(
            "{} records the joints pan, lift, wrist where {} records pan, lift, elbow",
            b.display(),
            a.display()
        ),
    );
    refused(&[&a, &t], &[], "holds a leader arm");
    refused(&[&a], &["--fps", "0"], "the frame rate must be 1 to 1000");
    refused(&[], &[], "needs one recording or more");
    refused(&[&a], &["--task", " "], "--task must say something");
    let backwards = dir.join("backwards.csv");
    std::fs::write(&backwards, "time_s,pan\n0.0,1\n0.3,1\n0.2,2\n")
        .unwrap_or_else(|e| panic!("{e}"));
    refused(
        &[&backwards],
        &[],
        "frame 2: its time 0.2 s is before the frame before",
    );
    // A folder that holds something is left as it is.
    std::fs::create_dir_all(&ds).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(ds.join("mine.txt"), "keep").unwrap_or_else(|e| panic!("{e}"));
    let out = export(&[&a], &ds, &[]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("is not an empty folder"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::fs::read_to_string(ds.join("mine.txt")).ok().as_deref(),
        Some("keep")
    );
    // An empty one is written into.
    std::fs::remove_file(ds.join("mine.txt")).unwrap_or_else(|e| panic!("{e}"));
    let out = export(&[&a], &ds, &[]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(ds.join("meta/info.json").exists());
    // Without -o, nothing to write into.
    let out = common::armctl(&["export", "lerobot", &a.display().to_string()], None);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("give it with -o DIR"),
        "{}",
        stderr(&out)
    );
}
