//! FK → IK round trips over seeded random in-limit configurations, and the
//! promises every solve keeps (limits, determinism, reported effector).

mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::ik::{Goal, Options, Solution, SolverKind};
use armctl::skeleton::JointAngles;
use glam::DVec3;

/// Checks what every solution must satisfy, whatever the goal.
fn check_solution(cfg: &ArmConfig, effector: armctl::skeleton::JointId, sol: &Solution) {
    sol.angles
        .check(&cfg.skeleton)
        .unwrap_or_else(|e| panic!("{e}"));
    let e = cfg.skeleton.forward(&sol.angles).tip(effector);
    assert!(
        (e - sol.effector_m).length() < 1e-9,
        "reported effector {} but FK gives {e}",
        sol.effector_m
    );
    assert!(sol.error_m.is_finite() && sol.error_m >= 0.0);
}

fn round_trip(cfg: &ArmConfig, kind: SolverKind, count: usize, seed: u64) -> usize {
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut solver = kind.build();
    let home = cfg.skeleton.home_angles();
    let options = Options::default();
    let mut reached = 0;
    for (_, target) in PoseSampler::new(seed).reachable(&cfg.skeleton, &chain, count) {
        let sol = common::solve(
            solver.as_mut(),
            &chain,
            Goal::Reach(target),
            &home,
            &options,
        );
        check_solution(cfg, chain.effector(), &sol);
        if sol.reached {
            assert!((sol.effector_m - target).length() <= options.tolerance_m);
            reached += 1;
        }
    }
    reached
}

#[test]
fn improved_solves_random_reachable_targets_on_the_arm() {
    let cfg = common::arm();
    let reached = round_trip(&cfg, SolverKind::Improved, 1000, 11);
    assert!(reached >= 995, "reached {reached} of 1000");
}

#[test]
fn improved_solves_random_reachable_targets_on_the_humanoid() {
    let cfg = common::humanoid();
    let reached = round_trip(&cfg, SolverKind::Improved, 200, 12);
    assert!(reached >= 198, "reached {reached} of 200");
}

#[test]
fn ccd_keeps_every_promise_even_when_it_fails() {
    let cfg = common::arm();
    let reached = round_trip(&cfg, SolverKind::Ccd, 300, 13);
    // The baseline is expected to miss some; it must still reach many.
    assert!(reached > 100, "ccd reached only {reached} of 300");
}

#[test]
fn ccd_swings_only() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut solver = SolverKind::Ccd.build();
    let home = cfg.skeleton.home_angles();
    for (_, target) in PoseSampler::new(14).reachable(&cfg.skeleton, &chain, 50) {
        let sol = common::reach(solver.as_mut(), &chain, target, &home);
        for (i, dof) in cfg.skeleton.dofs().iter().enumerate() {
            if dof.axis.is_twist() {
                assert_eq!(
                    sol.angles.angles_rad()[i],
                    home.angles_rad()[i],
                    "ccd moved twist DOF {}",
                    dof.name
                );
            }
        }
    }
}

#[test]
fn solves_are_deterministic() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let targets = PoseSampler::new(15).reachable(&cfg.skeleton, &chain, 100);
    for kind in SolverKind::ALL {
        let mut a = kind.build();
        let mut b = kind.build();
        let first: Vec<Solution> = targets
            .iter()
            .map(|(_, t)| common::reach(a.as_mut(), &chain, *t, &home))
            .collect();
        // Same solver again (state must not carry over), and a fresh one in
        // reverse order.
        for (i, (_, t)) in targets.iter().enumerate().rev() {
            let again = common::reach(a.as_mut(), &chain, *t, &home);
            let fresh = common::reach(b.as_mut(), &chain, *t, &home);
            assert_eq!(first[i], again, "{kind} target {i}");
            assert_eq!(first[i], fresh, "{kind} target {i}");
        }
    }
}

#[test]
fn warm_start_from_the_answer_needs_no_work() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut solver = SolverKind::Improved.build();
    for (pose, target) in PoseSampler::new(16).reachable(&cfg.skeleton, &chain, 20) {
        let sol = common::reach(solver.as_mut(), &chain, target, &pose);
        assert!(sol.reached);
        assert_eq!(sol.passes, 0);
        assert_eq!(sol.angles, pose);
    }
}

#[test]
fn aim_turns_the_hand_through_targets_beyond_reach() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut solver = SolverKind::Improved.build();
    let home = cfg.skeleton.home_angles();
    let mut sampler = PoseSampler::new(17);
    let mut reached = 0;
    let count = 200;
    for _ in 0..count {
        // A point 1–3 m out along the hand of a random pose: aimable, not reachable.
        let pose = sampler.pose(&cfg.skeleton, &chain);
        let frames = cfg.skeleton.forward(&pose);
        let wrist = frames.joint(chain.effector());
        let dir = wrist.rotation * cfg.ik.pointer_local;
        let target = frames.tip(chain.effector()) + dir * (1.0 + 2.0 * sampler.unit());
        let sol = common::solve(
            solver.as_mut(),
            &chain,
            Goal::Aim(target),
            &home,
            &Options::default(),
        );
        check_solution(&cfg, chain.effector(), &sol);
        let angle = sol.aim_error_rad.unwrap_or(f64::NAN);
        if sol.reached {
            reached += 1;
            // Within 0.1 mm at 1–3 m: well under a milliradian.
            assert!(angle < 1e-3, "{angle}");
        }
    }
    assert!(reached >= count * 99 / 100, "aimed {reached} of {count}");
}

#[test]
fn streaming_along_a_path_stays_smooth() {
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut solver = SolverKind::Improved.build();
    let path =
        armctl::ik::workload::tracking_path(DVec3::new(0.28, 0.0, 0.25), [0.12, 0.08], 4.0, 100.0);
    let mut start: JointAngles = cfg.skeleton.home_angles();
    for (i, t) in path.iter().enumerate() {
        let sol = common::reach(solver.as_mut(), &chain, *t, &start);
        assert!(sol.reached, "frame {i}");
        if i > 0 {
            let jump = sol.angles.max_difference_rad(&start);
            assert!(jump <= 0.02, "frame {i}: jump {jump} rad");
        }
        start = sol.angles;
    }
}
