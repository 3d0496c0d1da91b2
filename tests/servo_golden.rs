//! Golden bytes: every packet the controller sends, exactly as the ROBOTIS
//! e-Manual's Protocol 2.0 examples spell it, captured on the wire (the
//! other end of a pseudo-terminal pair) with the real dynamixel2 backend.

mod common;

use armctl::servo::{Arm, ArmOptions, Dynamixel2Bus, ServoBus};
use armctl::servo::{SyncRead, SyncWrite};
use armctl::skeleton::{DofId, JointAngles};
#[path = "common/wire.rs"]
mod wire;

use serial2::SerialPort;
use std::sync::mpsc;
use wire::{check, hex, peer};

fn bus_with_peer(
    script: Vec<(Vec<u8>, Vec<Vec<u8>>)>,
) -> (Dynamixel2Bus, mpsc::Receiver<Vec<Vec<u8>>>) {
    let (a, b) = SerialPort::pair().unwrap_or_else(|e| panic!("{e}"));
    let rx = peer(a, script.clone());
    (
        Dynamixel2Bus::from_port(b, 1_000_000).unwrap_or_else(|e| panic!("{e}")),
        rx,
    )
}

const OK_1: &str = "FF FF FD 00 01 04 00 55 00 A1 0C";

#[test]
fn ping_read_write_reboot_as_the_e_manual_spells_them() {
    let ping = "FF FF FD 00 01 03 00 01 19 4E";
    let read = "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15";
    let write = "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89";
    let reboot = "FF FF FD 00 01 03 00 08 2F 4E";
    let (mut bus, rx) = bus_with_peer(vec![
        (
            hex(ping),
            vec![hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")],
        ),
        (
            hex(read),
            vec![hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")],
        ),
        (hex(write), vec![hex(OK_1)]),
        (hex(reboot), vec![hex(OK_1)]),
    ]);
    let p = bus.ping(1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((p.data.model, p.data.firmware), (1030, 38));
    assert_eq!(
        bus.read(1, 132, 4).map(|r| r.data).ok(),
        Some(vec![0xA6, 0, 0, 0])
    );
    bus.write(1, 116, &512u32.to_le_bytes())
        .unwrap_or_else(|e| panic!("{e}"));
    bus.reboot(1).unwrap_or_else(|e| panic!("{e}"));
    check(rx, &[ping, read, write, reboot]);
}

#[test]
fn sync_read_and_sync_write_as_the_e_manual_spells_them() {
    let sync_read = "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA";
    let sync_write = "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87";
    let broadcast_ping = "FF FF FD 00 FE 03 00 01 31 42";
    let (mut bus, rx) = bus_with_peer(vec![
        (
            hex(sync_read),
            vec![
                hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"),
                hex("FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE"),
            ],
        ),
        (hex(sync_write), vec![]),
        (
            hex(broadcast_ping),
            vec![
                hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"),
                hex("FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D"),
            ],
        ),
    ]);
    let mut r = armctl::servo::SyncReplies::new();
    bus.sync_read(
        SyncRead {
            ids: &[1, 2],
            address: 132,
            length: 4,
        },
        &mut r,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.iter().map(|s| s.id).collect::<Vec<_>>(), vec![1, 2]);
    // The e-Manual's Sync Write example: 150 to servo 1, 170 to servo 2.
    let data: Vec<u8> = [150u32.to_le_bytes(), 170u32.to_le_bytes()].concat();
    bus.sync_write(SyncWrite {
        ids: &[1, 2],
        address: 116,
        length: 4,
        data: &data,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let pings = bus.broadcast_ping().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(pings.replies.len(), 2);
    check(rx, &[sync_read, sync_write, broadcast_ping]);
}

/// The e-Manual's Sync Write example: Goal Position 150 to id 1, 170 to id 2.
const E_MANUAL_SYNC_WRITE: &str =
    "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87";

/// Commands goals of 150 and 170 ticks to the two DOFs of `cfg` and checks
/// the wire carried exactly the e-Manual's Sync Write.
/// The Sync Write of the motion profile an arm not connected sends before
/// its first goal (Profile Acceleration 1 and Profile Velocity 1 at 108,
/// to servos 1 and 2), its CRC by the simulator's Protocol 2.0 code.
fn profile_write() -> String {
    let mut packet = hex("FF FF FD 00 FE 19 00 83 6C 00 08 00");
    for id in [1u8, 2] {
        packet.extend([id, 1, 0, 0, 0, 1, 0, 0, 0]);
    }
    let crc = armctl_sim::protocol::crc::crc16(&packet);
    packet.extend(crc.to_le_bytes());
    packet
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn commands_the_e_manual_sync_write(cfg: &armctl::config::ArmConfig) {
    // An arm not connected has written no profile: it does so first, so
    // its first goal is never taken at whatever speed the servos had.
    let profile = profile_write();
    let (bus, rx) = bus_with_peer(vec![
        (hex(&profile), vec![]),
        (hex(E_MANUAL_SYNC_WRITE), vec![]),
    ]);
    let options = ArmOptions {
        retries: 0,
        profile_velocity: 1,
        profile_acceleration: 1,
        ..ArmOptions::for_table(&armctl::servo::X_SERIES)
    };
    let mut arm = Arm::unchecked(bus, cfg.arm_servos(), options);
    let angle = |t: f64| (t - 2048.0) / 4096.0 * std::f64::consts::TAU;
    let mut pose = JointAngles::from_angles(vec![0.0, 0.0]);
    pose.set(DofId(0), angle(150.0));
    pose.set(DofId(1), angle(170.0));
    let report = arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        report.goals().iter().map(|g| g.ticks).collect::<Vec<_>>(),
        vec![150, 170]
    );
    check(rx, &[&profile, E_MANUAL_SYNC_WRITE]);
}

#[test]
fn the_arm_commands_goals_in_the_e_manual_sync_write() {
    // The arm's own Goal Position packet for goals 150 and 170 ticks is the
    // e-Manual's Sync Write example, byte for byte.
    commands_the_e_manual_sync_write(&common::two_servos());
}

#[test]
fn a_doubled_joint_s_goals_go_to_the_primary_alone() {
    // Servo 2 has a shadow (id 3): the Goal Position packet is still the
    // e-Manual's Sync Write for ids 1 and 2, byte for byte; the shadow takes
    // its goal from the primary's block through its Secondary ID.
    let text = common::TWO_SERVOS.replace(
        "servo = { id = 2, model = \"XM430-W350\" }",
        "servo = { id = 2, model = \"XM430-W350\" }\nshadow = { id = 3, model = \"XM430-W350\", direction = \"reversed\" }",
    );
    let cfg = armctl::config::ArmConfig::from_toml(&text, std::path::Path::new("two.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.arm_servos()[1].spec.shadow.map(|s| s.id), Some(3));
    commands_the_e_manual_sync_write(&cfg);
}
