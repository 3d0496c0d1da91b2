//! IK benchmarks on the default arm.
//!
//! First a survey: 10,000 seeded random reachable targets (forward
//! kinematics of uniformly random in-limit poses), each solved from home at
//! 0.1 mm and timed on its own (the fastest of three runs), giving the solve rate, median and p99 time,
//! and mean passes per solver; then tracking of a smooth path at 100 Hz, warm
//! started. Then criterion measures the mean time per solve of the same
//! workloads. Single-threaded throughout.

use armctl::config::ArmConfig;
use armctl::ik::workload::{tracking_path, PoseSampler};
use armctl::ik::{Chain, Goal, Options, SolverKind};
use armctl::skeleton::JointAngles;
use criterion::Criterion;
use glam::DVec3;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const TARGETS: usize = 10_000;
const SEED: u64 = 2003;
/// Timed runs per target in the survey.
const REPEATS: usize = 3;

/// A solver set-up to compare.
struct Variant {
    label: &'static str,
    kind: SolverKind,
    options: Options,
}

fn variants() -> Vec<Variant> {
    let with = |max_passes, extensions| Options {
        max_passes,
        extensions,
        ..Options::default()
    };
    vec![
        Variant {
            label: "improved (extended)",
            kind: SolverKind::Improved,
            options: with(100, true),
        },
        Variant {
            label: "improved (pure), 100 passes",
            kind: SolverKind::Improved,
            options: with(100, false),
        },
        Variant {
            label: "improved (pure), 500 passes",
            kind: SolverKind::Improved,
            options: with(500, false),
        },
        Variant {
            label: "ccd, 100 passes",
            kind: SolverKind::Ccd,
            options: with(100, false),
        },
        Variant {
            label: "ccd, 500 passes",
            kind: SolverKind::Ccd,
            options: with(500, false),
        },
    ]
}

/// Laps of the tracking path.
const LAPS: usize = 10;

