//! Connecting a config's arm as every front end does
//! ([`armctl::connection::connect`]), and the checks the front ends share:
//! the servos named by DOF, a straight line's timing, a wait's timeout.

mod common;

use armctl::config::ArmConfig;
use armctl::connection::{connect, ConnectError, ConnectOptions, Memory, Settings, Where};
use armctl::motion::linear::{Timing, TimingError, MAX_SPEED_M_S};
use armctl::motion::{wait_timeout, MAX_WAIT_S};

fn so101() -> ArmConfig {
    ArmConfig::load(&common::repo().join("config/so101.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn simulated(baud: Option<u32>) -> ConnectOptions {
    ConnectOptions {
        at: Where::Simulated,
        baud,
        memory: Memory::Forget,
        settings: Settings::Refuse,
    }
}

#[test]
fn the_configs_arm_connects_with_its_gripper_and_a_foreign_baud_is_refused() {
    let config = so101();
    let connected = connect(&config, &simulated(None)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(connected.arm.servos().len(), 5);
    assert_eq!(connected.arm.holding().len(), 6, "the gripper is attached");
    assert_eq!((connected.baud, connected.device), (config.bus.baud, None));
    assert!(connected.simulator.is_some());
    drop(connected.arm);

    // 4 Mbaud is a Dynamixel rate, not a Feetech one: refused before the bus
    // opens, the family's rates listed.
    match connect(&config, &simulated(Some(4_000_000))) {
        Err(e @ ConnectError::Baud { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("baud 4000000") && text.contains("1000000"),
                "{text}"
            );
        }
        other => panic!("{:?}", other.map(|c| c.baud)),
    }
}

#[test]
fn servos_are_named_by_their_dofs_and_the_gripper_by_its_name() {
    let config = so101();
    let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let gripper = config.gripper.as_ref().map(|g| g.servo.spec.id);
    assert_eq!(
        config.servo_ids_of(&names(&["elbow_flex", "gripper"])).ok(),
        Some(vec![3, gripper.unwrap_or(0)])
    );
    let e = config.servo_ids_of(&names(&["elbow"])).err();
    let text = e.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        text.contains("`elbow`") && text.contains("shoulder_pan") && text.ends_with("gripper)"),
        "{text}"
    );
}

#[test]
fn timings_and_timeouts_are_checked_once_for_every_front_end() {
    assert_eq!(Timing::checked(None, Some(2.0)), Ok(Timing::Duration(2.0)));
    assert_eq!(Timing::checked(Some(0.1), None), Ok(Timing::Speed(0.1)));
    assert_eq!(
        Timing::checked(Some(0.1), Some(2.0)),
        Err(TimingError::Both)
    );
    for bad in [0.0, -1.0, f64::NAN, MAX_SPEED_M_S * 2.0] {
        assert!(
            matches!(
                Timing::checked(Some(bad), None),
                Err(TimingError::OutOfRange { what: "speed", .. })
            ),
            "{bad}"
        );
    }
    assert!(wait_timeout(5.0).is_ok());
    for bad in [0.0, f64::INFINITY, MAX_WAIT_S + 1.0] {
        assert!(wait_timeout(bad).is_err(), "{bad}");
    }
}
