//! Every calibration flow against the simulator in another process: the
//! servos are moved "by hand" while limp, stdin gives the answers, and the
//! resulting file is checked — and an interrupted step writes nothing.

mod common;

use common::{code, stderr, stdout, SimProcess};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::Duration;

/// A copy of the default arm's config in a temp folder, so the calibration
/// file lands there.
fn config_copy(dir: &Path) -> PathBuf {
    config_copy_of(dir, "arm")
}

/// A copy of `config/NAME.toml` in a temp folder.
fn config_copy_of(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::repo_path(&format!("config/{name}.toml")))
        .unwrap_or_default();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn run(config: &Path, port: &str, args: &[&str], stdin: &str) -> Output {
    let mut full = vec![
        "-c".to_string(),
        config.display().to_string(),
        "--port".into(),
        port.into(),
    ];
    full.extend(args.iter().map(|a| a.to_string()));
    let refs: Vec<&str> = full.iter().map(String::as_str).collect();
    common::armctl(&refs, Some(stdin))
}

fn calibration(dir: &Path) -> armctl::calibration::Calibration {
    calibration_of(dir, "arm")
}

fn calibration_of(dir: &Path, name: &str) -> armctl::calibration::Calibration {
    armctl::calibration::Calibration::load(&dir.join(format!("{name}.calibration.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
        .unwrap_or_else(|| panic!("no calibration file"))
}

#[test]
fn zero_records_offsets_and_the_config_applies_them() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    // The elbow's horn sits 28 ticks off: at its 90° home it reads 3100.
    assert!(sim.say("move 4 3100").contains("turned by hand"));
    let out = run(&cfg, &port, &["calibrate", "zero"], "\n\n");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stdout(&out).contains("Hold the arm, then press Enter"));
    assert!(stdout(&out).contains("Put the arm in its reference pose"));
    assert!(!stdout(&out).contains("warning"), "{}", stdout(&out));
    let cal = calibration(dir.path());
    assert_eq!(cal.entries.len(), 7);
    assert_eq!(
        cal.entry("elbow_flex").map(|e| e.zero_offset_ticks),
        Some(28)
    );
    assert_eq!(
        cal.entry("shoulder_yaw").map(|e| e.zero_offset_ticks),
        Some(0)
    );
    // Loaded with the config: the elbow now reads its home angle.
    let status = common::one_json(&run(&cfg, &port, &["status", "--json"], ""));
    let deg = status["servos"][3]["position_deg"].as_f64().unwrap_or(0.0);
    assert!((deg - 90.0).abs() < 0.05, "{deg}");
    let show = run(&cfg, &port, &["calibrate", "show"], "");
    assert!(
        stdout(&show).contains("elbow_flex") && stdout(&show).contains("28"),
        "{}",
        stdout(&show)
    );
}

#[test]
fn an_interrupted_step_writes_nothing() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let sim = SimProcess::start();
    let port = sim.device.clone();
    // No calibration yet: end of input before Enter leaves none.
    let out = run(&cfg, &port, &["calibrate", "zero"], "");
    assert_eq!(code(&out), 6, "{}", stderr(&out));
    assert!(stderr(&out).contains("the calibration file was not touched"));
    assert!(!dir.path().join("arm.calibration.toml").exists());
    // With one: it stays byte for byte.
    assert_eq!(
        code(&run(&cfg, &port, &["calibrate", "zero", "--yes"], "\n")),
        0
    );
    let before = std::fs::read(dir.path().join("arm.calibration.toml")).unwrap_or_default();
    let out = run(&cfg, &port, &["calibrate", "range"], "");
    assert_eq!(code(&out), 6, "{}", stderr(&out));
    assert_eq!(
        std::fs::read(dir.path().join("arm.calibration.toml")).unwrap_or_default(),
        before
    );
}

