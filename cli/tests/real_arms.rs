//! The shipped arms (`config/wx250s.toml`, `config/vx300s.toml`,
//! `config/open_manipulator_x.toml`, and the Feetech `config/so101.toml`,
//! `config/so100.toml`) through every command, on the simulated bus: what
//! a user who owns one types first.

mod common;

use common::{armctl, code, json_lines, one_json, stderr, stdout, SimProcess};

const ARMS: [&str; 5] = [
    "config/wx250s.toml",
    "config/vx300s.toml",
    "config/open_manipulator_x.toml",
    "config/so101.toml",
    "config/so100.toml",
];

/// Whether the arm is of Feetech servos.
fn feetech(config: &str) -> bool {
    config.contains("/so10")
}

/// A target each arm reaches, in front of it and to the left.
fn target(config: &str) -> [&'static str; 3] {
    if config.contains("open_manipulator") || feetech(config) {
        ["0.2", "0.05", "0.15"]
    } else {
        ["0.3", "0.1", "0.2"]
    }
}

#[test]
fn check_fk_solve_render_and_export_work_without_a_bus() {
    for c in ARMS {
        let out = armctl(&["-c", c, "check", "--json"], None);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        let v = one_json(&out);
        assert!(
            v["dofs"]
                .as_array()
                .is_some_and(|d| d.iter().all(|d| d["servo"].is_object())),
            "{c}: every DOF has its servo"
        );
        let out = armctl(&["-c", c, "fk", "--json"], None);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert!(one_json(&out)["effector_quat"].is_array());
        let t = target(c);
        let out = armctl(&["-c", c, "solve", t[0], t[1], t[2], "--json"], None);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert_eq!(one_json(&out)["reached"], true, "{c}");
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let svg = dir.path().join("arm.svg").display().to_string();
        let out = armctl(
            &["-c", c, "render", "--target", t[0], t[1], t[2], "-o", &svg],
            None,
        );
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert!(std::fs::read_to_string(&svg)
            .unwrap_or_default()
            .starts_with("<svg"));
        let out = armctl(&["-c", c, "export", "urdf"], None);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert!(stdout(&out).contains("<robot"));
    }
}

#[test]
fn a_dry_run_reach_lands_within_servo_resolution() {
    for c in ARMS {
        let t = target(c);
        let out = armctl(
            &[
                "-c",
                c,
                "--dry-run",
                "reach",
                t[0],
                t[1],
                t[2],
                "--wait",
                "--json",
            ],
            None,
        );
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        let v = one_json(&out);
        assert_eq!(v["reached"], true, "{c}: {v}");
        let measured = v["wait"]["measured_error_mm"].as_f64().unwrap_or(f64::MAX);
        let resolution = v["wait"]["resolution_mm"].as_f64().unwrap_or(0.0);
        assert!(measured <= 0.1 + resolution, "{c}: {measured} mm");
        // Every goal within the servo's limits (the clamping is the same
        // for any arm): the ticks sent are whole and in range.
        for (dof, g) in v["servos"].as_object().into_iter().flatten() {
            let ticks = g["goal_ticks"].as_i64().unwrap_or(-1);
            assert!((0..=4095).contains(&ticks), "{c} {dof}: {ticks}");
        }
    }
}

#[test]
fn point_pose_status_scan_torque_and_reboot_on_the_simulated_bus() {
    for c in ARMS {
        let t = target(c);
        let run = |args: &[&str]| {
            let mut all = vec!["-c", c, "--dry-run"];
            all.extend_from_slice(args);
            armctl(&all, None)
        };
        let out = run(&["point", t[0], t[1], t[2], "--json"]);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        let out = run(&["pose", "--home", "--wait", "--json"]);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert_eq!(one_json(&out)["outcome"], "arrived");
        let out = run(&["status", "--json"]);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        let servos = one_json(&out)["servos"].as_array().map_or(0, Vec::len);
        let out = run(&["scan", "--json"]);
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert_eq!(
            one_json(&out)["servos"].as_array().map_or(0, Vec::len),
            servos,
            "{c}: scan finds every configured servo"
        );
        for args in [&["torque", "on"][..], &["torque", "off"]] {
            let out = run(args);
            assert_eq!(code(&out), 0, "{c} {args:?}: {}", stderr(&out));
        }
        // Feetech's protocol has no reboot: a clear refusal, nothing sent.
        let out = run(&["reboot"]);
        if feetech(c) {
            assert_eq!(code(&out), 5, "{c}: {}", stderr(&out));
            assert!(stderr(&out).contains("no reboot instruction"), "{c}");
        } else {
            assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        }
        if feetech(c) {
            // Found in its own protocol, and said so.
            let out = run(&["scan", "--family", "all", "--json"]);
            assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
            let v = one_json(&out);
            let families: Vec<&str> = v["servos"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|s| s["family"].as_str())
                .collect();
            assert_eq!(families.len(), servos, "{c}: {v}");
            assert!(families.iter().all(|f| *f == "feetech"), "{c}: {v}");
        }
        // A stream of targets, one Sync Write each.
        let all = ["-c", c, "--dry-run", "reach", "-", "--json"];
        let line = format!("{} {} {}\n", t[0], t[1], t[2]);
        let out = armctl(&all, Some(&line));
        assert_eq!(code(&out), 0, "{c}: {}", stderr(&out));
        assert_eq!(json_lines(&out).len(), 1);
    }
}

