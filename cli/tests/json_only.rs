//! `--json` keeps its promise on every command: stdout carries only JSON
//! lines (the human text goes to stderr), and a command that would print a
//! document or a console on stdout refuses `--json` (exit 5) with nothing
//! on stdout.

mod common;

use common::{armctl, code, json_lines, stderr, stdout};
use std::path::{Path, PathBuf};

/// A copy of a shipped config in `dir`, so calibration files land there.
fn config_copy(dir: &Path, name: &str) -> PathBuf {
    let from = common::repo_path(&format!("config/{name}"));
    let path = dir.join(name);
    std::fs::copy(&from, &path).unwrap_or_else(|e| panic!("{}: {e}", from.display()));
    path
}

/// `armctl -c CONFIG --dry-run --json ARGS` with `stdin`: exit 0, and only
/// JSON on stdout; returns the lines.
fn json_of(config: &Path, args: &[&str], stdin: &str) -> Vec<serde_json::Value> {
    let mut all = vec![
        "-c",
        config.to_str().unwrap_or_default(),
        "--dry-run",
        "--json",
    ];
    all.extend_from_slice(args);
    let out = armctl(&all, Some(stdin));
    assert_eq!(code(&out), 0, "{args:?}: {}", stderr(&out));
    let lines = json_lines(&out);
    assert!(!lines.is_empty(), "{args:?}: no JSON on stdout");
    lines
}

#[test]
fn every_command_prints_only_json_with_json() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let arm = config_copy(dir.path(), "arm.toml");
    let omx = config_copy(dir.path(), "open_manipulator_x.toml");
    for args in [
        &["check"][..],
        &["fk"],
        &["solve", "0.25", "0.1", "0.2"],
        &["reach", "0.25", "0.1", "0.2", "--wait"],
        &["point", "1", "0", "0.3"],
        &["pose", "elbow_flex=30", "--wait"],
        &["status"],
        &["scan", "--baud", "1000000"],
        &["ports"],
    ] {
        json_of(&arm, args, "");
    }
    // torque and reboot say what they did as JSON.
    let v = json_of(&arm, &["torque", "off", "elbow_flex"], "");
    assert_eq!(v[0]["torque"], "off");
    assert_eq!(v[0]["dofs"], serde_json::json!(["elbow_flex"]));
    let v = json_of(&arm, &["torque", "on"], "");
    assert_eq!(v[0]["dofs"].as_array().map(Vec::len), Some(7), "{v:?}");
    let v = json_of(&arm, &["reboot", "--torque-on"], "");
    assert_eq!(v[0]["faults_before"], serde_json::json!([]));
    assert_eq!(v[0]["torque"], "on");
    assert_eq!(v[0]["rebooted"].as_array().map(Vec::len), Some(7), "{v:?}");
    // The calibration: none yet, then zero (the prompts on stderr, Enter on
    // stdin), then shown, then the limits written.
    let v = json_of(&arm, &["calibrate", "show"], "");
    assert_eq!(
        (&v[0]["entries"], &v[0]["written"]),
        (&serde_json::Value::Null, &false.into())
    );
    let v = json_of(&arm, &["calibrate", "zero", "--yes"], "\n");
    assert_eq!(v[0]["written"], true, "{v:?}");
    let entries = v[0]["entries"].as_array().cloned().unwrap_or_default();
    assert_eq!(entries.len(), 7, "{v:?}");
    assert!(
        entries.iter().all(|e| e["zero_offset_ticks"].is_i64()),
        "{v:?}"
    );
    assert!(dir.path().join("arm.calibration.toml").exists());
    let v = json_of(&arm, &["calibrate", "show"], "");
    assert_eq!(
        (&v[0]["entries"], &v[0]["written"]),
        (&serde_json::Value::Array(entries), &false.into())
    );
    let v = json_of(&arm, &["calibrate", "write-limits"], "");
    assert_eq!(v[0]["limits"].as_array().map(Vec::len), Some(7), "{v:?}");
    // Files: with -o, a line saying where each went.
    let svg = dir.path().join("arm.svg");
    let urdf = dir.path().join("arm.urdf");
    let imported = dir.path().join("imported.toml");
    let svg_s = svg.display().to_string();
    let urdf_s = urdf.display().to_string();
    let imported_s = imported.display().to_string();
    let wx = common::repo_path("tests/robots/wx250s.urdf");
    let wx_s = wx.display().to_string();
    for (args, file) in [
        (vec!["render", "elbow_flex=45", "-o", &svg_s], &svg),
        (vec!["export", "urdf", "-o", &urdf_s], &urdf),
        (
            vec![
                "import",
                "urdf",
                &wx_s,
                "--tip",
                "wx250s/ee_gripper_link",
                "-o",
                &imported_s,
            ],
            &imported,
        ),
    ] {
        let v = json_of(&arm, &args, "");
        assert_eq!(v[0]["written"], file.display().to_string(), "{args:?}");
        assert!(file.exists(), "{args:?}");
    }
    // The gripper.
    json_of(&omx, &["grip", "open", "--wait"], "");
}

#[test]
fn commands_that_print_a_document_or_a_console_refuse_json() {
    for args in [
        &["render"][..],
        &["export", "urdf"],
        &["import", "urdf", "robot.urdf"],
        &["man"],
        &["completions", "bash"],
        &["sim"],
    ] {
        let mut all = vec!["--json", "--dry-run"];
        all.extend_from_slice(args);
        let out = armctl(&all, None);
        assert_eq!(code(&out), 5, "{args:?}: {}", stderr(&out));
        assert_eq!(stdout(&out), "", "{args:?}");
        assert!(
            stderr(&out).contains("--json"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
    // Without --json they print as before.
    let out = armctl(&["render"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stdout(&out).starts_with("<svg"));
}
