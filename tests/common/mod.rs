//! Helpers shared by the integration tests (the command line's tests use
//! them too, from `cli/tests/common`).
#![allow(dead_code)]

use armctl::config::ArmConfig;
use armctl::ik::{admit_any, Chain, Goal, Options, Solution, Solver};
use armctl::skeleton::JointAngles;
use std::path::{Path, PathBuf};

pub mod python;

/// The repository's top: the package's folder, or the one above it for
/// the command line's package (`cli/`).
pub fn repo() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .find(|p| p.join("config/arm.toml").exists())
        .unwrap_or(here)
        .to_path_buf()
}

/// A file of the repository.
pub fn repo_path(relative: &str) -> PathBuf {
    repo().join(relative)
}

/// Loads a config of the repository, failing the test with its message.
pub fn load(relative: &str) -> ArmConfig {
    ArmConfig::load(&repo_path(relative)).unwrap_or_else(|e| panic!("{e}"))
}

/// The default arm.
pub fn arm() -> ArmConfig {
    load("config/arm.toml")
}

/// The paper's whole body.
pub fn humanoid() -> ArmConfig {
    load("config/humanoid.toml")
}

/// A two-servo arm (ids 1 and 2, XM430-W350) whose limits, ±170°, take in
/// the ticks of the e-Manual's examples.
pub const TWO_SERVOS: &str = r#"
name = "two"
[bus]
port = "sim"
baud = 1000000
retries = 2
[motion]
max_velocity_dps = 90
max_acceleration_dps2 = 360
[ik]
effector = "elbow"
movable = "servo-driven"
[[joint]]
name = "shoulder"
kind = "hinge"
direction = [0, 0, 1]
bone = { name = "upper", length_m = 0.2 }
[[joint.dof]]
name = "a"
axis = "swing_z"
min_deg = -170
max_deg = 170
servo = { id = 1, model = "XM430-W350" }
[[joint]]
name = "elbow"
parent = "upper"
kind = "hinge"
bone = { name = "lower", length_m = 0.2 }
[[joint.dof]]
name = "b"
axis = "swing_z"
min_deg = -170
max_deg = 170
servo = { id = 2, model = "XM430-W350" }
"#;

/// [`TWO_SERVOS`] loaded.
pub fn two_servos() -> ArmConfig {
    ArmConfig::from_toml(TWO_SERVOS, Path::new("two.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Waits until `done` holds, looking every 5 ms, and fails the test saying
/// `what` if `within` passes first: for a condition, rather than a fixed
/// sleep that a loaded machine outruns.
pub fn wait_until(what: &str, within: std::time::Duration, mut done: impl FnMut() -> bool) {
    let deadline = std::time::Instant::now() + within;
    while !done() {
        assert!(
            std::time::Instant::now() < deadline,
            "waited {within:?} in vain for {what}"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// `cfg`'s arm connected on its simulated chain (at home, over a pty pair at
/// 1 Mbps, two retries) through the real dynamixel2 backend, as a
/// [`armctl::motion::Mover`]; the server holds the chain.
pub fn sim_mover(
    cfg: &ArmConfig,
) -> (
    armctl::motion::Mover<'_, armctl::servo::Dynamixel2Bus>,
    armctl_sim::serve::Server,
) {
    use armctl_sim::serve::{Clock, Server};
    const BAUD: u32 = 1_000_000;
    let chain = armctl::connection::simulated::simulated_chain(cfg, BAUD);
    let (port, server) = Server::pair(chain, Clock::RealTime).unwrap_or_else(|e| panic!("{e}"));
    let bus = armctl::servo::Dynamixel2Bus::from_port(port, BAUD).unwrap_or_else(|e| panic!("{e}"));
    let options = armctl::servo::ArmOptions {
        retries: 2,
        ..cfg.arm_options()
    };
    let arm = armctl::servo::Arm::connect(bus, cfg.arm_servos(), options)
        .unwrap_or_else(|e| panic!("{e}"));
    let mover = armctl::motion::Mover::new(cfg, arm).unwrap_or_else(|e| panic!("{e}"));
    (mover, server)
}

/// Whether every servo (ids 1 to `last_id`) of a simulated chain stands
/// still: read on the servos themselves twice, 50 ms apart.
pub fn at_rest(server: &armctl_sim::serve::Server, last_id: u8) -> bool {
    let read = || -> Vec<i64> {
        let chain = server.chain();
        (1..=last_id)
            .filter_map(|id| chain.servo(id).map(|s| s.actual_position()))
            .collect()
    };
    let first = read();
    std::thread::sleep(std::time::Duration::from_millis(50));
    first == read()
}

/// Sends `arm` the improved CCD's answers for `xyz` and for ten times as
/// far (out of reach), solved from a random in-limit pose of `seed`, as a
/// property test of what reaches the wire does.
pub fn command_near_and_far<B: armctl::servo::ServoBus>(
    cfg: &ArmConfig,
    arm: &mut armctl::servo::Arm<B>,
    xyz: [f64; 3],
    seed: u64,
) -> Result<(), String> {
    let chain = cfg.chain().map_err(|e| e.to_string())?;
    let start = armctl::ik::workload::PoseSampler::new(seed).pose(&cfg.skeleton, &chain);
    let mut solver = armctl::ik::SolverKind::Improved.build();
    for target in [
        glam::DVec3::from_array(xyz),
        glam::DVec3::from_array(xyz) * 10.0,
    ] {
        let sol = reach(solver.as_mut(), &chain, target, &start);
        arm.command(&sol.angles).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Where `chain`'s top joint (the shoulder of an arm) stands in `pose`.
pub fn top_joint_m(cfg: &ArmConfig, chain: &Chain, pose: &JointAngles) -> glam::DVec3 {
    cfg.skeleton
        .forward(pose)
        .joint(chain.top_joint())
        .position_m
}

/// `solver`'s answer for reaching `target` from `start` with the default
/// options ([`solve`]).
pub fn reach(
    solver: &mut dyn Solver,
    chain: &Chain,
    target: glam::DVec3,
    start: &JointAngles,
) -> Solution {
    solve(
        solver,
        chain,
        Goal::Reach(target),
        start,
        &Options::default(),
    )
}

/// `solver`'s answer for `goal` from `start`, nothing kept out, failing
/// the test on an error.
pub fn solve(
    solver: &mut dyn Solver,
    chain: &Chain,
    goal: Goal,
    start: &JointAngles,
    options: &Options,
) -> Solution {
    solver
        .solve(chain, goal, start, options, &admit_any)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Every goal of every Sync Write `server`'s chain received, decoded as
/// `table` has Goal Position: a command's (Goal Position alone) or a
/// stop's (a run of items with Goal Position at its place).
pub fn goal_writes(
    server: &armctl_sim::serve::Server,
    table: &armctl::servo::ControlTable,
) -> Vec<Vec<(u8, i64)>> {
    let goal = table.goal_position;
    server
        .chain()
        .packets()
        .iter()
        .filter_map(|p| match &p.instruction {
            armctl_sim::protocol::Instruction::SyncWrite {
                address,
                length,
                writes,
            } if *address <= goal.address && goal.address + goal.size <= address + length => Some(
                writes
                    .iter()
                    .filter_map(|(id, d)| {
                        let at = usize::from(goal.address - address);
                        let bytes = d.get(at..at + usize::from(goal.size))?;
                        Some((*id, goal.decode(bytes)?))
                    })
                    .collect(),
            ),
            _ => None,
        })
        .collect()
}