#[test]
fn sim_serves_a_shipped_arm_to_the_commands_shadows_and_all() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("wx250s-port").display().to_string();
    let wx = "config/wx250s.toml";
    let sim = SimProcess::spawn(&["-c", wx, "--no-wire-timing", "--link", &link]);
    let status = || {
        let out = armctl(&["-c", wx, "--port", &link, "status", "--json"], None);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        one_json(&out)["servos"]
            .as_array()
            .cloned()
            .unwrap_or_default()
    };
    let servos = status();
    let ids: Vec<i64> = servos.iter().filter_map(|s| s["id"].as_i64()).collect();
    assert_eq!(
        ids,
        [1, 2, 3, 4, 5, 6, 7, 8, 9],
        "the maker's ids, each shadow after its primary, the gripper last"
    );
    let shadows: Vec<(i64, i64)> = servos
        .iter()
        .filter_map(|s| Some((s["id"].as_i64()?, s["shadow_of"].as_i64()?)))
        .collect();
    assert_eq!(shadows, [(3, 2), (5, 4)]);
    let out = armctl(
        &[
            "-c", wx, "--port", &link, "reach", "0.3", "0.1", "0.2", "--wait", "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["reached"], true);
    // Goals went to the primaries alone; the shadows followed them there.
    let servos_sent: Vec<i64> = v["servos"]
        .as_object()
        .map(|m| m.values().filter_map(|g| g["servo"].as_i64()).collect())
        .unwrap_or_default();
    assert_eq!(servos_sent, [1, 2, 4, 6, 7, 8]);
    let after = status();
    let ticks = |id: i64| {
        after
            .iter()
            .find(|s| s["id"] == id)
            .and_then(|s| s["position_ticks"].as_i64())
    };
    let goal = |dof: &str| v["servos"][dof]["goal_ticks"].as_i64();
    assert_eq!(ticks(2), goal("shoulder"));
    assert_eq!(ticks(3), goal("shoulder"), "the shoulder's shadow followed");
    assert_eq!(ticks(4), goal("elbow"));
    assert_eq!(ticks(5), goal("elbow"), "the elbow's shadow followed");
    assert_ne!(goal("elbow"), Some(2048), "the elbow moved");
    assert!(
        after
            .iter()
            .filter(|s| s["shadow_of"].is_i64())
            .all(|s| s["torque"] == true),
        "torque on reached the shadows through their primaries"
    );
    assert!(sim.finish().success());
}

#[test]
fn a_fault_on_a_shadow_stops_the_arm_and_names_it() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("wx250s-port").display().to_string();
    let wx = "config/wx250s.toml";
    let mut sim = SimProcess::spawn(&["-c", wx, "--no-wire-timing", "--link", &link]);
    assert!(sim.say("fault 5 overload").contains("0x20"));
    let out = armctl(
        &["-c", wx, "--port", &link, "reach", "0.3", "0.1", "0.2"],
        None,
    );
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 5 (elbow's shadow)") && stderr(&out).contains("overload"),
        "{}",
        stderr(&out)
    );
    assert!(sim.finish().success());
}

