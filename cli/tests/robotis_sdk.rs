//! ROBOTIS's own Python SDK (`dynamixel-sdk` from PyPI) against `armctl
//! sim`'s pty: what it reads is what a real chain would answer. The SDK
//! comes from the tests' own Python environment (`common::python`).

mod common;

use common::SimProcess;
use std::process::Command;

/// Runs a Python script with the SDK on the pty; its stdout.
fn python(script: &str, port: &str) -> String {
    let out = Command::new(common::python::python3())
        .arg("-c")
        .arg(script)
        .arg(port)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Fast Sync Read of Present Position from servos 1–7 with the SDK's
/// GroupSyncRead: prints the result code, then each position.
const FAST_SYNC_READ: &str = r#"
import sys
from dynamixel_sdk import PortHandler, PacketHandler, GroupSyncRead, COMM_SUCCESS
port = PortHandler(sys.argv[1])
assert port.openPort() and port.setBaudRate(1000000)
ph = PacketHandler(2.0)
group = GroupSyncRead(port, ph, 132, 4)
for i in range(1, 8):
    group.addParam(i)
result = group.fastSyncRead()
values = [group.getData(i, 132, 4) if result == COMM_SUCCESS else -1 for i in range(1, 8)]
print(result == COMM_SUCCESS, *values)
"#;

#[test]
fn the_sdks_fast_sync_read_gets_every_position() {
    let mut sim = SimProcess::start();
    sim.say("move 4 2500");
    let listed = sim.list(7);
    let out = python(FAST_SYNC_READ, &sim.device);
    let mut words = out.split_whitespace();
    assert_eq!(words.next(), Some("True"), "{out}");
    let read: Vec<i64> = words.filter_map(|w| w.parse().ok()).collect();
    let expected: Vec<i64> = listed.iter().map(|s| s.present_ticks).collect();
    assert_eq!(read, expected);
    assert_eq!(read[3], 2500);
}

#[test]
fn a_servo_with_old_firmware_truncates_what_the_sdk_reads() {
    let mut sim = SimProcess::start();
    assert!(sim.say("firmware 5 44").contains("no Fast Sync Read"));
    let out = python(FAST_SYNC_READ, &sim.device);
    assert!(
        out.starts_with("False"),
        "the SDK must not accept a cut packet: {out}"
    );
}
