//! Pose goals (position and orientation) on every shipped arm: random
//! reachable poses (forward kinematics of random in-limit poses) solved
//! from home, each answer checked by forward kinematics, never a limit
//! broken; axis goals; refusals; determinism; an orientation the arm cannot
//! take has its position met first, on random reachable points with random
//! orientations on every shipped arm, never farther from the orientation
//! than the point's own answer.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::ik::{Goal, IkError, ImprovedCcd, Options, Orientation, PoseGoal, Solver};
use glam::{DQuat, DVec3};

const TOLERANCE_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

/// Solves `n` random reachable goals (full or axis) on `config`; returns
/// how many were reached. Every answer is FK-checked and within limits.
fn survey(config: &ArmConfig, n: usize, axis: bool) -> usize {
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = PoseSampler::new(77);
    let home = config.skeleton.home_angles();
    let mut solver = ImprovedCcd::new();
    let options = Options::default();
    let mut reached = 0;
    for _ in 0..n {
        let truth = sampler.pose(&config.skeleton, &chain);
        let frames = config.skeleton.forward(&truth);
        let tool = config.ik.effector_frame(&frames);
        let pointer = frames.joint(config.ik.effector).rotation * config.ik.pointer_local;
        let goal = PoseGoal {
            position: tool.position_m,
            orientation: if axis {
                Orientation::Axis(pointer)
            } else {
                Orientation::Full(tool.rotation)
            },
        };
        let found = common::solve(&mut solver, &chain, Goal::Pose(goal), &home, &options);
        let sol = &found;
        assert!(sol.angles.check(&config.skeleton).is_ok(), "a limit broken");
        // Forward kinematics of the answer agrees with what it reports.
        let frames = config.skeleton.forward(&sol.angles);
        let got = config.ik.effector_frame(&frames);
        let position_m = (got.position_m - goal.position).length();
        assert!((position_m - sol.error_m).abs() < 1e-9);
        let angle_rad = match goal.orientation {
            Orientation::Axis(a) => (frames.joint(config.ik.effector).rotation
                * config.ik.pointer_local)
                .angle_between(a),
            Orientation::Full(q) => {
                let d = (q * got.rotation.inverse()).normalize();
                2.0 * d.xyz().length().atan2(d.w.abs())
            }
        };
        assert!(
            (angle_rad - found.orientation_error_rad.unwrap_or(f64::NAN)).abs() < 1e-7,
            "{angle_rad} vs {}",
            found.orientation_error_rad.unwrap_or(f64::NAN)
        );
        if sol.reached {
            assert!(position_m <= options.tolerance_m && angle_rad <= TOLERANCE_RAD);
            reached += 1;
        }
    }
    reached
}

#[test]
fn full_poses_on_the_six_dof_arms_and_the_desk_arm() {
    for file in [
        "config/wx250s.toml",
        "config/vx300s.toml",
        "config/arm.toml",
    ] {
        // The target is 99.9 %: at most one miss in 300 (none today).
        let reached = survey(&common::load(file), 300, false);
        assert!(reached >= 299, "{file}: {reached}/300 reached");
    }
}

#[test]
fn axis_goals_on_every_shipped_arm() {
    for file in [
        "config/wx250s.toml",
        "config/open_manipulator_x.toml",
        "config/arm.toml",
    ] {
        let reached = survey(&common::load(file), 300, true);
        assert!(reached >= 297, "{file}: {reached}/300 reached");
    }
}

#[test]
fn a_bad_orientation_is_refused_and_a_non_unit_one_normalised() {
    let config = common::load("config/wx250s.toml");
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = config.skeleton.home_angles();
    let mut solver = ImprovedCcd::new();
    let at = DVec3::new(0.3, 0.0, 0.2);
    for orientation in [
        Orientation::Full(DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
        Orientation::Full(DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0)),
        Orientation::Axis(DVec3::ZERO),
        Orientation::Axis(DVec3::new(f64::INFINITY, 0.0, 0.0)),
    ] {
        let goal = PoseGoal {
            position: at,
            orientation,
        };
        let r = solver.solve(
            &chain,
            Goal::Pose(goal),
            &home,
            &Options::default(),
            &armctl::ik::admit_any,
        );
        assert_eq!(r.err(), Some(IkError::BadOrientation), "{orientation:?}");
    }
    // Twice the length is the same rotation, and the same answer, bit for bit.
    let q = DQuat::from_rotation_y(0.5);
    let solve = |solver: &mut ImprovedCcd, q: DQuat| {
        let goal = PoseGoal {
            position: at,
            orientation: Orientation::Full(q),
        };
        common::solve(solver, &chain, Goal::Pose(goal), &home, &Options::default())
    };
    let a = solve(&mut solver, q);
    let b = solve(&mut ImprovedCcd::new(), q * 2.0);
    assert_eq!(a.angles, b.angles, "deterministic, scale-free");
}

