//! The servo layer end to end: the real dynamixel2 backend over a pty pair
//! to the simulated chain.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::SolverKind;
use armctl::servo::{Arm, ArmError, ArmOptions, Dynamixel2Bus, ErrorKind, WaitOutcome};
use armctl_sim::protocol::Instruction;
use armctl_sim::serve::{Clock, Server};
use armctl_sim::{Chain, Fault, Servo};
use glam::DVec3;
use proptest::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

const BAUD: u32 = 1_000_000;

/// The configured chain at home; fast profiles keep the tests short.
fn chain_for(cfg: &ArmConfig) -> Chain {
    armctl::connection::simulated::simulated_chain(cfg, BAUD)
}

fn fast() -> ArmOptions {
    ArmOptions {
        retries: 2,
        profile_velocity: 2000,
        profile_acceleration: 2000,
        stop_deceleration: ArmOptions::stop_deceleration_for(&armctl::servo::X_SERIES, 2000, 0.1),
    }
}

fn connect_with(
    cfg: &ArmConfig,
    chain: Chain,
    clock: Clock,
    options: ArmOptions,
) -> (Result<Arm<Dynamixel2Bus>, ArmError>, Server) {
    let (port, server) = Server::pair(chain, clock).unwrap_or_else(|e| panic!("{e}"));
    let bus = Dynamixel2Bus::from_port(port, BAUD).unwrap_or_else(|e| panic!("{e}"));
    (Arm::connect(bus, cfg.arm_servos(), options), server)
}

fn connect(
    cfg: &ArmConfig,
    chain: Chain,
    clock: Clock,
) -> (Result<Arm<Dynamixel2Bus>, ArmError>, Server) {
    connect_with(cfg, chain, clock, fast())
}

/// Servo `dropped` drops its next reply; servo `garbled` corrupts its
/// next `corrupt` replies.
fn drop_one_and_corrupt(server: &Server, dropped: u8, garbled: u8, corrupt: u32) {
    let mut chain = server.chain();
    chain
        .servo_mut(dropped)
        .map(|s| s.reply_faults.drop = 1)
        .unwrap_or_default();
    chain
        .servo_mut(garbled)
        .map(|s| s.reply_faults.corrupt = corrupt)
        .unwrap_or_default();
}

/// The default arm connected to its simulated chain, failing the test if
/// it cannot connect.
fn connected(cfg: &ArmConfig, clock: Clock) -> (Arm<Dynamixel2Bus>, Server) {
    let (arm, server) = connect(cfg, chain_for(cfg), clock);
    (arm.unwrap_or_else(|e| panic!("{e}")), server)
}

