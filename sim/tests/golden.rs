//! Golden bytes: the ROBOTIS e-Manual's Protocol 2.0 example packets, in and
//! out, byte for byte.

use armctl_sim::protocol::{crc::crc16, encode, Instruction};
use armctl_sim::table::{addr, Model, XM430_W350};
use armctl_sim::{Chain, Servo};

const BAUD: u32 = 1_000_000;

/// The e-Manual's examples come from a servo reporting model 1030 (an
/// XM430-W210), firmware 38; the tables are the same as the W350's.
const EXAMPLE_MODEL: Model = Model {
    number: 1030,
    firmware: 38,
    ..XM430_W350
};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap_or_else(|e| panic!("{b}: {e}")))
        .collect()
}

/// Two servos, ids 1 and 2, at the positions the e-Manual reads back.
fn chain() -> Chain {
    let mut c = Chain::new();
    c.attach(Servo::new(EXAMPLE_MODEL, 1, BAUD, 0xA6));
    c.attach(Servo::new(EXAMPLE_MODEL, 2, BAUD, 0x081F));
    c
}

fn replies(chain: &mut Chain, packet: &str) -> Vec<Vec<u8>> {
    chain
        .receive(&hex(packet), BAUD)
        .into_iter()
        .map(|r| r.bytes)
        .collect()
}

const OK_FROM_1: &str = "FF FF FD 00 01 04 00 55 00 A1 0C";

#[test]
fn ping() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 03 00 01 19 4E"),
        vec![hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")]
    );
}

#[test]
fn broadcast_ping_answers_in_id_order() {
    let mut c = Chain::new();
    // Attached out of order: replies still come by id.
    c.attach(Servo::new(EXAMPLE_MODEL, 2, BAUD, 0));
    c.attach(Servo::new(EXAMPLE_MODEL, 1, BAUD, 0));
    assert_eq!(
        replies(&mut c, "FF FF FD 00 FE 03 00 01 31 42"),
        vec![
            hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"),
            hex("FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D")
        ]
    );
}

#[test]
fn read() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
        vec![hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")]
    );
}

#[test]
fn write() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
        vec![hex(OK_FROM_1)]
    );
    assert_eq!(c.servo(1).map(|s| s.goal_position()), Some(512));
}

#[test]
fn reg_write_then_action() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"),
        vec![hex(OK_FROM_1)]
    );
    // Registered, not yet written.
    assert_eq!(c.servo(1).map(|s| s.peek(104)), Some(0));
    assert_eq!(
        c.servo_mut(1)
            .and_then(|s| s.read(addr::REGISTERED_INSTRUCTION, 1).ok()),
        Some(vec![1])
    );
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 03 00 05 02 CE"),
        vec![hex(OK_FROM_1)]
    );
    assert_eq!(c.servo(1).map(|s| s.peek(104)), Some(200));
}

#[test]
fn factory_reset_keeping_the_id() {
    let mut c = chain();
    if let Some(s) = c.servo_mut(1) {
        s.poke(addr::RETURN_DELAY_TIME, 0);
    }
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 04 00 06 01 A1 E6"),
        vec![hex(OK_FROM_1)]
    );
    let s = c.servo(1).unwrap_or_else(|| panic!("the id must survive"));
    assert_eq!(s.peek(addr::RETURN_DELAY_TIME), 250);
    // Everything else is factory again, the baud rate too.
    assert_eq!(s.baud(), 57_600);
}

#[test]
fn reboot() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 01 03 00 08 2F 4E"),
        vec![hex(OK_FROM_1)]
    );
}