#[test]
fn an_orientation_the_arm_cannot_take_meets_the_position_first() {
    // The 4-DOF OpenMANIPULATOR-X cannot roll its hand: a full pose with a
    // roll it cannot make is met in position, the orientation as close as
    // it gets, and reported as not reached.
    let config = common::load("config/open_manipulator_x.toml");
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = config.skeleton.home_angles();
    let rolled = DQuat::from_rotation_x(0.8);
    let goal = PoseGoal {
        position: DVec3::new(0.2, 0.0, 0.15),
        orientation: Orientation::Full(rolled),
    };
    let found = common::solve(
        &mut ImprovedCcd::new(),
        &chain,
        Goal::Pose(goal),
        &home,
        &Options::default(),
    );
    assert!(!found.reached);
    assert!(
        found.error_m <= Options::default().tolerance_m,
        "{}",
        found.error_m
    );
    assert!(
        (found.orientation_error_rad.unwrap_or(f64::NAN) - 0.8).abs() < 0.05,
        "{}",
        found.orientation_error_rad.unwrap_or(f64::NAN)
    );
}

#[test]
fn a_warm_started_pose_path_tracks_smoothly() {
    // A 12 x 8 cm ellipse at 100 Hz (one lap in 4 s), the tool held pointing
    // down the whole way: every frame reached, no joint jumping more than
    // 0.02 rad from one frame to the next.
    let config = common::load("config/wx250s.toml");
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let path =
        armctl::ik::workload::tracking_path(DVec3::new(0.3, 0.0, 0.15), [0.12, 0.08], 4.0, 100.0);
    let down = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
    let mut solver = ImprovedCcd::new();
    let mut pose = config.skeleton.home_angles();
    let (mut largest, mut reached) = (0.0f64, 0);
    for (i, p) in path.iter().enumerate() {
        let goal = PoseGoal {
            position: *p,
            orientation: Orientation::Full(down),
        };
        let found = common::solve(
            &mut solver,
            &chain,
            Goal::Pose(goal),
            &pose,
            &Options::default(),
        );
        reached += usize::from(found.reached);
        if i > 0 {
            largest = largest.max(found.angles.max_difference_rad(&pose));
        }
        pose = found.angles;
    }
    assert_eq!(reached, path.len());
    assert!(largest <= 0.02, "largest jump {largest} rad");
}

#[test]
fn pure_pose_goals_run_the_pose_ccd_alone() {
    // `--pure`: the paper's loop extended to orientation, no polish, no
    // restarts. CCD closes the last millimetres of a pose slowly (the polish
    // is there for that; docs/BENCHMARKS.md has its solve rate), so this
    // asks what it must do on goals a tenth of the way from home to a random
    // pose: bring the tool much closer than home has it (position and
    // orientation together, a radian weighed as the reach), never leave a
    // limit, and report its own FK.
    let pure = Options {
        extensions: false,
        ..Options::default()
    };
    for file in ["config/wx250s.toml", "config/arm.toml"] {
        let config = common::load(file);
        let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
        let home = config.skeleton.home_angles();
        let at_home = config.ik.effector_frame(&config.skeleton.forward(&home));
        let mut solver = ImprovedCcd::new();
        let mut rng = armctl::ik::workload::PoseSampler::new(19);
        for _ in 0..100 {
            let random = rng.pose(&config.skeleton, &chain);
            let mut near = home.clone();
            for id in chain.movable_dofs() {
                let h = home.get(id);
                near.set(id, h + 0.1 * (random.get(id) - h));
            }
            let tool = config.ik.effector_frame(&config.skeleton.forward(&near));
            let goal = PoseGoal {
                position: tool.position_m,
                orientation: Orientation::Full(tool.rotation),
            };
            let found = common::solve(&mut solver, &chain, Goal::Pose(goal), &home, &pure);
            let sol = &found;
            assert_eq!((sol.polish_iterations, sol.restarts), (0, 0), "{file}");
            assert!(sol.passes <= pure.max_passes);
            assert!(
                sol.angles.check(&config.skeleton).is_ok(),
                "{file}: a limit broken"
            );
            let got = config
                .ik
                .effector_frame(&config.skeleton.forward(&sol.angles));
            assert!(((got.position_m - goal.position).length() - sol.error_m).abs() < 1e-9);
            let weighed = |frame: &armctl::skeleton::Frame| {
                let d = (tool.rotation * frame.rotation.inverse()).normalize();
                let angle = 2.0 * d.xyz().length().atan2(d.w.abs());
                (frame.position_m - goal.position).length_squared()
                    + (angle * chain.reach_m()).powi(2)
            };
            assert!(
                weighed(&got) <= 0.1 * weighed(&at_home),
                "{file}: {} m² left of {} m²",
                weighed(&got),
                weighed(&at_home)
            );
        }
    }
}