/// The default arm with these servos (ids 1–4, XM430-W350) in these
/// operating modes.
fn arm_with_modes(modes: &[(u8, &str)]) -> ArmConfig {
    let mut text =
        std::fs::read_to_string(common::repo_path("config/arm.toml")).unwrap_or_default();
    for (id, mode) in modes {
        let plain = format!("servo = {{ id = {id}, model = \"XM430-W350\", direction = ");
        let at = text
            .find(&plain)
            .unwrap_or_else(|| panic!("no XM430-W350 servo {id}"));
        let end = at + text[at..].find('}').unwrap_or(0);
        text.insert_str(end, &format!(", mode = \"{mode}\" "));
    }
    ArmConfig::from_toml(&text, &common::repo_path("config/arm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn reach_arrives_at_the_goal_ticks_within_tolerance() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::RealTime);
    // Sync writes are not answered: a read round trip makes sure each was handled.
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    // Connect wrote the joint limits into every servo.
    for s in arm.servos() {
        let sim = server.chain();
        let servo = sim
            .servo(s.spec.id)
            .unwrap_or_else(|| panic!("servo {}", s.spec.id));
        assert_eq!(
            (servo.peek(52), servo.peek(48)),
            s.limits_ticks,
            "{}",
            s.dof_name
        );
    }
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let start = arm
        .read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let target = DVec3::new(0.25, 0.1, 0.2);
    let sol = common::reach(
        SolverKind::Improved.build().as_mut(),
        &chain,
        target,
        &start,
    );
    assert!(sol.reached);
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    arm.command(&sol.angles).unwrap_or_else(|e| panic!("{e}"));
    let outcome = arm
        .wait(Duration::from_secs(5), &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(outcome, WaitOutcome::Arrived);
    // Every servo stands at its goal tick.
    for (s, g) in arm.last_command().iter() {
        assert_eq!(
            server
                .chain()
                .servo(s.spec.id)
                .map(|x| x.present_position()),
            Some(g.ticks),
            "{}",
            s.dof_name
        );
    }
    // The error measured from what the servos report: only the rounding to
    // whole ticks (4096 a turn) separates it from the solution.
    let measured = arm
        .read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let e = cfg.skeleton.forward(&measured).tip(cfg.ik.effector);
    let err_mm = (e - target).length() * 1e3;
    assert!(err_mm < 1.5, "measured error {err_mm} mm");
    // Two goal Sync Writes: the safe start (every goal := where the servo
    // stands, before torque goes on) and the reach itself.
    let writes = common::goal_writes(&server, &armctl::servo::X_SERIES);
    assert_eq!(writes.len(), 2, "safe start, then one Sync Write per reach");
    let at_start: Vec<(u8, i64)> = arm
        .servos()
        .iter()
        .map(|s| (s.spec.id, s.spec.ticks_for(start.get(s.dof))))
        .collect();
    assert_eq!(
        writes[0], at_start,
        "the safe start holds each servo where it was"
    );
}

/// Servo 1, its goal 2048 (home), turned by hand to 2300 while limp.
fn turn_servo_1_by_hand_to_2300(server: &Server) {
    let turned = server.chain().servo_mut(1).map(|s| {
        s.poke(116, 2048);
        s.turn_by_hand(2300)
    });
    assert_eq!(turned, Some(true));
}

#[test]
fn a_servo_turned_by_hand_while_limp_does_not_snap_back_at_torque_on() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    turn_servo_1_by_hand_to_2300(&server);
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let writes = common::goal_writes(&server, &armctl::servo::X_SERIES);
    let first = writes.first().cloned().unwrap_or_default();
    assert!(
        first.contains(&(1, 2300)),
        "goal := present before torque on: {first:?}"
    );
    // The goal write came before the torque write.
    let order: Vec<u16> = server
        .chain()
        .packets()
        .iter()
        .filter_map(|p| match &p.instruction {
            Instruction::SyncWrite { address, .. } => Some(*address),
            _ => None,
        })
        .collect();
    let goal_at = order.iter().rposition(|&a| a == 116);
    let torque_at = order.iter().rposition(|&a| a == 64);
    assert!(goal_at < torque_at, "{order:?}");
    server.advance(Duration::from_millis(500));
    assert_eq!(
        server.chain().servo(1).map(|s| s.present_position()),
        Some(2300)
    );
}

#[test]
fn a_missing_servo_is_named_at_connect() {
    let cfg = common::arm();
    let mut chain = chain_for(&cfg);
    chain.detach(5);
    let (arm, _server) = connect(&cfg, chain, Clock::Manual);
    let err = arm.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        err.starts_with("servo 5 (forearm_twist, joint elbow) does not answer"),
        "{err}"
    );
}

#[test]
fn a_model_mismatch_is_named_at_connect() {
    let cfg = common::arm();
    let mut chain = chain_for(&cfg);
    chain.detach(6);
    chain.attach(Servo::new(armctl_sim::table::XL430_W250, 6, BAUD, 2048));
    let (arm, _server) = connect(&cfg, chain, Clock::Manual);
    let err = arm.err().map(|e| e.to_string()).unwrap_or_default();
    assert_eq!(
        err,
        "servo 6 (wrist_flex) is an XL430-W250 (model 1060) where the config says XC330-M288 (model 1240)"
    );
}

#[test]
fn dropped_and_corrupted_replies_are_retried() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    // Plain Sync Read: every servo answers each attempt on its own.
    assert!(!arm.use_fast_sync_read(false));
    drop_one_and_corrupt(&server, 3, 4, 2);
    let pose = arm
        .read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(pose, cfg.skeleton.home_angles());
    // More failures than retries: an error naming the servo and the operation.
    server
        .chain()
        .servo_mut(2)
        .map(|s| s.reply_faults.drop = 3)
        .unwrap_or_default();
    let err = arm.read_angles(&cfg.skeleton.home_angles()).err();
    match &err {
        Some(ArmError::Bus {
            op,
            id: Some(2),
            kind: ErrorKind::Timeout,
            attempts: 3,
            ..
        }) => {
            assert_eq!(op, "sync read of Present Position");
        }
        other => panic!("{other:?}"),
    }
    let text = err.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        text.starts_with(
            "sync read of Present Position of servo 2 (shoulder_pitch) failed after 3 attempt(s)"
        ),
        "{text}"
    );
}

