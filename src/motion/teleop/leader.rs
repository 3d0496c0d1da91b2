//! The leader's side of teleoperation: made ready to be moved by hand
//! (limp, or held at a small current where its config says so), then read
//! on a thread of its own at the loop's rate, its latest reading shared
//! with the follower's cycle. A hardware fault of a leader's servo ends
//! its thread with the error, which stops the follower.

use super::map::HandHold;
use crate::config::ArmConfig;
use crate::servo::{Arm, ArmError, MotionReading, ServoBus};
use crate::skeleton::JointAngles;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long the follower holds on a leader that does not answer before it
/// gives up (and stops).
pub const LEADER_LOST: Duration = Duration::from_secs(1);

/// How often the leader's health is checked.
const LEADER_HEALTH: Duration = Duration::from_millis(500);

/// Makes `arm` (the leader of `config`) ready to be moved by hand: limp,
/// or, where `[teleop] hold_current_ma` is set, holding itself where it
/// stands at that current (its gripper limp, for the hand). The current
/// held at, mA, when held.
pub fn prepare_leader<B: ServoBus>(
    arm: &mut Arm<B>,
    config: &ArmConfig,
) -> Result<Option<f64>, ArmError> {
    arm.set_torque(false, None)?;
    let Some(ma) = config.teleop.hold_current_ma else {
        return Ok(None);
    };
    arm.set_hold_current_ma(ma)?;
    let ids = arm.dof_servo_ids();
    arm.set_torque(true, Some(&ids))?;
    Ok(Some(ma))
}

/// A reading of the leader.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Its pose (DOFs without a servo at home).
    pub pose: JointAngles,
    /// Its gripper's servo angle, radians, where it has one.
    pub gripper_rad: Option<f64>,
    /// When it was read.
    pub at: Instant,
}

/// What the leader's thread last read, shared with the follower.
#[derive(Debug, Default)]
pub struct LeaderState {
    /// The latest reading.
    pub sample: Option<Sample>,
    /// Counts the reads, so the follower knows a new one.
    pub reads: u64,
    /// The last read's failure, while the leader does not answer.
    pub failing: Option<String>,
    /// A fault that ended the leader's thread.
    pub fault: Option<ArmError>,
}

/// The leader's thread: reads `arm` every `period` into `shared` until
/// `done` is raised; a held leader's goal follows the hand. A servo's
/// hardware fault ends it, the error left in `shared`.
pub fn lead<B: ServoBus>(
    arm: &mut Arm<B>,
    home: &JointAngles,
    held: bool,
    shared: &Mutex<LeaderState>,
    done: &AtomicBool,
    period: Duration,
) {
    let mut hold = held.then(HandHold::new);
    let mut motion = MotionReading::default();
    let start = Instant::now();
    let mut checked = start;
    let mut n: u32 = 0;
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep((start + period * n).saturating_duration_since(Instant::now()));
        n = n.wrapping_add(1);
        let read = arm.read_motion_into(&mut motion).and_then(|()| {
            let mut pose = home.clone();
            for (servo, p) in arm.servos().iter().zip(&motion.position_rad) {
                pose.set(servo.dof, *p);
            }
            // A held leader's goal follows the hand (not its weight).
            if let Some(goal) = hold.as_mut().and_then(|h| h.goal_for(&pose)) {
                arm.command(goal)?;
            }
            Ok(pose)
        });
        let Ok(mut state) = shared.lock() else {
            return;
        };
        match read {
            Ok(pose) => {
                state.sample = Some(Sample {
                    pose,
                    gripper_rad: motion.gripper.map(|g| g.position_rad),
                    at: Instant::now(),
                });
                state.reads += 1;
                state.failing = None;
            }
            Err(e) => state.failing = Some(e.to_string()),
        }
        drop(state);
        if checked.elapsed() >= LEADER_HEALTH {
            checked = Instant::now();
            if let Err(e) = arm.check_health() {
                if e.is_servo_fault() && matches!(e.root(), ArmError::Hardware(_)) {
                    if let Ok(mut state) = shared.lock() {
                        state.fault = Some(e);
                    }
                    return;
                }
            }
        }
    }
}
