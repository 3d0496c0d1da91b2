//! `armctl servo` and `status --watch` on both families' simulators, what
//! armctl wrote read back by the makers' own SDKs (ROBOTIS's
//! `dynamixel-sdk`, Feetech's `scservo_sdk`): items by name and address,
//! EEPROM only with torque off (Feetech's Lock closed again after), what
//! moves the arm refused, an id and the baud changed with the config in
//! the same step, Dynamixel's factory reset, Feetech's refusal saying what
//! it has instead.

mod common;

use common::{code, kill, stderr, stdout, SimProcess};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs a Python script (with `port` as its argument); its stdout's words.
fn python(script: &str, port: &str) -> Vec<String> {
    let out = Command::new(common::python::python3())
        .arg("-c")
        .arg(script)
        .arg(port)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

/// ROBOTIS's SDK reading one byte at `address` of servo `id`, at `baud`.
fn robotis_read1(port: &str, id: u8, address: u16) -> String {
    let script = format!(
        "import sys\nfrom dynamixel_sdk import PortHandler, PacketHandler\np = PortHandler(sys.argv[1])\nassert p.openPort() and p.setBaudRate(1000000)\nv, r, e = PacketHandler(2.0).read1ByteTxRx(p, {id}, {address})\nprint(v, r)\n"
    );
    python(&script, port).join(" ")
}

/// Feetech's SDK reading one byte at `address` of servo `id`, at `baud`.
fn feetech_read1(port: &str, baud: u32, id: u8, address: u16) -> String {
    let script = format!(
        "import sys\nfrom scservo_sdk import *\np = PortHandler(sys.argv[1])\nassert p.openPort() and p.setBaudRate({baud})\nv, r, e = PacketHandler(0).read1ByteTxRx(p, {id}, {address})\nprint(v, r)\n"
    );
    python(&script, port).join(" ")
}

fn copy_of(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::repo_path(&format!("config/{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn on(config: &Path, port: &str, args: &[&str]) -> std::process::Output {
    let c = config.display().to_string();
    let mut all = vec!["-c", c.as_str(), "--port", port];
    all.extend_from_slice(args);
    common::armctl(&all, None)
}

#[test]
fn dynamixel_items_read_and_written_by_name_or_address_as_the_sdk_reads_them() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "arm");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    let port = sim.device.clone();
    // RAM: LED on servo 3, by name; the SDK sees it.
    let out = on(&cfg, &port, &["servo", "write", "3", "led", "1"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stdout(&out).contains("LED 0 → 1"), "{}", stdout(&out));
    assert_eq!(robotis_read1(&port, 3, 65), "1 0");
    // EEPROM, by address: Return Delay Time, torque off.
    let out = on(&cfg, &port, &["--json", "servo", "write", "all", "9", "5"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    assert_eq!(v["written"].as_array().map(Vec::len), Some(7), "{v}");
    assert_eq!(v["written"][0]["area"], "EEPROM");
    assert_eq!(robotis_read1(&port, 6, 9), "5 0");
    // Read: the SDK's value, in the family's unit.
    let out = on(
        &cfg,
        &port,
        &[
            "--json",
            "servo",
            "read",
            "elbow_flex",
            "present_temperature",
        ],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = common::one_json(&out);
    let sdk = robotis_read1(&port, 4, 146);
    assert_eq!(
        v["reads"][0]["raw"].to_string(),
        sdk.split(' ').next().unwrap_or("")
    );
    assert_eq!(v["reads"][0]["unit"], "°C");
    // With torque on, EEPROM is refused and nothing changes.
    assert_eq!(code(&on(&cfg, &port, &["torque", "on"])), 0);
    let out = on(
        &cfg,
        &port,
        &["servo", "write", "3", "return_delay_time", "7"],
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(" torque off` first") && stderr(&out).contains("`armctl -c "),
        "{}",
        stderr(&out)
    );
    assert_eq!(robotis_read1(&port, 3, 9), "5 0");
    // What moves the arm, the id and the baud: refused, saying the command.
    for (item, value, says) in [
        ("goal_position", "100", " pose DOF=DEG`"),
        ("torque_enable", "0", " torque"),
        ("id", "9", "servo set-id"),
        ("baud_rate", "3", "servo set-baud"),
        ("present_position", "0", "read-only"),
        (
            "max_position_limit",
            "4095",
            "past the config's joint limits",
        ),
    ] {
        let out = on(&cfg, &port, &["servo", "write", "3", item, value]);
        assert_eq!(code(&out), 5, "{item}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{item}: {}", stderr(&out));
    }
    let listed = sim.list(7);
    assert!(
        listed.iter().all(|s| s.goal_ticks == s.present_ticks),
        "{listed:?}"
    );
}

#[test]
fn a_feetech_eeprom_write_opens_the_lock_and_closes_it_again() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    sim.servos = 6;
    let port = sim.device.clone();
    let out = on(
        &cfg,
        &port,
        &["servo", "write", "wrist_flex", "return_delay_time", "3"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(feetech_read1(&port, 1_000_000, 4, 7), "3 0");
    // Lock (55) is back at 1.
    assert_eq!(feetech_read1(&port, 1_000_000, 4, 55), "1 0");
    // The family has no LED item; the table lists what it has.
    let out = on(&cfg, &port, &["servo", "read", "4", "led"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(" servo items` lists them") && stderr(&out).contains("`armctl -c "),
        "{}",
        stderr(&out)
    );
    let out = on(&cfg, &port, &["--json", "servo", "items"]);
    let v = common::one_json(&out);
    assert!(
        v["items"].as_array().is_some_and(|a| a
            .iter()
            .any(|i| i["key"] == "unloading_condition" && i["address"] == 19)),
        "{v}"
    );
    // No factory reset on the STS: refused with what it has instead.
    let out = on(&cfg, &port, &["servo", "factory-reset", "4"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("what it has: `armctl -c ")
            && stderr(&out).contains(" servo write` of each"),
        "{}",
        stderr(&out)
    );
    drop(sim.list(6));
}

#[test]
fn set_id_changes_the_servo_and_the_config_in_one_step() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    sim.servos = 6;
    let port = sim.device.clone();
    let out = on(&cfg, &port, &["servo", "set-id", "wrist_roll", "12"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = std::fs::read_to_string(&cfg).unwrap_or_default();
    assert!(text.contains("id = 12"), "{text}");
    // The maker's SDK finds it at 12 (and nothing at 5), its Lock closed.
    assert_eq!(feetech_read1(&port, 1_000_000, 12, 5), "12 0");
    assert_eq!(feetech_read1(&port, 1_000_000, 12, 55), "1 0");
    // And armctl drives the arm with the config as it now is.
    let out = on(&cfg, &port, &["status"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // An id another servo has is refused, nothing sent.
    let out = on(&cfg, &port, &["servo", "set-id", "12", "3"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("elbow_flex already"),
        "{}",
        stderr(&out)
    );
    // An id past the family's is refused by the family's range (Feetech's
    // go to 253).
    let out = on(&cfg, &port, &["servo", "set-id", "12", "254"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("254 is not a feetech servo's id (they take 0 to 253)"),
        "{}",
        stderr(&out)
    );
    drop(sim.list(6));
}

#[test]
fn set_baud_moves_every_servo_and_the_config_to_the_new_rate() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "so101");
    let mut sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    sim.servos = 6;
    let port = sim.device.clone();
    let out = on(&cfg, &port, &["servo", "set-baud", "12345"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("12345 is not a feetech servo's rate (its rates: 38400,"),
        "{}",
        stderr(&out)
    );
    // The rate it is at already: nothing to do, nothing sent.
    let out = on(&cfg, &port, &["servo", "set-baud", "1000000"]);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("at 1000000 baud already"),
        "{}",
        stderr(&out)
    );
    // A silent servo: the table's code for a servo missing, nothing changed.
    assert!(sim.say("absent 4").contains('4'));
    let out = on(&cfg, &port, &["servo", "set-baud", "500000"]);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 4: no reply (timeout)"),
        "{}",
        stderr(&out)
    );
    assert!(
        !stderr(&out).contains("(no reply)"),
        "said once: {}",
        stderr(&out)
    );
    assert!(std::fs::read_to_string(&cfg)
        .unwrap_or_default()
        .contains("baud = 1000000"));
    sim.say("present 4");
    let out = on(&cfg, &port, &["servo", "set-baud", "500000"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = std::fs::read_to_string(&cfg).unwrap_or_default();
    assert!(text.contains("baud = 500000"), "{text}");
    assert_eq!(
        feetech_read1(&port, 500_000, 3, 6),
        "1 0",
        "Baud Rate code 1"
    );
    let out = on(&cfg, &port, &["status"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    drop(sim.list(6));
}

#[test]
fn a_dynamixel_factory_reset_restores_the_table_and_keeps_id_and_baud() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "arm");
    let sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    let port = sim.device.clone();
    assert_eq!(
        code(&on(
            &cfg,
            &port,
            &["servo", "write", "2", "return_delay_time", "5"]
        )),
        0
    );
    let out = on(&cfg, &port, &["servo", "factory-reset", "2"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stdout(&out).contains("factory settings restored"),
        "{}",
        stdout(&out)
    );
    // The factory's Return Delay Time (250), the id kept.
    assert_eq!(robotis_read1(&port, 2, 9), "250 0");
    assert_eq!(robotis_read1(&port, 2, 7), "2 0");
    // The next connect writes the config's settings again: status works.
    let out = on(&cfg, &port, &["status"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn status_watch_reads_again_at_its_rate_until_ctrl_c() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cfg = copy_of(dir.path(), "so101");
    let sim = SimProcess::start_with(&["-c", &cfg.display().to_string()]);
    let c = cfg.display().to_string();
    let mut child = common::spawn_armctl(&[
        "-c",
        &c,
        "--port",
        &sim.device,
        "--json",
        "status",
        "--watch",
        "--rate",
        "10",
    ]);
    // Ten readings as they come, at its rate: 0.9 s from the first to the
    // tenth (the watch keeps to its schedule), then Ctrl-C.
    use std::io::BufRead;
    let stdout = child.stdout.take().unwrap_or_else(|| panic!("stdout"));
    let mut lines = Vec::new();
    let mut first = None;
    for line in std::io::BufReader::new(stdout).lines().take(10) {
        first.get_or_insert_with(std::time::Instant::now);
        let line = line.unwrap_or_else(|e| panic!("{e}"));
        lines.push(
            serde_json::from_str::<serde_json::Value>(&line)
                .unwrap_or_else(|e| panic!("{e}: {line}")),
        );
    }
    let took = first.map(|t| t.elapsed()).unwrap_or_default();
    kill("-INT", child.id());
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(lines.len(), 10, "{}", stderr(&out));
    assert!(
        took >= std::time::Duration::from_millis(850),
        "ten readings in {took:?} at 10 Hz"
    );
    assert!(lines
        .iter()
        .all(|l| l["servos"].as_array().map(Vec::len) == Some(6)));
}
