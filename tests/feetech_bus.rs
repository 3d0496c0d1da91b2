//! The Feetech backend on the wire: the packets it sends, byte for byte
//! (a scripted peer on a pseudo-terminal pair), and the backend against the
//! simulated STS3215 chain (its own tables, its own framing), with the
//! errors a real bus gives: a servo missing, a reply damaged.

mod common;

use armctl::servo::{ErrorKind, FeetechBus, ServoBus, SyncReplies};
use armctl::servo::{SyncRead, SyncWrite};
use armctl_sim::serve::{Clock, Server};
use armctl_sim::table::{sts_addr, Family, STS3215};
use armctl_sim::{Chain, Servo};
#[path = "common/wire.rs"]
mod wire;

use serial2::SerialPort;
use wire::{check, hex, peer};

fn bus_with_peer(
    script: Vec<(Vec<u8>, Vec<Vec<u8>>)>,
) -> (FeetechBus, std::sync::mpsc::Receiver<Vec<Vec<u8>>>) {
    let (a, b) = SerialPort::pair().unwrap_or_else(|e| panic!("{e}"));
    let rx = peer(a, script);
    (
        FeetechBus::from_port(b, 1_000_000).unwrap_or_else(|e| panic!("{e}")),
        rx,
    )
}

#[test]
fn ping_read_write_and_the_sync_instructions_byte_for_byte() {
    // The protocol manual's ping of servo 1 and its reply; then the read
    // of Model Number that follows it (Feetech's ping carries none). The
    // ping, the read of Present Position, the write, the Sync Write and the
    // Sync Read are byte for byte what Feetech's own SDK sends for the same
    // operations (cli/tests/feetech_sdk.rs captures them).
    let ping = "FF FF 01 02 01 FB";
    let read_model = "FF FF 01 04 02 00 05 F3";
    // Present Position (56, 2 bytes) of servo 1.
    let read = "FF FF 01 04 02 38 02 BE";
    // Goal Position 2048, Goal Time 0, Goal Speed 1000 from address 42.
    let write = "FF FF 01 09 03 2A 00 08 00 00 E8 03 D5";
    // Goal Position of servos 1 and 2: 2048 and 4095.
    let sync_write = "FF FF FE 0A 83 2A 02 01 00 08 02 FF 0F 2F";
    // Present Position of servos 1 and 2.
    let sync_read = "FF FF FE 06 82 38 02 01 02 3C";
    let (mut bus, rx) = bus_with_peer(vec![
        (hex(ping), vec![hex("FF FF 01 02 00 FC")]),
        // Firmware 3.10, model 777 (0x0309) at 3.
        (
            hex(read_model),
            vec![hex("FF FF 01 07 00 03 0A 00 09 03 DE")],
        ),
        (hex(read), vec![hex("FF FF 01 04 00 00 08 F2")]),
        (hex(write), vec![hex("FF FF 01 02 00 FC")]),
        (hex(sync_write), vec![]),
        (
            hex(sync_read),
            vec![
                hex("FF FF 01 04 00 00 08 F2"),
                hex("FF FF 02 04 20 FF 0F CB"),
            ],
        ),
    ]);
    let p = bus.ping(1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((p.data.model, p.data.firmware), (777, 3));
    assert!(!p.alert);
    assert_eq!(
        bus.read(1, 56, 2).map(|r| r.data).ok(),
        Some(vec![0x00, 0x08])
    );
    bus.write(1, 42, &[0x00, 0x08, 0, 0, 0xE8, 0x03])
        .unwrap_or_else(|e| panic!("{e}"));
    bus.sync_write(SyncWrite {
        ids: &[1, 2],
        address: 42,
        length: 2,
        data: &[0x00, 0x08, 0xFF, 0x0F],
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let mut r = SyncReplies::new();
    bus.sync_read(
        SyncRead {
            ids: &[1, 2],
            address: 56,
            length: 2,
        },
        &mut r,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let got: Vec<(u8, bool, Vec<u8>)> =
        r.iter().map(|s| (s.id, s.alert, s.data.to_vec())).collect();
    // Servo 2's reply carries the overload bit (0x20): its alert.
    assert_eq!(
        got,
        [(1, false, vec![0x00, 0x08]), (2, true, vec![0xFF, 0x0F])]
    );
    check(rx, &[ping, read_model, read, write, sync_write, sync_read]);
}

#[test]
fn a_sync_write_that_does_not_fit_is_refused_before_the_wire() {
    let (mut bus, _rx) = bus_with_peer(vec![]);
    let e = bus
        .sync_write(SyncWrite {
            ids: &[1, 2],
            address: 42,
            length: 2,
            data: &[0, 8, 0],
        })
        .err()
        .unwrap_or_else(|| panic!("three bytes for two servos of two"));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Request);
    let e = bus
        .read(1, 300, 2)
        .err()
        .unwrap_or_else(|| panic!("an address past one byte"));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Request);
}

/// Three STS3215s (ids 1-3) at 1 Mbps, at `positions`.
fn chain(positions: [i64; 3]) -> Chain {
    let mut chain = Chain::for_family(Family::Feetech);
    for (id, at) in (1u8..).zip(positions) {
        chain.attach(Servo::new(STS3215, id, 1_000_000, at));
    }
    chain
}

fn bus_to(chain: Chain) -> (FeetechBus, Server) {
    let (port, server) = Server::pair(chain, Clock::RealTime).unwrap_or_else(|e| panic!("{e}"));
    (
        FeetechBus::from_port(port, 1_000_000).unwrap_or_else(|e| panic!("{e}")),
        server,
    )
}

#[test]
fn the_backend_and_the_simulator_agree_on_every_instruction() {
    let (mut bus, server) = bus_to(chain([1000, 2048, 3000]));
    for id in 1..=3 {
        let p = bus.ping(id).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.data.model, 777);
    }
    let e = bus.ping(9).err().unwrap_or_else(|| panic!("no servo 9"));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Timeout);
    let mut r = SyncReplies::new();
    bus.sync_read(
        SyncRead {
            ids: &[1, 2, 3],
            address: sts_addr::PRESENT_POSITION,
            length: 2,
        },
        &mut r,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let at: Vec<u16> = r
        .iter()
        .map(|s| u16::from_le_bytes([s.data[0], s.data[1]]))
        .collect();
    assert_eq!(at, [1000, 2048, 3000]);
    // Torque on, then one Sync Write of goals: each servo takes its own.
    bus.sync_write(SyncWrite {
        ids: &[1, 2, 3],
        address: sts_addr::TORQUE_ENABLE,
        length: 1,
        data: &[1, 1, 1],
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let goals: Vec<u8> = [1100u16, 2100, 2900]
        .iter()
        .flat_map(|g| g.to_le_bytes())
        .collect();
    bus.sync_write(SyncWrite {
        ids: &[1, 2, 3],
        address: sts_addr::GOAL_POSITION,
        length: 2,
        data: &goals,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    bus.sync_read(
        SyncRead {
            ids: &[1, 2, 3],
            address: sts_addr::GOAL_POSITION,
            length: 2,
        },
        &mut r,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let got: Vec<u8> = r.iter().flat_map(|s| s.data.to_vec()).collect();
    assert_eq!(got, goals);
    // A missing servo in a Sync Read is named.
    let e = bus
        .sync_read(
            SyncRead {
                ids: &[1, 7, 3],
                address: sts_addr::PRESENT_POSITION,
                length: 2,
            },
            &mut r,
        )
        .err()
        .unwrap_or_else(|| panic!("servo 7 is missing"));
    assert_eq!(armctl::servo::BusError::servo(&e), Some(7));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Timeout);
    bus.settle().unwrap_or_else(|e| panic!("{e}"));
    // Reboot and Fast Sync Read are not in the protocol: the bus does not
    // offer them, so nothing can send one.
    assert!(bus.as_reboot().is_none());
    assert!(bus.as_fast_sync_read().is_none());
    drop(bus);
    let (chain, _) = server.finish();
    // What the simulator received: no reboot, and the goals in place.
    let goals_now: Vec<i64> = chain.servos().iter().map(Servo::goal_position).collect();
    assert_eq!(goals_now, [1100, 2100, 2900]);
}

#[test]
fn a_damaged_reply_is_corrupted_and_a_dropped_one_a_timeout_naming_the_servo() {
    let mut c = chain([1000, 2048, 3000]);
    if let Some(s) = c.servo_mut(2) {
        s.reply_faults.corrupt = 1;
    }
    if let Some(s) = c.servo_mut(3) {
        s.reply_faults.drop = 1;
    }
    let (mut bus, _server) = bus_to(c);
    let e = bus
        .read(2, sts_addr::PRESENT_POSITION, 2)
        .err()
        .unwrap_or_else(|| panic!("a corrupted reply"));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Corrupted);
    assert_eq!(armctl::servo::BusError::servo(&e), Some(2));
    let mut r = SyncReplies::new();
    let e = bus
        .sync_read(
            SyncRead {
                ids: &[1, 3],
                address: sts_addr::PRESENT_POSITION,
                length: 2,
            },
            &mut r,
        )
        .err()
        .unwrap_or_else(|| panic!("servo 3 dropped its reply"));
    assert_eq!(armctl::servo::BusError::servo(&e), Some(3));
    assert_eq!(armctl::servo::BusError::kind(&e), ErrorKind::Timeout);
    // Each fault was one reply: the next ones come whole.
    bus.settle().unwrap_or_else(|e| panic!("{e}"));
    bus.sync_read(
        SyncRead {
            ids: &[1, 2, 3],
            address: sts_addr::PRESENT_POSITION,
            length: 2,
        },
        &mut r,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.len(), 3);
}

#[test]
fn a_scan_finds_a_servo_that_answers_later_than_the_scan_waits() {
    // Servo 2's next reply comes 12 ms late: past the scan's wait for its
    // ping, while servo 3 is asked. It is set aside there (not taken for
    // servo 3's), and servo 2 asked again with the full wait.
    let mut c = chain([1000, 2048, 3000]);
    if let Some(s) = c.servo_mut(2) {
        s.reply_faults.delay = (1, std::time::Duration::from_millis(12));
    }
    let (mut bus, _server) = bus_to(c);
    let heard = bus.broadcast_ping().unwrap_or_else(|e| panic!("{e}"));
    let ids: Vec<u8> = heard.replies.iter().map(|r| r.id).collect();
    assert_eq!(ids, [1, 2, 3]);
    assert!(heard.cut_short.is_none(), "{:?}", heard.cut_short);
    // A unicast read does not take another servo's late reply for its own:
    // servo 1's comes 50 ms late, during the wait for servo 2's (30 ms).
    let mut c = chain([1000, 2048, 3000]);
    if let Some(s) = c.servo_mut(1) {
        s.reply_faults.delay = (1, std::time::Duration::from_millis(50));
    }
    if let Some(s) = c.servo_mut(2) {
        s.reply_faults.delay = (1, std::time::Duration::from_millis(30));
    }
    let (mut bus, _server) = bus_to(c);
    let first = bus.read(1, sts_addr::PRESENT_POSITION, 2);
    assert_eq!(
        first.err().map(|e| armctl::servo::BusError::kind(&e)),
        Some(ErrorKind::Timeout)
    );
    let r = bus
        .read(2, sts_addr::PRESENT_POSITION, 2)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((r.id, r.data), (2, vec![0x00, 0x08]));
}
