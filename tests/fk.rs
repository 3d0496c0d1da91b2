//! Forward kinematics against poses worked out by hand.

mod common;

use armctl::skeleton::{JointAngles, Skeleton};
use glam::DVec3;

fn pose(skeleton: &Skeleton, angles_deg: &[(&str, f64)]) -> JointAngles {
    let mut pose = skeleton.home_angles();
    for (name, deg) in angles_deg {
        let id = skeleton
            .find_dof(name)
            .unwrap_or_else(|| panic!("no DOF {name}"));
        pose.set(id, deg.to_radians());
    }
    pose
}

fn assert_near(got: DVec3, want: DVec3) {
    assert!((got - want).length() < 1e-12, "got {got}, want {want}");
}

#[test]
fn arm_home_pose_holds_the_forearm_forward() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    let frames = sk.forward(&sk.home_angles());
    // Shoulder on its 10 cm post, upper arm 0.22 up, forearm 0.20 and hand
    // 0.09 forward.
    assert_near(
        frames.joint(sk.find_joint("shoulder").unwrap()).position_m,
        DVec3::new(0.0, 0.0, 0.10),
    );
    assert_near(
        frames.joint(sk.find_joint("elbow").unwrap()).position_m,
        DVec3::new(0.0, 0.0, 0.32),
    );
    assert_near(
        frames.joint(sk.find_joint("wrist").unwrap()).position_m,
        DVec3::new(0.20, 0.0, 0.32),
    );
    assert_near(frames.tip(cfg.ik.effector), DVec3::new(0.29, 0.0, 0.32));
    // The wrist frame's +Y is the hand, its +Z the palm normal (facing left).
    let wrist = frames.joint(cfg.ik.effector);
    assert_near(wrist.rotation * DVec3::Y, DVec3::X);
    assert_near(wrist.rotation * DVec3::Z, DVec3::Y);
}

#[test]
fn arm_straight_up_and_straight_forward() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    let up = sk.forward(&pose(sk, &[("elbow_flex", 0.0)]));
    assert_near(up.tip(cfg.ik.effector), DVec3::new(0.0, 0.0, 0.61));
    let forward = sk.forward(&pose(sk, &[("elbow_flex", 0.0), ("shoulder_pitch", 90.0)]));
    assert_near(forward.tip(cfg.ik.effector), DVec3::new(0.51, 0.0, 0.10));
}

#[test]
fn arm_yaw_turns_the_whole_arm_about_z() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    let left = sk.forward(&pose(sk, &[("shoulder_yaw", 90.0)]));
    assert_near(left.tip(cfg.ik.effector), DVec3::new(0.0, 0.29, 0.32));
}

#[test]
fn arm_pitch_and_elbow_add_up_about_the_same_axis() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    // Upper arm forward, forearm and hand pointing down.
    let f = sk.forward(&pose(sk, &[("shoulder_pitch", 90.0), ("elbow_flex", 90.0)]));
    assert_near(f.tip(cfg.ik.effector), DVec3::new(0.22, 0.0, 0.10 - 0.29));
}

#[test]
fn arm_forearm_twist_turns_the_palm_up() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    let f = sk.forward(&pose(sk, &[("forearm_twist", 90.0)]));
    let wrist = f.joint(cfg.ik.effector);
    assert_near(
        wrist.rotation * sk.joint(cfg.ik.effector).orientation,
        DVec3::Z,
    );
    // Twisting about the forearm does not move a straight hand's tip.
    assert_near(f.tip(cfg.ik.effector), DVec3::new(0.29, 0.0, 0.32));
}

#[test]
fn arm_wrist_deviation_tilts_the_hand() {
    let cfg = common::arm();
    let sk = &cfg.skeleton;
    let f = sk.forward(&pose(sk, &[("wrist_deviation", 30.0)]));
    let a = 30f64.to_radians();
    // About the wrist's local Z (world +y at home): the hand tilts down.
    assert_near(
        f.tip(cfg.ik.effector),
        DVec3::new(0.20 + 0.09 * a.cos(), 0.0, 0.32 - 0.09 * a.sin()),
    );
}

#[test]
fn humanoid_home_stands_with_arms_down() {
    let cfg = common::humanoid();
    let sk = &cfg.skeleton;
    assert_eq!(sk.joints().len(), 23);
    assert_eq!(sk.bones().len(), 23);
    assert_eq!(sk.bone(sk.root()).name, "hip");
    // The hip bone carries three joints: the waist and both thighs.
    assert_eq!(sk.bone(sk.root()).children.len(), 3);
    let f = sk.forward(&sk.home_angles());
    let shoulder_z = 0.10 + 0.2325 + 0.1715;
    let l_shoulder = f.joint(sk.find_joint("l_shoulder").unwrap()).position_m;
    assert_near(l_shoulder, DVec3::new(0.0, 0.2266, shoulder_z));
    let r_shoulder = f.joint(sk.find_joint("r_shoulder").unwrap()).position_m;
    assert_near(r_shoulder, DVec3::new(0.0, -0.2266, shoulder_z));
    let hand = f.tip(sk.find_joint("l_wrist").unwrap());
    assert_near(
        hand,
        DVec3::new(0.0, 0.2266, shoulder_z - 0.3255 - 0.2555 - 0.1096),
    );
    let l_ankle = f.joint(sk.find_joint("l_ankle").unwrap()).position_m;
    assert_near(l_ankle, DVec3::new(0.0, 0.1671, -0.4287 - 0.4305));
    let toe_tip = f.tip(sk.find_joint("l_toe").unwrap());
    assert_near(
        toe_tip,
        DVec3::new(0.1942 + 0.0718, 0.1671, -0.4287 - 0.4305),
    );
}

#[test]
fn humanoid_left_elbow_flexion_brings_the_forearm_forward() {
    let cfg = common::humanoid();
    let sk = &cfg.skeleton;
    let f = sk.forward(&pose(sk, &[("l_elbow_flex", -90.0)]));
    let elbow = f.joint(sk.find_joint("l_elbow").unwrap()).position_m;
    let wrist = f.joint(sk.find_joint("l_wrist").unwrap()).position_m;
    assert_near(wrist - elbow, DVec3::new(0.2555, 0.0, 0.0));
}
