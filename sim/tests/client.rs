//! The real `dynamixel2` client against the in-process simulated chain,
//! over a pseudo-terminal pair.

use armctl_sim::serve::{Clock, Server};
use armctl_sim::servo::motion::{
    profile_time_s, TICKS_PER_S2_PER_ACCELERATION_UNIT, TICKS_PER_S_PER_VELOCITY_UNIT,
};
use armctl_sim::table::{addr, hardware_error, XC330_M288, XL430_W250, XM430_W350};
use armctl_sim::{Chain, Fault, Logged, Servo};
use dynamixel2::{Bus, ReadError, TransferError};
use std::time::{Duration, Instant};

const BAUD: u32 = 1_000_000;

type Client = Bus<Vec<u8>, Vec<u8>>;

/// Three servos of the three models, ids 1–3, at 1 Mbps.
fn three() -> Chain {
    let mut c = Chain::new();
    c.attach(Servo::new(XM430_W350, 1, BAUD, 2048));
    c.attach(Servo::new(XL430_W250, 2, BAUD, 1000));
    c.attach(Servo::new(XC330_M288, 3, BAUD, 3000));
    c
}

fn connect(chain: Chain, clock: Clock) -> (Client, Server) {
    let (port, server) = Server::pair(chain, clock).unwrap_or_else(|e| panic!("{e}"));
    let mut bus = Bus::new(port).unwrap_or_else(|e| panic!("{e}"));
    bus.set_baud_rate(BAUD).unwrap_or_else(|e| panic!("{e}"));
    (bus, server)
}

fn read_error(e: &TransferError) -> Option<&ReadError> {
    match e {
        TransferError::ReadError(r) => Some(r),
        TransferError::WriteError(_) => None,
    }
}

fn motor_error(e: &TransferError) -> Option<u8> {
    match read_error(e) {
        Some(ReadError::MotorError(m)) => Some(m.error_number()),
        _ => None,
    }
}

fn is_timeout(e: &TransferError) -> bool {
    matches!(read_error(e), Some(ReadError::Io(io)) if io.kind() == std::io::ErrorKind::TimedOut)
}

fn is_bad_checksum(e: &TransferError) -> bool {
    matches!(
        read_error(e),
        Some(ReadError::InvalidMessage(
            dynamixel2::InvalidMessage::InvalidChecksum(_)
        ))
    )
}

/// Changes servo `id` of a served chain.
fn with_servo(server: &Server, id: u8, change: impl FnOnce(&mut Servo)) {
    let mut chain = server.chain();
    change(
        chain
            .servo_mut(id)
            .unwrap_or_else(|| panic!("no servo {id}")),
    );
}

#[test]
fn ping_and_scan_find_every_servo_with_its_model() {
    let (mut bus, _server) = connect(three(), Clock::Manual);
    let p = bus.ping(2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.data.model, 1060);
    let found: Vec<(u8, u16)> = bus
        .scan()
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .filter_map(Result::ok)
        .map(|r| (r.motor_id, r.data.model))
        .collect();
    assert_eq!(found, vec![(1, 1020), (2, 1060), (3, 1240)]);
    assert!(is_timeout(
        &bus.ping(9).err().unwrap_or_else(|| panic!("id 9 answered"))
    ));
}

