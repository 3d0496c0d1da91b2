//! `cargo bench -p armctl-python`: what calling armctl from Python costs,
//! against the library's own time on the same targets in one run. The Rust
//! side solves 10,000 seeded reachable targets of the default arm (each
//! from home, and as a batch warm-started in order), writes them out, and
//! runs benches/bench.py in the tests' Python environment (the package
//! installed as the README says), which times `cfg.solve` per call and
//! `cfg.solve_many` per target on the same targets.

#[path = "../tests/common/mod.rs"]
mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::ik::Goal;
use armctl::motion::Planner;
use std::time::Instant;

const TARGETS: usize = 10_000;
const SEED: u64 = 2003;
const RUNS: usize = 3;

/// The fastest of three runs of `work`, seconds.
fn fastest(mut work: impl FnMut()) -> f64 {
    (0..RUNS)
        .map(|_| {
            let t0 = Instant::now();
            work();
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let repo = common::repo();
    let config_path = repo.join("config/arm.toml");
    let config = ArmConfig::load(&config_path).unwrap_or_else(|e| panic!("{e}"));
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut planner = Planner::new(&config).unwrap_or_else(|e| panic!("{e}"));
    let home = config.skeleton.home_angles();
    // Targets the safe path takes from home (an answer that keeps out of
    // the floor), as the Python calls would raise KeepOut for the rest.
    let targets: Vec<_> = PoseSampler::new(SEED)
        .reachable(&config.skeleton, &chain, TARGETS * 2)
        .into_iter()
        .map(|(_, t)| t)
        .filter(|t| planner.plan(Goal::Reach(*t), &home).is_ok())
        .take(TARGETS)
        .collect();
    let n = targets.len();
    let singles = fastest(|| {
        for t in &targets {
            let _ = std::hint::black_box(planner.plan(Goal::Reach(*t), &home));
        }
    });
    let batch = fastest(|| {
        let mut at = home.clone();
        for t in &targets {
            if let Ok(found) = planner.plan(Goal::Reach(*t), &at) {
                at = found.angles;
            }
        }
    });
    let rust_solve_us = singles / n as f64 * 1e6;
    let rust_batch_us = batch / n as f64 * 1e6;

    let dir = repo.join("target/python-bench");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let file = dir.join("targets.txt");
    let text: String = targets
        .iter()
        .map(|t| format!("{:.17e} {:.17e} {:.17e}\n", t.x, t.y, t.z))
        .collect();
    std::fs::write(&file, text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let script = repo.join("python/benches/bench.py");
    let out = common::run(&[
        &script.display().to_string(),
        &config_path.display().to_string(),
        &file.display().to_string(),
    ]);
    assert!(out.status.success(), "bench.py: {}", common::shown(&out));
    let line = String::from_utf8_lossy(&out.stdout);
    let figure = |key: &str| -> f64 {
        let at = line
            .find(&format!("\"{key}\": "))
            .unwrap_or_else(|| panic!("no {key} in {line}"));
        line[at + key.len() + 4..]
            .split([',', '}'])
            .next()
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("{key} is not a number in {line}"))
    };
    let py_solve_us = figure("solve_us");
    let py_batch_us = figure("solve_many_us");
    println!("{n} reachable targets of config/arm.toml (seed {SEED}), fastest of {RUNS} runs");
    println!("| call | Rust in-process µs/target | Python µs/target | Python's cost µs |");
    println!("|---|---|---|---|");
    println!(
        "| one solve from home (`cfg.solve`) | {rust_solve_us:.2} | {py_solve_us:.2} | {:.2} |",
        py_solve_us - rust_solve_us
    );
    println!(
        "| a batch, warm in order (`cfg.solve_many`) | {rust_batch_us:.2} | {py_batch_us:.2} | {:.2} |",
        py_batch_us - rust_batch_us
    );
    println!("python: {}", line.trim());
}
