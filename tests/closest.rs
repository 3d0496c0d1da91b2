//! A target out of reach gets the closest point the arm's limits allow:
//! on 300 random targets 0.7–3 m away, the desk arm's answer is never more
//! than 5 mm farther from the target than the best of 20,000 random
//! in-limit poses (a sampled lower bound), and it is reported not reached.

mod common;

use armctl::ik::workload::PoseSampler;
use armctl::ik::SolverKind;
use glam::DVec3;

#[test]
fn an_unreachable_target_gets_the_closest_pose_the_limits_allow() {
    let config = common::arm();
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = PoseSampler::new(11);
    let samples: Vec<DVec3> = (0..20_000)
        .map(|_| {
            let p = sampler.pose(&config.skeleton, &chain);
            chain.effector_m(&config.skeleton.forward(&p))
        })
        .collect();
    let mut solver = SolverKind::Improved.build();
    let home = config.skeleton.home_angles();
    let mut rng = PoseSampler::new(5);
    let mut worst_gap_m = 0.0f64;
    for n in 0..300 {
        let dir = DVec3::new(
            rng.unit() * 2.0 - 1.0,
            rng.unit() * 2.0 - 1.0,
            rng.unit() * 2.0 - 1.0,
        )
        .normalize();
        let target = DVec3::new(0.0, 0.0, 0.1) + dir * (0.7 + rng.unit() * 2.3);
        let sol = common::reach(solver.as_mut(), &chain, target, &home);
        assert!(!sol.reached, "target {n} is out of reach");
        assert!(sol.angles.check(&config.skeleton).is_ok());
        let bound = samples
            .iter()
            .map(|p| (*p - target).length())
            .fold(f64::INFINITY, f64::min);
        let gap = sol.error_m - bound;
        worst_gap_m = worst_gap_m.max(gap);
        assert!(
            gap <= 5e-3,
            "target {n}: {:.1} mm farther than a sampled pose",
            gap * 1e3
        );
    }
    eprintln!("worst gap {:.2} mm", worst_gap_m * 1e3);
}
