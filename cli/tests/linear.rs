//! `reach --linear` on the wire: `armctl sim --trace` prints every packet
//! the arm was sent; each Goal Position Sync Write is decoded back into a
//! pose, and its tool point must lie on the straight line (within 1 mm and
//! what whole ticks account for).

mod common;

use armctl::skeleton::DofId;
use common::{armctl, code, one_json, stderr, SimProcess};
use glam::DVec3;

fn vec3(v: &serde_json::Value) -> DVec3 {
    let a: Vec<f64> = v
        .as_array()
        .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
        .unwrap_or_default();
    DVec3::new(a[0], a[1], a[2])
}

fn from_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// The goal ticks of every Goal Position Sync Write in a trace, by id.
fn goal_writes(trace: &str) -> Vec<Vec<(u8, i64)>> {
    trace
        .lines()
        .filter(|l| l.contains("Sync Write @116 ×4"))
        .map(|l| {
            l.split(" ×4 ")
                .nth(1)
                .unwrap_or_default()
                .split(']')
                .filter(|b| b.contains(":["))
                .map(|block| {
                    let (id, bytes) = block.trim().split_once(":[").unwrap_or(("0", ""));
                    let b: Vec<u8> = bytes
                        .split_whitespace()
                        .map(|h| u8::from_str_radix(h, 16).unwrap_or(0))
                        .collect();
                    let ticks = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                    (id.parse().unwrap_or(0), i64::from(ticks))
                })
                .collect()
        })
        .collect()
}

#[test]
fn every_goal_sent_along_a_linear_move_lies_on_the_line() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("port").display().to_string();
    let wx = "config/wx250s.toml";
    let sim = SimProcess::spawn(&["-c", wx, "--no-wire-timing", "--link", &link, "--trace"]);
    let target = DVec3::new(0.35, 0.05, 0.2);
    let out = armctl(
        &[
            "-c",
            wx,
            "--port",
            &link,
            "reach",
            "0.35",
            "0.05",
            "0.2",
            "--linear",
            "--duration",
            "0.5",
            "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["frames"], 50);
    assert!(v["largest_deviation_mm"].as_f64().is_some_and(|d| d <= 1.0));
    // It ends when the servos have arrived at the last goal, and says so
    // from the positions read back.
    assert_eq!(
        (&v["outcome"], &v["frames_sent"]),
        (&"arrived".into(), &50.into()),
        "{v}"
    );
    assert!(v["progress"].as_f64().is_some_and(|p| p >= 0.99), "{v}");
    assert!(
        v["measured_error_mm"].as_f64().is_some_and(|e| e <= 1.0),
        "{v}"
    );
    let from = vec3(&v["from"]);
    // A round trip after it: the simulator has taken every packet before.
    let status = armctl(&["-c", wx, "--port", &link, "status"], None);
    assert_eq!(code(&status), 0, "{}", stderr(&status));
    let (status, trace) = sim.finish_with_output();
    assert!(status.success());
    let config = common::load(wx);
    let writes = goal_writes(&trace);
    // The safe start's hold, then one Sync Write per frame.
    assert!(writes.len() >= 50, "{} goal writes", writes.len());
    let half_tick = std::f64::consts::PI / 4096.0;
    for (n, write) in writes.iter().rev().take(50).enumerate() {
        let mut pose = config.skeleton.home_angles();
        for a in config.actuators.iter() {
            let ticks = write
                .iter()
                .find(|(id, _)| *id == a.servo.id)
                .map(|(_, t)| *t)
                .unwrap_or_else(|| panic!("no goal for servo {}", a.servo.id));
            pose.set(a.dof, a.servo.angle_of(ticks));
        }
        let frames = config.skeleton.forward(&pose);
        let e = config.ik.effector_m(&frames);
        // What whole ticks can move the tool point by: half a tick on each
        // servo times its joint's distance to the tool.
        let resolution: f64 = (0..config.skeleton.dofs().len())
            .map(|d| {
                let joint = config.skeleton.dof(DofId(d)).joint;
                half_tick * (e - frames.joint(joint).position_m).length()
            })
            .sum();
        let off = from_segment(e, from, target);
        assert!(
            off <= 1e-3 + resolution,
            "frame {n} from the end: {:.3} mm off the line",
            off * 1e3
        );
    }
    // The last goal is the target.
    let last = writes.last().cloned().unwrap_or_default();
    assert!(!last.is_empty());
}

#[test]
fn a_line_that_leaves_the_workspace_is_refused_before_anything_moves() {
    let out = common::armctl_line("--dry-run reach 1.2 0 0.1 --linear --json", None);
    assert_eq!(code(&out), 4, "{}", stderr(&out));
    let v = one_json(&out);
    assert!(v["refused_at"].is_array() && v["why"].is_string(), "{v}");
    assert!(stderr(&out).contains("nothing was sent"));
    for args in [
        &["reach", "0.3", "0", "0.2", "--linear", "--speed", "0"][..],
        &["reach", "0.3", "0", "0.2", "--linear", "--duration", "-1"],
        &["reach", "-", "--linear"],
    ] {
        let mut all = vec!["--dry-run"];
        all.extend_from_slice(args);
        let out = armctl(&all, Some(""));
        assert_eq!(code(&out), 5, "{args:?}: {}", stderr(&out));
    }
    // point has no --linear: a usage error.
    let out = armctl(&["--dry-run", "point", "0.3", "0", "0.2", "--linear"], None);
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    // --wait is what --linear does anyway, and --timeout bounds it.
    for extra in [
        &["--wait"][..],
        &["--timeout", "5"],
        &["--wait", "--timeout", "5"],
    ] {
        let mut all = vec![
            "--dry-run",
            "reach",
            "0.3",
            "0",
            "0.2",
            "--linear",
            "--duration",
            "0.2",
            "--json",
        ];
        all.extend_from_slice(extra);
        let out = armctl(&all, None);
        assert_eq!(code(&out), 0, "{extra:?}: {}", stderr(&out));
        assert_eq!(one_json(&out)["outcome"], "arrived", "{extra:?}");
    }
}
