//! `cargo bench -p armctl-cli --bench teleop`: the rate `armctl teleop`
//! holds against the rate its buses allow, and its lag, for three pairs:
//! the desk arm leading itself, a WidowX 250 leading a ViperX 300 (ALOHA's
//! pair), and an SO-101 leader with its follower. The ceiling is measured
//! in-process on each config's simulated chain (wire timing on, its own
//! baud): the slower of a cycle of the leader's (its one sync read of
//! position, velocity and current) and of the follower's (one Sync Write of
//! its goals, the gripper's with it). Then `armctl teleop` runs against two
//! `armctl sim` processes at that ceiling for 4 s with `--json`, and its own
//! once-a-second figures (rate, lag) are read back.

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::servo::{Arm, MotionReading};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CYCLES: u32 = 300;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Seconds a cycle of reading the leader, and of commanding the follower,
/// on their simulated chains.
fn cycle_times(leader: &str, follower: &str) -> (f64, f64) {
    let load = |c: &str| ArmConfig::load(&repo().join(c)).unwrap_or_else(|e| panic!("{c}: {e}"));
    let (lc, fc) = (load(leader), load(follower));
    let connect = |c: &ArmConfig| {
        let conn = open(c, &Where::Simulated, None).unwrap_or_else(|e| panic!("{e}"));
        let mut arm = Arm::connect(conn.bus, c.arm_servos(), c.arm_options())
            .unwrap_or_else(|e| panic!("{e}"));
        if let Some(g) = &c.gripper {
            arm.attach_gripper(g.servo.clone())
                .unwrap_or_else(|e| panic!("{e}"));
        }
        (arm, conn.simulator)
    };
    let (mut l, _lsim) = connect(&lc);
    let mut motion = MotionReading::default();
    let t0 = Instant::now();
    for _ in 0..CYCLES {
        l.read_motion_into(&mut motion)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let read_s = t0.elapsed().as_secs_f64() / f64::from(CYCLES);
    let (mut f, _fsim) = connect(&fc);
    let pose = f
        .read_angles(&fc.skeleton.home_angles())
        .unwrap_or_else(|e| panic!("{e}"));
    f.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let t0 = Instant::now();
    for _ in 0..CYCLES {
        f.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    }
    let write_s = t0.elapsed().as_secs_f64() / f64::from(CYCLES);
    (read_s, write_s)
}

/// `armctl sim` of `config`, with wire timing; its pty.
fn sim(config: &str, state: &Path) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_armctl"))
        .current_dir(repo())
        .env("ARMCTL_STATE_DIR", state)
        .args(["-c", config, "sim", "--reset"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut line = String::new();
    let stdout = child.stdout.take().unwrap_or_else(|| panic!("stdout"));
    BufReader::new(stdout)
        .read_line(&mut line)
        .unwrap_or_else(|e| panic!("{e}"));
    (child, line.trim().to_string())
}

/// A number after `"key":` in a JSON line.
fn field(line: &str, key: &str) -> f64 {
    let at = line
        .find(&format!("\"{key}\":"))
        .unwrap_or_else(|| panic!("no {key} in {line}"));
    line[at + key.len() + 3..]
        .split([',', '}'])
        .next()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("{key} in {line}"))
}

fn main() {
    let pairs = [
        ("desk arm → desk arm", "config/arm.toml", "config/arm.toml"),
        (
            "WidowX 250 → ViperX 300",
            "config/wx250s.toml",
            "config/vx300s.toml",
        ),
        (
            "SO-101 leader → SO-101",
            "config/so101_leader.toml",
            "config/so101.toml",
        ),
    ];
    let state = std::env::temp_dir().join(format!("armctl-teleop-bench-{}", std::process::id()));
    println!("| pair | leader read ms | follower write ms | ceiling Hz | asked Hz | achieved Hz | of the ceiling | lag ms | lag cycles |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, leader, follower) in pairs {
        let (read_s, write_s) = cycle_times(leader, follower);
        let ceiling = 1.0 / read_s.max(write_s);
        let asked = ceiling.floor().min(2000.0);
        let (mut lsim, lport) = sim(leader, &state.join("l"));
        let (mut fsim, fport) = sim(follower, &state.join("f"));
        let out = Command::new(env!("CARGO_BIN_EXE_armctl"))
            .current_dir(repo())
            .env("ARMCTL_STATE_DIR", &state)
            .args([
                "-c", follower, "--port", &fport, "--json", "teleop", "--leader", leader,
            ])
            .args([
                "--leader-port",
                &lport,
                "--rate",
                &format!("{asked}"),
                "--duration",
                "4",
            ])
            .output()
            .unwrap_or_else(|e| panic!("{e}"));
        let _ = lsim.kill();
        let _ = fsim.kill();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The seconds after the first (the ease-in); the run's summary,
        // last, is not a second.
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| !l.contains("\"summary\":true"))
            .skip(1)
            .collect();
        assert!(!lines.is_empty(), "{name}: no figures: {text}");
        let mean =
            |key: &str| lines.iter().map(|l| field(l, key)).sum::<f64>() / lines.len() as f64;
        let (rate, lag_ms, lag_cycles) = (mean("rate_hz"), mean("lag_ms"), mean("lag_cycles"));
        println!(
            "| {name} | {:.2} | {:.2} | {ceiling:.0} | {asked:.0} | {rate:.1} | {:.1} % | {lag_ms:.2} | {lag_cycles:.2} |",
            read_s * 1e3,
            write_s * 1e3,
            rate / ceiling * 100.0
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let _ = std::fs::remove_dir_all(&state);
}