/// Runs `calibrate range` while the sim's servos are moved by hand.
fn range_with_moves(cfg: &Path, sim: &mut SimProcess, moves: &[&str]) -> Output {
    let mut child = common::command()
        .args([
            "-c",
            &cfg.display().to_string(),
            "--port",
            &sim.device,
            "calibrate",
            "range",
            "--yes",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut reader = BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("stdout")));
    let mut first = String::new();
    reader
        .read_line(&mut first)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(first.contains("Move each joint"), "{first}");
    for m in moves {
        assert!(sim.say(m).contains("turned by hand"), "{m}");
        // The next packet is answered from where the hand left the servo:
        // armctl has sampled the move once one more has come.
        let seen = sim.packets_received();
        common::wait_until(
            "armctl to read after the move",
            Duration::from_secs(5),
            || sim.packets_received() > seen,
        );
    }
    let mut stdin = child.stdin.take().unwrap_or_else(|| panic!("stdin"));
    writeln!(stdin).unwrap_or_else(|e| panic!("{e}"));
    drop(stdin);
    let status = child.wait().unwrap_or_else(|e| panic!("{e}"));
    let mut rest = String::new();
    let _ = std::io::Read::read_to_string(&mut reader, &mut rest);
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut err);
    }
    Output {
        status,
        stdout: format!("{first}{rest}").into_bytes(),
        stderr: err.into_bytes(),
    }
}

#[test]
fn range_stores_what_each_joint_moved_through_within_its_limits() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    let out = range_with_moves(
        &cfg,
        &mut sim,
        &["move 4 2000", "move 4 3500", "move 7 1900", "move 7 2300"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let cal = calibration(dir.path());
    // The elbow: moved 2000..3500, its joint limits 0..140° are 2048..3641
    // ticks, so 2048..3500 is stored.
    assert_eq!(
        cal.entry("elbow_flex").and_then(|e| e.range_ticks),
        Some((2048, 3500))
    );
    // The wrist deviation: ±35° is 1650..2446 ticks, moved 1900..2300.
    assert_eq!(
        cal.entry("wrist_deviation").and_then(|e| e.range_ticks),
        Some((1900, 2300))
    );
    // Untouched joints keep no range.
    assert_eq!(cal.entry("shoulder_yaw").and_then(|e| e.range_ticks), None);
    // Loaded, the narrowed range is the DOF's limits: 140° no longer fits.
    let out = run(&cfg, &sim.device.clone(), &["fk", "elbow_flex=139"], "");
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let limits = run(
        &cfg,
        &sim.device.clone(),
        &["calibrate", "write-limits"],
        "",
    );
    assert_eq!(code(&limits), 0, "{}", stderr(&limits));
    assert!(
        stdout(&limits)
            .lines()
            .any(|l| l.starts_with("elbow_flex") && l.contains("2048") && l.contains("3500")),
        "{}",
        stdout(&limits)
    );
}

#[test]
fn a_range_across_the_seam_calibrates_with_a_homing_offset_and_drives_within_limits() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    // The yaw servo, from its home at 2048, turned down past 0 to 4000: the
    // same spot as -96. Its travel -96..2048 crosses the seam, which
    // position control cannot follow.
    let out = range_with_moves(
        &cfg,
        &mut sim,
        &["move 1 1000", "move 1 100", "move 1 4000"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out)
            .contains("shoulder_yaw: Homing Offset 1024 moves the 0/4095 seam out of its travel"),
        "{}",
        stdout(&out)
    );
    let cal = calibration(dir.path());
    let yaw = cal
        .entry("shoulder_yaw")
        .unwrap_or_else(|| panic!("no entry"));
    assert_eq!(yaw.homing_offset_ticks, 1024);
    assert_eq!(yaw.zero_offset_ticks, 1024, "the zero moved with the seam");
    // Centring -96..2048 would take 1072; ±1024 is the most, so the travel
    // reads 928..3072, cut to the joint's -150° (1366 with the new zero).
    assert_eq!(yaw.range_ticks, Some((1366, 3072)));
    // The next connect writes the offset (torque is off): the shaft at
    // 4000 now reads 4000 + 1024 - 4096 = 928, inside one turn.
    let port = sim.device.clone();
    let out = run(&cfg, &port, &["status", "--json"], "");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    assert_eq!(v["servos"][0]["position_ticks"], 928);
    // And it drives within its limits, on the wire: a pose at each end of
    // the calibrated range (-150°..0°).
    for (angle, want) in [("shoulder_yaw=-149.9", 1366), ("shoulder_yaw=0", 3072)] {
        let out = run(&cfg, &port, &["pose", angle, "--wait", "--json"], "");
        assert_eq!(code(&out), 0, "{angle}: {}", stderr(&out));
        let sent = common::one_json(&out)["servos"]["shoulder_yaw"]["goal_ticks"].as_i64();
        assert_eq!(sent, Some(want), "{angle}");
    }
    assert_eq!(code(&run(&cfg, &port, &["torque", "off"], "")), 0);
}