#[test]
fn a_hardware_error_stops_motion_and_reboot_clears_it() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::RealTime);
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = cfg.skeleton.home_angles();
    let elbow = cfg
        .skeleton
        .find_dof("elbow_flex")
        .unwrap_or_else(|| panic!("elbow"));
    pose.set(elbow, 0.5);
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    server
        .chain()
        .servo_mut(4)
        .map(|s| s.inject(Fault::Overload))
        .unwrap_or_default();
    let err = arm
        .wait(Duration::from_secs(2), &AtomicBool::new(false))
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("servo 4 (elbow_flex): overload"), "{err}");
    assert!(matches!(arm.command(&pose), Err(ArmError::Hardware(_))));
    arm.reboot(Some(&[4])).unwrap_or_else(|e| panic!("{e}"));
    assert!(arm.faults().is_empty());
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_stop_decelerates_to_rest_and_never_turns_back() {
    let cfg = common::arm();
    // The default profile (66, 17: 90 °/s, 360 °/s²) and stop (43: to rest
    // from 90 °/s in 100 ms).
    let options = cfg.arm_options();
    let (arm, server) = connect_with(&cfg, chain_for(&cfg), Clock::RealTime, options.clone());
    let mut arm = arm.unwrap_or_else(|e| panic!("{e}"));
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = cfg.skeleton.home_angles();
    let yaw = cfg
        .skeleton
        .find_dof("shoulder_yaw")
        .unwrap_or_else(|| panic!("yaw"));
    pose.set(yaw, -2.0);
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    // Up to cruising speed (90 °/s, 66 units, is 0.25 s away at 360 °/s²).
    common::wait_until(
        "servo 1 at its profile velocity",
        Duration::from_secs(3),
        || {
            let velocity = server
                .chain()
                .servo_mut(1)
                .and_then(|s| s.read(128, 4).ok());
            velocity.is_some_and(|v| i32::from_le_bytes([v[0], v[1], v[2], v[3]]).abs() >= 65)
        },
    );
    let at_stop = server
        .chain()
        .servo(1)
        .map(|s| s.present_position())
        .unwrap_or_else(|| panic!("servo 1"));
    let stop = AtomicBool::new(true);
    assert_eq!(
        arm.wait(Duration::from_secs(1), &stop).ok(),
        Some(WaitOutcome::Interrupted)
    );
    let halt = arm
        .last_stop()
        .cloned()
        .unwrap_or_else(|| panic!("no stop"));
    assert!(halt.at_rest(), "{halt}");
    assert!(halt.moving.contains(&1), "{halt:?}");
    let rest_ms = halt.rest_after_ms.unwrap_or(f64::INFINITY);
    assert!(rest_ms < 200.0, "{halt}");
    assert!(
        halt.to_string().contains("decelerated to rest in"),
        "{halt}"
    );
    // Sync writes are not answered: a read round trip makes sure each was handled.
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let c = server.chain();
    let s = c.servo(1).unwrap_or_else(|| panic!("servo 1"));
    assert!(!s.moving(), "still moving after the stop");
    // At rest a little further on (v²/2a ≈ 51 ticks), held there, and
    // the profile put back.
    let travelled = at_stop - s.present_position();
    assert!(
        (1..=120).contains(&travelled),
        "{at_stop} -> {}",
        s.present_position()
    );
    assert!((s.goal_position() - s.present_position()).abs() <= 1);
    assert_eq!(s.peek(108), i64::from(options.profile_acceleration));
    assert_eq!(s.peek(112), i64::from(options.profile_velocity));
}

