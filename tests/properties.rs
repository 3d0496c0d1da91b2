//! Property tests: whatever the target, no solver returns an angle outside
//! its limits, a NaN, or a panic.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::{Chain, Goal, Options, SolverKind};
use armctl::skeleton::JointAngles;
use glam::DVec3;
use proptest::prelude::*;
use std::sync::OnceLock;

fn arm() -> &'static (ArmConfig, Chain) {
    static ARM: OnceLock<(ArmConfig, Chain)> = OnceLock::new();
    ARM.get_or_init(|| {
        let cfg = common::arm();
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        (cfg, chain)
    })
}

fn humanoid() -> &'static (ArmConfig, Chain) {
    static BODY: OnceLock<(ArmConfig, Chain)> = OnceLock::new();
    BODY.get_or_init(|| {
        let cfg = common::humanoid();
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        (cfg, chain)
    })
}

/// A coordinate: mostly near the arm, sometimes far, sometimes any finite
/// double at all.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0..1.0f64,
        2 => -1e3..1e3f64,
        1 => proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
    ]
}

fn target() -> impl Strategy<Value = DVec3> {
    (coordinate(), coordinate(), coordinate()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A start pose: each DOF's fraction of its range, some outside it (to be
/// clamped by the solver).
fn start(cfg: &ArmConfig, fractions: &[f64]) -> JointAngles {
    let mut pose = cfg.skeleton.home_angles();
    for (i, (dof, f)) in cfg.skeleton.dofs().iter().zip(fractions).enumerate() {
        let l = dof.limits;
        pose.set(armctl::skeleton::DofId(i), l.min_rad + f * l.span_rad());
    }
    pose
}

fn check_all_solvers(
    cfg: &ArmConfig,
    chain: &Chain,
    target: DVec3,
    start: &JointAngles,
    extensions: bool,
) -> Result<(), TestCaseError> {
    let options = Options {
        extensions,
        ..Options::default()
    };
    for kind in SolverKind::ALL {
        for goal in [Goal::Reach(target), Goal::Aim(target)] {
            let sol = kind
                .build()
                .solve(chain, goal, start, &options, &armctl::ik::admit_any)
                .map_err(|e| TestCaseError::fail(format!("{kind} {goal:?}: {e}")))?;
            if let Err(e) = sol.angles.check(&cfg.skeleton) {
                return Err(TestCaseError::fail(format!("{kind} {goal:?}: {e}")));
            }
            prop_assert!(
                sol.error_m.is_finite() && sol.error_m >= 0.0,
                "{kind} {goal:?}: error {}",
                sol.error_m
            );
            prop_assert!(sol.effector_m.is_finite());
            if let Some(a) = sol.aim_error_rad {
                prop_assert!(a.is_finite());
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn arm_angles_stay_within_limits_for_any_target(
        t in target(),
        fractions in proptest::collection::vec(-0.2..1.2f64, 7),
        extensions in any::<bool>(),
    ) {
        let (cfg, chain) = arm();
        check_all_solvers(cfg, chain, t, &start(cfg, &fractions), extensions)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn humanoid_angles_stay_within_limits_for_any_target(
        t in target(),
        fractions in proptest::collection::vec(0.0..1.0f64, 48),
    ) {
        let (cfg, chain) = humanoid();
        check_all_solvers(cfg, chain, t, &start(cfg, &fractions), true)?;
    }
}

#[test]
fn non_finite_targets_are_refused_not_solved() {
    let (cfg, chain) = arm();
    let home = cfg.skeleton.home_angles();
    for bad in [
        DVec3::new(f64::NAN, 0.0, 0.0),
        DVec3::new(0.0, f64::INFINITY, 0.0),
    ] {
        for kind in SolverKind::ALL {
            let got = kind.build().solve(
                chain,
                Goal::Reach(bad),
                &home,
                &Options::default(),
                &armctl::ik::admit_any,
            );
            assert!(got.is_err(), "{kind} accepted {bad}");
        }
    }
}

#[test]
fn extreme_targets_lean_the_arm_the_right_way() {
    let (cfg, chain) = arm();
    let home = cfg.skeleton.home_angles();
    let shoulder = common::top_joint_m(cfg, chain, &home);
    for dir in [
        DVec3::X,
        DVec3::new(1.0, 1.0, 1.0).normalize(),
        DVec3::new(0.3, -1.0, 0.2).normalize(),
    ] {
        let target = shoulder + dir * 1e300;
        let sol = common::reach(SolverKind::Improved.build().as_mut(), chain, target, &home);
        let arm_dir = (sol.effector_m - shoulder).normalize();
        assert!(
            arm_dir.angle_between(dir) < 1e-3,
            "leaning {arm_dir} for {dir}"
        );
        assert!(sol.error_m.is_finite() && sol.error_m > 9e299);
    }
}
