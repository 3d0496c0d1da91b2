//! A tracking loop: targets from a closure at 100 Hz, each solved warm from
//! the last answer and sent as one Sync Write, with the servos' health read
//! every 50 ms — the loop `armctl reach -` runs, in a program of your own.
//!
//! Runs on the simulated bus (no hardware); give a serial device to drive a
//! real arm: `cargo run --example tracking -- /dev/ttyUSB0`.

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::ik::{Goal, Options, SolverKind};
use armctl::servo::{Arm, HEALTH_CHECK_PERIOD};
use glam::DVec3;
use std::time::{Duration, Instant};

/// The control rate.
const PERIOD: Duration = Duration::from_millis(10);
/// How long to track.
const FRAMES: u32 = 200;

/// Where the hand should be at `t` seconds: a slow circle in front of the arm.
fn target_at(t: f64) -> DVec3 {
    DVec3::new(0.3, 0.05 * (t * 2.0).sin(), 0.2 + 0.05 * (t * 2.0).cos())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ArmConfig::load("config/arm.toml".as_ref())?;
    let at = Where::device_or_simulated(std::env::args().nth(1));
    let connection = open(&config, &at, None)?;
    let mut arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
    let chain = config.chain()?;
    let mut solver = SolverKind::Improved.build();
    let options = Options::default();
    let mut pose = arm.read_angles(&config.skeleton.home_angles())?;
    arm.set_torque(true, None)?;

    let start = Instant::now();
    let mut checked = start;
    let (mut reached, mut worst_jump_rad) = (0, 0.0f64);
    for frame in 0..FRAMES {
        let due = start + PERIOD * frame;
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        let target = target_at(due.duration_since(start).as_secs_f64());
        let found = solver.solve(
            &chain,
            Goal::Reach(target),
            &pose,
            &options,
            &armctl::ik::admit_any,
        )?;
        if let Err(fault) = arm.command(&found.angles) {
            return Err(arm.halt_for(fault).into());
        }
        // The first frame moves from wherever the arm was (at the motion
        // profile's pace); from then on, frame to frame is the tracking.
        if frame > 0 {
            for (a, b) in found.angles.angles_rad().iter().zip(pose.angles_rad()) {
                worst_jump_rad = worst_jump_rad.max((a - b).abs());
            }
        }
        reached += u32::from(found.reached);
        pose = found.angles;
        if checked.elapsed() >= HEALTH_CHECK_PERIOD {
            checked = Instant::now();
            if let Err(fault) = arm.check_health() {
                return Err(arm.halt_for(fault).into());
            }
        }
    }
    arm.stop()?;
    println!(
        "{FRAMES} frames at {} Hz in {:.2} s: {reached} reached, largest joint jump {worst_jump_rad:.4} rad",
        1000 / PERIOD.as_millis(),
        start.elapsed().as_secs_f64()
    );
    if reached == FRAMES {
        Ok(())
    } else {
        Err(format!("{} frames not reached", FRAMES - reached).into())
    }
}
