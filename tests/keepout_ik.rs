//! Keep-out zones as constraints of the solvers: `solve` with an admit check takes as
//! met only an answer the check admits, and its restarts look for one.
//! Measured on targets whose plain answer enters a zone: how many get an
//! answer that keeps out instead.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::ik::{Goal, ImprovedCcd, Options, Orientation, PoseGoal, Solver, SolverKind};
use armctl::workspace::{KeepOutBox, Workspace};
use glam::DVec3;

/// A floor at the base and one box.
fn with_zones(mut config: ArmConfig, min: [f64; 3], max: [f64; 3]) -> ArmConfig {
    config.workspace = Workspace {
        floor_z_m: Some(0.0),
        boxes: vec![KeepOutBox {
            name: "block".into(),
            min_m: DVec3::from_array(min),
            max_m: DVec3::from_array(max),
        }],
    };
    config
}

/// Of the targets whose plain answer is reached but enters a zone: how many
/// there were, and how many `solve` with the zones' check answered outside the zones.
fn rescued(config: &ArmConfig, n: usize, pose: bool) -> (usize, usize) {
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = config.skeleton.home_angles();
    let options = Options::default();
    let mut sampler = PoseSampler::new(41);
    let mut point = SolverKind::Improved.build();
    let mut poses = ImprovedCcd::new();
    let admits = |p: &armctl::skeleton::JointAngles| config.keeps_out(p);
    let (mut crossing, mut kept) = (0, 0);
    for _ in 0..n {
        let truth = sampler.pose(&config.skeleton, &chain);
        // Only goals that some pose reaches outside the zones.
        if !config.keeps_out(&truth) {
            continue;
        }
        let tool = config.ik.effector_frame(&config.skeleton.forward(&truth));
        let goal = PoseGoal {
            position: tool.position_m,
            orientation: Orientation::Full(tool.rotation),
        };
        let (plain, admitted) = if pose {
            let a = poses.solve(
                &chain,
                Goal::Pose(goal),
                &home,
                &options,
                &armctl::ik::admit_any,
            );
            let b = poses.solve(&chain, Goal::Pose(goal), &home, &options, &admits);
            let a = a.unwrap_or_else(|e| panic!("{e}"));
            let b = b.unwrap_or_else(|e| panic!("{e}"));
            (a, b)
        } else {
            let g = Goal::Reach(tool.position_m);
            let a = point.solve(&chain, g, &home, &options, &armctl::ik::admit_any);
            let b = point.solve(&chain, g, &home, &options, &admits);
            (
                a.unwrap_or_else(|e| panic!("{e}")),
                b.unwrap_or_else(|e| panic!("{e}")),
            )
        };
        if plain.reached && !config.keeps_out(&plain.angles) {
            crossing += 1;
            assert!(admitted.angles.check(&config.skeleton).is_ok());
            kept += usize::from(admitted.reached && config.keeps_out(&admitted.angles));
        }
        // An answer the plain solve keeps out is the same answer.
        if plain.reached && config.keeps_out(&plain.angles) {
            assert_eq!(plain.angles, admitted.angles);
        }
    }
    (crossing, kept)
}

#[test]
fn point_goals_look_again_for_an_answer_outside_the_zones() {
    let config = with_zones(common::arm(), [0.05, -0.15, 0.0], [0.2, 0.15, 0.12]);
    let (crossing, kept) = rescued(&config, 2_000, false);
    println!("desk arm, points: {kept} of {crossing} kept out");
    assert!(
        crossing >= 20,
        "only {crossing} plain answers crossed a zone"
    );
    assert!(kept * 10 >= crossing * 9, "{kept} of {crossing}");
}

#[test]
fn pose_goals_look_again_for_an_answer_outside_the_zones() {
    let config = with_zones(
        common::load("config/wx250s.toml"),
        [-0.1, -0.3, 0.25],
        [0.1, 0.3, 0.6],
    );
    let (crossing, kept) = rescued(&config, 2_000, true);
    println!("WidowX, poses: {kept} of {crossing} kept out");
    assert!(
        crossing >= 20,
        "only {crossing} plain answers crossed a zone"
    );
    assert!(kept * 10 >= crossing * 9, "{kept} of {crossing}");
}

