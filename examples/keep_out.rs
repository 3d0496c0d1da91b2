//! A pose goal on an arm with a keep-out zone, moved the safe way
//! (`armctl::motion::Mover`): a target inside the zone is refused with the
//! zone named and nothing sent, one outside is solved keeping out of it
//! and sent in one Sync Write, and the move is followed to the end.
//!
//! Runs on the simulated bus: `cargo run --example keep_out`.

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::ik::{Goal, Orientation, PoseGoal};
use armctl::motion::{MoveError, Mover};
use armctl::servo::Arm;
use glam::{DQuat, DVec3};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The desk arm, with a box it must keep out of: the monitor.
    let path = std::path::Path::new("config/arm.toml");
    let text = std::fs::read_to_string(path)?
        + "\n[[workspace.box]]\nname = \"the monitor\"\nmin_m = [0.2, -0.1, 0.0]\nmax_m = [0.4, 0.1, 0.15]\n";
    let config = ArmConfig::from_toml(&text, path)?;
    let connection = open(&config, &Where::Simulated, None)?;
    let arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
    let mut mover = Mover::new(&config, arm)?;

    // Inside the box: refused before anything is solved or sent.
    match mover.move_to(Goal::Reach(DVec3::new(0.3, 0.0, 0.1))) {
        Err(MoveError::Refused(why)) => println!("refused: {why}"),
        other => println!("unexpected: {other:?}"),
    }

    // Above it, the tool pointing straight down: a pose goal.
    let down = Orientation::Full(DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2));
    let goal = PoseGoal {
        position: DVec3::new(0.3, 0.0, 0.3),
        orientation: down,
    };
    let moved = mover.move_to(Goal::Pose(goal))?;
    // The point first; the orientation as near as the arm's wrist allows.
    let found = &moved.solution;
    println!(
        "sent: the point {} ({:.2} mm off), the orientation {:.1}° off",
        if found.position_met { "met" } else { "not met" },
        found.error_m * 1000.0,
        found.orientation_error_rad.unwrap_or(0.0).to_degrees()
    );
    for (servo, goal) in moved.sent.iter() {
        println!(
            "  {:<16} servo {:>2}: {:>5} ticks",
            servo.dof_name, servo.spec.id, goal.ticks
        );
    }
    // Follow it to the end, health watched; a fault would stop the arm.
    let outcome = mover.wait(Duration::from_secs(5), &AtomicBool::new(false))?;
    println!("after the move: {outcome:?}");
    Ok(())
}