/// The tracking path: a tilted ellipse of 12 × 8 cm around a point in front
/// of the arm, one lap in 4 s, at 100 Hz (peak speed about 0.2 m/s), driven
/// round ten times (redundancy could let the pose drift from lap to lap).
fn path() -> Vec<DVec3> {
    let lap = tracking_path(DVec3::new(0.28, 0.0, 0.25), [0.12, 0.08], 4.0, 100.0);
    let mut frames = lap.clone();
    for _ in 1..LAPS {
        frames.extend_from_slice(&lap[1..]);
    }
    frames
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

fn survey(cfg: &ArmConfig, chain: &Chain, targets: &[(JointAngles, DVec3)]) {
    let home = cfg.skeleton.home_angles();
    println!("| solver | solved | median µs | p99 µs | mean passes | tracking: frames reached | mean µs/frame | largest jump rad | limit violations |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for v in variants() {
        let mut solver = v.kind.build();
        // Warm caches, branch predictors and the clock on one round first.
        for (_, t) in targets {
            let _ = solver.solve(
                chain,
                Goal::Reach(*t),
                &home,
                &v.options,
                &armctl::ik::admit_any,
            );
        }
        let mut micros = Vec::with_capacity(targets.len());
        let (mut solved, mut passes, mut violations) = (0usize, 0u64, 0usize);
        for (_, t) in targets {
            // The fastest of three runs: the solve's own cost, without the
            // preemptions and interrupts a shared machine adds at random.
            let mut fastest = f64::INFINITY;
            let mut sol = None;
            for _ in 0..REPEATS {
                let t0 = Instant::now();
                let s = solver.solve(
                    chain,
                    Goal::Reach(*t),
                    &home,
                    &v.options,
                    &armctl::ik::admit_any,
                );
                fastest = fastest.min(t0.elapsed().as_secs_f64() * 1e6);
                sol = Some(s);
            }
            micros.push(fastest);
            let Some(Ok(sol)) = sol else { continue };
            solved += usize::from(sol.reached);
            passes += u64::from(sol.passes);
            violations += usize::from(sol.angles.check(&cfg.skeleton).is_err());
        }
        micros.sort_by(f64::total_cmp);

        let frames = path();
        let mut start = home.clone();
        let (mut reached, mut largest_jump, mut frame_micros) = (0usize, 0.0f64, 0.0);
        for (i, t) in frames.iter().enumerate() {
            let t0 = Instant::now();
            let Ok(sol) = solver.solve(
                chain,
                Goal::Reach(*t),
                &start,
                &v.options,
                &armctl::ik::admit_any,
            ) else {
                continue;
            };
            frame_micros += t0.elapsed().as_secs_f64() * 1e6;
            reached += usize::from(sol.reached);
            violations += usize::from(sol.angles.check(&cfg.skeleton).is_err());
            // Frame 0 moves from home onto the path; jumps count from frame 1.
            if i > 0 {
                largest_jump = largest_jump.max(sol.angles.max_difference_rad(&start));
            }
            start = sol.angles;
        }
        println!(
            "| {} | {:.2} % | {:.1} | {:.1} | {:.1} | {}/{} | {:.1} | {:.4} | {} |",
            v.label,
            100.0 * solved as f64 / targets.len() as f64,
            percentile(&micros, 0.5),
            percentile(&micros, 0.99),
            passes as f64 / targets.len() as f64,
            reached,
            frames.len(),
            frame_micros / frames.len() as f64,
            largest_jump,
            violations
        );
    }
    println!();
}

/// The arms `armctl` ships, each surveyed with the improved solver.
const ARMS: [&str; 4] = [
    "config/arm.toml",
    "config/wx250s.toml",
    "config/vx300s.toml",
    "config/open_manipulator_x.toml",
];

/// Per shipped arm: 10,000 seeded random reachable targets solved from home
/// at 0.1 mm by the improved solver (extended), each timed on its own (the
/// fastest of three runs).
fn arms_survey() {
    println!("| arm | DOFs | solved | median µs | p99 µs | slowest µs | limit violations |");
    println!("|---|---|---|---|---|---|---|");
    for relative in ARMS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
        let cfg = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        let targets = PoseSampler::new(SEED).reachable(&cfg.skeleton, &chain, TARGETS);
        let home = cfg.skeleton.home_angles();
        let options = Options::default();
        let mut solver = SolverKind::Improved.build();
        let mut micros = Vec::with_capacity(targets.len());
        let (mut solved, mut violations) = (0usize, 0usize);
        for (_, t) in &targets {
            let mut fastest = f64::INFINITY;
            let mut sol = None;
            for _ in 0..REPEATS {
                let t0 = Instant::now();
                let s = solver.solve(
                    &chain,
                    Goal::Reach(*t),
                    &home,
                    &options,
                    &armctl::ik::admit_any,
                );
                fastest = fastest.min(t0.elapsed().as_secs_f64() * 1e6);
                sol = Some(s);
            }
            micros.push(fastest);
            let Some(Ok(sol)) = sol else { continue };
            solved += usize::from(sol.reached);
            violations += usize::from(sol.angles.check(&cfg.skeleton).is_err());
        }
        micros.sort_by(f64::total_cmp);
        println!(
            "| {} | {} | {:.2} % | {:.1} | {:.1} | {:.0} | {} |",
            relative,
            chain.movable_dofs().len(),
            100.0 * solved as f64 / targets.len() as f64,
            percentile(&micros, 0.5),
            percentile(&micros, 0.99),
            micros.last().copied().unwrap_or(0.0),
            violations
        );
    }
    println!();
}

