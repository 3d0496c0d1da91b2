//! Where a move ended, measured (`Mover::follow`): the tool read back
//! against the goal by the goal's own measure, through the real dynamixel2
//! backend to the simulated desk arm.

mod common;

use armctl::ik::Goal;
use armctl::motion::resolution_m;
use armctl::servo::WaitOutcome;
use glam::DVec3;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

#[test]
fn a_reach_arrives_within_the_tolerance_give_or_take_whole_ticks() {
    let cfg = common::arm();
    let (mut mover, _server) = common::sim_mover(&cfg);
    let goal = Goal::Reach(DVec3::new(0.25, 0.05, 0.18));
    let moved = mover.move_to(goal).unwrap_or_else(|e| panic!("{e}"));
    assert!(moved.solution.reached);
    let arrival = mover
        .follow(&goal, Duration::from_secs(10), &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arrival.outcome, WaitOutcome::Arrived);
    let tolerance_m = mover.options().tolerance_m;
    assert!(arrival.reached(tolerance_m), "{arrival:?}");
    // The measure is the goal's: the distance from the point read back.
    let off = (arrival.effector_m - goal.target()).length();
    assert!((arrival.error_m - off).abs() < 1e-12, "{arrival:?}");
    assert_eq!(arrival.orientation_error_rad, None, "a point has none");
    // Half a tick (0.044°) on each of the desk arm's seven servos, at their
    // lever arms to the tool: a millimetre or so, summed.
    assert!(
        arrival.resolution_m > 1e-4 && arrival.resolution_m < 5e-3,
        "{arrival:?}"
    );
    let angles = mover.read_angles().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        resolution_m(&cfg, &angles, arrival.effector_m),
        arrival.resolution_m
    );
}

#[test]
fn an_aim_is_measured_by_its_miss_of_the_line_not_its_distance() {
    let cfg = common::arm();
    let (mut mover, _server) = common::sim_mover(&cfg);
    // Far away, straight ahead: the tool points at it from under a metre.
    let goal = Goal::Aim(DVec3::new(3.0, 0.4, 0.3));
    mover.move_to(goal).unwrap_or_else(|e| panic!("{e}"));
    let arrival = mover
        .follow(&goal, Duration::from_secs(10), &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{e}"));
    let distance = (arrival.effector_m - goal.target()).length();
    assert!(distance > 2.0, "{arrival:?}");
    assert!(arrival.error_m < 0.05 * distance, "{arrival:?}");
    // A wait already over: measured where the arm stands all the same.
    let again = mover
        .measure(&goal, WaitOutcome::Interrupted)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.outcome, WaitOutcome::Interrupted);
    assert!((again.effector_m - arrival.effector_m).length() < 1e-9);
}
