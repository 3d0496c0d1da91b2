//! Feetech's own Python SDK (`feetech-servo-sdk` from PyPI, module
//! `scservo_sdk`) against `armctl sim -c config/so101.toml`'s pty: an
//! SO-101 that the maker's SDK pings, reads, writes, sync reads and sync
//! writes, seeing a real STS3215's answers, error bits and silences.

mod common;

use common::SimProcess;
use std::process::Command;

/// Runs a Python script with the SDK on the pty; its stdout, one value a
/// line.
fn python(script: &str, port: &str) -> Vec<String> {
    run_python(&format!("{PRELUDE}{script}"), port)
}

/// Runs a whole Python script with `arg`; its stdout, one value a line.
fn run_python(script: &str, arg: &str) -> Vec<String> {
    let out = Command::new(common::python::python3())
        .arg("-c")
        .arg(script)
        .arg(arg)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

/// The port at 1 Mbps and the STS packet handler (little-endian items).
const PRELUDE: &str = r#"
import sys
from scservo_sdk import *
port = PortHandler(sys.argv[1])
assert port.openPort() and port.setBaudRate(1000000)
ph = PacketHandler(0)
"#;

fn so101() -> SimProcess {
    SimProcess::start_with(&["-c", "config/so101.toml"])
}

#[test]
fn the_sdk_pings_every_servo_and_reads_its_model_and_position() {
    let mut sim = so101();
    sim.say("move 3 2500");
    let listed = sim.list(6);
    let out = python(
        r#"
for i in range(1, 8):
    model, result, error = ph.ping(port, i)
    print(i, model, result == COMM_SUCCESS, error)
for i in range(1, 7):
    pos, result, error = ph.read2ByteTxRx(port, i, 56)
    print(pos, result == COMM_SUCCESS)
"#,
        &sim.device,
    );
    for (k, line) in out.iter().take(6).enumerate() {
        assert_eq!(line, &format!("{} 777 True 0", k + 1));
    }
    // Servo 7 is not on the bus: the SDK times out.
    assert_eq!(out[6], "7 0 False 0");
    let read: Vec<i64> = out[7..]
        .iter()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    let expected: Vec<i64> = listed.iter().map(|s| s.present_ticks).collect();
    assert_eq!(read, expected);
    assert_eq!(read[2], 2500);
    assert!(out[7..].iter().all(|l| l.ends_with("True")));
}

#[test]
fn the_sdk_moves_servos_with_sync_write_and_reads_them_back_with_sync_read() {
    let mut sim = so101();
    let out = python(
        r#"
import time
for i in range(1, 6):
    ph.write1ByteTxRx(port, i, 40, 1)
write = GroupSyncWrite(port, ph, 41, 7)
for i, goal in zip(range(1, 6), [1000, 1500, 2048, 2600, 3000]):
    # Acceleration 0 (no ramp), the goal, Goal Time 0, Goal Speed 0 (full).
    write.addParam(i, [0, SCS_LOBYTE(goal), SCS_HIBYTE(goal), 0, 0, 0, 0])
print(write.txPacket() == COMM_SUCCESS)
read = GroupSyncRead(port, ph, 56, 2)
for i in range(1, 6):
    read.addParam(i)
# Read again until the servos have arrived (10 s at most).
deadline = time.monotonic() + 10
while True:
    ok = read.txRxPacket() == COMM_SUCCESS
    at = [read.getData(i, 56, 2) for i in range(1, 6)]
    if (ok and at == [1000, 1500, 2048, 2600, 3000]) or time.monotonic() > deadline:
        break
    time.sleep(0.02)
print(ok)
for a in at:
    print(a)
# A sync read with a servo missing fails where the SDK waits for it.
missing = GroupSyncRead(port, ph, 56, 2)
for i in (1, 9):
    missing.addParam(i)
print(missing.txRxPacket() == COMM_SUCCESS)
"#,
        &sim.device,
    );
    assert_eq!(out[0], "True", "{out:?}");
    assert_eq!(out[1], "True", "{out:?}");
    assert_eq!(out[2..7], ["1000", "1500", "2048", "2600", "3000"]);
    assert_eq!(out[7], "False");
    let listed = sim.list(6);
    let goals: Vec<i64> = listed.iter().take(5).map(|s| s.goal_ticks).collect();
    assert_eq!(goals, [1000, 1500, 2048, 2600, 3000]);
}

#[test]
fn an_eeprom_write_is_kept_only_with_the_lock_open() {
    let sim = so101();
    let out = python(
        r#"
def min_limit():
    value, result, _ = ph.read2ByteTxRx(port, 2, 9)
    assert result == COMM_SUCCESS
    return value
before = min_limit()
# Locked (Lock = 1, as the servo starts): answered, and not kept.
result, error = ph.write2ByteTxRx(port, 2, 9, 321)
print(result == COMM_SUCCESS, min_limit() == before)
# Unlocked: kept; locked again after.
ph.write1ByteTxRx(port, 2, 55, 0)
result, error = ph.write2ByteTxRx(port, 2, 9, 321)
ph.write1ByteTxRx(port, 2, 55, 1)
print(result == COMM_SUCCESS, min_limit())
"#,
        &sim.device,
    );
    assert_eq!(out, ["True True", "True 321"]);
    drop(sim);
}

#[test]
fn a_fault_shows_in_the_error_bits_of_every_reply() {
    let mut sim = so101();
    assert!(sim.say("fault 4 overload").contains("0x20"));
    let out = python(
        r#"
model, result, error = ph.ping(port, 4)
print(result == COMM_SUCCESS, error, ph.getRxPacketError(error))
value, result, error = ph.read1ByteTxRx(port, 4, 65)
print(value, error)
model, result, error = ph.ping(port, 3)
print(error)
"#,
        &sim.device,
    );
    assert_eq!(out[0], "True 32 [RxPacketError] Overload error!");
    // Status (65) holds the same bits.
    assert_eq!(out[1], "32 32");
    assert_eq!(out[2], "0");
}

/// The SDK's own packets, captured on a pseudo-terminal it writes to (no
/// servo answers): each line one operation's bytes, in hex.
const SDK_PACKETS: &str = r#"
import os, pty, select, tty
from scservo_sdk import *
master, slave = pty.openpty()
tty.setraw(master)
port = PortHandler(os.ttyname(slave))
assert port.openPort() and port.setBaudRate(1000000)
ph = PacketHandler(0)
def sent():
    data = b""
    while True:
        try:
            chunk = os.read(master, 4096) if select.select([master], [], [], 0.05)[0] else b""
        except OSError:
            chunk = b""
        if not chunk:
            return data.hex(" ").upper()
        data += chunk
ph.ping(port, 1); print(sent())
ph.read2ByteTxRx(port, 1, 56); print(sent())
ph.writeTxRx(port, 1, 42, 6, [0x00, 0x08, 0x00, 0x00, 0xE8, 0x03]); print(sent())
write = GroupSyncWrite(port, ph, 42, 2)
write.addParam(1, [0x00, 0x08]); write.addParam(2, [0xFF, 0x0F])
write.txPacket(); print(sent())
read = GroupSyncRead(port, ph, 56, 2)
read.addParam(1); read.addParam(2)
read.txPacket(); print(sent())
"#;

#[test]
fn the_sdk_sends_the_very_bytes_armctl_s_backend_sends() {
    // The same operations as tests/feetech_bus.rs's golden bytes, which
    // armctl's Feetech backend is held to: the maker's SDK puts exactly
    // these packets on the wire.
    let out = run_python(SDK_PACKETS, "");
    assert_eq!(
        out,
        [
            "FF FF 01 02 01 FB",
            "FF FF 01 04 02 38 02 BE",
            "FF FF 01 09 03 2A 00 08 00 00 E8 03 D5",
            "FF FF FE 0A 83 2A 02 01 00 08 02 FF 0F 2F",
            "FF FF FE 06 82 38 02 01 02 3C",
        ]
    );
}