#[test]
fn reads_and_writes_of_every_size() {
    let (mut bus, _server) = connect(three(), Clock::Manual);
    // 1 byte: LED; 2 bytes: Position P Gain; 4 bytes: Profile Velocity.
    bus.write_u8(1, 65, 1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(bus.read_u8(1, 65).map(|r| r.data).ok(), Some(1));
    bus.write_u16(1, 84, 1234).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(bus.read_u16(1, 84).map(|r| r.data).ok(), Some(1234));
    bus.write_u32(1, 112, 77).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(bus.read_u32(1, 112).map(|r| r.data).ok(), Some(77));
    // A block read across many items, gaps included.
    // (dynamixel2's default read buffer holds 128 bytes.)
    let block = bus.read(3, 40, 100).unwrap_or_else(|e| panic!("{e}")).data;
    assert_eq!(block.len(), 100);
    assert_eq!(
        u32::from_le_bytes([block[8], block[9], block[10], block[11]]),
        4095
    );
    assert_eq!(
        u32::from_le_bytes([block[92], block[93], block[94], block[95]]),
        3000
    );
    // A multi-item write: Goal PWM and the Goal Current after it.
    bus.write(1, 100, &[10, 0, 20, 0])
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(bus.read_u16(1, 102).map(|r| r.data).ok(), Some(20));
}

#[test]
fn sync_read_and_sync_write_cover_every_servo() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    let mut got = Vec::new();
    bus.sync_read_u32_cb(&[1, 2, 3], addr::PRESENT_POSITION, |r| {
        got.push(r.map(|r| (r.motor_id, r.data)))
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let got: Vec<(u8, u32)> = got
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("{e}")))
        .collect();
    assert_eq!(got, vec![(1, 2048), (2, 1000), (3, 3000)]);
    bus.sync_write_u32(
        addr::GOAL_POSITION,
        [(1, 100u32), (2, 200), (3, 300)]
            .map(|(motor_id, data)| dynamixel2::instructions::SyncWriteData { motor_id, data }),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // Nothing answers a Sync Write: a ping makes sure it has been handled.
    bus.ping(1).unwrap_or_else(|e| panic!("{e}"));
    let chain = server.chain();
    let goals: Vec<i64> = chain.servos().iter().map(|s| s.goal_position()).collect();
    assert_eq!(goals, vec![100, 200, 300]);
    // One packet each way in the log.
    let names: Vec<&str> = chain
        .packets()
        .iter()
        .map(|p| p.instruction.name())
        .collect();
    assert_eq!(names, vec!["Sync Read", "Sync Write", "Ping"]);
}

#[test]
fn access_range_length_and_limit_errors() {
    let (mut bus, _server) = connect(three(), Clock::Manual);
    let err =
        |r: Result<dynamixel2::Response<()>, TransferError>| r.err().as_ref().and_then(motor_error);
    // Read-only item.
    assert_eq!(err(bus.write_u32(1, addr::PRESENT_POSITION, 5)), Some(0x07));
    // EEPROM with torque on.
    bus.write_u8(1, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(err(bus.write_u8(1, addr::RETURN_DELAY_TIME, 0)), Some(0x07));
    bus.write_u8(1, addr::TORQUE_ENABLE, 0)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.write_u8(1, addr::RETURN_DELAY_TIME, 0).is_ok());
    // Outside an item's range.
    assert_eq!(
        err(bus.write_u8(1, addr::RETURN_DELAY_TIME, 255)),
        Some(0x04)
    );
    // XC330 tops out at 4 Mbps (index 6).
    assert_eq!(err(bus.write_u8(3, addr::BAUD_RATE, 7)), Some(0x04));
    // Part of an item.
    assert_eq!(err(bus.write_u16(1, addr::GOAL_POSITION, 5)), Some(0x05));
    // Goal Position beyond the position limits, in position mode.
    bus.write_u32(1, addr::MAX_POSITION_LIMIT, 3000)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u32(1, addr::MIN_POSITION_LIMIT, 1000)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(err(bus.write_u32(1, addr::GOAL_POSITION, 3001)), Some(0x06));
    assert_eq!(err(bus.write_u32(1, addr::GOAL_POSITION, 999)), Some(0x06));
    assert!(bus.write_u32(1, addr::GOAL_POSITION, 3000).is_ok());
    // Reading past the table's end.
    assert_eq!(
        bus.read(3, 200, 100).err().as_ref().and_then(motor_error),
        Some(0x04)
    );
    // An Action with nothing registered.
    assert_eq!(
        bus.action(2).err().as_ref().and_then(motor_error),
        Some(0x02)
    );
}

#[test]
fn a_goal_is_reached_in_the_time_the_profile_says() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    let (pv, pa) = (120u32, 30u32);
    bus.write_u32(1, addr::PROFILE_VELOCITY, pv)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u32(1, addr::PROFILE_ACCELERATION, pa)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(1, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u32(1, addr::GOAL_POSITION, 3548)
        .unwrap_or_else(|e| panic!("{e}"));
    let t = profile_time_s(
        1500.0,
        f64::from(pv) * TICKS_PER_S_PER_VELOCITY_UNIT,
        f64::from(pa) * TICKS_PER_S2_PER_ACCELERATION_UNIT,
    );
    // 0.1 s before the profile's end: still moving, braking; just after: arrived.
    server.advance(Duration::from_secs_f64(t - 0.1));
    assert_eq!(bus.read_u8(1, addr::MOVING).map(|r| r.data).ok(), Some(1));
    let pos = bus
        .read_u32(1, addr::PRESENT_POSITION)
        .map(|r| r.data)
        .unwrap_or(0);
    assert!((3500..3548).contains(&pos), "{pos}");
    // Moving Status: profile under way, trapezoid.
    assert_eq!(
        bus.read_u8(1, addr::MOVING_STATUS)
            .map(|r| r.data & 0b11_0010)
            .ok(),
        Some(0b11_0010)
    );
    server.advance(Duration::from_millis(105));
    assert_eq!(bus.read_u8(1, addr::MOVING).map(|r| r.data).ok(), Some(0));
    assert_eq!(
        bus.read_u32(1, addr::PRESENT_POSITION).map(|r| r.data).ok(),
        Some(3548)
    );
    assert_eq!(
        bus.read_u8(1, addr::MOVING_STATUS).map(|r| r.data & 1).ok(),
        Some(1)
    );
}

#[test]
fn motion_follows_the_wall_clock_in_real_time() {
    let (mut bus, _server) = connect(three(), Clock::RealTime);
    bus.write_u32(2, addr::PROFILE_VELOCITY, 200)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(2, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    let start = Instant::now();
    bus.write_u32(2, addr::GOAL_POSITION, 2000)
        .unwrap_or_else(|e| panic!("{e}"));
    // 1000 ticks at 200 × 15.6 ticks/s: about 0.32 s.
    loop {
        let moving = bus.read_u8(2, addr::MOVING).map(|r| r.data).unwrap_or(1);
        if moving == 0 || start.elapsed() > Duration::from_secs(3) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let took = start.elapsed().as_secs_f64();
    let expected = 1000.0 / (200.0 * TICKS_PER_S_PER_VELOCITY_UNIT);
    assert!(
        took >= expected,
        "arrived after {took} s, the profile needs {expected} s"
    );
    assert_eq!(
        bus.read_u32(2, addr::PRESENT_POSITION).map(|r| r.data).ok(),
        Some(2000)
    );
}

#[test]
fn torque_off_makes_a_servo_limp_and_movable_by_hand() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    assert_eq!(
        server.chain().servo_mut(1).map(|s| s.turn_by_hand(500)),
        Some(true)
    );
    assert_eq!(
        bus.read_u32(1, addr::PRESENT_POSITION).map(|r| r.data).ok(),
        Some(500)
    );
    // Goal written while limp: nothing moves.
    bus.write_u32(1, addr::GOAL_POSITION, 4000)
        .unwrap_or_else(|e| panic!("{e}"));
    server.advance(Duration::from_secs(2));
    assert_eq!(
        bus.read_u32(1, addr::PRESENT_POSITION).map(|r| r.data).ok(),
        Some(500)
    );
    // Torque on holds where the hand left it, and resists the hand.
    bus.write_u8(1, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        bus.read_u32(1, addr::GOAL_POSITION).map(|r| r.data).ok(),
        Some(500)
    );
    assert_eq!(
        server.chain().servo_mut(1).map(|s| s.turn_by_hand(900)),
        Some(false)
    );
}

#[test]
fn hardware_faults_raise_the_alert_and_reboot_clears_them() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    for (id, fault, bit) in [
        (1, Fault::Overload, hardware_error::OVERLOAD),
        (2, Fault::Overheating, hardware_error::OVERHEATING),
    ] {
        bus.write_u8(id, addr::TORQUE_ENABLE, 1)
            .unwrap_or_else(|e| panic!("{e}"));
        if let Some(s) = server.chain().servo_mut(id) {
            s.inject(fault);
        }
        let r = bus
            .read_u8(id, addr::HARDWARE_ERROR_STATUS)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(r.alert, "{fault:?}: no alert");
        assert_eq!(r.data, bit);
        // Shutdown (52 by default) lists both: torque went off and stays off.
        assert_eq!(
            bus.read_u8(id, addr::TORQUE_ENABLE).map(|r| r.data).ok(),
            Some(0)
        );
        let refused = bus.write_u8(id, addr::TORQUE_ENABLE, 1).err();
        assert_eq!(refused.as_ref().and_then(motor_error), Some(0x01));
        bus.reboot(id).unwrap_or_else(|e| panic!("{e}"));
        let r = bus
            .read_u8(id, addr::HARDWARE_ERROR_STATUS)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(!r.alert);
        assert_eq!(r.data, 0);
    }
    assert_eq!(
        bus.read_u8(2, addr::PRESENT_TEMPERATURE)
            .map(|r| r.data)
            .ok(),
        Some(30)
    );
}

#[test]
fn input_voltage_fault_follows_the_shutdown_setting() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    bus.write_u8(1, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(s) = server.chain().servo_mut(1) {
        s.inject(Fault::InputVoltage);
    }
    let r = bus
        .read_u16(1, addr::PRESENT_INPUT_VOLTAGE)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(r.alert);
    assert!(r.data > 160, "{}", r.data);
    // Not in the default Shutdown (52): torque stays on, as on a real servo.
    assert_eq!(
        bus.read_u8(1, addr::TORQUE_ENABLE).map(|r| r.data).ok(),
        Some(1)
    );
    // With the input-voltage bit in Shutdown, the same fault switches torque off.
    bus.reboot(2).unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(2, addr::SHUTDOWN, 52 | hardware_error::INPUT_VOLTAGE)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(2, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(s) = server.chain().servo_mut(2) {
        s.inject(Fault::InputVoltage);
    }
    assert_eq!(
        bus.read_u8(2, addr::TORQUE_ENABLE).map(|r| r.data).ok(),
        Some(0)
    );
}

#[test]
fn reply_faults_reach_the_client_as_real_ones_do() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    with_servo(&server, 1, |s| s.reply_faults.drop = 1);
    assert!(is_timeout(
        &bus.ping(1)
            .err()
            .unwrap_or_else(|| panic!("a dropped reply arrived"))
    ));
    assert!(bus.ping(1).is_ok(), "only one reply was to be dropped");

    with_servo(&server, 2, |s| s.reply_faults.corrupt = 1);
    assert!(is_bad_checksum(
        &bus.ping(2)
            .err()
            .unwrap_or_else(|| panic!("a corrupted reply was accepted"))
    ));
    assert!(bus.ping(2).is_ok());

    // Later than the client's timeout (34 ms plus the transfer time).
    with_servo(&server, 3, |s| {
        s.reply_faults.delay = (1, Duration::from_millis(80))
    });
    let replied = server.timing().replies;
    assert!(is_timeout(
        &bus.ping(3)
            .err()
            .unwrap_or_else(|| panic!("a late reply was in time"))
    ));
    // The late reply goes out when it is due; then the bus is quiet.
    let deadline = std::time::Instant::now() + Duration::from_secs(3);
    while server.timing().replies == replied && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(
        server.timing().replies,
        replied + 1,
        "the late reply never came"
    );

    with_servo(&server, 3, |s| s.reply_faults.absent = true);
    assert!(is_timeout(
        &bus.read_u8(3, 65)
            .err()
            .unwrap_or_else(|| panic!("an absent servo answered"))
    ));
    // Absent servos do not execute writes either.
    let _ = bus.write_u8(3, 65, 1);
    assert_eq!(server.chain().servo(3).map(|s| s.peek(65)), Some(0));
}

#[test]
fn id_and_baud_changes_take_effect_as_on_real_servos() {
    let (mut bus, _server) = connect(three(), Clock::Manual);
    // The reply to the id change comes from the old id; then the new id answers.
    bus.write_u8(3, addr::ID, 30)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(3).is_err());
    assert_eq!(bus.ping(30).map(|r| r.data.model).ok(), Some(1240));
    // Baud: the reply at the old rate, then silence until the host follows.
    bus.write_u8(30, addr::BAUD_RATE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(30).is_err());
    bus.set_baud_rate(57_600).unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(30).is_ok());
    assert!(bus.ping(1).is_err(), "id 1 is still at 1 Mbps");
}

