//! One exit-code table, one meaning per code, for every command: the table
//! `--help` prints is the README's, and each fault gives its code whichever
//! command meets it.

mod common;

use common::{armctl, code, stderr, stdout, SimProcess};

/// The "Exit codes:" block of `armctl --help`.
fn help_table() -> String {
    let text = stdout(&armctl(&["--help"], None));
    let start = text
        .find("Exit codes:")
        .unwrap_or_else(|| panic!("no exit codes in --help: {text}"));
    text[start..].trim_end().to_string()
}

#[test]
fn the_readme_gives_the_same_table_as_help() {
    let readme = std::fs::read_to_string(common::repo_path("README.md")).unwrap_or_default();
    let table = help_table();
    assert!(
        readme.contains(&table),
        "README.md must hold `armctl --help`'s table exactly:\n{table}"
    );
    for code in 0..=10 {
        assert!(
            table.contains(&format!("\n  {code:>2}  ")),
            "code {code} missing"
        );
    }
}

/// Every command that talks to the servos, with arguments that need no
/// input.
const BUS_COMMANDS: [&[&str]; 8] = [
    &["status"],
    &["reach", "0.25", "0.1", "0.2"],
    &["point", "2", "0.5", "1"],
    &["pose", "--home"],
    &["torque", "on"],
    &["torque", "off"],
    &["reboot"],
    &["calibrate", "write-limits"],
];

#[test]
fn a_missing_servo_is_7_for_every_command() {
    let mut sim = SimProcess::start();
    sim.say("absent 6");
    for cmd in BUS_COMMANDS {
        let mut args = vec!["--port", sim.device.as_str()];
        args.extend_from_slice(cmd);
        let out = armctl(&args, None);
        assert_eq!(code(&out), 7, "{cmd:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("servo 6"),
            "{cmd:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn replies_that_stay_garbled_are_7_for_every_command() {
    let mut sim = SimProcess::start();
    for cmd in BUS_COMMANDS {
        sim.say("corrupt 2 1000");
        let mut args = vec!["--port", sim.device.as_str()];
        args.extend_from_slice(cmd);
        let out = armctl(&args, None);
        assert_eq!(code(&out), 7, "{cmd:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("servo 2"),
            "{cmd:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn an_unknown_dof_is_5_and_a_bad_config_3_and_a_bad_port_8() {
    for cmd in [
        &["torque", "on", "knee"][..],
        &["torque", "off", "knee"],
        &["reboot", "knee"],
        &["pose", "knee=3"],
        &["fk", "knee=3"],
    ] {
        let mut args = vec!["--dry-run"];
        args.extend_from_slice(cmd);
        let out = armctl(&args, None);
        assert_eq!(code(&out), 5, "{cmd:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("`knee`"), "{}", stderr(&out));
    }
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = 3\n").unwrap_or_else(|e| panic!("{e}"));
    let bad = bad.display().to_string();
    for cmd in BUS_COMMANDS {
        let mut args = vec!["-c", bad.as_str(), "--dry-run"];
        args.extend_from_slice(cmd);
        assert_eq!(code(&armctl(&args, None)), 3, "{cmd:?}");
        let mut args = vec!["--port", "/dev/does-not-exist"];
        args.extend_from_slice(cmd);
        assert_eq!(code(&armctl(&args, None)), 8, "{cmd:?}");
    }
    assert_eq!(code(&armctl(&["reach", "--no-such-flag"], None)), 2);
}

#[test]
fn status_with_a_servo_absent_shows_the_others_and_marks_it() {
    let mut sim = SimProcess::start();
    sim.say("absent 3");
    let out = armctl(&["--port", &sim.device, "status"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let table = common::stdout(&out);
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 7, "{table}");
    for (i, row) in rows.iter().enumerate() {
        let id = i + 1;
        assert!(row.trim_start().starts_with(&id.to_string()), "{table}");
        // The others with their readings, servo 3 marked.
        assert_eq!(row.contains("NO REPLY"), id == 3, "{table}");
        assert!(row.contains("XM430") || row.contains("XL430") || row.contains("XC330"));
    }
    assert!(stderr(&out).contains("servo 3") && stderr(&out).contains("scan --baud all"));
    let out = armctl(&["--port", &sim.device, "status", "--json"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let v = common::one_json(&out);
    let ids: Vec<u64> = v["servos"]
        .as_array()
        .map(|a| a.iter().filter_map(|s| s["id"].as_u64()).collect())
        .unwrap_or_default();
    assert_eq!(ids, [1, 2, 4, 5, 6, 7], "{v}");
    assert!(v["servos"][0]["temperature_c"].is_i64(), "{v}");
    assert_eq!(v["silent"][0]["id"], 3, "{v}");
    assert!(
        v["silent"][0]["error"]
            .as_str()
            .is_some_and(|e| e.contains("does not answer")),
        "{v}"
    );
    // Back on the bus: all seven, no `silent`, exit 0.
    sim.say("present 3");
    let out = armctl(&["--port", &sim.device, "status", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    assert_eq!(v["servos"].as_array().map(Vec::len), Some(7));
    assert!(v.get("silent").is_none(), "{v}");
}
