//! Replies that come after their attempt timed out must not pass for the
//! next attempt's: the real backend on a pty pair, the far end played by
//! hand so that it can answer late.

use armctl::servo::SyncRead;
use armctl::servo::{Dynamixel2Bus, ServoBus};
use armctl_sim::protocol::encode_status;
use serial2::SerialPort;
use std::time::Duration;

/// Reads one Sync Read request for `ids` (14 bytes plus one per id).
fn read_request(port: &SerialPort, ids: usize) -> Vec<u8> {
    let mut got = Vec::new();
    let mut buf = [0u8; 64];
    while got.len() < 14 + ids {
        let n = port.read(&mut buf).unwrap_or_else(|e| panic!("{e}"));
        got.extend_from_slice(&buf[..n]);
    }
    got
}

fn replies(ids: &[u8], ticks: u32) -> Vec<u8> {
    ids.iter()
        .flat_map(|&id| encode_status(id, 0, &ticks.to_le_bytes()))
        .collect()
}

#[test]
fn settle_drops_replies_that_come_late() {
    let (near, far) = SerialPort::pair().unwrap_or_else(|e| panic!("{e}"));
    let mut far = far;
    far.set_read_timeout(Duration::from_secs(5))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut bus = Dynamixel2Bus::from_port(near, 1_000_000).unwrap_or_else(|e| panic!("{e}"));
    let ids = [1u8, 2];
    let (settling, wait_for_settle) = std::sync::mpsc::channel::<()>();
    let servo = std::thread::spawn(move || {
        // Replies to an attempt the client has given up on arrive a moment
        // after it did ...
        let _ = wait_for_settle.recv();
        std::thread::sleep(Duration::from_millis(2));
        far.write_all(&replies(&ids, 1111))
            .unwrap_or_else(|e| panic!("{e}"));
        // ... and the retry is answered as it should be.
        read_request(&far, ids.len());
        far.write_all(&replies(&ids, 2222))
            .unwrap_or_else(|e| panic!("{e}"));
        far
    });

    let _ = settling.send(());
    bus.settle().unwrap_or_else(|e| panic!("{e}"));
    let mut retry = armctl::servo::SyncReplies::new();
    bus.sync_read(
        SyncRead {
            ids: &ids,
            address: 132,
            length: 4,
        },
        &mut retry,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let ticks: Vec<u32> = retry
        .iter()
        .map(|r| u32::from_le_bytes([r.data[0], r.data[1], r.data[2], r.data[3]]))
        .collect();
    assert_eq!(
        ticks,
        vec![2222, 2222],
        "the late replies were taken for the retry's"
    );
    let _ = servo.join();
}