#[test]
fn a_range_no_homing_offset_can_bring_inside_one_turn_is_refused() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    // Down past 0 to 2096 (-2000), back up to 1500: -2000..1500 would need
    // an offset of 2298, past the ±1024 position control honours.
    let out = range_with_moves(
        &cfg,
        &mut sim,
        &[
            "move 1 1000",
            "move 1 100",
            "move 1 3000",
            "move 1 2096",
            "move 1 3000",
            "move 1 100",
            "move 1 1500",
        ],
    );
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no Homing Offset within ±1024 moves it inside one turn"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.path().join("arm.calibration.toml").exists());
}

#[test]
fn check_reverses_the_directions_the_user_says_are_wrong() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let sim = SimProcess::start();
    // shoulder_roll is the third servo: answer no for it.
    let out = run(
        &cfg,
        &sim.device,
        &["calibrate", "check"],
        "y\ny\nn\ny\ny\ny\ny\n",
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("direction reversed for: shoulder_roll"),
        "{}",
        stdout(&out)
    );
    let cal = calibration(dir.path());
    assert_eq!(
        cal.entry("shoulder_roll").map(|e| e.direction),
        Some(armctl::servo::Direction::Normal)
    );
    assert_eq!(
        cal.entry("shoulder_yaw").map(|e| e.direction),
        Some(armctl::servo::Direction::Normal)
    );
    // A wrong answer writes nothing.
    let bad = run(&cfg, &sim.device, &["calibrate", "check"], "maybe\n");
    assert_eq!(code(&bad), 5, "a wrong answer is bad input");
}

/// `calibrate check` probes the arm (it writes no setting the calibration
/// depends on), yet its ±5° moves go at the config's speed, never at
/// whatever the servos had (a factory-new X servo's Profile Velocity 0 is
/// its full speed): the servos hold the config's profile afterwards.
#[test]
fn checks_moves_go_at_the_configured_profile() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let sim = SimProcess::start();
    let profile = |sim: &SimProcess| -> Vec<(String, i64)> {
        let out = run(
            &cfg,
            &sim.device,
            &[
                "servo",
                "read",
                "all",
                "profile_velocity",
                "profile_acceleration",
                "--json",
            ],
            "",
        );
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let v: serde_json::Value =
            serde_json::from_str(stdout(&out).trim()).unwrap_or_else(|e| panic!("{e}"));
        v["reads"]
            .as_array()
            .unwrap_or_else(|| panic!("{v}"))
            .iter()
            .map(|r| {
                (
                    r["item"].as_str().unwrap_or_default().to_string(),
                    r["raw"].as_i64().unwrap_or(-1),
                )
            })
            .collect()
    };
    assert!(profile(&sim).iter().all(|(_, raw)| *raw == 0));
    let out = run(&cfg, &sim.device, &["calibrate", "check"], &"y\n".repeat(7));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // 90 °/s and 360 °/s² (config/arm.toml) in the X series' units.
    let after = profile(&sim);
    assert_eq!(after.len(), 14);
    for (item, raw) in after {
        let want = if item == "Profile Velocity" { 66 } else { 17 };
        assert_eq!(raw, want, "{item}");
    }
}

#[test]
fn a_calibration_for_other_servos_is_refused_at_load() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    std::fs::write(
        dir.path().join("arm.calibration.toml"),
        "# from another arm\n[[servo]]\ndof = \"elbow_flex\"\nid = 9\nmodel = \"XM430-W350\"\nzero_offset_ticks = 4\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let out = common::armctl(&["-c", &cfg.display().to_string(), "check"], None);
    assert_eq!(code(&out), 3);
    let err = stderr(&out);
    assert!(
        err.contains("arm.calibration.toml:2:1: `servo[0]`")
            && err.contains("made for another set of servos"),
        "{err}"
    );
}

