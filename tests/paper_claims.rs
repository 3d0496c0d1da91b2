//! The paper's claims for its improved CCD, each checked against the plain
//! CCD baseline on the same problem.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::{Chain, Goal, Options, Solution, SolverKind};
use armctl::skeleton::{DofId, JointAngles};
use glam::DVec3;

fn solve(chain: &Chain, kind: SolverKind, goal: Goal, start: &JointAngles) -> Solution {
    common::solve(
        kind.build().as_mut(),
        chain,
        goal,
        start,
        &Options::default(),
    )
}

fn dof(cfg: &ArmConfig, name: &str) -> DofId {
    cfg.skeleton
        .find_dof(name)
        .unwrap_or_else(|| panic!("no DOF {name}"))
}

fn with_angles(cfg: &ArmConfig, start: &JointAngles, angles_deg: &[(&str, f64)]) -> JointAngles {
    let mut p = start.clone();
    for (n, a) in angles_deg {
        p.set(dof(cfg, n), a.to_radians());
    }
    p
}

/// (a) A near target that the elbow and wrist alone can reach is solved
/// without moving the shoulder; plain CCD, climbing to the root every pass,
/// moves it.
#[test]
fn a_near_target_moves_only_the_distal_joints() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    // 4–5 cm from the hand: a pose that differs from home at elbow and wrist only.
    let near = with_angles(
        &cfg,
        &home,
        &[
            ("elbow_flex", 100.0),
            ("wrist_flex", 20.0),
            ("wrist_deviation", -15.0),
        ],
    );
    let target = cfg.skeleton.forward(&near).tip(chain.effector());
    let e0 = cfg.skeleton.forward(&home).tip(chain.effector());
    eprintln!(
        "near target {target}, {:.1} mm from the hand",
        (target - e0).length() * 1e3
    );
    let shoulder = ["shoulder_yaw", "shoulder_pitch", "shoulder_roll"];
    let moved = |sol: &Solution| -> f64 {
        shoulder
            .iter()
            .map(|n| (sol.angles.get(dof(&cfg, n)) - home.get(dof(&cfg, n))).abs())
            .fold(0.0, f64::max)
    };

    let improved = solve(&chain, SolverKind::Improved, Goal::Reach(target), &home);
    let ccd = solve(&chain, SolverKind::Ccd, Goal::Reach(target), &home);
    eprintln!(
        "improved: reached {} in {} passes, JTmpRoot {}, shoulder moved {:.2e} rad; ccd: reached {}, shoulder moved {:.3} rad",
        improved.reached,
        improved.passes,
        cfg.skeleton.joint(improved.tmp_root).name,
        moved(&improved),
        ccd.reached,
        moved(&ccd)
    );
    assert!(improved.reached);
    assert_eq!(cfg.skeleton.joint(improved.tmp_root).name, "elbow");
    assert_eq!(
        moved(&improved),
        0.0,
        "the improved solver moved the shoulder"
    );
    assert!(
        moved(&ccd) > 1e-3,
        "plain CCD was expected to move the shoulder"
    );
}

/// (b) Palm up, target below the back of the hand: the improved solution
/// twists so that the palm (the wrist's O) turns toward the target; plain
/// CCD never twists, so the palm still faces away.
#[test]
fn palm_up_target_below_the_hand_is_met_with_a_twist() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let palm_up = with_angles(&cfg, &home, &[("forearm_twist", 90.0)]);
    let wrist = chain.effector();
    let o_local = cfg.skeleton.joint(wrist).orientation;
    let palm = |pose: &JointAngles| {
        let f = cfg.skeleton.forward(pose);
        let w = f.joint(wrist);
        (w.position_m, w.rotation * o_local)
    };
    let (wrist_pos, normal) = palm(&palm_up);
    assert!(
        normal.dot(DVec3::Z) > 0.999,
        "the start pose must hold the palm up, normal {normal}"
    );
    // 8 cm below the middle of the hand.
    let hand_mid = cfg.skeleton.forward(&palm_up).tip(wrist) * 0.5 + wrist_pos * 0.5;
    let target = hand_mid - DVec3::Z * 0.08;
    // Where the target lay, seen from the hand at the start: straight down.
    let toward = (target - hand_mid).normalize();
    let facing = |sol: &Solution| palm(&sol.angles).1.dot(toward);
    let improved = solve(&chain, SolverKind::Improved, Goal::Reach(target), &palm_up);
    let ccd = solve(&chain, SolverKind::Ccd, Goal::Reach(target), &palm_up);
    eprintln!(
        "palm normal · (toward the target): start {:.3}, improved {:.3} (reached {}), ccd {:.3} (reached {}); forearm twist improved {:.1}°",
        normal.dot(toward),
        facing(&improved),
        improved.reached,
        facing(&ccd),
        ccd.reached,
        improved.angles.get(dof(&cfg, "forearm_twist")).to_degrees()
    );
    assert!(improved.reached);
    assert!(facing(&improved) > 0.5, "the palm should face the target");
    assert!(facing(&ccd) < 0.0, "plain CCD keeps the palm facing away");
    assert!(improved.angles.get(dof(&cfg, "forearm_twist")) < 90f64.to_radians() - 0.5);
}

