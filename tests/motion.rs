//! `Arm::read_motion_into` against the simulated chain: one read gives
//! every servo's angle where it was sent, a rate while it moves and none
//! at rest, and the gripper's angle in the same transfer.

mod common;

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::servo::{Arm, MotionReading};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

const TICK_RAD: f64 = std::f64::consts::TAU / 4096.0;

#[test]
fn one_read_gives_the_arms_and_the_grippers_motion() {
    let root = env!("CARGO_MANIFEST_DIR");
    let config = ArmConfig::load(format!("{root}/config/wx250s.toml").as_ref())
        .unwrap_or_else(|e| panic!("{e}"));
    let gripper = config
        .gripper
        .clone()
        .unwrap_or_else(|| panic!("wx250s has a gripper"));
    let connection = open(&config, &Where::Simulated, None).unwrap_or_else(|e| panic!("{e}"));
    let mut arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())
        .unwrap_or_else(|e| panic!("{e}"));
    arm.attach_gripper(gripper.servo.clone())
        .unwrap_or_else(|e| panic!("{e}"));
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));

    // A pose inside every limit, and the gripper part-way closed.
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut pose = config.skeleton.home_angles();
    for (i, id) in chain.movable_dofs().into_iter().enumerate() {
        let d = &config.skeleton.dofs()[id.0];
        pose.set(
            id,
            d.limits.min_rad + (0.3 + 0.07 * i as f64) * d.limits.span_rad(),
        );
    }
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    let grip_rad = gripper.angle_rad(0.25 * gripper.open + 0.75 * gripper.closed);
    let spec = &gripper.servo.spec;
    arm.grip(spec.ticks_for(grip_rad), None)
        .unwrap_or_else(|e| panic!("{e}"));

    // On its way: some servo turns.
    let mut m = MotionReading::default();
    common::wait_until("a servo to turn", Duration::from_secs(5), || {
        arm.read_motion_into(&mut m)
            .unwrap_or_else(|e| panic!("{e}"));
        m.velocity_rad_s.iter().any(|v| v.abs() > 0.01)
    });
    assert_eq!(m.position_rad.len(), arm.servos().len());
    assert!(
        m.velocity_rad_s.iter().any(|v| v.abs() > 0.01),
        "nothing moves: {m:?}"
    );

    let stop = AtomicBool::new(false);
    arm.wait(Duration::from_secs(30), &stop)
        .unwrap_or_else(|e| panic!("{e}"));
    arm.wait_grip(Duration::from_secs(30), &stop)
        .unwrap_or_else(|e| panic!("{e}"));
    arm.read_motion_into(&mut m)
        .unwrap_or_else(|e| panic!("{e}"));
    for (s, (&at, &v)) in arm
        .servos()
        .iter()
        .zip(m.position_rad.iter().zip(&m.velocity_rad_s))
    {
        let want = pose.get(s.dof);
        assert!(
            (at - want).abs() <= TICK_RAD,
            "{}: at {at} rad, sent {want} rad",
            s.dof_name
        );
        assert_eq!(v, 0.0, "{} still turns", s.dof_name);
    }
    let g = m.gripper.unwrap_or_else(|| panic!("no gripper motion"));
    assert!(
        (g.position_rad - grip_rad).abs() <= TICK_RAD,
        "gripper at {} rad, sent {grip_rad} rad",
        g.position_rad
    );
    assert_eq!(g.velocity_rad_s, 0.0);
    drop(connection.simulator);
}