#[test]
fn a_bad_calibration_file_is_no_dead_end() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let file = dir.path().join("arm.calibration.toml");
    let broken = "[[servo]\ndof = \"elbow_flex\"\n";
    std::fs::write(&file, broken).unwrap_or_else(|e| panic!("{e}"));
    let config = cfg.display().to_string();
    // Any other command is refused, and says how to get out.
    let out = common::armctl(&["-c", &config, "check"], None);
    assert_eq!(code(&out), 3);
    assert!(
        stderr(&out).contains("`armctl calibrate zero` (or `range`, `check`) starts over"),
        "{}",
        stderr(&out)
    );
    // `show` shows what is there.
    let out = common::armctl(&["-c", &config, "calibrate", "show"], None);
    assert_eq!(code(&out), 3);
    assert!(stdout(&out).contains("[[servo]"), "{}", stdout(&out));
    // `zero` starts over, keeping the bad file as .bad.
    let sim = SimProcess::start();
    let out = run(&cfg, &sim.device, &["calibrate", "zero"], "\n\n");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("kept as") && stderr(&out).contains("calibration starts over"),
        "{}",
        stderr(&out)
    );
    let kept = dir.path().join("arm.calibration.toml.bad");
    assert_eq!(std::fs::read_to_string(&kept).unwrap_or_default(), broken);
    assert!(calibration(dir.path()).entry("elbow_flex").is_some());
    assert_eq!(code(&common::armctl(&["-c", &config, "check"], None)), 0);
}

#[test]
fn torque_goes_off_only_after_the_person_says_they_hold_the_arm() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    assert_eq!(code(&run(&cfg, &port, &["torque", "on"], "")), 0);
    for step in ["zero", "range"] {
        // No answer to the question: nothing goes limp, nothing is written.
        let out = run(&cfg, &port, &["calibrate", step], "");
        assert_eq!(code(&out), 6, "{step}: {}", stderr(&out));
        assert!(
            stdout(&out).contains("the arm goes limp at once"),
            "{}",
            stdout(&out)
        );
        let servos = sim.list(7);
        assert!(servos.iter().all(|s| s.torque_on), "{step}: {servos:?}");
        assert!(!dir.path().join("arm.calibration.toml").exists());
    }
}

#[test]
fn a_zero_far_from_the_configs_is_asked_about_again() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    // The elbow 89° (1013 ticks) short of its 90° home: not the home pose.
    assert!(sim.say("move 4 2059").contains("turned by hand"));
    // Asked, and the input ends: nothing recorded.
    let out = run(&cfg, &port, &["calibrate", "zero"], "\n\n");
    assert_eq!(code(&out), 6, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("warning: elbow_flex is 89° from where the config expects it"),
        "{}",
        stdout(&out)
    );
    assert!(stdout(&out).contains("Is the arm in its home pose?"));
    assert!(!dir.path().join("arm.calibration.toml").exists());
    // Measured again (Enter), still far, then `yes`: recorded as found.
    let out = run(&cfg, &port, &["calibrate", "zero"], "\n\n\nyes\n");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(stdout(&out).matches("warning: elbow_flex").count(), 2);
    assert_eq!(
        calibration(dir.path())
            .entry("elbow_flex")
            .map(|e| e.zero_offset_ticks),
        Some(-1013)
    );
}

