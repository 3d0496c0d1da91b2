//! The servo layer against the scripted fake bus: exactly which calls it
//! makes, and what it does with failures.

mod common;

use armctl::servo::{Answer, Arm, ArmError, ArmOptions, Call, ErrorKind, FakeBus, PingInfo};
use armctl::skeleton::{DofId, JointAngles};

const XM430: PingInfo = PingInfo {
    model: 1020,
    firmware: 48,
};

fn options() -> ArmOptions {
    ArmOptions {
        retries: 2,
        profile_velocity: 66,
        profile_acceleration: 17,
        ..ArmOptions::for_table(&armctl::servo::X_SERIES)
    }
}

/// The limits of ±170° on a servo with no offset: ticks 114..=3982.
fn limits_bytes() -> Vec<u8> {
    let mut v = 3982u32.to_le_bytes().to_vec();
    v.extend(114u32.to_le_bytes());
    v
}

/// Drive Mode (10) through Homing Offset (20..=23) of a servo in `mode`,
/// as connect reads them back: Drive Mode 0, no Homing Offset.
fn settings(mode: u8) -> Vec<u8> {
    let mut b = vec![0, mode, 255, 2];
    b.extend([0; 6]);
    b.extend(0i32.to_le_bytes());
    b
}

/// Model Number (0) through Homing Offset (20..=23), as connect reads
/// them first: the model and firmware of `info`, then [`settings`] of a
/// servo in `mode`.
fn identity(info: PingInfo, mode: u8) -> Vec<u8> {
    let mut b = info.model.to_le_bytes().to_vec();
    b.extend([0; 4]);
    b.push(info.firmware);
    b.extend([0; 3]);
    b.extend(settings(mode));
    b
}

/// Torque Enable (64) through Hardware Error Status (70).
fn health(torque: u8, error: u8) -> Vec<u8> {
    vec![torque, 0, 0, 0, 0, 0, error]
}

/// A connect's first calls: the two servos found (one Sync Read of Model
/// Number … Homing Offset), their health read with torque off and these
/// Hardware Error Status values.
fn found(bus: FakeBus, errors: [u8; 2]) -> FakeBus {
    bus.expect(
        Call::SyncRead(vec![1, 2], 0, 24),
        Answer::SyncData(vec![identity(XM430, 3), identity(XM430, 3)]),
    )
    .expect(
        Call::FastSyncRead(vec![1, 2], 64, 7),
        Answer::SyncData(vec![health(0, errors[0]), health(0, errors[1])]),
    )
}

/// The motion profile's Sync Write, connect's last call.
fn profile_write() -> Call {
    let mut profile = 17u32.to_le_bytes().to_vec();
    profile.extend(66u32.to_le_bytes());
    Call::SyncWrite(108, 8, vec![(1, profile.clone()), (2, profile)])
}

/// The calls of a clean connect whose servos already hold the right limits.
fn connect_script(bus: FakeBus) -> FakeBus {
    connect_script_with_errors(bus, [0, 0])
}

/// The same, with these Hardware Error Status values: four transfers.
fn connect_script_with_errors(bus: FakeBus, errors: [u8; 2]) -> FakeBus {
    found(bus, errors)
        .expect(
            Call::FastSyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![limits_bytes(), limits_bytes()]),
        )
        .expect(profile_write(), Answer::Done)
}