/// Per arm: 2,000 seeded random reachable poses (position and the tool's
/// full orientation, from FK of random in-limit poses) solved from home at
/// 0.1 mm / 0.1°, each timed on its own (the fastest of three runs).
fn pose_survey() {
    use armctl::ik::{ImprovedCcd, Orientation, PoseGoal, Solver};
    const POSES: usize = 2_000;
    println!("| arm | goal | solved | median µs | p99 µs | slowest µs | limit violations |");
    println!("|---|---|---|---|---|---|---|");
    for relative in ARMS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
        let cfg = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        // A 4-DOF arm cannot take every orientation: it is surveyed with
        // axis goals (5 constraints) instead.
        let full = chain.movable_dofs().len() >= 6;
        for (label, options) in [
            ("", Options::default()),
            (
                ", pose CCD alone (--pure)",
                Options {
                    extensions: false,
                    ..Options::default()
                },
            ),
        ] {
            let mut sampler = PoseSampler::new(SEED);
            let home = cfg.skeleton.home_angles();
            let mut solver = ImprovedCcd::new();
            let mut micros = Vec::with_capacity(POSES);
            let (mut solved, mut violations) = (0usize, 0usize);
            for _ in 0..POSES {
                let truth = sampler.pose(&cfg.skeleton, &chain);
                let frames = cfg.skeleton.forward(&truth);
                let tool = cfg.ik.effector_frame(&frames);
                let goal = PoseGoal {
                    position: tool.position_m,
                    orientation: if full {
                        Orientation::Full(tool.rotation)
                    } else {
                        Orientation::Axis(
                            frames.joint(cfg.ik.effector).rotation * cfg.ik.pointer_local,
                        )
                    },
                };
                let mut fastest = f64::INFINITY;
                let mut sol = None;
                for _ in 0..REPEATS {
                    let t0 = Instant::now();
                    let s = solver.solve(
                        &chain,
                        Goal::Pose(goal),
                        &home,
                        &options,
                        &armctl::ik::admit_any,
                    );
                    fastest = fastest.min(t0.elapsed().as_secs_f64() * 1e6);
                    sol = Some(s);
                }
                micros.push(fastest);
                let Some(Ok(sol)) = sol else { continue };
                solved += usize::from(sol.reached);
                violations += usize::from(sol.angles.check(&cfg.skeleton).is_err());
            }
            micros.sort_by(f64::total_cmp);
            println!(
                "| {} | {}{label} | {:.2} % | {:.1} | {:.1} | {:.0} | {} |",
                relative,
                if full { "full pose" } else { "axis" },
                100.0 * solved as f64 / POSES as f64,
                percentile(&micros, 0.5),
                percentile(&micros, 0.99),
                micros.last().copied().unwrap_or(0.0),
                violations
            );
        }
    }
    println!();
}

/// Per arm: 1,000 seeded reachable points (FK of random in-limit poses),
/// each with a random orientation (uniform over rotations; for axis goals
/// its x axis), which the arm mostly cannot take there, solved from home at
/// 0.1 mm / 0.1°: how often the point is met, the time, and the orientation
/// error against the position-only answer's (the improved CCD on the point
/// alone, from home).
fn position_first_survey() {
    use armctl::ik::{ImprovedCcd, Orientation, PoseGoal, Solver};
    const GOALS: usize = 1_000;
    println!(
        "| arm | goal | point met | median µs | p99 µs | orientation error, mean ° | position-only answer's, mean ° | worse than it |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for relative in ARMS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
        let cfg = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        let options = Options::default();
        for axis in [false, true] {
            let mut sampler = PoseSampler::new(SEED);
            let home = cfg.skeleton.home_angles();
            let (mut solver, mut point) = (ImprovedCcd::new(), ImprovedCcd::new());
            let mut micros = Vec::with_capacity(GOALS);
            let (mut met, mut worse) = (0usize, 0usize);
            let (mut sum_deg, mut sum_point_deg) = (0.0, 0.0);
            for _ in 0..GOALS {
                let truth = sampler.pose(&cfg.skeleton, &chain);
                let position = cfg.ik.effector_m(&cfg.skeleton.forward(&truth));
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
                let t0 = Instant::now();
                let found = solver.solve(
                    &chain,
                    Goal::Pose(goal),
                    &home,
                    &options,
                    &armctl::ik::admit_any,
                );
                micros.push(t0.elapsed().as_secs_f64() * 1e6);
                let Ok(found) = found else { continue };
                let Ok(alone) = point.solve(
                    &chain,
                    Goal::Reach(position),
                    &home,
                    &options,
                    &armctl::ik::admit_any,
                ) else {
                    continue;
                };
                let frames = cfg.skeleton.forward(&alone.angles);
                let alone_rad = orientation.angle_from(
                    cfg.ik.effector_frame(&frames).rotation,
                    frames.joint(cfg.ik.effector).rotation * cfg.ik.pointer_local,
                );
                met += usize::from(found.error_m <= options.tolerance_m);
                worse +=
                    usize::from(found.orientation_error_rad.unwrap_or(f64::NAN) > alone_rad + 1e-9);
                sum_deg += found.orientation_error_rad.unwrap_or(f64::NAN).to_degrees();
                sum_point_deg += alone_rad.to_degrees();
            }
            micros.sort_by(f64::total_cmp);
            println!(
                "| {relative} | {} | {:.1} % | {:.0} | {:.0} | {:.1} | {:.1} | {worse} |",
                if axis { "axis" } else { "full pose" },
                100.0 * met as f64 / GOALS as f64,
                percentile(&micros, 0.5),
                percentile(&micros, 0.99),
                sum_deg / GOALS as f64,
                sum_point_deg / GOALS as f64,
            );
        }
    }
    println!();
}

