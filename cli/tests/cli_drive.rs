//! The driving commands as a user runs them: on the in-process simulated
//! bus (`--dry-run`), and through the pty of a separate `armctl sim`.

mod common;

use common::{armctl, code, json_lines, one_json, stderr, stdout, SimProcess};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn reach_on_the_dry_run_bus_arrives_and_measures_its_error() {
    let out = common::armctl_line("--dry-run reach 0.25 0.1 0.2 --wait --json", None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["reached"], true);
    let servos = v["servos"]
        .as_object()
        .unwrap_or_else(|| panic!("no servos: {v}"));
    assert_eq!(servos.len(), 7);
    for key in ["servo", "goal_ticks", "clamped"] {
        assert!(servos["elbow_flex"].get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["wait"]["outcome"], "arrived");
    let err = v["wait"]["measured_error_mm"].as_f64().unwrap_or(99.0);
    assert!(err < 1.5, "measured {err} mm");
}

#[test]
fn one_sync_write_of_goals_per_reach_after_the_safe_start_seen_with_trace() {
    let out = armctl(&["--dry-run", "--trace", "reach", "0.3", "0", "0.2"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let trace = stderr(&out);
    // Sync Write (0x83) to Goal Position (116 = 0x74, 0x00).
    let goal_writes = trace
        .lines()
        .filter(|l| l.contains("sending") && l.contains("FE, ") && l.contains("83, 74, 00, 04, 00"))
        .count();
    // The safe start (goals := where the servos stand, before torque on),
    // then the reach's one Sync Write.
    assert_eq!(goal_writes, 2, "{trace}");
    assert!(
        trace.lines().any(|l| l.starts_with("trace ←")),
        "replies are traced too"
    );
}

#[test]
fn reach_stream_skips_bad_lines_without_sending() {
    let out = armctl(
        &["--dry-run", "reach", "-", "--json"],
        Some("0.3 0 0.2\n1 2\n0.3 0.02 0.2\n"),
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1]["line"], 2);
    assert!(lines[1]["error"].is_string());
    assert_eq!(lines[2]["reached"], true);
    assert!(stderr(&out).contains("line 2: expected three numbers"));
}

#[test]
fn point_aims_and_pose_moves_named_dofs() {
    let out = armctl(&["--dry-run", "point", "2", "0.5", "1", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["goal"], "aim");
    assert!(v["aim_error_deg"].as_f64().unwrap_or(9.0) < 0.01);
    let out = armctl(&["--dry-run", "pose", "elbow_flex=60", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["servos"]["elbow_flex"]["goal_ticks"], 2048 + 683);
    // Unnamed DOFs stay where they are: the shoulder at its home, 0°.
    assert_eq!(v["servos"]["shoulder_yaw"]["goal_ticks"], 2048);
    let out = armctl(&["--dry-run", "pose", "elbow_flex=200"], None);
    assert_eq!(code(&out), 5);
    assert!(stderr(&out).contains("outside its limits"));
    assert_eq!(
        code(&armctl(&["--dry-run", "pose", "--home", "--wait"], None)),
        0
    );
}

#[test]
fn status_scan_torque_reboot_on_the_dry_run_bus() {
    let out = armctl(&["--dry-run", "status", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    let servos = v["servos"].as_array().unwrap_or_else(|| panic!("{v}"));
    assert_eq!(servos.len(), 7);
    for key in [
        "id",
        "dof",
        "model",
        "position_deg",
        "position_ticks",
        "temperature_c",
        "voltage_v",
        "load",
        "hardware_error",
        "torque",
    ] {
        assert!(servos[0].get(key).is_some(), "missing {key}");
    }
    let out = armctl(&["--dry-run", "scan", "--json"], None);
    let v = one_json(&out);
    assert_eq!(v["servos"].as_array().map(Vec::len), Some(7));
    assert_eq!(v["servos"][4]["model"], "XL430-W250");
    let out = armctl(&["--dry-run", "scan", "--baud", "57600", "--json"], None);
    assert_eq!(one_json(&out)["servos"].as_array().map(Vec::len), Some(0));
    assert_eq!(code(&out), 7);
    // Without --json, nothing found says what was tried and what to check;
    // either way it fails (exit 7): there is no servo to drive.
    let out = armctl(&["--dry-run", "scan", "--baud", "57600"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("no servo answered at 57600 baud (a broadcast ping at each)")
            && stdout(&out).contains("have power")
            && stdout(&out).contains("`armctl -c config/arm.toml --dry-run scan --baud all`"),
        "{}",
        stdout(&out)
    );
    assert_eq!(
        code(&armctl(&["--dry-run", "torque", "off", "elbow_flex"], None)),
        0
    );
    let out = armctl(&["--dry-run", "torque", "on", "knee"], None);
    assert_eq!(code(&out), 5, "an unknown DOF is bad input");
    assert!(stderr(&out).contains("no servo drives a DOF named `knee`"));
    assert_eq!(code(&armctl(&["--dry-run", "reboot"], None)), 0);

    // The gripper by its name, on an arm that has one; an unknown name
    // lists it among the servos' names, before the bus is opened.
    let so101 = ["-c", "config/so101.toml", "--dry-run", "--json"];
    let out = armctl(&[&so101[..], &["torque", "on", "gripper"]].concat(), None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = armctl(&[&so101[..], &["torque", "off", "wrist"]].concat(), None);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("no servo drives a DOF named `wrist`")
            && err.contains("wrist_roll, gripper)")
            && err.contains("nothing was sent"),
        "{err}"
    );
    assert!(!err.contains("simulated bus"), "the bus was opened: {err}");
}

#[test]
fn a_missing_port_says_what_to_do() {
    let out = armctl(&["--port", "/dev/does-not-exist", "status"], None);
    assert_eq!(code(&out), 8);
    let err = stderr(&out);
    assert!(
        err.contains("/dev/does-not-exist: no such serial port"),
        "{err}"
    );
    // The hint lists the ports `armctl ports` sees (or says there are none).
    assert_eq!(code(&armctl(&["ports"], None)), 0);
    let listed = armctl(&["ports", "--json"], None);
    assert_eq!(code(&listed), 0);
    let ports: Vec<String> = common::one_json(&listed)["ports"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| p["path"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    if ports.is_empty() {
        assert!(
            err.contains("no serial port is there now (`armctl ports`"),
            "{err}"
        );
    } else {
        assert!(
            err.contains(&format!(
                "the other serial ports there are: {}",
                ports.join(", ")
            )),
            "{err}"
        );
    }
    // Something that is not a serial port is called that, not an ioctl.
    let out = armctl(&["--port", "/dev/null", "status"], None);
    assert_eq!(code(&out), 8);
    assert!(
        stderr(&out).contains("/dev/null: not a serial port"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn ctrl_c_during_a_wait_stops_the_arm_and_exits_6() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let slow = common::slow_arm(dir.path());
    let config = slow.display().to_string();
    let mut child = common::command()
        .args([
            "-c",
            &config,
            "--dry-run",
            "--trace",
            "reach",
            "0.25",
            "0.1",
            "0.2",
            "--wait",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    // Wait until it follows the move (its first read of Moving, 122, one
    // byte, on the trace: the goals are sent), then Ctrl-C.
    let mut err = BufReader::new(child.stderr.take().unwrap_or_else(|| panic!("stderr")));
    let mut seen = String::new();
    let following = |l: &str| l.contains("8A, 7A, 00, 01, 00") || l.contains("82, 7A, 00, 01, 00");
    loop {
        let mut line = String::new();
        if err.read_line(&mut line).unwrap_or(0) == 0 {
            panic!("armctl ended before it followed the move: {seen}");
        }
        let found = following(&line);
        seen.push_str(&line);
        if found {
            break;
        }
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .map(|s| s.success())
        .unwrap_or(false));
    let status = child.wait().unwrap_or_else(|e| panic!("{e}"));
    let mut rest = String::new();
    let _ = std::io::Read::read_to_string(&mut err, &mut rest);
    assert_eq!(status.code(), Some(6), "{seen}{rest}");
    assert!(
        rest.contains("interrupted by SIGINT (Ctrl-C); the arm decelerated to rest in"),
        "{rest}"
    );
}

#[test]
fn every_command_works_through_armctl_sims_pty() {
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    let with_port = |args: &[&str]| {
        let mut full = vec!["--port", port.as_str()];
        full.extend_from_slice(args);
        armctl(&full, None)
    };
    let out = with_port(&["reach", "0.25", "0.1", "0.2", "--wait", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(one_json(&out)["wait"]["outcome"], "arrived");
    // The move happened in the other process: its servos stay where they went.
    let status = one_json(&with_port(&["status", "--json"]));
    assert_eq!(status["servos"][3]["torque"], true);
    assert_ne!(status["servos"][3]["position_ticks"], 3072);
    assert_eq!(
        one_json(&with_port(&["scan", "--json"]))["servos"]
            .as_array()
            .map(Vec::len),
        Some(7)
    );
    assert_eq!(code(&with_port(&["torque", "off"])), 0);
    // A Sync Write is not answered: the read round trip of `status` makes
    // sure the simulator handled it before the console turns the shaft.
    let status = one_json(&with_port(&["status", "--json"]));
    assert_eq!(status["servos"][3]["torque"], false);
    assert!(sim.say("move 4 2500").contains("turned by hand"));
    let status = one_json(&with_port(&["status", "--json"]));
    assert_eq!(status["servos"][3]["position_ticks"], 2500);

    // A hardware error: reported, nothing moves until a reboot.
    assert!(sim.say("fault 4 overload").contains("0x20"));
    let out = with_port(&["reach", "0.25", "0.1", "0.2"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 4 (elbow_flex): overload"),
        "{}",
        stderr(&out)
    );
    assert_eq!(code(&with_port(&["reboot", "elbow_flex"])), 0);
    assert_eq!(code(&with_port(&["reach", "0.25", "0.1", "0.2"])), 0);

    // A servo gone: named with its joint.
    assert!(sim.say("detach 5").contains("unplugged"));
    let out = with_port(&["status"]);
    assert_eq!(code(&out), 7);
    assert!(
        stderr(&out).contains("servo 5 (forearm_twist, joint elbow) does not answer"),
        "{}",
        stderr(&out)
    );
    // And what to try.
    assert!(
        stderr(&out).contains("hint: check that the servo has power")
            && stderr(&out).contains("`armctl -c config/arm.toml --port ")
            && stderr(&out).contains(" scan --baud all`"),
        "{}",
        stderr(&out)
    );
    // The whole chain at another baud: every servo silent, the same hint.
    let out = with_port(&["--baud", "57600", "status"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(" scan --baud all`"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn low_latency_holds_the_cpus_awake_or_says_why_not() {
    let out = common::armctl_line("--dry-run --low-latency -v reach 0.25 0.1 0.2", None);
    let err = stderr(&out);
    // Whether this machine lets the test hold the request decides which
    // answer is right.
    let permitted = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")
        .is_ok();
    if permitted {
        assert_eq!(code(&out), 0, "{err}");
        assert!(
            err.contains("holding CPU wake-up latency at 0 µs through /dev/cpu_dma_latency"),
            "{err}"
        );
    } else {
        assert_eq!(code(&out), 9, "{err}");
        assert!(err.contains("/dev/cpu_dma_latency"), "{err}");
        assert!(err.contains("hint:"), "{err}");
    }
    // Without the flag nothing is asked of the host.
    let out = armctl(&["--dry-run", "-v", "reach", "0.25", "0.1", "0.2"], None);
    assert_eq!(code(&out), 0);
    assert!(!stderr(&out).contains("cpu_dma_latency"));
}

#[test]
fn a_one_shot_reach_puts_at_most_12_instructions_on_the_wire() {
    let out = armctl(
        &["--dry-run", "--trace", "reach", "0.25", "0.1", "0.2"],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let sent: Vec<String> = stderr(&out)
        .lines()
        .filter(|l| l.contains("sending instruction"))
        .map(str::to_string)
        .collect();
    // Connect (5 on the simulated chain, fresh from the factory: identity,
    // health, limits read and written, the profile), the safe start (its
    // read is the pose the solve starts from, its goal := present), torque
    // on and its check, the goals: 10.
    assert!(sent.len() <= 12, "{} instructions: {sent:#?}", sent.len());
}
