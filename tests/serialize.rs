//! With the `serde` feature, results serialize: a program can log or send
//! a solution, the goals it sent and the servos' status as they are.
#![cfg(feature = "serde")]

mod common;

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::ik::SolverKind;
use armctl::servo::Arm;
use glam::DVec3;
use serde_json::Value;

fn config() -> ArmConfig {
    let root = env!("CARGO_MANIFEST_DIR");
    ArmConfig::load(format!("{root}/config/arm.toml").as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_solution_serializes_with_its_fields_and_units() {
    let config = config();
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let target = DVec3::new(0.25, 0.1, 0.2);
    let sol = common::reach(
        SolverKind::Improved.build().as_mut(),
        &chain,
        target,
        &config.skeleton.home_angles(),
    );
    let v = serde_json::to_value(&sol).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v["reached"], Value::Bool(sol.reached));
    assert_eq!(v["error_m"].as_f64(), Some(sol.error_m));
    let effector: Vec<f64> = v["effector_m"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    assert_eq!(effector, sol.effector_m.to_array());
    assert_eq!(
        v["angles"]["angles_rad"].as_array().map(Vec::len),
        Some(config.skeleton.dofs().len())
    );
}

#[test]
fn goals_and_status_serialize_with_names_as_the_config_spells_them() {
    let config = config();
    let connection = open(&config, &Where::Simulated, None).unwrap_or_else(|e| panic!("{e}"));
    let mut arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())
        .unwrap_or_else(|e| panic!("{e}"));
    let status = arm.status().unwrap_or_else(|e| panic!("{e}"));
    let v = serde_json::to_value(&status).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v[0]["model"], Value::from("XM430-W350"));
    assert_eq!(v[0]["id"], Value::from(1));
    assert_eq!(v[0]["torque_on"], Value::Bool(false));
    let sent = arm
        .command(&config.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    let goals = serde_json::to_value(sent.goals()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(goals.as_array().map(Vec::len), Some(config.actuators.len()));
    assert!(goals[0]["ticks"].is_i64());
    drop(connection.simulator);
}