/// armctl's pose solver and a peer, side by side on the same targets: the
/// `k` crate's Jacobian solver (a Rust kinematics library that loads the
/// maker's URDF itself), both from the zero pose at 0.1 mm and 0.1°, on the
/// two 6-DOF Interbotix arms.
fn peer_survey() {
    use armctl::ik::{ImprovedCcd, Orientation, PoseGoal, Solver};
    use k::nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
    use k::InverseKinematicsSolver;
    const POSES: usize = 1_000;
    println!("| arm | solver | solved | median µs | p99 µs |");
    println!("|---|---|---|---|---|");
    for (config, urdf, tip, base) in [
        (
            "config/wx250s.toml",
            "tests/robots/wx250s.urdf",
            "ee_gripper",
            "wx250s/base_link",
        ),
        (
            "config/vx300s.toml",
            "tests/robots/vx300s.urdf",
            "ee_gripper",
            "vx300s/base_link",
        ),
    ] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let cfg = ArmConfig::load(&root.join(config)).unwrap_or_else(|e| panic!("{e}"));
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        let mut sampler = PoseSampler::new(SEED);
        let goals: Vec<PoseGoal> = (0..POSES)
            .map(|_| {
                let truth = sampler.pose(&cfg.skeleton, &chain);
                let tool = cfg.ik.effector_frame(&cfg.skeleton.forward(&truth));
                PoseGoal {
                    position: tool.position_m,
                    orientation: Orientation::Full(tool.rotation),
                }
            })
            .collect();
        let tolerance_rad = 0.1f64.to_radians();
        // armctl.
        let home = cfg.skeleton.home_angles();
        let options = Options::default();
        let mut solver = ImprovedCcd::new();
        let mut micros = Vec::with_capacity(POSES);
        let mut solved = 0usize;
        for goal in &goals {
            let t0 = Instant::now();
            let found = solver.solve(
                &chain,
                Goal::Pose(*goal),
                &home,
                &options,
                &armctl::ik::admit_any,
            );
            micros.push(t0.elapsed().as_secs_f64() * 1e6);
            solved += usize::from(found.is_ok_and(|f| f.reached));
        }
        micros.sort_by(f64::total_cmp);
        println!(
            "| {config} | armctl (improved CCD + 6-D polish) | {:.2} % | {:.1} | {:.1} |",
            100.0 * solved as f64 / POSES as f64,
            percentile(&micros, 0.5),
            percentile(&micros, 0.99)
        );
        // k, on the URDF.
        let robot =
            k::Chain::<f64>::from_urdf_file(root.join(urdf)).unwrap_or_else(|e| panic!("{e}"));
        let end = robot
            .iter()
            .find(|n| n.joint().name.ends_with(tip))
            .unwrap_or_else(|| panic!("no joint {tip}"));
        let arm = k::SerialChain::from_end(end);
        let peer = k::JacobianIkSolver::new(1e-4, tolerance_rad, 0.5, 100);
        // From the zero pose, as the figures to beat were taken; and, as
        // k's undamped Jacobian cannot invert there (the wrist's two rolls
        // line up: InverseMatrixError), from every joint at 0.1 rad too.
        for (label, start) in [("from zero", 0.0), ("from 0.1 rad", 0.1)] {
            let seed = vec![start; arm.dof()];
            let mut micros = Vec::with_capacity(POSES);
            let mut solved = 0usize;
            for goal in &goals {
                let Orientation::Full(q) = goal.orientation else {
                    continue;
                };
                let target = Isometry3::from_parts(
                    Translation3::new(goal.position.x, goal.position.y, goal.position.z),
                    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
                );
                let _ = arm.set_joint_positions(&seed);
                let t0 = Instant::now();
                let ok = peer.solve(&arm, &target).is_ok();
                micros.push(t0.elapsed().as_secs_f64() * 1e6);
                solved += usize::from(ok);
            }
            micros.sort_by(f64::total_cmp);
            println!(
                "| {config} | k 0.31 JacobianIkSolver, {label} | {:.2} % | {:.1} | {:.1} |",
                100.0 * solved as f64 / POSES as f64,
                percentile(&micros, 0.5),
                percentile(&micros, 0.99)
            );
        }
        let ee_link = format!("{}/{tip}_link", base.split('/').next().unwrap_or(""));
        match optik_peer(&root.join(urdf), base, &ee_link, &goals) {
            Ok((solved, mut micros)) => {
                micros.sort_by(f64::total_cmp);
                println!(
                    "| {config} | optik 0.5 (optik-py), from zero, 1 thread | {:.2} % | {:.1} | {:.1} |",
                    100.0 * solved as f64 / micros.len().max(1) as f64,
                    percentile(&micros, 0.5),
                    percentile(&micros, 0.99)
                );
            }
            Err(why) => println!("| {config} | optik: not run ({why}) | | | |"),
        }
    }
    println!();
}