#[test]
fn connect_finds_checks_faults_limits_and_sets_the_profile_in_four_transfers() {
    let cfg = common::two_servos();
    let arm = Arm::connect(
        connect_script(FakeBus::new(1_000_000)),
        cfg.arm_servos(),
        options(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
    assert_eq!(arm.servos()[0].limits_ticks, (114, 3982));
}

#[test]
fn limits_are_written_when_they_differ_and_torque_is_off() {
    let cfg = common::two_servos();
    let wrong = vec![0xFF, 0x0F, 0, 0, 0, 0, 0, 0]; // factory 4095 / 0
                                                    // Torque off on both: both written, in one Sync Write.
    let bus = found(FakeBus::new(1_000_000), [0, 0])
        .expect(
            Call::FastSyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![wrong.clone(), wrong.clone()]),
        )
        .expect(
            Call::SyncWrite(48, 8, vec![(1, limits_bytes()), (2, limits_bytes())]),
            Answer::Done,
        )
        .expect(profile_write(), Answer::Done);
    let arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
    // Torque on on servo 2: refused with the fix, nothing written.
    let bus = FakeBus::new(1_000_000)
        .expect(
            Call::SyncRead(vec![1, 2], 0, 24),
            Answer::SyncData(vec![identity(XM430, 3), identity(XM430, 3)]),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 64, 7),
            Answer::SyncData(vec![health(0, 0), health(1, 0)]),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![limits_bytes(), wrong.clone()]),
        );
    let err = Arm::connect(bus, cfg.arm_servos(), options()).err();
    match err {
        Some(ArmError::LimitsNeedTorqueOff {
            id: 2,
            found: (0, 4095),
            wanted: (114, 3982),
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_servo_is_named_with_its_joint_after_the_retries() {
    let cfg = common::two_servos();
    let identify = || Call::SyncRead(vec![1, 2], 0, 24);
    let silent = || Answer::FailFrom(2, ErrorKind::Timeout);
    let bus = FakeBus::new(1_000_000)
        .expect(identify(), silent())
        .expect(identify(), silent())
        .expect(identify(), silent());
    let err = Arm::connect(bus, cfg.arm_servos(), options())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        err.starts_with("servo 2 (b, joint elbow) does not answer"),
        "{err}"
    );
}

#[test]
fn a_transient_failure_is_retried_and_then_succeeds() {
    let cfg = common::two_servos();
    let bus = FakeBus::new(1_000_000)
        .expect(
            Call::SyncRead(vec![1, 2], 0, 24),
            Answer::Fail(ErrorKind::Corrupted),
        )
        .expect(
            Call::SyncRead(vec![1, 2], 0, 24),
            Answer::SyncData(vec![identity(XM430, 3), identity(XM430, 3)]),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 64, 7),
            Answer::Fail(ErrorKind::Timeout),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 64, 7),
            Answer::SyncData(vec![health(0, 0), health(0, 0)]),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![limits_bytes(), limits_bytes()]),
        )
        .expect(
            Call::SyncWrite(
                108,
                8,
                vec![
                    (1, [17, 0, 0, 0, 66, 0, 0, 0].to_vec()),
                    (2, [17, 0, 0, 0, 66, 0, 0, 0].to_vec()),
                ],
            ),
            Answer::Done,
        );
    let arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
    // Each retry first lets late replies to the failed attempt drain.
    assert_eq!(arm.bus().settles(), 2);
}

#[test]
fn a_motor_error_is_not_retried() {
    let cfg = common::two_servos();
    let bus = FakeBus::new(1_000_000).expect(
        Call::SyncRead(vec![1, 2], 0, 24),
        Answer::Fail(ErrorKind::Motor(7)),
    );
    let err = Arm::connect(bus, cfg.arm_servos(), options()).err();
    assert!(
        matches!(
            err,
            Some(ArmError::Bus {
                kind: ErrorKind::Motor(7),
                attempts: 1,
                ..
            })
        ),
        "{err:?}"
    );
}

#[test]
fn a_model_mismatch_stops_the_connect() {
    let cfg = common::two_servos();
    let other = PingInfo {
        model: 1060,
        firmware: 46,
    };
    let bus = FakeBus::new(1_000_000).expect(
        Call::SyncRead(vec![1, 2], 0, 24),
        Answer::SyncData(vec![identity(other, 3), identity(XM430, 3)]),
    );
    let err = Arm::connect(bus, cfg.arm_servos(), options())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert_eq!(
        err,
        "servo 1 (a) is an XL430-W250 (model 1060) where the config says XM430-W350 (model 1020)"
    );
}

#[test]
fn a_command_is_one_sync_write_of_clamped_goals() {
    let cfg = common::two_servos();
    let bus = connect_script(FakeBus::new(1_000_000));
    let mut arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = JointAngles::from_angles(vec![0.0, 0.0]);
    pose.set(DofId(0), 3.0); // beyond +170°: clamped to 3982
    pose.set(DofId(1), -0.5);
    let expected_b = (2048.0 - 0.5 / std::f64::consts::TAU * 4096.0).round() as u32;
    *arm.bus_mut() = arm.bus().clone().expect(
        Call::SyncWrite(
            116,
            4,
            vec![
                (1, 3982u32.to_le_bytes().to_vec()),
                (2, expected_b.to_le_bytes().to_vec()),
            ],
        ),
        Answer::Done,
    );
    let report = arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.goals()[0].clamped);
    assert!(!report.goals()[1].clamped);
    assert_eq!(arm.bus().done(), Ok(()));
    let goal_writes = arm
        .bus()
        .calls()
        .iter()
        .filter(|c| matches!(c, Call::SyncWrite(116, ..)))
        .count();
    assert_eq!(goal_writes, 1);
}

