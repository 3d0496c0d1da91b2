//! A hardware error, from what shows it to a move that lands, on both
//! families: `status` says it and exits 7, every hint names the command
//! that clears it on that family (`armctl clear-fault`: a reboot on
//! Dynamixel, torque on again on Feetech, which has no reboot), that
//! command clears it, and the arm moves again. A cause that stays (a
//! servo too hot) is named, and a power cycle (the next `armctl sim`)
//! clears it.

mod common;

use common::{armctl_remembering, code, one_json, stderr, stdout, SimProcess};
use std::path::Path;

const SO101: &str = "config/so101.toml";

fn so101_sim(state: &Path) -> SimProcess {
    let mut sim = SimProcess::spawn_remembering(&["-c", SO101, "--no-wire-timing"], state);
    sim.servos = 6;
    sim
}

fn on(port: &str, state: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["-c", SO101, "--port", port];
    all.extend_from_slice(args);
    armctl_remembering(&all, b"", state)
}

#[test]
fn a_feetech_overload_is_shown_cleared_by_the_hinted_command_and_the_arm_moves_again() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    let mut sim = so101_sim(state);
    let port = sim.device.clone();
    assert_eq!(code(&on(&port, state, &["torque", "on"])), 0);
    sim.say("fault 3 overload");
    assert!(!sim.list(6)[2].torque_on, "the protection released it");

    // status shows it, exits with the table's hardware-fault code, and
    // its hint names a command this family has.
    let out = on(&port, state, &["status"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("servo 3 (elbow_flex): overload"), "{err}");
    // The hint's command reaches this arm as printed: its config and port.
    let hinted = format!("`armctl -c {SO101} --port {port} clear-fault`");
    assert!(err.contains(&hinted), "{err}");
    assert!(!err.contains("armctl reboot"), "{err}");
    // A move is refused with the same hint.
    let out = on(&port, state, &["pose", "elbow_flex=30"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(stderr(&out).contains(&hinted), "{}", stderr(&out));
    // `reboot` is refused, pointing at the command that works.
    let out = on(&port, state, &["reboot"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(stderr(&out).contains(&hinted), "{}", stderr(&out));

    // The hint's command clears it: said before and after, torque off.
    let out = on(&port, state, &["clear-fault"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("before clearing: servo 3 (elbow_flex): overload (0x20)"),
        "{text}"
    );
    let listed = sim.list(6);
    assert_eq!(
        (listed[2].hardware_error, listed[2].torque_on),
        (0, false),
        "{listed:?}"
    );
    // status is clean, and a move lands.
    let out = on(&port, state, &["status"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = on(&port, state, &["pose", "elbow_flex=30", "--wait", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let moved = one_json(&out);
    assert_eq!(moved["outcome"], "arrived", "{moved}");
    let listed = sim.list(6);
    assert!(listed[2].torque_on, "{listed:?}");
    assert!(
        (listed[2].goal_ticks - listed[2].present_ticks).abs() <= 2,
        "{listed:?}"
    );
    assert!(sim.finish().success());
}

#[test]
fn a_cause_that_stays_is_named_and_a_power_cycle_clears_it() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    let mut sim = so101_sim(state);
    let port = sim.device.clone();
    assert_eq!(code(&on(&port, state, &["torque", "on"])), 0);
    sim.say("fault 2 overheating");
    let out = on(&port, state, &["--json", "clear-fault"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains(
            "still faulty after torque was switched on again: servo 2 (shoulder_lift): overheating"
        ),
        "{err}"
    );
    assert!(err.contains("power switched off and on"), "{err}");
    assert_eq!(sim.list(6)[1].hardware_error, 0x04);
    assert!(sim.finish().success());
    // The next simulator is the power switched off and on.
    let mut sim = so101_sim(state);
    let port = sim.device.clone();
    assert_eq!(sim.list(6)[1].hardware_error, 0);
    let out = on(&port, state, &["--json", "clear-fault"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["how"], "torque_reenable", "{v}");
    assert_eq!(v["faults_before"], serde_json::json!([]), "{v}");
    assert!(v.get("rebooted").is_none(), "{v}");
    assert!(sim.finish().success());
}

#[test]
fn on_dynamixel_clear_fault_is_a_reboot() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let state = dir.path();
    let mut sim = SimProcess::spawn_remembering(&["--no-wire-timing"], state);
    let port = sim.device.clone();
    let run = |args: &[&str]| {
        let mut all = vec!["--port", &port];
        all.extend_from_slice(args);
        armctl_remembering(&all, b"", state)
    };
    assert_eq!(code(&run(&["torque", "on"])), 0);
    sim.say("fault 4 overheating");
    let out = run(&["status", "--json"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let hinted = format!("`armctl -c config/arm.toml --port {port} reboot`");
    assert!(stderr(&out).contains(&hinted), "{}", stderr(&out));
    // The JSON still carries every servo.
    assert_eq!(one_json(&out)["servos"][3]["hardware_error"], 0x04);
    let out = run(&["--json", "clear-fault", "elbow_flex", "--torque-on"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["how"], "reboot", "{v}");
    assert_eq!(v["rebooted"], serde_json::json!(["elbow_flex"]), "{v}");
    assert_eq!(v["faults_before"][0]["id"], 4, "{v}");
    let listed = sim.list(7);
    assert_eq!((listed[3].hardware_error, listed[3].torque_on), (0, true));
    assert!(sim.finish().success());
}