#[test]
fn the_gripper_opens_closes_and_holds_an_object() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("omx-port").display().to_string();
    let omx = "config/open_manipulator_x.toml";
    let mut sim = SimProcess::spawn(&["-c", omx, "--no-wire-timing", "--link", &link]);
    let grip = |args: &[&str]| {
        let mut all = vec!["-c", omx, "--port", link.as_str(), "grip"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--wait", "--json"]);
        armctl(&all, None)
    };
    let out = grip(&["close"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["outcome"], "closed", "{v}");
    assert_eq!(v["unit"], "m");
    let out = grip(&["open"]);
    assert_eq!(one_json(&out)["outcome"], "open");
    // An object between the fingers: closing stops on it and holds it,
    // pressing with the current limit. That is success.
    assert!(sim.say("obstruct 15 2000").contains("in the way"));
    let out = grip(&["close", "--current-ma", "400"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["outcome"], "holding", "{v}");
    assert_eq!(v["position_ticks"], 2000);
    let pressing = v["holding_current_ma"].as_f64().unwrap_or(0.0);
    assert!(
        (pressing - 400.0).abs() < 3.0,
        "pressing with {pressing} mA"
    );
    // The object taken away, the same grip closes.
    assert!(sim.say("clear 15").contains("clear"));
    let out = grip(&["close"]);
    assert_eq!(one_json(&out)["outcome"], "closed");
    assert!(sim.finish().success());
}

#[test]
fn a_gripper_without_current_sensing_holds_by_its_load() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("wx-port").display().to_string();
    let wx = "config/wx250s.toml";
    let mut sim = SimProcess::spawn(&["-c", wx, "--no-wire-timing", "--link", &link]);
    assert!(sim.say("obstruct 9 1800").contains("in the way"));
    let out = armctl(
        &[
            "-c", wx, "--port", &link, "grip", "close", "--wait", "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["outcome"], "holding", "{v}");
    assert!(
        v.get("current_ma").is_none(),
        "an XL430 grips by position alone"
    );
    assert!(sim.finish().success());
}

#[test]
fn a_grip_outside_the_gripper_s_range_is_refused_and_nothing_is_sent() {
    let omx = "config/open_manipulator_x.toml";
    for args in [
        &["grip", "0.5"][..],
        &["grip", "-0.02"],
        &["grip", "wide"],
        &["grip", "close", "--current-ma", "5000"],
        &["grip", "close", "--current-ma", "-1"],
        &["grip", "close", "--wait", "--timeout", "0"],
    ] {
        let mut all = vec!["-c", omx, "--dry-run"];
        all.extend_from_slice(args);
        let out = armctl(&all, None);
        assert_eq!(code(&out), 5, "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("nothing was sent"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
    // The desk arm has no gripper.
    let out = armctl(&["--dry-run", "grip", "open"], None);
    assert_eq!(code(&out), 5);
    assert!(stderr(&out).contains("no [gripper]"));
}

#[test]
fn calibrate_runs_on_a_doubled_arm() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = dir.path().join("wx250s.toml");
    std::fs::copy(common::repo_path("config/wx250s.toml"), &config)
        .unwrap_or_else(|e| panic!("{e}"));
    let c = config.display().to_string();
    // Zero: the arm held at its home pose, Enter.
    let out = armctl(
        &["-c", &c, "--dry-run", "calibrate", "zero"],
        Some("\n\n\n"),
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let written = dir.path().join("wx250s.calibration.toml");
    let text = std::fs::read_to_string(&written).unwrap_or_default();
    for dof in [
        "waist",
        "shoulder",
        "elbow",
        "forearm_roll",
        "wrist_angle",
        "wrist_rotate",
    ] {
        assert!(
            text.contains(&format!("dof = \"{dof}\"")),
            "{dof} in {text}"
        );
    }
    // The calibrated arm still connects, shadows checked, and drives.
    let out = common::armctl_line(&format!("-c {c} --dry-run reach 0.3 0.1 0.2 --wait"), None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn the_so101_leader_is_read_and_kept_limp() {
    let leader = "config/so101_leader.toml";
    let run = |args: &[&str]| {
        let mut all = vec!["-c", leader, "--dry-run"];
        all.extend_from_slice(args);
        armctl(&all, None)
    };
    // Read: every servo answers, limp.
    let out = run(&["status", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    let servos = v["servos"].as_array().cloned().unwrap_or_default();
    assert_eq!(servos.len(), 6, "{v}");
    assert!(servos.iter().all(|s| s["torque"] == false), "{v}");
    // Driven: refused, nothing sent, the servos still limp.
    for args in [
        &["reach", "0.2", "0.05", "0.15"][..],
        &["point", "0.2", "0.05", "0.15"],
        &["pose", "--home"],
        &["grip", "open"],
    ] {
        let out = run(args);
        assert_eq!(code(&out), 5, "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("is a leader arm"), "{args:?}");
    }
    let v = one_json(&run(&["status", "--json"]));
    assert!(
        v["servos"]
            .as_array()
            .into_iter()
            .flatten()
            .all(|s| s["torque"] == false),
        "{v}"
    );
    // Asked for explicitly, it holds.
    let out = run(&["torque", "on"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

/// `v` turned by the unit quaternion `q` (x, y, z, w).
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    [0, 1, 2].map(|i| v[i] + w * t[i] + ut[i])
}

#[test]
fn an_so101_solves_the_pose_and_axis_goals_its_five_dofs_allow() {
    let so101 = "config/so101.toml";
    // A pose the arm takes (its forward kinematics at some angles): solved
    // back, the point and the orientation both met.
    let out = armctl(
        &[
            "-c",
            so101,
            "fk",
            "shoulder_pan=20",
            "shoulder_lift=-30",
            "elbow_flex=20",
            "wrist_flex=60",
            "wrist_roll=10",
            "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    let p: Vec<f64> = v["effector"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|x| x.as_f64())
        .collect();
    let q: Vec<f64> = v["effector_quat"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|x| x.as_f64())
        .collect();
    assert_eq!((p.len(), q.len()), (3, 4), "{v}");
    let text = |x: &[f64]| x.iter().map(f64::to_string).collect::<Vec<_>>();
    let (pt, qt) = (text(&p), text(&q));
    let mut args = vec!["-c", so101, "solve", &pt[0], &pt[1], &pt[2], "--quat"];
    args.extend(qt.iter().map(String::as_str));
    args.push("--json");
    let out = armctl(&args, None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["reached"], true, "{v}");
    assert_eq!(v["goal"], "pose");
    // The tool's pointer there, as an axis goal.
    let pointer = [
        0.027599735169655304,
        0.9996190547461186,
        -0.00000265358979335273,
    ];
    let axis = text(&rotate([q[0], q[1], q[2], q[3]], pointer));
    let out = armctl(
        &[
            "-c", so101, "solve", &pt[0], &pt[1], &pt[2], "--axis", &axis[0], &axis[1], &axis[2],
            "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["reached"], true, "{v}");
    assert_eq!(v["goal"], "axis");
    // A pose five DOFs cannot take: the point met, the orientation as near
    // as it goes (exit 4).
    let out = armctl(
        &[
            "-c", so101, "solve", "0.2", "0.05", "0.15", "--rpy", "90", "0", "0", "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 4, "{}", stderr(&out));
    assert_eq!(one_json(&out)["position_met"], true);
}

#[test]
fn the_so101_gripper_holds_an_object_by_its_load() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("so101-port").display().to_string();
    let so101 = "config/so101.toml";
    let mut sim = SimProcess::spawn(&["-c", so101, "--no-wire-timing", "--link", &link]);
    // An object between the jaws, at 2400 ticks (closed is 1991).
    assert!(sim.say("obstruct 6 2400").contains("in the way"));
    let out = armctl(
        &[
            "-c", so101, "--port", &link, "grip", "close", "--wait", "--json",
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["outcome"], "holding", "{v}");
    assert!(sim.finish().success());
}

#[test]
fn calibrate_check_and_write_limits_run_on_an_so101() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = dir.path().join("so101.toml");
    std::fs::copy(common::repo_path("config/so101.toml"), &config)
        .unwrap_or_else(|e| panic!("{e}"));
    let c = config.display().to_string();
    // Every DOF went the way printed.
    let out = armctl(
        &["-c", &c, "--dry-run", "calibrate", "check"],
        Some("y\ny\ny\ny\ny\n"),
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let out = armctl(
        &["-c", &c, "--dry-run", "calibrate", "write-limits", "--json"],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // The limits now in the servos (Min/Max Angle Limit, through the
    // EEPROM lock) are the joints', read back from them: shoulder_pan's
    // ±110° is 2048 ± 1251.6 ticks, whole ticks inside.
    let v = one_json(&out);
    let limits = v["limits"].as_array().cloned().unwrap_or_default();
    assert_eq!(limits.len(), 5, "{v}");
    assert_eq!(limits[0]["dof"], "shoulder_pan");
    assert_eq!(
        (
            limits[0]["min_ticks"].as_i64(),
            limits[0]["max_ticks"].as_i64()
        ),
        (Some(797), Some(3299))
    );
}