#[test]
fn stop_never_sends_a_goal_outside_the_limits() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    let yaw = arm.servos()[0].clone();
    let hi = yaw.limits_ticks.1;
    // Limp, and pushed by hand past its upper limit.
    let past = (hi + 200).min(4095);
    assert!(past > hi, "shoulder_yaw has no room past its limit");
    let turned = server
        .chain()
        .servo_mut(yaw.spec.id)
        .map(|s| s.turn_by_hand(past));
    assert_eq!(turned, Some(true));
    arm.stop().unwrap_or_else(|e| panic!("{e}"));
    // Sync writes are not answered: a read round trip makes sure it was handled.
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let writes = common::goal_writes(&server, &armctl::servo::X_SERIES);
    let last = writes
        .last()
        .unwrap_or_else(|| panic!("stop wrote no goal"));
    let sent = last
        .iter()
        .find(|(id, _)| *id == yaw.spec.id)
        .map(|(_, t)| *t);
    assert_eq!(sent, Some(hi));
    for (s, (id, ticks)) in arm.servos().iter().zip(last) {
        assert_eq!(s.spec.id, *id);
        let (lo_s, hi_s) = s.limits_ticks;
        assert!((lo_s..=hi_s).contains(ticks), "{id}: {ticks}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Whatever the target, reachable or not, every Goal Position the
    /// simulator receives lies within the configured limits.
    #[test]
    fn every_goal_sent_lies_within_the_limits(xyz in proptest::array::uniform3(-1.5..1.5f64), seed in any::<u64>()) {
        let cfg = common::arm();
        let (arm, server) = connect(&cfg, chain_for(&cfg), Clock::Manual);
        let mut arm = arm.map_err(|e| TestCaseError::fail(e.to_string()))?;
        common::command_near_and_far(&cfg, &mut arm, xyz, seed).map_err(TestCaseError::fail)?;
        // Ping once so that the last Sync Write has surely been handled.
        arm.bus_mut();
        let _ = arm.read_angles(&cfg.skeleton.home_angles());
        let writes = common::goal_writes(&server, &armctl::servo::X_SERIES);
        prop_assert_eq!(writes.len(), 2);
        for w in writes {
            for (id, ticks) in w {
                let s = arm.servos().iter().find(|s| s.spec.id == id).ok_or_else(|| TestCaseError::fail("unknown id"))?;
                let t = ticks;
                prop_assert!(s.limits_ticks.0 <= t && t <= s.limits_ticks.1, "servo {} got {} outside {:?}", id, t, s.limits_ticks);
                let angle = s.spec.angle_of(t);
                prop_assert!(s.joint_limits.contains(angle), "servo {} angle {} outside the joint limits", id, angle);
            }
        }
    }
}

#[test]
fn a_negative_present_position_reads_as_negative() {
    // Extended position mode turns past 0: Present Position is a signed
    // 32-bit value.
    let cfg = arm_with_modes(&[(1, "extended-position")]);
    let mut chain = chain_for(&cfg);
    if let Some(s) = chain.servo_mut(1) {
        *s = Servo::new(armctl_sim::table::XM430_W350, 1, BAUD, -300);
        s.poke(11, 4);
    }
    let (arm, _server) = connect(&cfg, chain, Clock::Manual);
    let mut arm = arm.unwrap_or_else(|e| panic!("{e}"));
    let ticks = arm.present_ticks().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ticks[0], -300);
    let status = arm.status().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(status[0].position_ticks, -300);
    let pose = arm
        .read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let expected = armctl::servo::X_SERIES.angle_of(-300, armctl::servo::Direction::Normal, 0);
    assert!((pose.get(arm.servos()[0].dof) - expected).abs() < 1e-12);
}

