//! `armctl sim` as a separate process, driven by a real client through the
//! pty path it prints.

mod common;

use armctl::servo::cpu_latency::{in_force_us, CPU_DMA_LATENCY};
use common::SimProcess;
use dynamixel2::Bus;
use std::process::Command;
use std::time::Duration;

fn open(path: &str) -> Bus<Vec<u8>, Vec<u8>> {
    Bus::open(path, 1_000_000).unwrap_or_else(|e| panic!("cannot open {path}: {e}"))
}

#[test]
fn serves_the_configured_chain_to_another_client() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("arm-port");
    let link_s = link.display().to_string();
    let mut sim = SimProcess::spawn(&["--link", &link_s]);
    assert!(sim.device.starts_with("/dev/pts/"), "{}", sim.device);
    assert_eq!(
        std::fs::read_link(&link)
            .ok()
            .map(|p| p.display().to_string()),
        Some(sim.device.clone())
    );

    // Through the symlink, like any serial port.
    let mut bus = open(&link_s);
    let found: Vec<(u8, u16)> = bus
        .scan()
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .filter_map(Result::ok)
        .map(|r| (r.motor_id, r.data.model))
        .collect();
    assert_eq!(
        found,
        vec![
            (1, 1020),
            (2, 1020),
            (3, 1020),
            (4, 1020),
            (5, 1060),
            (6, 1240),
            (7, 1240)
        ]
    );
    // The elbow starts at its home angle, 90°: 2048 + 1024 ticks.
    assert_eq!(bus.read_u32(4, 132).map(|r| r.data).ok(), Some(3072));

    // Moved by hand from the console while limp.
    assert!(sim.say("move 4 1000").contains("turned by hand"));
    assert_eq!(bus.read_u32(4, 132).map(|r| r.data).ok(), Some(1000));
    // A fault injected from the console shows in the next reply.
    assert!(sim.say("fault 2 overload").contains("0x20"));
    let r = bus.read_u8(2, 70).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.alert);
    assert_eq!(r.data, 0x20);
    assert!(sim.say("frobnicate").starts_with("error: unknown command"));

    let status = sim.finish();
    assert!(status.success(), "{status}");
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the symlink was left behind"
    );
}

#[test]
fn factory_mode_plugs_servos_in_one_at_a_time() {
    let mut sim = SimProcess::spawn(&["--factory", "--no-wire-timing"]);
    let device = sim.device.clone();
    let mut bus = Bus::open(&device, 57_600).unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(1).is_err(), "nothing is plugged in yet");
    assert!(sim.say("next").contains("XM430-W350 for shoulder_yaw"));
    assert_eq!(bus.ping(1).map(|r| r.data.model).ok(), Some(1020));
    let status = sim.finish();
    assert!(status.success());
}

#[test]
fn help_lists_the_console_commands() {
    let out = common::command()
        .args(["sim", "--help"])
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    // Every command the console takes is listed…
    let listed: Vec<&str> = text
        .split("Commands (one per line):")
        .nth(1)
        .unwrap_or_default()
        .lines()
        .filter(|l| l.starts_with("  ") && !l.starts_with("    "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for verb in [
        "list", "move", "fault", "drop", "corrupt", "delay", "absent", "present", "obstruct",
        "clear", "firmware", "detach", "attach", "factory", "trace", "count", "help", "quit",
        "next",
    ] {
        assert!(
            listed.contains(&verb),
            "`{verb}` missing from armctl sim --help: {listed:?}"
        );
    }
    // …and every command listed is one the console knows.
    let mut input: String = listed
        .iter()
        .filter(|v| **v != "quit")
        .map(|v| format!("{v}\n"))
        .collect();
    input.push_str("quit\n");
    let mut child = common::command()
        .args(["sim"])
        .current_dir(common::repo())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(mut stdin) = child.stdin.take() {
        use std::io::Write;
        stdin
            .write_all(input.as_bytes())
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let answers = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!answers.contains("unknown command"), "{answers}");
    assert!(
        answers.contains("Commands (one per line)"),
        "help answered: {answers}"
    );
}

#[test]
fn ctrl_c_stops_serving_and_removes_the_link() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("port");
    let link_s = link.display().to_string();
    let mut sim = SimProcess::spawn(&["--link", &link_s]);
    assert!(std::fs::symlink_metadata(&link).is_ok());
    let pid = sim.child.id().to_string();
    let sent = Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(sent.success());
    let status = sim
        .wait_for_exit(Duration::from_secs(5))
        .unwrap_or_else(|| panic!("armctl sim ignored Ctrl-C"));
    assert!(status.success(), "{status}");
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the symlink was left behind"
    );
}

#[test]
fn low_latency_holds_the_cpus_awake_while_it_serves() {
    let permitted = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")
        .is_ok();
    if !permitted {
        let out = common::command()
            .args(["sim", "--low-latency"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("{e}"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(9), "{err}");
        assert!(err.contains("/dev/cpu_dma_latency"), "{err}");
        return;
    }
    let sim = SimProcess::start_with(&["--low-latency"]);
    assert!(sim.device.starts_with("/dev/pts/"), "{}", sim.device);
    assert_eq!(in_force_us(std::path::Path::new(CPU_DMA_LATENCY)), Some(0));
    let status = sim.finish();
    assert!(status.success(), "{status}");
}