#[test]
fn a_factory_chain_is_set_up_one_servo_at_a_time() {
    let (port, server) =
        Server::pair(Chain::new(), Clock::Manual).unwrap_or_else(|e| panic!("{e}"));
    let mut bus = Bus::new(port).unwrap_or_else(|e| panic!("{e}"));
    bus.set_baud_rate(57_600).unwrap_or_else(|e| panic!("{e}"));
    for (n, model) in [XM430_W350, XL430_W250].into_iter().enumerate() {
        let id = n as u8 + 1;
        server.chain().attach(Servo::factory(model, 2048));
        // New servos all answer as id 1 at 57,600 baud.
        let found: Vec<u8> = bus
            .scan()
            .unwrap_or_else(|e| panic!("{e}"))
            .into_iter()
            .filter_map(Result::ok)
            .map(|r| r.motor_id)
            .collect();
        assert!(found.contains(&1), "{found:?}");
        bus.write_u8(1, addr::ID, id + 10)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let found: Vec<(u8, u16)> = bus
        .scan()
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .filter_map(Result::ok)
        .map(|r| (r.motor_id, r.data.model))
        .collect();
    assert_eq!(found, vec![(11, 1020), (12, 1060)]);
    // Unplugging one at run time.
    assert!(server.chain().detach(11).is_some());
    assert!(bus.ping(11).is_err());
}

#[test]
fn reg_write_and_broadcast_action_move_together() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    for id in [1, 2] {
        bus.write_u8(id, addr::TORQUE_ENABLE, 1)
            .unwrap_or_else(|e| panic!("{e}"));
        bus.reg_write_u32(id, addr::GOAL_POSITION, 2500)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    assert_eq!(
        bus.read_u8(1, addr::REGISTERED_INSTRUCTION)
            .map(|r| r.data)
            .ok(),
        Some(1)
    );
    assert_eq!(
        server.chain().servo(2).map(|s| s.goal_position()),
        Some(1000)
    );
    bus.broadcast_action().unwrap_or_else(|e| panic!("{e}"));
    bus.ping(1).unwrap_or_else(|e| panic!("{e}"));
    let goals: Vec<i64> = server
        .chain()
        .servos()
        .iter()
        .take(2)
        .map(|s| s.goal_position())
        .collect();
    assert_eq!(goals, vec![2500, 2500]);
}

#[test]
fn factory_reset_and_status_return_level() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    let reset = bus.factory_reset(
        2,
        dynamixel2::instructions::FactoryResetKind::KeepIdAndBaudRate,
    );
    reset.unwrap_or_else(|e| panic!("{e}: {:?}", server.chain().log()));
    assert_eq!(bus.ping(2).map(|r| r.motor_id).ok(), Some(2));
    // Status Return Level 1: reads answered, writes not.
    bus.write_u8(1, addr::STATUS_RETURN_LEVEL, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.read_u8(1, 65).is_ok());
    assert!(is_timeout(
        &bus.write_u8(1, 65, 1)
            .err()
            .unwrap_or_else(|| panic!("a write was answered at level 1"))
    ));
    assert_eq!(
        server.chain().servo(1).map(|s| s.peek(65)),
        Some(1),
        "the write was still carried out"
    );
}