#[test]
fn sync_read() {
    let mut c = chain();
    assert_eq!(
        replies(&mut c, "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
        vec![
            hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"),
            hex("FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE")
        ]
    );
}

#[test]
fn sync_write_is_silent() {
    let mut c = chain();
    let r = replies(
        &mut c,
        "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
    );
    assert!(r.is_empty());
    assert_eq!(c.servo(1).map(|s| s.goal_position()), Some(150));
    assert_eq!(c.servo(2).map(|s| s.goal_position()), Some(170));
}

#[test]
fn bulk_read() {
    let mut c = chain();
    let r = replies(
        &mut c,
        "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
    );
    // ID 1: Present Input Voltage (2 bytes), then ID 2: Present Temperature.
    assert_eq!(r.len(), 2);
    assert_eq!(r[0], encode(1, 0x55, &[0x00, 120, 0]));
    assert_eq!(r[1], encode(2, 0x55, &[0x00, 30]));
    for p in &r {
        let n = p.len();
        assert_eq!(
            u16::from_le_bytes([p[n - 2], p[n - 1]]),
            dynamixel2::checksum::calculate_checksum(0, &p[..n - 2])
        );
    }
}

#[test]
fn bulk_write_is_silent() {
    let mut c = chain();
    let r = replies(
        &mut c,
        "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68",
    );
    assert!(r.is_empty());
    assert_eq!(
        c.servo(1).map(|s| s.peek(addr::MAX_VOLTAGE_LIMIT)),
        Some(160)
    );
    assert_eq!(
        c.servo(2).map(|s| s.peek(addr::TEMPERATURE_LIMIT)),
        Some(80)
    );
}

#[test]
fn stuffed_parameters_decode() {
    // A read addressed to id 3 whose parameters are FF FF FD (stuffed).
    let raw = hex("FF FF FD 00 03 07 00 02 FF FF FD FD 0B 71");
    assert_eq!(encode(3, 0x02, &[0xFF, 0xFF, 0xFD]), raw);
    let mut c = Chain::new();
    c.attach(Servo::new(EXAMPLE_MODEL, 3, BAUD, 0));
    // Three parameters is no valid Read: the servo says Instruction Error.
    let r = c.receive(&raw, BAUD);
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].bytes[8], 0x02);
    assert!(matches!(
        c.packets()[0].instruction,
        Instruction::Invalid { code: 0x02, .. }
    ));
}

#[test]
fn every_status_packet_carries_a_valid_crc() {
    let mut c = chain();
    for p in replies(&mut c, "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA") {
        let n = p.len();
        assert_eq!(u16::from_le_bytes([p[n - 2], p[n - 1]]), crc16(&p[..n - 2]));
    }
}

#[test]
fn silence_on_bad_crc_and_on_broadcast_read_or_write() {
    let mut c = chain();
    assert!(replies(&mut c, "FF FF FD 00 01 03 00 01 19 4F").is_empty());
    // A Read to the broadcast id.
    let read_all = encode(0xFE, 0x02, &[0x84, 0x00, 0x04, 0x00]);
    assert!(c.receive(&read_all, BAUD).is_empty());
    // A Write to the broadcast id: carried out, never answered.
    let write_all = encode(0xFE, 0x03, &[0x41, 0x00, 0x01]);
    assert!(c.receive(&write_all, BAUD).is_empty());
    assert!(c.servos().iter().all(|s| s.peek(65) == 1));
}

#[test]
fn unknown_instruction_gets_instruction_error() {
    let mut c = chain();
    let r = c.receive(&encode(1, 0x77, &[]), BAUD);
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].bytes, encode(1, 0x55, &[0x02]));
}

#[test]
fn our_crc_matches_dynamixel2s_on_many_inputs() {
    let mut x: u32 = 12345;
    for len in 0..200usize {
        let data: Vec<u8> = (0..len)
            .map(|_| {
                x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                (x >> 16) as u8
            })
            .collect();
        assert_eq!(
            crc16(&data),
            dynamixel2::checksum::calculate_checksum(0, &data)
        );
    }
}

mod fast_sync_read {
    use armctl_sim::protocol::{crc::crc16, encode};
    use armctl_sim::table::XM430_W350;
    use armctl_sim::{Chain, Servo};

