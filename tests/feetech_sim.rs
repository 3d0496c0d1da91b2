//! The SO-101 end to end in its own protocol: the Feetech backend over a
//! pty pair to the simulated STS3215 chain, and every goal the simulated
//! servos receive read from their packets in Feetech's encoding.

mod common;

use armctl::config::ArmConfig;
use armctl::servo::{Arm, ArmError, FamilyBus, STS_SERIES};
use armctl_sim::serve::{Clock, Server};
use proptest::prelude::*;

fn so101() -> ArmConfig {
    common::load("config/so101.toml")
}

fn connect(cfg: &ArmConfig) -> (Result<Arm<FamilyBus>, ArmError>, Server) {
    let chain = armctl::connection::simulated::simulated_chain(cfg, cfg.bus.baud);
    let (port, server) = Server::pair(chain, Clock::Manual).unwrap_or_else(|e| panic!("{e}"));
    let bus =
        FamilyBus::from_port(cfg.bus.family, port, cfg.bus.baud).unwrap_or_else(|e| panic!("{e}"));
    (
        Arm::connect(bus, cfg.arm_servos(), cfg.arm_options()),
        server,
    )
}

#[test]
fn a_stop_never_sends_a_goal_outside_the_limits() {
    let cfg = so101();
    let (arm, server) = connect(&cfg);
    let mut arm = arm.unwrap_or_else(|e| panic!("{e}"));
    let pan = arm.servos()[0].clone();
    let hi = pan.limits_ticks.1;
    // Limp, and pushed by hand past its upper limit.
    let past = (hi + 200).min(4095);
    let turned = server
        .chain()
        .servo_mut(pan.spec.id)
        .map(|s| s.turn_by_hand(past));
    assert_eq!(turned, Some(true));
    arm.stop().unwrap_or_else(|e| panic!("{e}"));
    let _ = arm.read_angles(&cfg.skeleton.home_angles());
    let writes = common::goal_writes(&server, &STS_SERIES);
    let last = writes
        .last()
        .unwrap_or_else(|| panic!("the stop wrote no goal"));
    assert_eq!(
        last.iter()
            .find(|(id, _)| *id == pan.spec.id)
            .map(|(_, t)| *t),
        Some(hi)
    );
    for (id, ticks) in last {
        let s = arm
            .servos()
            .iter()
            .find(|s| s.spec.id == *id)
            .unwrap_or_else(|| panic!("servo {id}"));
        assert!(
            (s.limits_ticks.0..=s.limits_ticks.1).contains(ticks),
            "{id}: {ticks}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Whatever the target, reachable or not, every Goal Position the
    /// simulated STS3215s receive lies within the configured limits.
    #[test]
    fn every_goal_sent_lies_within_the_limits(xyz in proptest::array::uniform3(-1.0..1.0f64), seed in any::<u64>()) {
        let cfg = so101();
        let (arm, server) = connect(&cfg);
        let mut arm = arm.map_err(|e| TestCaseError::fail(e.to_string()))?;
        common::command_near_and_far(&cfg, &mut arm, xyz, seed).map_err(TestCaseError::fail)?;
        // A read round trip: the last Sync Write has surely been handled.
        let _ = arm.read_angles(&cfg.skeleton.home_angles());
        let writes = common::goal_writes(&server, &STS_SERIES);
        prop_assert_eq!(writes.len(), 2);
        for w in writes {
            prop_assert_eq!(w.len(), 5);
            for (id, t) in w {
                let s = arm.servos().iter().find(|s| s.spec.id == id).ok_or_else(|| TestCaseError::fail("unknown id"))?;
                prop_assert!(s.limits_ticks.0 <= t && t <= s.limits_ticks.1, "servo {} got {} outside {:?}", id, t, s.limits_ticks);
                prop_assert!(s.joint_limits.contains(s.spec.angle_of(t)), "servo {} outside its joint limits", id);
            }
        }
    }
}

/// Reboot is Dynamixel's: on the SO-101 the arm refuses it before the wire,
/// naming the family and how its servos clear a fault instead, and its
/// reads go as Sync Reads (the bus offers no Fast Sync Read).
#[test]
fn an_sts_arm_refuses_a_reboot_before_the_wire_and_never_fast_sync_reads() {
    let cfg = so101();
    let (arm, server) = connect(&cfg);
    let mut arm = arm.unwrap_or_else(|e| panic!("{e}"));
    assert!(!arm.supports_fast_sync_read());
    assert!(!arm.use_fast_sync_read(true));
    let sent = server.chain().packets_received();
    let e = arm
        .reboot(None)
        .err()
        .unwrap_or_else(|| panic!("an STS3215 was rebooted"));
    assert_eq!(server.chain().packets_received(), sent, "{e}");
    assert!(
        matches!(
            e,
            ArmError::InstructionNotInFamily {
                instruction: "reboot",
                ..
            }
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(text.contains("no reboot instruction"), "{text}");
    assert!(text.contains("torque switched on again"), "{text}");
    assert_eq!(
        e.hint(),
        Some(armctl::servo::Hint::ClearFault(
            armctl::servo::FaultClearing::TorqueReenable
        ))
    );
    // Clearing the family's way works on the same arm.
    arm.clear_faults(None).unwrap_or_else(|e| panic!("{e}"));
}