#[test]
fn bulk_read_of_one_servo() {
    let (mut bus, _server) = connect(three(), Clock::Manual);
    let reads = [dynamixel2::instructions::BulkReadData {
        motor_id: 3,
        address: addr::PRESENT_POSITION,
        count: 4,
    }];
    let got = bus.bulk_read(&reads).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(got[0].data, 3000u32.to_le_bytes().to_vec());
}

#[test]
fn the_log_decodes_every_packet() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    let _ = bus.ping(1);
    let _ = bus.write_u8(2, 65, 1);
    let chain = server.chain();
    let lines: Vec<String> = chain.log().iter().map(|e| e.to_string()).collect();
    assert!(lines[0].ends_with("→ id 1   Ping"), "{lines:?}");
    assert!(lines[1].ends_with("→ id 2   Write @65 [01]"), "{lines:?}");
    assert!(matches!(chain.log()[0].what, Logged::Packet(_)));
}

#[test]
fn wire_timing_adds_transfer_and_return_delay() {
    let mut chain = three();
    chain.set_wire_timing(true);
    let (mut bus, server) = connect(chain, Clock::RealTime);
    // Return Delay Time 250 = 500 µs; a ping and its reply take about 0.2 ms on the wire.
    let start = Instant::now();
    for _ in 0..20 {
        bus.ping(1).unwrap_or_else(|e| panic!("{e}"));
    }
    let each = start.elapsed() / 20;
    assert!(each >= Duration::from_micros(650), "{each:?}");
    // The server counts what it wrote, and when.
    let timing = server.timing();
    assert_eq!(timing.replies, 20);
    // Each ping waits for its reply, so each is at least one read, and the
    // last read came before the last reply.
    assert!(timing.reads >= 20, "{timing:?}");
    match (timing.last_read, timing.last_reply) {
        (Some(read), Some(reply)) => assert!(read <= reply, "{timing:?}"),
        _ => panic!("{timing:?}"),
    }
}