/// Reachable points near the shipped floor, each with a random
/// orientation the arm mostly cannot take there, through the safe path
/// (`Planner`, the config's own zones): wherever the point alone has an
/// answer that keeps out, the pose goal is never refused for a zone, and
/// its answer's orientation is never farther from the goal's than the
/// point's own answer leaves it. Returns how many such goals were tried.
fn the_point_is_the_floor_of_a_pose_goal(file: &str, n: usize) -> usize {
    use armctl::motion::Planner;
    let config = common::load(file);
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = config.skeleton.home_angles();
    let mut planner = Planner::new(&config).unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = PoseSampler::new(2027);
    let floor = config.workspace.floor_z_m.unwrap_or(0.0);
    let mut tried = 0;
    while tried < n {
        let truth = sampler.pose(&config.skeleton, &chain);
        let position = config.ik.effector_m(&config.skeleton.forward(&truth));
        // Near the floor: where the zones bite.
        if position.z < floor || position.z > floor + 0.08 {
            continue;
        }
        let Ok(point) = planner.plan(Goal::Reach(position), &home) else {
            continue;
        };
        if !point.reached {
            continue;
        }
        tried += 1;
        let orientation = Orientation::Full(sampler.rotation());
        let frames = config.skeleton.forward(&point.angles);
        let point_off = orientation.angle_from(
            config.ik.effector_frame(&frames).rotation,
            frames.joint(config.ik.effector).rotation * config.ik.pointer_local,
        );
        let goal = Goal::Pose(PoseGoal {
            position,
            orientation,
        });
        let found = planner
            .plan(goal, &home)
            .unwrap_or_else(|e| panic!("{file}: goal {tried} at {position}: {e}"));
        assert!(config.keeps_out(&found.angles), "{file}: goal {tried}");
        assert!(
            found.position_met,
            "{file}: goal {tried}: {:.3} mm",
            found.error_m * 1e3
        );
        let frames = config.skeleton.forward(&found.angles);
        let found_off = orientation.angle_from(
            config.ik.effector_frame(&frames).rotation,
            frames.joint(config.ik.effector).rotation * config.ik.pointer_local,
        );
        assert!(
            found_off <= point_off + 1e-6,
            "{file}: goal {tried}: {:.2}° off, the point alone {:.2}°",
            found_off.to_degrees(),
            point_off.to_degrees()
        );
    }
    tried
}

#[test]
fn near_the_shipped_floor_a_pose_goal_is_no_worse_than_its_point_on_the_open_manipulator() {
    assert_eq!(
        the_point_is_the_floor_of_a_pose_goal("config/open_manipulator_x.toml", 150),
        150
    );
}

#[test]
fn near_the_shipped_floor_a_pose_goal_is_no_worse_than_its_point_on_the_widowx() {
    assert_eq!(
        the_point_is_the_floor_of_a_pose_goal("config/wx250s.toml", 150),
        150
    );
}

/// The planner's keep-out check (its frames kept for their buffers) admits
/// exactly what the config's own check does: the same answers, target by
/// target, as the solver handed `ArmConfig::keeps_out`.
#[test]
fn the_planners_buffered_check_gives_the_configs_answers() {
    use armctl::ik::workload::PoseSampler;
    let cfg = common::arm();
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut planner = armctl::motion::Planner::new(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let options = planner.options().clone();
    let mut solver = planner.solver().build();
    let home = cfg.skeleton.home_angles();
    let mut compared = 0;
    for (_, t) in PoseSampler::new(7).reachable(&cfg.skeleton, &chain, 300) {
        let Ok(ours) = planner.plan(armctl::ik::Goal::Reach(t), &home) else {
            continue;
        };
        let theirs = solver
            .solve(&chain, armctl::ik::Goal::Reach(t), &home, &options, &|p| {
                cfg.keeps_out(p)
            })
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ours.angles, theirs.angles, "target {t}");
        compared += 1;
    }
    assert!(compared > 100, "only {compared} targets compared");
}