/// (c) An unreachable target: the arm ends straight, along the line from the
/// shoulder toward it — no spinning, no NaN.
#[test]
fn an_unreachable_target_straightens_the_arm_toward_it() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let shoulder = common::top_joint_m(&cfg, &chain, &home);
    for target in [
        DVec3::new(2.0, 1.0, 1.5),
        DVec3::new(0.8, -0.4, 0.3),
        DVec3::new(0.1, 0.5, 1.2),
    ] {
        for kind in SolverKind::ALL {
            let sol = solve(&chain, kind, Goal::Reach(target), &home);
            let arm = sol.effector_m - shoulder;
            let angle = arm.angle_between(target - shoulder).to_degrees();
            let straightness = arm.length() / chain.reach_m();
            eprintln!(
                "{kind}: target {target}: off the line by {angle:.3}°, length {:.4} of full reach, {} passes",
                straightness, sol.passes
            );
            assert!(!sol.reached);
            assert!(sol.angles.angles_rad().iter().all(|a| a.is_finite()));
            if kind == SolverKind::Improved {
                assert!(angle < 0.5, "{kind}: off the line by {angle}°");
                assert!(
                    straightness > 0.999,
                    "{kind}: the arm is not straight ({straightness})"
                );
                let expect_m = (target - shoulder).length() - chain.reach_m();
                assert!(
                    (sol.error_m - expect_m).abs() < 1e-3,
                    "error {} vs {}",
                    sol.error_m,
                    expect_m
                );
            }
        }
    }
}

/// (d) The paper's figures 6–7: on the whole body, the left hand to
/// (0.6, −0.1, 0.3) relative to the root. The arm alone is too short, so the
/// temporary root climbs above the shoulder.
#[test]
fn humanoid_left_hand_reaches_the_figure_target() {
    let cfg = common::humanoid();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let target = DVec3::new(0.6, -0.1, 0.3);
    let sk = &cfg.skeleton;
    let frames = sk.forward(&home);
    let l_shoulder = sk
        .find_joint("l_shoulder")
        .unwrap_or_else(|| panic!("no l_shoulder"));
    let arm_len = chain.len_to_effector_m(l_shoulder).unwrap_or(0.0);
    let dist = (target - frames.joint(l_shoulder).position_m).length();
    assert!(
        dist > arm_len,
        "the figure's target should lie beyond the arm alone ({dist} vs {arm_len})"
    );

    let count_moved = |sol: &Solution| {
        sol.angles
            .angles_rad()
            .iter()
            .zip(home.angles_rad())
            .filter(|(a, b)| (*a - *b).abs() > 1e-9)
            .count()
    };
    let improved = solve(&chain, SolverKind::Improved, Goal::Reach(target), &home);
    let ccd = solve(&chain, SolverKind::Ccd, Goal::Reach(target), &home);
    let tmp_root = &sk.joint(improved.tmp_root).name;
    eprintln!(
        "improved: reached {} ({:.4} mm) in {} passes, JTmpRoot {tmp_root}, {} DOFs moved; \
         ccd: reached {} ({:.4} mm) in {} passes, {} DOFs moved",
        improved.reached,
        improved.error_m * 1e3,
        improved.passes,
        count_moved(&improved),
        ccd.reached,
        ccd.error_m * 1e3,
        ccd.passes,
        count_moved(&ccd)
    );
    assert!(improved.reached);
    assert_eq!(tmp_root, "l_clavicle");
    assert!(
        count_moved(&improved) < count_moved(&ccd),
        "the improved solver should move fewer DOFs"
    );
}