#[test]
fn a_delayed_reply_holds_back_that_servo_only() {
    let (mut bus, server) = connect(three(), Clock::RealTime);
    with_servo(&server, 3, |s| {
        s.reply_faults.delay = (1, Duration::from_millis(400))
    });
    // Servo 3's reply is late past the client's timeout ...
    assert!(bus.ping(3).is_err());
    // ... and servo 1 answers meanwhile, at once, as on a real bus.
    let asked = Instant::now();
    assert_eq!(bus.ping(1).map(|r| r.motor_id).ok(), Some(1));
    assert!(
        asked.elapsed() < Duration::from_millis(100),
        "servo 1 waited {:?} behind servo 3's delay",
        asked.elapsed()
    );
    // The late reply still comes, when it is due.
    assert_eq!(server.timing().replies, 1, "only servo 1's so far");
    let deadline = std::time::Instant::now() + Duration::from_secs(3);
    while server.timing().replies < 2 && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(server.timing().replies, 2);
}

#[test]
fn homing_offset_and_drive_mode_change_present_position_as_the_e_manual_says() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    // Servo 1's shaft at 100: Present Position = actual + Homing Offset.
    server
        .chain()
        .servo_mut(1)
        .map(|s| s.turn_by_hand(100))
        .unwrap_or_default();
    let present = |bus: &mut Client| bus.read_u32(1, 132).map(|r| r.data as i32).ok();
    assert_eq!(present(&mut bus), Some(100));
    assert!(bus.write_u32(1, addr::HOMING_OFFSET, 1000).is_ok());
    assert_eq!(present(&mut bus), Some(1100));
    // In position control one turn wraps: the 0/4095 seam moves with it.
    assert!(bus
        .write_u32(1, addr::HOMING_OFFSET, -200i32 as u32)
        .is_ok());
    assert_eq!(present(&mut bus), Some(3996));
    // Past ±1024 the offset is ignored in position control.
    assert!(bus.write_u32(1, addr::HOMING_OFFSET, 2000).is_ok());
    assert_eq!(present(&mut bus), Some(100));
    // Extended position control counts turns instead of wrapping.
    assert!(bus.write_u8(1, addr::OPERATING_MODE, 4).is_ok());
    assert!(bus
        .write_u32(1, addr::HOMING_OFFSET, -200i32 as u32)
        .is_ok());
    assert_eq!(present(&mut bus), Some(-100));
    // Drive Mode's reverse bit: the other way round.
    assert!(bus.write_u32(1, addr::HOMING_OFFSET, 0).is_ok());
    assert!(bus.write_u8(1, addr::DRIVE_MODE, 1).is_ok());
    assert_eq!(present(&mut bus), Some(-100));
    // A goal is in Present Position's terms: torque on, goal 300, and the
    // shaft turns to actual -300.
    assert!(bus.write_u8(1, addr::TORQUE_ENABLE, 1).is_ok());
    assert!(bus.write_u32(1, addr::GOAL_POSITION, 300).is_ok());
    server.advance(Duration::from_secs(5));
    assert_eq!(present(&mut bus), Some(300));
    assert_eq!(
        server.chain().servo(1).map(|s| s.actual_position()),
        Some(-300)
    );
}