/// Runs the optik peer (`benches/peer_optik.py`, optik-py from PyPI) on
/// `goals`: how many it reached and the time of each solve, microseconds.
fn optik_peer(
    urdf: &Path,
    base: &str,
    ee: &str,
    goals: &[armctl::ik::PoseGoal],
) -> Result<(usize, Vec<f64>), String> {
    use armctl::ik::Orientation;
    use std::io::Write;
    use std::process::{Command, Stdio};
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/peer_optik.py");
    let mut child = Command::new("python3")
        .arg(script)
        .arg(urdf)
        .arg(base)
        .arg(ee)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("python3: {e}"))?;
    let mut input = String::new();
    for goal in goals {
        let Orientation::Full(q) = goal.orientation else {
            continue;
        };
        let m = glam::DMat3::from_quat(q);
        let p = goal.position;
        for (row, t) in [(m.row(0), p.x), (m.row(1), p.y), (m.row(2), p.z)] {
            input.push_str(&format!("{} {} {} {} ", row.x, row.y, row.z, t));
        }
        input.push_str("0 0 0 1\n");
    }
    child
        .stdin
        .take()
        .ok_or("no stdin")?
        .write_all(input.as_bytes())
        .map_err(|e| e.to_string())?;
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(err.lines().last().unwrap_or("failed").to_string());
    }
    let mut solved = 0;
    let mut micros = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let mut f = line.split_whitespace();
        solved += usize::from(f.next() == Some("1"));
        micros.push(f.next().and_then(|t| t.parse().ok()).unwrap_or(f64::NAN));
    }
    Ok((solved, micros))
}

/// The desk arm's config and its IK chain.
fn desk_arm() -> (ArmConfig, Chain) {
    let cfg = match ArmConfig::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/arm.toml"
    ))) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    let chain = match cfg.chain() {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    (cfg, chain)
}

/// Targets in the command line's survey.
const CLI_TARGETS: usize = 2_000;

