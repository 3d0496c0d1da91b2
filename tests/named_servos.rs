//! The servos a person names (`armctl servo read shoulder`, `servo write 3
//! ...`): every servo of a shipped config, by id or by what it drives, and
//! the items connect writes from the config.

use armctl::config::ArmConfig;
use std::path::Path;

fn load(path: &str) -> ArmConfig {
    ArmConfig::load(Path::new(path)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_doubled_arm_lists_each_shadow_after_its_primary_and_the_gripper_last() {
    let config = load("config/vx300s.toml");
    let named: Vec<(u8, String)> = config
        .named_servos()
        .into_iter()
        .map(|s| (s.id, s.name))
        .collect();
    let ids: Vec<u8> = named.iter().map(|(id, _)| *id).collect();
    assert_eq!(ids, [1, 2, 3, 4, 5, 6, 7, 8, 9], "{named:?}");
    assert_eq!(named[2].1, "shoulder (shadow)");
    assert_eq!(named[4].1, "elbow (shadow)");
    let gripper = config.gripper.as_ref().map(|g| g.servo.name.clone());
    assert_eq!(Some(named[8].1.clone()), gripper);
    // A shadow keeps its primary's range.
    let by_name = config.named_servo("shoulder (shadow)");
    let by_id = config.named_servo("3");
    assert_eq!(by_name, by_id);
    assert_eq!(
        by_id.map(|s| s.limits_ticks),
        config.named_servo("2").map(|s| s.limits_ticks)
    );
    assert_eq!(config.named_servo("knee"), None);
    assert_eq!(config.named_servo("42"), None);
}

#[test]
fn an_so101_s_gripper_is_named_by_its_name_with_its_own_range() {
    let config = load("config/so101.toml");
    let gripper = config
        .gripper
        .as_ref()
        .unwrap_or_else(|| panic!("the SO-101 has a gripper"));
    let named = config
        .named_servo(&gripper.servo.name)
        .unwrap_or_else(|| panic!("the gripper by name"));
    assert_eq!(named.id, gripper.servo.spec.id);
    assert_eq!(named.limits_ticks, gripper.servo.range_ticks());
}

#[test]
fn connect_writes_the_modes_the_homing_offset_and_the_limits_and_nothing_else() {
    for path in ["config/arm.toml", "config/so101.toml"] {
        let t = load(path).servo_table();
        for r in [
            t.operating_mode,
            t.homing_offset,
            t.min_position_limit,
            t.max_position_limit,
        ] {
            assert!(t.written_at_connect(r.address), "{path}: {}", r.name);
        }
        for r in [t.torque_enable, t.goal_position, t.present_position] {
            assert!(!t.written_at_connect(r.address), "{path}: {}", r.name);
        }
    }
}