#[test]
fn a_time_based_profile_takes_the_time_profile_velocity_gives() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    // Drive Mode bit 2: Profile Velocity 1000 = the move takes 1 s, 200 ms
    // of it accelerating.
    assert!(bus.write_u8(1, addr::DRIVE_MODE, 0b100).is_ok());
    assert!(bus.write_u32(1, addr::PROFILE_VELOCITY, 1000).is_ok());
    assert!(bus.write_u32(1, addr::PROFILE_ACCELERATION, 200).is_ok());
    assert!(bus.write_u8(1, addr::TORQUE_ENABLE, 1).is_ok());
    assert!(bus.write_u32(1, addr::GOAL_POSITION, 3048).is_ok());
    let at = |bus: &mut Client| bus.read_u32(1, 132).map(|r| r.data as i64).unwrap_or(-1);
    server.advance(Duration::from_millis(500));
    // Halfway in time is halfway in distance (a symmetric trapezoid).
    assert!((at(&mut bus) - 2548).abs() <= 2, "{}", at(&mut bus));
    server.advance(Duration::from_millis(480));
    assert!(at(&mut bus) < 3048, "not yet there at 0.98 s");
    server.advance(Duration::from_millis(40));
    assert_eq!(at(&mut bus), 3048);
}

/// A doubled joint as Interbotix builds one: servo 2, and servo 3 mounted
/// mirrored (Drive Mode reverse bit), its Secondary ID 2.
fn doubled() -> Chain {
    let mut c = Chain::new();
    c.attach(Servo::new(XM430_W350, 2, BAUD, 2048));
    let mut shadow = Servo::new(XM430_W350, 3, BAUD, 2048);
    shadow.poke(addr::DRIVE_MODE, 1);
    shadow.poke(addr::SECONDARY_ID, 2);
    c.attach(shadow);
    c
}

