//! The dry run remembers: successive commands on the simulated bus of one
//! config continue where the last left off (positions, torque, EEPROM
//! settings), `armctl sim` serves the same arm, `--fresh` and `sim --reset`
//! start a new one, each command says once on stderr that nothing real
//! moves, and two at once on one config are refused as a busy port is.

mod common;

use common::{armctl_remembering, code, one_json, stderr, SimProcess};
use std::path::Path;

const NOTICE: &str = "simulated bus: no hardware is moving";

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["--dry-run"];
    all.extend_from_slice(args);
    armctl_remembering(&all, b"", dir)
}

/// `status --json`'s servo for `dof`.
fn servo(dir: &Path, dof: &str) -> serde_json::Value {
    let out = run(dir, &["status", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    v["servos"]
        .as_array()
        .and_then(|a| a.iter().find(|s| s["dof"] == dof).cloned())
        .unwrap_or_else(|| panic!("no {dof}: {v}"))
}

/// The remembered chain of the default config, from its state file.
fn remembered(dir: &Path) -> Vec<armctl_sim::Servo> {
    let file = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "sim"))
        .unwrap_or_else(|| panic!("no state file in {}", dir.display()));
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{e}"));
    armctl_sim::state::decode(&text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn successive_dry_runs_continue_where_the_last_left_off() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    let out = run(state, &["pose", "elbow_flex=60", "--wait", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // Said once, on stderr only.
    assert_eq!(stderr(&out).matches(NOTICE).count(), 1, "{}", stderr(&out));
    assert!(!common::stdout(&out).contains(NOTICE));
    let elbow = servo(state, "elbow_flex");
    assert!(
        (elbow["position_deg"].as_f64().unwrap_or(0.0) - 60.0).abs() < 0.2,
        "{elbow}"
    );
    assert_eq!(elbow["torque"], true);
    // Torque off stays off; the elbow stays where it was.
    assert_eq!(code(&run(state, &["torque", "off"])), 0);
    let elbow = servo(state, "elbow_flex");
    assert_eq!(elbow["torque"], false);
    assert!(
        (elbow["position_deg"].as_f64().unwrap_or(0.0) - 60.0).abs() < 0.2,
        "{elbow}"
    );
    // An EEPROM write lasts: the calibrated limits written into the servos.
    let before = remembered(state);
    let out = run(state, &["calibrate", "write-limits", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let written = one_json(&out);
    let after = remembered(state);
    let max_limit = 48; // Max Position Limit, X series
    for (i, limit) in written["limits"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        assert_eq!(
            after[i].peek(max_limit),
            limit["max_ticks"].as_i64().unwrap_or(-1),
            "servo {i}"
        );
    }
    assert_eq!(before.len(), after.len());
    // `armctl sim` serves the same arm: the elbow at 60°, limp.
    let mut sim = SimProcess::spawn_remembering(&["--no-wire-timing"], state);
    let listed = sim.list(7);
    let elbow_ticks = listed
        .iter()
        .find(|s| s.id == 4)
        .map(|s| (s.present_ticks, s.torque_on));
    assert_eq!(elbow_ticks, Some((2731, false)), "{listed:?}");
    // While it serves, a dry run of the config is refused as a busy port.
    let out = run(state, &["status"]);
    assert_eq!(code(&out), 8, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("port busy: held by pid"),
        "{}",
        stderr(&out)
    );
    assert!(sim.finish().success());
    // --fresh starts a new arm (home, as set up) and it is remembered.
    let out = run(state, &["--fresh", "status", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let elbow = servo(state, "elbow_flex");
    assert!(
        (elbow["position_deg"].as_f64().unwrap_or(0.0) - 90.0).abs() < 0.01,
        "{elbow}"
    );
}

#[test]
fn sim_reset_starts_a_new_arm_and_sim_leaves_its_arm_to_the_next_dry_run() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    assert_eq!(code(&run(state, &["pose", "elbow_flex=60", "--wait"])), 0);
    // Reset: the arm at home.
    let mut sim = SimProcess::spawn_remembering(&["--no-wire-timing", "--reset"], state);
    let listed = sim.list(7);
    assert_eq!(
        listed.iter().find(|s| s.id == 4).map(|s| s.present_ticks),
        Some(3072)
    );
    // What the console does lasts too: servo 4 turned by hand.
    sim.say("move 4 2500");
    assert!(sim.finish().success());
    let elbow = servo(state, "elbow_flex");
    assert_eq!(elbow["position_ticks"], 2500, "{elbow}");
}

#[test]
fn a_state_of_other_servos_is_set_aside_with_a_warning() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    assert_eq!(code(&run(state, &["status"])), 0);
    let file = std::fs::read_dir(state)
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "sim"))
        .unwrap_or_else(|| panic!("no state file"));
    std::fs::write(&file, "garbage").unwrap_or_else(|e| panic!("{e}"));
    let out = run(state, &["status"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("cannot be used"), "{}", stderr(&out));
    assert!(file.with_extension("sim.bad").exists());
    // And the new arm is remembered from then on.
    assert!(!remembered(state).is_empty());
}
