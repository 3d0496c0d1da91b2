//! A follower's DOFs onto a leader's: by name, through `[teleop] map`
//! where the names differ, and refused naming what the leader lacks.

use armctl::config::ArmConfig;
use armctl::motion::teleop::JointMap;
use std::path::Path;

fn so101(extra: &str) -> ArmConfig {
    let text = std::fs::read_to_string("config/so101.toml").unwrap_or_default();
    ArmConfig::from_toml(&format!("{text}\n{extra}"), Path::new("config/so101.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn dofs_map_by_name_or_by_the_configs_map() {
    let leader =
        ArmConfig::load(Path::new("config/so101_leader.toml")).unwrap_or_else(|e| panic!("{e}"));
    let follower = so101("");
    let map = JointMap::by_name(&follower, &leader).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(map.pairs.len(), 5);
    assert!(map.pairs.iter().all(|(f, l)| f == l));
    let crossed = so101("[teleop]\nmap = { shoulder_pan = \"wrist_roll\" }\n");
    let map = JointMap::by_name(&crossed, &leader).unwrap_or_else(|e| panic!("{e}"));
    let pan = crossed.skeleton.find_dof("shoulder_pan");
    let roll = leader.skeleton.find_dof("wrist_roll");
    assert!(map
        .pairs
        .iter()
        .any(|(f, l)| Some(*f) == pan && Some(*l) == roll));
    let unknown = so101("[teleop]\nmap = { shoulder_pan = \"waist\" }\n");
    let err = JointMap::by_name(&unknown, &leader).unwrap_err();
    assert_eq!(err.missing, vec!["waist".to_string()]);
    assert!(err.to_string().contains("has no DOF named waist"), "{err}");
}

#[test]
fn a_leader_of_another_arm_leads_by_the_tool_s_pose_not_joint_by_joint() {
    use armctl::motion::teleop::{Mapping, MappingError};
    let load = |p: &str| ArmConfig::load(Path::new(p)).unwrap_or_else(|e| panic!("{e}"));
    let (desk, so101) = (load("config/arm.toml"), load("config/so101.toml"));
    // The desk arm's DOFs are not the SO-101's: refused joint by joint,
    // with what it lacks; by the tool's pose, led.
    let joints = Mapping::of(&so101, &desk, false, 1.0);
    assert!(
        matches!(&joints, Err(MappingError::Unmapped(u)) if u.missing.contains(&"shoulder_pan".to_string())),
        "{joints:?}"
    );
    assert!(matches!(
        Mapping::of(&so101, &desk, true, 0.5),
        Ok(Mapping::Tool(_))
    ));
    assert!(matches!(
        Mapping::of(&so101, &so101, false, 1.0),
        Ok(Mapping::Joints(_))
    ));
}