#[test]
fn a_shadow_obeys_its_primary_without_answering_and_turns_the_other_way() {
    let (mut bus, server) = connect(doubled(), Clock::Manual);
    // One reply to the primary's id: the shadow never answers it.
    assert_eq!(bus.ping(2).map(|r| r.motor_id).ok(), Some(2));
    let found: Vec<u8> = bus
        .scan()
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .filter_map(Result::ok)
        .map(|r| r.motor_id)
        .collect();
    assert_eq!(found, [2, 3], "a broadcast ping hears each by its own id");
    // RAM writes to id 2 reach both: torque, profile, goal.
    bus.write_u8(2, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        bus.read_u8(3, addr::TORQUE_ENABLE).map(|r| r.data).ok(),
        Some(1)
    );
    bus.write_u32(2, addr::GOAL_POSITION, 2548)
        .unwrap_or_else(|e| panic!("{e}"));
    server.advance(Duration::from_secs(3));
    let present = |bus: &mut Client, id| {
        bus.read_u32(id, addr::PRESENT_POSITION)
            .map(|r| r.data)
            .ok()
    };
    assert_eq!(present(&mut bus, 2), Some(2548));
    // The shadow reads the same value, but its shaft turned the other way.
    assert_eq!(present(&mut bus, 3), Some(2548));
    {
        let chain = server.chain();
        let actual = |id| chain.servo(id).map(|s| s.actual_position());
        assert_eq!(actual(2), Some(2548));
        assert_eq!(actual(3), Some(4096 - 2548), "mirrored");
    }
    // A Sync Write block for id 2 moves both too.
    bus.sync_write_u32(
        addr::GOAL_POSITION,
        [dynamixel2::instructions::SyncWriteData {
            motor_id: 2,
            data: 1800u32,
        }],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // A round trip, so the Sync Write (no reply) has arrived before time passes.
    assert_eq!(present(&mut bus, 2), Some(2548));
    server.advance(Duration::from_secs(3));
    assert_eq!(present(&mut bus, 2), Some(1800));
    assert_eq!(present(&mut bus, 3), Some(1800));
    // The EEPROM cannot be changed through a Secondary ID.
    bus.write_u8(2, addr::TORQUE_ENABLE, 0)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u32(2, addr::MAX_POSITION_LIMIT, 3000)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        bus.read_u32(2, addr::MAX_POSITION_LIMIT)
            .map(|r| r.data)
            .ok(),
        Some(3000)
    );
    assert_eq!(
        bus.read_u32(3, addr::MAX_POSITION_LIMIT)
            .map(|r| r.data)
            .ok(),
        Some(4095)
    );
    // A Sync Read of both gets two replies, each by its own id.
    let ids: Vec<u8> = bus
        .sync_read_u32(&[2, 3], addr::PRESENT_POSITION)
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .map(|r| r.motor_id)
        .collect();
    assert_eq!(ids, [2, 3]);
    // Secondary ID 253 and above switches the feature off.
    bus.write_u8(3, addr::SECONDARY_ID, 253)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(2, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        bus.read_u8(3, addr::TORQUE_ENABLE).map(|r| r.data).ok(),
        Some(0)
    );
}