#[test]
fn fast_sync_read_is_used_and_retried_like_sync_read() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    assert!(arm.uses_fast_sync_read(), "firmware 46..49 answers 0x8A");
    let home = cfg.skeleton.home_angles();
    arm.read_angles(&home).unwrap_or_else(|e| panic!("{e}"));
    let fast_reads = || {
        server
            .chain()
            .packets()
            .iter()
            .filter(|p| matches!(p.instruction, Instruction::FastSyncRead { .. }))
            .count()
    };
    let before = fast_reads();
    // In one packet a dropped reply cuts the rest off: servo 4's garbled
    // reply comes only on the next attempt.
    drop_one_and_corrupt(&server, 3, 4, 1);
    assert_eq!(arm.read_angles(&home).ok(), Some(home.clone()));
    assert_eq!(fast_reads() - before, 3, "two retries");
    // A servo that stays silent is named, as with Sync Read.
    server
        .chain()
        .servo_mut(6)
        .map(|s| s.reply_faults.absent = true)
        .unwrap_or_default();
    match arm.read_angles(&home).err() {
        Some(ArmError::Bus {
            id: Some(6),
            kind: ErrorKind::Timeout,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn operating_modes_are_written_at_connect_and_extended_mode_keeps_no_limits() {
    let cfg = arm_with_modes(&[(1, "extended-position"), (4, "current-position")]);
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    // Sync writes are not answered: a read round trip makes sure each was handled.
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let c = server.chain();
    let mode = |id: u8| c.servo(id).map(|s| s.peek(11));
    assert_eq!((mode(1), mode(2), mode(4)), (Some(4), Some(3), Some(5)));
    // Extended position mode ignores Min/Max Position Limit: left as they were.
    assert_eq!(
        c.servo(1).map(|s| (s.peek(52), s.peek(48))),
        Some((0, 4095))
    );
    assert_eq!(
        c.servo(4).map(|s| (s.peek(52), s.peek(48))),
        Some(arm.servos()[3].limits_ticks)
    );
}

#[test]
fn connect_takes_five_transfers_for_seven_servos() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    // A round trip, so connect's last (unanswered) Sync Write is logged.
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let first: Vec<String> = server
        .chain()
        .packets()
        .iter()
        .map(|p| p.instruction.to_string())
        .collect();
    // Model Number … Homing Offset, health, the limits, the factory limits written,
    // the profile; then the round trip.
    assert_eq!(first.len(), 6, "{first:#?}");
    // Again, with the limits in place: one transfer fewer.
    let bus = arm.into_bus();
    let _ = server.chain().take_log();
    let mut arm = Arm::connect(bus, cfg.arm_servos(), fast()).unwrap_or_else(|e| panic!("{e}"));
    arm.read_angles(&cfg.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(server.chain().packets().len(), 5);
}

#[test]
fn torque_on_here_holds_where_the_arm_stands_and_gives_that_pose_in_one_read() {
    let cfg = common::arm();
    let (mut arm, server) = connected(&cfg, Clock::Manual);
    turn_servo_1_by_hand_to_2300(&server);
    let _ = server.chain().take_log();
    let home = cfg.skeleton.home_angles();
    let pose = arm.torque_on_here(&home).unwrap_or_else(|e| panic!("{e}"));
    // The pose is the present one: servo 1 where the hand left it.
    let shoulder = &arm.servos()[0];
    assert!((pose.get(shoulder.dof) - shoulder.spec.angle_of(2300)).abs() < 1e-12);
    for s in &arm.servos()[1..] {
        assert!(
            (pose.get(s.dof) - home.get(s.dof)).abs() < 2e-3,
            "{}",
            s.dof_name
        );
    }
    // Held there (goal := present), then torque on; one read of Present
    // Position (132) for both.
    assert!(common::goal_writes(&server, &armctl::servo::X_SERIES)
        .first()
        .is_some_and(|w| w.contains(&(1, 2300))));
    let present_reads = server
        .chain()
        .packets()
        .iter()
        .filter(|p| {
            matches!(
                p.instruction,
                Instruction::FastSyncRead { address: 132, .. }
                    | Instruction::SyncRead { address: 132, .. }
            )
        })
        .count();
    assert_eq!(present_reads, 1);
    assert!(arm.check_health().is_ok());
}