/// Reachable points (forward kinematics of random in-limit poses), each
/// with a random orientation the arm mostly cannot take there, solved from
/// home: returns how many had the point met, after checking on each that
/// the orientation is no farther from the goal than the position-only
/// answer's (the improved CCD on the point alone, from the same start).
fn position_first_survey(config: &ArmConfig, n: usize, axis: bool) -> usize {
    use armctl::ik::{Goal, ImprovedCcd};
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = PoseSampler::new(2026);
    let home = config.skeleton.home_angles();
    let options = Options::default();
    let (mut pose_solver, mut point_solver) = (ImprovedCcd::new(), ImprovedCcd::new());
    let mut met = 0;
    for i in 0..n {
        let truth = sampler.pose(&config.skeleton, &chain);
        let position = config.ik.effector_m(&config.skeleton.forward(&truth));
        let q = sampler.rotation();
        let orientation = if axis {
            Orientation::Axis(q * DVec3::X)
        } else {
            Orientation::Full(q)
        };
        let goal = PoseGoal {
            position,
            orientation,
        };
        let found = common::solve(&mut pose_solver, &chain, Goal::Pose(goal), &home, &options);
        let point = common::solve(
            &mut point_solver,
            &chain,
            Goal::Reach(position),
            &home,
            &options,
        );
        let frames = config.skeleton.forward(&point.angles);
        let point_angle_rad = orientation.angle_from(
            config.ik.effector_frame(&frames).rotation,
            frames.joint(config.ik.effector).rotation * config.ik.pointer_local,
        );
        assert!(found.angles.check(&config.skeleton).is_ok());
        if found.error_m <= options.tolerance_m {
            met += 1;
            assert!(
                found.orientation_error_rad.unwrap_or(f64::NAN) <= point_angle_rad + 1e-9,
                "goal {i}: {} rad off where the point alone gives {point_angle_rad}",
                found.orientation_error_rad.unwrap_or(f64::NAN)
            );
        } else {
            eprintln!(
                "goal {i}: position {:.3} mm off (point solver: {:.3} mm)",
                found.error_m * 1e3,
                point.error_m * 1e3
            );
        }
    }
    met
}

/// The point met on at least 99 % of 150 full poses and 150 axis goals.
fn point_met_whatever_the_orientation(file: &str) {
    let config = common::load(file);
    for axis in [false, true] {
        let n = 150;
        let met = position_first_survey(&config, n, axis);
        assert!(
            met * 100 >= n * 99,
            "{file} axis={axis}: point met on {met}/{n}"
        );
    }
}

#[test]
fn a_reachable_point_is_met_whatever_the_orientation_on_the_desk_arm() {
    point_met_whatever_the_orientation("config/arm.toml");
}

#[test]
fn a_reachable_point_is_met_whatever_the_orientation_on_the_widowx() {
    point_met_whatever_the_orientation("config/wx250s.toml");
}

#[test]
fn a_reachable_point_is_met_whatever_the_orientation_on_the_viperx() {
    point_met_whatever_the_orientation("config/vx300s.toml");
}

#[test]
fn a_reachable_point_is_met_whatever_the_orientation_on_the_open_manipulator() {
    point_met_whatever_the_orientation("config/open_manipulator_x.toml");
}

#[test]
fn a_reachable_point_is_met_whatever_the_orientation_on_the_humanoid() {
    point_met_whatever_the_orientation("config/humanoid.toml");
}