#[test]
fn current_based_position_presses_on_an_object_at_its_goal_current() {
    let (mut bus, server) = connect(three(), Clock::Manual);
    bus.write_u8(1, addr::OPERATING_MODE, 5)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u16(1, addr::GOAL_CURRENT, 200)
        .unwrap_or_else(|e| panic!("{e}"));
    bus.write_u8(1, addr::TORQUE_ENABLE, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    with_servo(&server, 1, |s| s.obstruct(2300));
    bus.write_u32(1, addr::GOAL_POSITION, 2600)
        .unwrap_or_else(|e| panic!("{e}"));
    server.advance(Duration::from_secs(2));
    let read = |bus: &mut Client| {
        (
            bus.read_u32(1, addr::PRESENT_POSITION).map(|r| r.data).ok(),
            bus.read_u16(1, addr::PRESENT_CURRENT)
                .map(|r| r.data as i16)
                .ok(),
            bus.read_u8(1, addr::MOVING).map(|r| r.data).ok(),
        )
    };
    // Stopped at the object, pressing with the Goal Current, not moving.
    assert_eq!(read(&mut bus), (Some(2300), Some(200), Some(0)));
    // Away from it: free, no current.
    bus.write_u32(1, addr::GOAL_POSITION, 2100)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(1).is_ok());
    server.advance(Duration::from_secs(2));
    assert_eq!(read(&mut bus), (Some(2100), Some(0), Some(0)));
    // Into it again, then the way cleared: the goal is reached.
    bus.write_u32(1, addr::GOAL_POSITION, 2600)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(bus.ping(1).is_ok());
    server.advance(Duration::from_secs(2));
    assert_eq!(read(&mut bus).0, Some(2300));
    with_servo(&server, 1, |s| s.clear_obstruction());
    server.advance(Duration::from_secs(2));
    assert_eq!(read(&mut bus), (Some(2600), Some(0), Some(0)));
}
