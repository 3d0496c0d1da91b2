//! Doubled joints against the simulated chain: connect checks each shadow
//! is set up to follow its primary (and refuses with the fix when not),
//! and a move turns both servos.

mod common;

use armctl::connection::simulated::simulated_chain;
use armctl::servo::{Arm, ArmError, Dynamixel2Bus};
use armctl_sim::serve::{Clock, Server};
use armctl_sim::table::addr;
use armctl_sim::Chain;

fn wx250s() -> armctl::config::ArmConfig {
    common::load("config/wx250s.toml")
}

fn connect(chain: Chain) -> (Result<Arm<Dynamixel2Bus>, ArmError>, Server) {
    let cfg = wx250s();
    let (port, server) = Server::pair(chain, Clock::Manual).unwrap_or_else(|e| panic!("{e}"));
    let bus = Dynamixel2Bus::from_port(port, cfg.bus.baud).unwrap_or_else(|e| panic!("{e}"));
    (
        Arm::connect(bus, cfg.arm_servos(), cfg.arm_options()),
        server,
    )
}

/// The WidowX's chain with shadow `id`'s register `address` set to `value`.
fn with(id: u8, address: u16, value: i64) -> Chain {
    let cfg = wx250s();
    let mut chain = simulated_chain(&cfg, cfg.bus.baud);
    chain
        .servo_mut(id)
        .unwrap_or_else(|| panic!("no servo {id}"))
        .poke(address, value);
    chain
}

#[test]
fn connect_refuses_a_shadow_that_does_not_follow_and_says_how_to_fix_it() {
    for (address, value, setting, wanted) in [
        (addr::SECONDARY_ID, 255, "Secondary ID", 2),
        (addr::DRIVE_MODE, 0, "Drive Mode", 1),
        (addr::OPERATING_MODE, 4, "Operating Mode", 3),
    ] {
        let (arm, _server) = connect(with(3, address, value));
        match arm.err() {
            Some(ArmError::ShadowNotSetUp {
                dof,
                primary,
                shadow,
                setting: s,
                found,
                wanted: w,
            }) => {
                assert_eq!((dof.as_str(), primary, shadow), ("shoulder", 2, 3));
                assert_eq!((s, found, w), (setting, value, wanted));
            }
            other => panic!("{setting}: {other:?}"),
        }
    }
    let (arm, _server) = connect(with(5, addr::SECONDARY_ID, 255));
    let err = arm.err();
    let message = err.as_ref().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        message.contains("servo 5 (elbow's shadow)") && message.contains("set the shadow up"),
        "{message}"
    );
    assert_eq!(
        err.and_then(|e| e.hint()),
        Some(armctl::servo::Hint::SetUp {
            dof: "elbow".into()
        })
    );
}

#[test]
fn a_missing_shadow_is_named() {
    let cfg = wx250s();
    let mut chain = simulated_chain(&cfg, cfg.bus.baud);
    chain.detach(3);
    let (arm, _server) = connect(chain);
    match arm.err() {
        Some(ArmError::Missing { id, dof, .. }) => {
            assert_eq!((id, dof.as_str()), (3, "shoulder's shadow"))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_move_turns_the_shadow_the_other_way() {
    let cfg = wx250s();
    let (arm, server) = connect(simulated_chain(&cfg, cfg.bus.baud));
    let mut arm = arm.unwrap_or_else(|e| panic!("{e}"));
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = cfg.skeleton.home_angles();
    let shoulder = cfg
        .skeleton
        .find_dof("shoulder")
        .unwrap_or_else(|| panic!("shoulder"));
    pose.set(shoulder, 0.5);
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    let goal = arm.last_command().goals()[1].ticks;
    // A round trip, so the Sync Write (no reply) has arrived before time passes.
    arm.check_health().unwrap_or_else(|e| panic!("{e}"));
    server.advance(std::time::Duration::from_secs(5));
    let chain = server.chain();
    let primary = chain
        .servo(2)
        .map(|s| (s.present_position(), s.actual_position()));
    let shadow = chain
        .servo(3)
        .map(|s| (s.present_position(), s.actual_position()));
    assert_eq!(primary, Some((goal, goal)));
    assert_eq!(
        shadow,
        Some((goal, 4096 - goal)),
        "the same reading, the shaft mirrored"
    );
}