#[test]
fn an_so101_is_zeroed_through_its_homing_offset_with_feetech_s_sign() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    let port = sim.device.clone();
    // shoulder_pan's horn sits far round: at home it reads 300.
    assert!(sim.say("move 1 300").contains("turned by hand"));
    let out = run(&cfg, &port, &["calibrate", "zero"], "\n\nyes\n");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let cal = calibration_of(dir.path(), "so101");
    let pan = cal
        .entry("shoulder_pan")
        .unwrap_or_else(|| panic!("no entry"));
    // LeRobot's rule: Homing Offset = present - 2048 (Present = actual -
    // offset), armctl's own zero offset left 0.
    assert_eq!((pan.homing_offset_ticks, pan.zero_offset_ticks), (-1748, 0));
    // The next connect writes it (its EEPROM unlocked and locked again):
    // the servo itself now reads its centre at home.
    let v = common::one_json(&run(&cfg, &port, &["status", "--json"], ""));
    assert_eq!(v["servos"][0]["position_ticks"], 2048, "{v}");
    let listed = sim.list(6);
    assert_eq!(listed[0].present_ticks, 2048);
    // And it drives: 90° is 1024 ticks on, through the offset.
    let out = run(
        &cfg,
        &port,
        &["pose", "shoulder_pan=90", "--wait", "--json"],
        "",
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let sent = common::one_json(&out)["servos"]["shoulder_pan"]["goal_ticks"].as_i64();
    assert_eq!(sent, Some(3072));
    assert_eq!(code(&run(&cfg, &port, &["torque", "off"], "")), 0);
}

#[test]
fn an_so101_s_range_across_the_seam_takes_an_offset_beyond_the_x_series_reach() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    // From 300 up to 1500, back, then down past 0 to 3400 (-696): the travel
    // -696..1500 crosses the seam. Centring it takes 1646 ticks, past the
    // X series' ±1024 and inside Feetech's ±2047.
    assert!(sim.say("move 1 300").contains("turned by hand"));
    let out = range_with_moves(
        &cfg,
        &mut sim,
        &["move 1 1500", "move 1 300", "move 1 3400"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("shoulder_pan: Homing Offset -1646 moves the 0/4095 seam"),
        "{}",
        stdout(&out)
    );
    let cal = calibration_of(dir.path(), "so101");
    let pan = cal
        .entry("shoulder_pan")
        .unwrap_or_else(|| panic!("no entry"));
    assert_eq!(
        pan.homing_offset_ticks, -1646,
        "Feetech's sign: Present = actual - offset"
    );
    // The shaft at 3400 now reads 3400 + 1646 - 4096 = 950, inside one turn.
    let v = common::one_json(&run(&cfg, &sim.device, &["status", "--json"], ""));
    assert_eq!(v["servos"][0]["position_ticks"], 950, "{v}");
}

/// A LeRobot calibration of an SO-101 follower, as LeRobot writes it.
const LEROBOT_SO101: &str = r#"{
  "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -12, "range_min": 750, "range_max": 3300},
  "shoulder_lift": {"id": 2, "drive_mode": 0, "homing_offset": 1050, "range_min": 820, "range_max": 3250},
  "elbow_flex": {"id": 3, "drive_mode": 0, "homing_offset": -870, "range_min": 870, "range_max": 3090},
  "wrist_flex": {"id": 4, "drive_mode": 0, "homing_offset": 120, "range_min": 860, "range_max": 3190},
  "wrist_roll": {"id": 5, "drive_mode": 0, "homing_offset": -1500, "range_min": 0, "range_max": 4095},
  "gripper": {"id": 6, "drive_mode": 0, "homing_offset": 1200, "range_min": 2030, "range_max": 3450}
}"#;

