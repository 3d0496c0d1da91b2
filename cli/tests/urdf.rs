//! The URDF export, parsed by a URDF crate, gives the same forward
//! kinematics as the skeleton at random configurations.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::skeleton::JointAngles;
use glam::{DQuat, DVec3, EulerRot};
use std::collections::HashMap;

/// Forward kinematics of a parsed URDF: the world position of `link`, with
/// revolute joints at the angles in `q` (by joint name).
fn urdf_link_position(robot: &urdf_rs::Robot, link: &str, q: &HashMap<String, f64>) -> DVec3 {
    let by_child: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();
    // Walk from the link up to the root, then compose down.
    let mut chain = Vec::new();
    let mut at = link;
    while let Some(j) = by_child.get(at) {
        chain.push(*j);
        at = j.parent.link.as_str();
    }
    let mut pos = DVec3::ZERO;
    let mut rot = DQuat::IDENTITY;
    for j in chain.iter().rev() {
        let o = &j.origin;
        let r = DQuat::from_euler(EulerRot::ZYX, o.rpy[2], o.rpy[1], o.rpy[0]);
        pos += rot * DVec3::from_array(*o.xyz);
        rot *= r;
        if matches!(j.joint_type, urdf_rs::JointType::Revolute) {
            let angle = q.get(&j.name).copied().unwrap_or(0.0);
            rot *= DQuat::from_axis_angle(DVec3::from_array(*j.axis.xyz), angle);
        }
    }
    pos
}

fn check(cfg: &ArmConfig, samples: usize) {
    let text = armctl::export::urdf(cfg);
    let robot =
        urdf_rs::read_from_string(&text).unwrap_or_else(|e| panic!("the URDF does not parse: {e}"));
    let dofs = cfg.skeleton.dofs();
    // One revolute joint per DOF, limits in radians.
    let revolute: Vec<&urdf_rs::Joint> = robot
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Revolute))
        .collect();
    assert_eq!(revolute.len(), dofs.len());
    for (j, d) in revolute.iter().zip(dofs) {
        assert_eq!(j.name, d.name);
        assert!(
            (j.limit.lower - d.limits.min_rad).abs() < 1e-12
                && (j.limit.upper - d.limits.max_rad).abs() < 1e-12
        );
    }
    assert!(robot.links.iter().any(|l| l.name == "tip"));
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = PoseSampler::new(99);
    let all_poses: Vec<JointAngles> = (0..samples)
        .map(|_| sampler.pose(&cfg.skeleton, &chain))
        .collect();
    for pose in all_poses
        .iter()
        .chain(std::iter::once(&cfg.skeleton.home_angles()))
    {
        let q: HashMap<String, f64> = dofs
            .iter()
            .zip(pose.angles_rad())
            .map(|(d, &a)| (d.name.clone(), a))
            .collect();
        let ours = cfg.skeleton.forward(pose).tip(cfg.ik.effector);
        let theirs = urdf_link_position(&robot, "tip", &q);
        assert!(
            (ours - theirs).length() < 1e-9,
            "ours {ours}, URDF {theirs}"
        );
    }
}

#[test]
fn the_arm_exports_to_a_urdf_with_the_same_kinematics() {
    check(&common::arm(), 300);
}

#[test]
fn the_whole_body_exports_too() {
    check(&common::humanoid(), 100);
}

#[test]
fn export_writes_the_file_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("arm.urdf");
    let p = path.display().to_string();
    let out = common::armctl(&["export", "urdf", "-o", &p], None);
    assert_eq!(common::code(&out), 0, "{}", common::stderr(&out));
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(urdf_rs::read_from_string(&text).is_ok());
    let stdout = common::armctl(&["export", "urdf"], None);
    assert_eq!(common::stdout(&stdout), text);
}