    const BAUD: u32 = 1_000_000;

    /// Servos 1–3 at 100, 2048, 4000 ticks.
    fn chain() -> Chain {
        let mut c = Chain::new();
        for (id, ticks) in [(1, 100), (2, 2048), (3, 4000)] {
            c.attach(Servo::new(XM430_W350, id, BAUD, ticks));
        }
        c
    }

    /// Fast Sync Read of Present Position (132, 4 bytes) from `ids`.
    fn ask(c: &mut Chain, ids: &[u8]) -> Vec<Vec<u8>> {
        let mut params = vec![132, 0, 4, 0];
        params.extend_from_slice(ids);
        c.receive(&encode(0xFE, 0x8A, &params), BAUD)
            .into_iter()
            .map(|r| r.bytes)
            .collect()
    }

    /// Checks the packet's frame and every cumulative CRC; returns its
    /// blocks as (error, id, data).
    fn blocks(bytes: &[u8], asked: usize) -> Vec<(u8, u8, Vec<u8>)> {
        assert_eq!(&bytes[..5], &[0xFF, 0xFF, 0xFD, 0x00, 0xFE]);
        let len = usize::from(u16::from_le_bytes([bytes[5], bytes[6]]));
        assert_eq!(
            len,
            1 + asked * (4 + 4),
            "the length counts every servo asked"
        );
        assert_eq!(bytes[7], 0x55);
        let mut out = Vec::new();
        let mut at = 8;
        while at < bytes.len() {
            let end = at + 2 + 4;
            let crc = u16::from_le_bytes([bytes[end], bytes[end + 1]]);
            assert_eq!(crc, crc16(&bytes[..end]), "block {} CRC", out.len());
            out.push((bytes[at], bytes[at + 1], bytes[at + 2..end].to_vec()));
            at = end + 2;
        }
        out
    }

    #[test]
    fn one_packet_answers_every_servo_in_order() {
        let mut c = chain();
        let replies = ask(&mut c, &[3, 1, 2]);
        assert_eq!(replies.len(), 1, "one status packet for all");
        let b = blocks(&replies[0], 3);
        let ticks = |d: &[u8]| i32::from_le_bytes([d[0], d[1], d[2], d[3]]);
        assert_eq!(
            b.iter()
                .map(|(e, id, d)| (*e, *id, ticks(d)))
                .collect::<Vec<_>>(),
            vec![(0, 3, 4000), (0, 1, 100), (0, 2, 2048)]
        );
        // 8 header bytes and 3 blocks of error, id, 4 data bytes, CRC.
        assert_eq!(replies[0].len(), 8 + 3 * 8);
    }

    #[test]
    fn a_missing_or_old_servo_truncates_the_packet() {
        let mut c = chain();
        if let Some(s) = c.servo_mut(2) {
            s.reply_faults.absent = true;
        }
        let replies = ask(&mut c, &[1, 2, 3]);
        assert_eq!(blocks(&replies[0], 3).len(), 1, "only servo 1 answered");
        let mut c = chain();
        if let Some(s) = c.servo_mut(3) {
            s.set_firmware(44);
        }
        let replies = ask(&mut c, &[1, 2, 3]);
        assert_eq!(blocks(&replies[0], 3).len(), 2, "firmware 44 stays silent");
        // Nobody answers: no packet at all.
        let replies = ask(&mut c, &[3, 1]);
        assert!(replies.is_empty(), "{replies:?}");
    }

    #[test]
    fn a_hardware_error_sets_that_servos_alert_bit() {
        let mut c = chain();
        if let Some(s) = c.servo_mut(2) {
            s.inject(armctl_sim::Fault::Overload);
        }
        let replies = ask(&mut c, &[1, 2, 3]);
        let errors: Vec<u8> = blocks(&replies[0], 3).iter().map(|b| b.0).collect();
        assert_eq!(errors, vec![0, 0x80, 0]);
    }
}
