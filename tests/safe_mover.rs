//! The library's safe path (`armctl::motion::Mover`) against the simulated
//! chain, watched from the chain's own packet log: a program's target
//! inside a keep-out zone, a pose given joint by joint that enters one, and
//! a target too far to be meant are refused with nothing on the wire; a
//! target outside the zones is solved, clamped and sent in one Sync Write.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::Goal;
use armctl::motion::{MoveError, Mover, Refusal};
use armctl::servo::{Arm, Dynamixel2Bus};
use armctl_sim::protocol::Instruction;
use armctl_sim::serve::{Clock, Server};
use glam::DVec3;

/// The default arm with a box to keep out of, in front of it.
fn config() -> ArmConfig {
    let text = std::fs::read_to_string(common::repo_path("config/arm.toml")).unwrap_or_default();
    let text = format!(
        "{text}\n[[workspace.box]]\nname = \"the monitor\"\nmin_m = [0.2, -0.1, 0.0]\nmax_m = [0.4, 0.1, 0.15]\n"
    );
    ArmConfig::from_toml(&text, &common::repo_path("config/arm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// How many Sync Writes of Goal Position (116) the chain has received.
fn goal_writes(server: &Server) -> usize {
    server
        .chain()
        .packets()
        .iter()
        .filter(|p| matches!(p.instruction, Instruction::SyncWrite { address: 116, .. }))
        .count()
}

#[test]
fn a_program_s_goals_keep_out_of_the_zones_and_nothing_reaches_the_wire() {
    let cfg = config();
    let chain = armctl::connection::simulated::simulated_chain(&cfg, cfg.bus.baud);
    let (port, server) = Server::pair(chain, Clock::RealTime).unwrap_or_else(|e| panic!("{e}"));
    let bus = Dynamixel2Bus::from_port(port, cfg.bus.baud).unwrap_or_else(|e| panic!("{e}"));
    let arm =
        Arm::connect(bus, cfg.arm_servos(), cfg.arm_options()).unwrap_or_else(|e| panic!("{e}"));
    let mut mover = Mover::new(&cfg, arm).unwrap_or_else(|e| panic!("{e}"));
    // A round trip, so that everything sent so far is logged.
    let home = cfg.skeleton.home_angles();
    let sync = |m: &mut Mover<'_, Dynamixel2Bus>| {
        let _ = m.arm_mut().read_angles(&home);
    };
    sync(&mut mover);
    let before = goal_writes(&server);

    // Inside the box: refused, the zone named, nothing sent.
    let inside = mover.move_to(Goal::Reach(DVec3::new(0.3, 0.0, 0.1)));
    match inside {
        Err(MoveError::Refused(Refusal::InZone { zone, .. })) => {
            assert!(zone.contains("the monitor"), "{zone}")
        }
        other => panic!("not refused: {other:?}"),
    }
    // Below the floor, and absurdly far (millimetres for metres).
    for target in [DVec3::new(0.25, 0.1, -0.3), DVec3::new(250.0, 100.0, 200.0)] {
        let r = mover.move_to(Goal::Reach(target));
        assert!(matches!(r, Err(MoveError::Refused(_))), "{target}: {r:?}");
    }
    // A pose given joint by joint that reaches into the box.
    let mut pose = home.clone();
    let pitch = cfg
        .skeleton
        .find_dof("shoulder_pitch")
        .unwrap_or_else(|| panic!("shoulder_pitch"));
    pose.set(pitch, 80f64.to_radians());
    assert!(
        cfg.intrusion(&pose).is_some(),
        "the test's pose should reach into the box"
    );
    let r = mover.move_joints(&pose);
    assert!(
        matches!(r, Err(MoveError::Refused(Refusal::JointsEnterZone(_)))),
        "{r:?}"
    );
    sync(&mut mover);
    assert_eq!(
        goal_writes(&server),
        before,
        "a refused goal reached the wire"
    );

    // Outside the zones: solved, kept out, one Sync Write.
    let target = DVec3::new(0.25, 0.1, 0.25);
    let moved = mover
        .move_to(Goal::Reach(target))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(moved.solution.reached);
    assert!(cfg.keeps_out(&moved.solution.angles));
    assert_eq!(moved.sent.goals().len(), cfg.arm_servos().len());
    sync(&mut mover);
    assert_eq!(goal_writes(&server), before + 1);
}