#[test]
fn a_nan_goal_is_never_sent() {
    let cfg = common::two_servos();
    let mut arm = Arm::connect(
        connect_script(FakeBus::new(1_000_000)),
        cfg.arm_servos(),
        options(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let err = arm
        .command(&JointAngles::from_angles(vec![f64::NAN, 0.0]))
        .err();
    assert!(matches!(err, Some(ArmError::BadGoal { .. })), "{err:?}");
    assert!(!arm
        .bus()
        .calls()
        .iter()
        .any(|c| matches!(c, Call::SyncWrite(116, ..))));
}

#[test]
fn hardware_errors_refuse_motion_until_a_reboot() {
    let cfg = common::two_servos();
    let bus = connect_script_with_errors(FakeBus::new(1_000_000), [0, 0x20]);
    let mut arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    let err = arm
        .command(&JointAngles::from_angles(vec![0.0, 0.0]))
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert_eq!(
        err,
        "hardware error on servo 2 (b): overload (0x20); nothing moves until it is cleared"
    );
    *arm.bus_mut() = arm
        .bus()
        .clone()
        .expect(Call::Reboot(2), Answer::Done)
        .expect(
            Call::FastSyncRead(vec![1, 2], 64, 7),
            Answer::SyncData(vec![health(0, 0), health(0, 0)]),
        )
        .expect(
            Call::SyncWrite(
                116,
                4,
                vec![
                    (1, 2048u32.to_le_bytes().to_vec()),
                    (2, 2048u32.to_le_bytes().to_vec()),
                ],
            ),
            Answer::Done,
        );
    arm.reboot(Some(&[2])).unwrap_or_else(|e| panic!("{e}"));
    arm.command(&JointAngles::from_angles(vec![0.0, 0.0]))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
}

#[test]
fn servos_on_firmware_before_45_are_read_with_plain_sync_read() {
    // Fast Sync Read came with X-series firmware 45: one older servo on the
    // line and every multi-servo read is a Sync Read.
    let old = PingInfo {
        model: 1020,
        firmware: 44,
    };
    let bus = FakeBus::new(1_000_000)
        .expect(
            Call::SyncRead(vec![1, 2], 0, 24),
            Answer::SyncData(vec![identity(XM430, 3), identity(old, 3)]),
        )
        .expect(
            Call::SyncRead(vec![1, 2], 64, 7),
            Answer::SyncData(vec![health(0, 0), health(0, 0)]),
        )
        .expect(
            Call::SyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![limits_bytes(), limits_bytes()]),
        )
        .expect(profile_write(), Answer::Done);
    let cfg = common::two_servos();
    let arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    assert!(!arm.uses_fast_sync_read());
    assert!(!arm.supports_fast_sync_read());
    assert_eq!(arm.bus().done(), Ok(()));
}

#[test]
fn an_operating_mode_that_differs_is_written_with_torque_off_and_checked() {
    let text = common::TWO_SERVOS.replace(
        "servo = { id = 2, model = \"XM430-W350\" }",
        "servo = { id = 2, model = \"XM430-W350\", mode = \"current-position\" }",
    );
    let cfg = armctl::config::ArmConfig::from_toml(&text, std::path::Path::new("two.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let start = |torque: u8| {
        FakeBus::new(1_000_000)
            .expect(
                Call::SyncRead(vec![1, 2], 0, 24),
                Answer::SyncData(vec![identity(XM430, 3), identity(XM430, 3)]),
            )
            .expect(
                Call::FastSyncRead(vec![1, 2], 64, 7),
                Answer::SyncData(vec![health(0, 0), health(torque, 0)]),
            )
    };
    // Torque on: refused with the fix, nothing written.
    let bus = start(1);
    match Arm::connect(bus, cfg.arm_servos(), options()).err() {
        Some(
            e @ ArmError::SettingNeedsTorqueOff {
                id: 2,
                setting: "Operating Mode",
                found: 3,
                wanted: 5,
                ..
            },
        ) => {
            assert!(e.to_string().contains("switch torque off"), "{e}");
            assert_eq!(e.hint(), Some(armctl::servo::Hint::TorqueOff));
        }
        other => panic!("{other:?}"),
    }
    // Torque off: written (5) in a Sync Write, read back in a Sync Read.
    let bus = start(0)
        .expect(Call::SyncWrite(11, 1, vec![(2, vec![5])]), Answer::Done)
        .expect(
            Call::FastSyncRead(vec![2], 10, 14),
            Answer::SyncData(vec![settings(3)]),
        );
    match Arm::connect(bus, cfg.arm_servos(), options()).err() {
        Some(ArmError::SettingNotTaken {
            id: 2, found: 3, ..
        }) => {}
        other => panic!("a mode that did not take: {other:?}"),
    }
    // And when it takes, connect goes on to the profile.
    let bus = start(0)
        .expect(Call::SyncWrite(11, 1, vec![(2, vec![5])]), Answer::Done)
        .expect(
            Call::FastSyncRead(vec![2], 10, 14),
            Answer::SyncData(vec![settings(5)]),
        )
        .expect(
            Call::FastSyncRead(vec![1, 2], 48, 8),
            Answer::SyncData(vec![limits_bytes(), limits_bytes()]),
        )
        .expect(profile_write(), Answer::Done);
    let arm = Arm::connect(bus, cfg.arm_servos(), options()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
}

/// A table whose position limits lie apart, Min before Max, another
/// setting between them (as no X-series table has them): writing the
/// limits must not touch what lies between.
static LIMITS_APART: armctl::servo::ControlTable = armctl::servo::ControlTable {
    min_position_limit: armctl::servo::registers::Register {
        address: 40,
        ..armctl::servo::X_SERIES.min_position_limit
    },
    max_position_limit: armctl::servo::registers::Register {
        address: 48,
        ..armctl::servo::X_SERIES.max_position_limit
    },
    ..armctl::servo::X_SERIES
};

#[test]
fn limits_apart_are_written_as_two_writes_and_nothing_between() {
    let cfg = common::two_servos();
    let mut bus = FakeBus::new(1_000_000).expect(
        Call::SyncWrite(64, 1, vec![(1, vec![0]), (2, vec![0])]),
        Answer::Done,
    );
    for id in [1u8, 2] {
        // Min (40..44) and Max (48..52), each on its own: 44..48 untouched.
        bus = bus
            .expect(
                Call::Write(id, 40, 114u32.to_le_bytes().to_vec()),
                Answer::Done,
            )
            .expect(
                Call::Write(id, 48, 3982u32.to_le_bytes().to_vec()),
                Answer::Done,
            );
        // Read back in one read that covers both.
        let mut back = 114u32.to_le_bytes().to_vec();
        back.extend([0xAA; 4]);
        back.extend(3982u32.to_le_bytes());
        bus = bus.expect(Call::Read(id, 40, 12), Answer::Data(back));
    }
    let mut arm = Arm::new(bus, cfg.arm_servos(), &LIMITS_APART).with_options(options());
    let written = arm
        .write_position_limits()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
    assert!(written.iter().all(|(_, limits)| *limits == (114, 3982)));
}

/// As [`LIMITS_APART`], with an EEPROM lock at 55 (as Feetech's).
static LOCKED: armctl::servo::ControlTable = armctl::servo::ControlTable {
    eeprom_lock: Some(armctl::servo::registers::Register {
        name: "Lock",
        address: 55,
        size: 1,
        ..armctl::servo::X_SERIES.torque_enable
    }),
    ..LIMITS_APART
};

#[test]
fn an_eeprom_lock_is_opened_for_each_write_and_closed_after() {
    let cfg = common::two_servos();
    let mut bus = FakeBus::new(1_000_000).expect(
        Call::SyncWrite(64, 1, vec![(1, vec![0]), (2, vec![0])]),
        Answer::Done,
    );
    for id in [1u8, 2] {
        for (address, value) in [(40u16, 114u32), (48, 3982)] {
            bus = bus
                .expect(Call::Write(id, 55, vec![0]), Answer::Done)
                .expect(
                    Call::Write(id, address, value.to_le_bytes().to_vec()),
                    Answer::Done,
                )
                .expect(Call::Write(id, 55, vec![1]), Answer::Done);
        }
        let mut back = 114u32.to_le_bytes().to_vec();
        back.extend([0; 4]);
        back.extend(3982u32.to_le_bytes());
        bus = bus.expect(Call::Read(id, 40, 12), Answer::Data(back));
    }
    let mut arm = Arm::new(bus, cfg.arm_servos(), &LOCKED).with_options(options());
    arm.write_position_limits()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.bus().done(), Ok(()));
    // A write that fails still leaves the EEPROM locked.
    let bus = FakeBus::new(1_000_000)
        .expect(
            Call::SyncWrite(64, 1, vec![(1, vec![0]), (2, vec![0])]),
            Answer::Done,
        )
        .expect(Call::Write(1, 55, vec![0]), Answer::Done)
        .expect(
            Call::Write(1, 40, 114u32.to_le_bytes().to_vec()),
            Answer::Fail(ErrorKind::Io),
        )
        .expect(Call::Write(1, 55, vec![1]), Answer::Done);
    let mut arm = Arm::new(bus, cfg.arm_servos(), &LOCKED).with_options(options());
    assert!(arm.write_position_limits().is_err());
    assert_eq!(arm.bus().done(), Ok(()));
}