#[test]
fn a_lerobot_calibration_drives_an_so101_without_calibrating_again() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let json = dir.path().join("my_so101.json");
    std::fs::write(&json, LEROBOT_SO101).unwrap_or_else(|e| panic!("{e}"));
    let c = cfg.display().to_string();
    let j = json.display().to_string();
    let out = common::armctl(&["-c", &c, "calibrate", "import", &j, "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(common::one_json(&out)["written"], true);
    // The same file again: nothing changes, the file is left as it was
    // (no backup made), and the JSON says it was not written.
    let written = dir.path().join("so101.calibration.toml");
    let before = std::fs::metadata(&written).and_then(|m| m.modified()).ok();
    let again = common::armctl(&["-c", &c, "calibrate", "import", &j, "--json"], None);
    assert_eq!(code(&again), 0, "{}", stderr(&again));
    assert_eq!(common::one_json(&again)["written"], false);
    assert!(
        stderr(&again).contains("is left as it was"),
        "{}",
        stderr(&again)
    );
    assert_eq!(
        std::fs::metadata(&written).and_then(|m| m.modified()).ok(),
        before
    );
    assert!(!dir.path().join("so101.calibration.toml.bak").exists());
    let cal = calibration_of(dir.path(), "so101");
    let lift = cal
        .entry("shoulder_lift")
        .unwrap_or_else(|| panic!("no entry"));
    assert_eq!(lift.homing_offset_ticks, 1050);
    assert_eq!(lift.range_ticks, Some((820, 3250)));
    // LeRobot's zero, the middle of the range: 2035, 13 below the centre.
    assert_eq!(lift.zero_offset_ticks, -13);
    assert!(
        cal.entry("gripper").is_none(),
        "the gripper is the config's"
    );
    // The imported arm connects (its Homing Offsets written) and reaches.
    let out = common::armctl_line(
        &format!("-c {c} --dry-run reach 0.2 0.05 0.15 --wait --json"),
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    assert_eq!(v["wait"]["outcome"], "arrived", "{v}");
    for (dof, g) in v["servos"].as_object().into_iter().flatten() {
        let ticks = g["goal_ticks"].as_i64().unwrap_or(-1);
        let (lo, hi) = cal
            .entry(dof)
            .and_then(|e| e.range_ticks)
            .unwrap_or((0, 4095));
        assert!(
            (lo..=hi).contains(&ticks),
            "{dof}: {ticks} outside {lo}..{hi}"
        );
    }
}

#[test]
fn a_lerobot_file_that_does_not_fit_is_refused_by_motor_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let c = cfg.display().to_string();
    let json = dir.path().join("cal.json");
    let j = json.display().to_string();
    for (text, says) in [
        (
            LEROBOT_SO101.replace("\"wrist_roll\"", "\"wrist_twist\""),
            "motor `wrist_twist`: the config has no DOF of that name",
        ),
        (
            LEROBOT_SO101.replace("{\"id\": 3,", "{\"id\": 9,"),
            "motor `elbow_flex`: its id is 9 in the file and 3 in the config",
        ),
        (
            LEROBOT_SO101.replace("\"range_max\": 3300", "\"range_max\": 5000"),
            "motor `shoulder_pan`: range_min..range_max 750..5000 is not a range",
        ),
        (LEROBOT_SO101.replace("}\n}", "}"), "cal.json:"),
    ] {
        std::fs::write(&json, &text).unwrap_or_else(|e| panic!("{e}"));
        let out = common::armctl(&["-c", &c, "calibrate", "import", &j], None);
        assert_eq!(code(&out), 5, "{says}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{says}: {}", stderr(&out));
        assert!(!dir.path().join("so101.calibration.toml").exists());
    }
}

#[test]
fn a_lerobot_dynamixel_file_with_a_reversed_motor_is_turned_round() {
    // LeRobot's Koch arms run one motor with Drive Mode's reverse bit;
    // armctl keeps Drive Mode 0 and counts that one the other way.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let c = cfg.display().to_string();
    let json = dir.path().join("koch.json");
    std::fs::write(
        &json,
        r#"{"shoulder_yaw": {"id": 1, "drive_mode": 0, "homing_offset": 0, "range_min": 1000, "range_max": 3000},
            "elbow_flex": {"id": 4, "drive_mode": 1, "homing_offset": 1000, "range_min": 1200, "range_max": 2800}}"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let j = json.display().to_string();
    let out = common::armctl(&["-c", &c, "calibrate", "import", &j], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stdout(&out).contains("not in the file; the config's own zero and direction"));
    let cal = calibration(dir.path());
    let elbow = cal
        .entry("elbow_flex")
        .unwrap_or_else(|| panic!("no entry"));
    assert_eq!(elbow.direction, armctl::servo::Direction::Reversed);
    let (lo, hi) = elbow.range_ticks.unwrap_or((0, 0));
    assert_eq!(hi - lo, 1600);
}

#[test]
fn an_import_on_a_held_arm_reads_then_torque_off_writes_the_offsets_and_a_move_lands() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    sim.servos = 6;
    let port = sim.device.clone();
    // The arm holds (torque on), as after any move.
    assert_eq!(code(&run(&cfg, &port, &["torque", "on"], "")), 0);
    let json = dir.path().join("my_so101.json");
    std::fs::write(&json, LEROBOT_SO101).unwrap_or_else(|e| panic!("{e}"));
    let out = run(
        &cfg,
        &port,
        &["calibrate", "import", &json.display().to_string()],
        "",
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // A reading works whatever the servos hold, and says what will change.
    let out = run(&cfg, &port, &["status"], "");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 2 (shoulder_lift): Homing Offset 0 → 1050"),
        "{}",
        stderr(&out)
    );
    // A move is refused, saying what it would write and the command.
    let out = run(&cfg, &port, &["pose", "elbow_flex=20"], "");
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    // The command as printed reaches this arm: its config and port.
    let hinted = format!("`armctl -c {} --port {port} torque off`", cfg.display());
    assert!(stderr(&out).contains(&hinted), "{}", stderr(&out));
    assert!(sim.list(6).iter().all(|s| s.torque_on));
    // The hint's command works, and writes the offsets with torque off.
    let out = run(&cfg, &port, &["torque", "off"], "");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("wrote the config's setting now that torque is off: servo 2 (shoulder_lift): Homing Offset 0 → 1050"),
        "{}",
        stdout(&out)
    );
    // And a move lands.
    let out = run(
        &cfg,
        &port,
        &["pose", "elbow_flex=20", "--wait", "--json"],
        "",
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    assert_eq!(v["outcome"], "arrived", "{v}");
    let out = run(&cfg, &port, &["status", "--json"], "");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        !stderr(&out).contains("differs from the config"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn an_import_replaces_the_calibration_and_says_what_changed() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy_of(dir.path(), "so101");
    let c = cfg.display().to_string();
    let json = dir.path().join("my_so101.json");
    std::fs::write(&json, LEROBOT_SO101).unwrap_or_else(|e| panic!("{e}"));
    let j = json.display().to_string();
    let out = common::armctl(&["-c", &c, "calibrate", "import", &j], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("changed: no calibration before"),
        "{}",
        stdout(&out)
    );
    // As an earlier `calibrate check` leaves it: elbow_flex reversed.
    let mut cal = calibration_of(dir.path(), "so101");
    let mut elbow = cal
        .entry("elbow_flex")
        .cloned()
        .unwrap_or_else(|| panic!("no entry"));
    elbow.direction = armctl::servo::Direction::Reversed;
    cal.set(elbow);
    cal.save().unwrap_or_else(|e| panic!("{e}"));
    // The same file again: it says elbow_flex runs as the config has it.
    let out = common::armctl(&["-c", &c, "calibrate", "import", &j], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("changed: elbow_flex: direction reversed → normal"),
        "{text}"
    );
    assert_eq!(text.matches("changed:").count(), 1, "{text}");
    let cal = calibration_of(dir.path(), "so101");
    assert_eq!(
        cal.entry("elbow_flex").map(|e| e.direction),
        Some(armctl::servo::Direction::Normal)
    );
    // Once more: nothing changed, and it says so.
    let out = common::armctl(&["-c", &c, "calibrate", "import", &j], None);
    assert!(
        stdout(&out).contains("changed: nothing"),
        "{}",
        stdout(&out)
    );
}

#[test]
fn a_signal_during_checks_move_stops_the_arm_at_rest() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = config_copy(dir.path());
    let mut sim = SimProcess::start();
    let child = common::spawn_armctl(&[
        "-c",
        &cfg.display().to_string(),
        "--port",
        &sim.device,
        "calibrate",
        "check",
    ]);
    // The first ±5° move is under way: Ctrl-C.
    sim.wait_for_motion();
    common::kill("-INT", child.id());
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 6, "{}", stderr(&out));
    assert!(stderr(&out).contains("SIGINT"), "{}", stderr(&out));
    sim.assert_still(&[]);
    // Nothing was written.
    assert!(!dir.path().join("arm.calibration.toml").exists());
}