/// What `armctl solve -` costs a target against the solver alone: on the
/// desk arm, 2,000 seeded random reachable targets outside the keep-out
/// zones (as a user's would be), each solved from home
/// at 0.1 mm and timed as the command times it (`micros`: the planner's
/// checks, the solve admitting only poses that keep out of the zones, the
/// answer checked), beside the same solver with every pose admitted and
/// with the keep-out check alone. Median and p99 of each target's fastest
/// of three runs.
fn cli_survey() {
    let (cfg, chain) = desk_arm();
    // Reachable targets the safe path takes: the pose that reached each
    // keeps out of the zones (the floor), so no target is refused unsolved.
    let targets: Vec<(JointAngles, DVec3)> = PoseSampler::new(SEED)
        .reachable(&cfg.skeleton, &chain, 4 * CLI_TARGETS)
        .into_iter()
        .filter(|(pose, t)| cfg.keeps_out(pose) && armctl::motion::check_target(&cfg, *t).is_ok())
        .take(CLI_TARGETS)
        .collect();
    assert_eq!(
        targets.len(),
        CLI_TARGETS,
        "too few targets outside the zones"
    );
    let home = cfg.skeleton.home_angles();
    let mut planner = match armctl::motion::Planner::new(&cfg) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    planner.options_mut().tolerance_m = 1e-4;
    let options = planner.options().clone();
    // The planner's own solver, so the rows differ by the checks alone.
    let mut solver = planner.solver().build();
    let time = |f: &mut dyn FnMut(DVec3)| -> (f64, f64) {
        for (_, t) in &targets {
            f(*t);
        }
        let mut micros: Vec<f64> = targets
            .iter()
            .map(|(_, t)| {
                (0..REPEATS)
                    .map(|_| {
                        let t0 = Instant::now();
                        f(*t);
                        t0.elapsed().as_secs_f64() * 1e6
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        micros.sort_by(f64::total_cmp);
        (percentile(&micros, 0.5), percentile(&micros, 0.99))
    };
    let alone = time(&mut |t| {
        let _ = black_box(solver.solve(
            &chain,
            Goal::Reach(t),
            &home,
            &options,
            &armctl::ik::admit_any,
        ));
    });
    let keeping_out = time(&mut |t| {
        let _ = black_box(solver.solve(&chain, Goal::Reach(t), &home, &options, &|p| {
            cfg.keeps_out(p)
        }));
    });
    let planned = time(&mut |t| {
        let _ = black_box(planner.plan(Goal::Reach(t), &home));
    });
    println!("| the desk arm, {CLI_TARGETS} targets from home at 0.1 mm | median µs | p99 µs |");
    println!("|---|---|---|");
    println!(
        "| the solver alone (every pose admitted) | {:.2} | {:.2} |",
        alone.0, alone.1
    );
    println!(
        "| the solver, keeping out of the zones | {:.2} | {:.2} |",
        keeping_out.0, keeping_out.1
    );
    println!(
        "| `armctl solve -`'s path (`Planner::plan`) | {:.2} | {:.2} |",
        planned.0, planned.1
    );
    println!();
}

fn main() {
    // `ARMCTL_BENCH_ONLY=position_first` (or `pose`, `cli`) runs that
    // survey alone.
    match std::env::var("ARMCTL_BENCH_ONLY").as_deref() {
        Ok("position_first") => return position_first_survey(),
        Ok("pose") => return pose_survey(),
        Ok("cli") => return cli_survey(),
        _ => {}
    }
    cli_survey();
    position_first_survey();
    arms_survey();
    pose_survey();
    peer_survey();
    let (cfg, chain) = desk_arm();
    let targets = PoseSampler::new(SEED).reachable(&cfg.skeleton, &chain, TARGETS);
    survey(&cfg, &chain, &targets);

    let mut c = Criterion::default().configure_from_args();
    let home = cfg.skeleton.home_angles();
    for v in variants() {
        let mut solver = v.kind.build();
        let mut i = 0;
        c.bench_function(&format!("solve_from_home/{}", v.label), |b| {
            b.iter(|| {
                let t = targets[i % targets.len()].1;
                i += 1;
                black_box(
                    solver
                        .solve(
                            &chain,
                            Goal::Reach(black_box(t)),
                            &home,
                            &v.options,
                            &armctl::ik::admit_any,
                        )
                        .is_ok(),
                )
            })
        });
    }
    let frames = path();
    let mut solver = SolverKind::Improved.build();
    let options = Options::default();
    let mut start = home.clone();
    let mut i = 0;
    c.bench_function("tracking_frame/improved (extended)", |b| {
        b.iter(|| {
            let t = frames[i % frames.len()];
            i += 1;
            if let Ok(sol) = solver.solve(
                &chain,
                Goal::Reach(black_box(t)),
                &start,
                &options,
                &armctl::ik::admit_any,
            ) {
                start = sol.angles;
            }
        })
    });
    c.final_summary();
}
