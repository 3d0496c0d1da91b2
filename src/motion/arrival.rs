//! Where a move ended: the servos followed until they arrive (or the wait
//! times out, or is stopped), and the tool measured from the positions read
//! back against the goal the move was sent for, give or take what whole
//! ticks alone account for. `armctl reach --wait`, `pose --wait` and
//! Python's `wait=True` say the same figures.

use super::Mover;
use crate::config::ArmConfig;
use crate::ik::Goal;
use crate::servo::{ArmError, ServoBus, WaitOutcome};
use crate::skeleton::JointAngles;
use glam::DVec3;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// A move followed to its end, measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// How the wait ended.
    pub outcome: WaitOutcome,
    /// The tool point by the positions read back, base frame, metres.
    pub effector_m: DVec3,
    /// How far that is from the goal, by the goal's own measure (a point's
    /// distance; an aim's miss of its line), metres.
    pub error_m: f64,
    /// For a goal with an orientation: how far the tool's is from it,
    /// radians.
    pub orientation_error_rad: Option<f64>,
    /// What whole ticks alone can account for ([`resolution_m`]), metres.
    pub resolution_m: f64,
}

impl Arrival {
    /// Whether the servos arrived with the tool within `tolerance_m` of the
    /// goal, give or take what whole ticks account for.
    pub fn reached(&self, tolerance_m: f64) -> bool {
        self.outcome == WaitOutcome::Arrived && self.error_m <= tolerance_m + self.resolution_m
    }
}

/// How far the tool point can be from where the solver put it only because
/// every servo sits on a whole tick: half a tick on each servo-driven DOF,
/// times that DOF's joint's distance to the tool point, summed (a bound),
/// metres.
pub fn resolution_m(config: &ArmConfig, angles: &JointAngles, effector_m: DVec3) -> f64 {
    let frames = config.skeleton.forward(angles);
    config
        .actuators
        .iter()
        .map(|a| {
            let joint = config.skeleton.dof(a.dof).joint;
            let half_tick_rad = a.servo.table().rad_per_tick() / 2.0;
            half_tick_rad * (effector_m - frames.joint(joint).position_m).length()
        })
        .sum()
}

impl<B: ServoBus> Mover<'_, B> {
    /// Waits (at most `timeout`; `stop` ends it) until the servos arrive,
    /// then measures where the tool came against `goal`.
    pub fn follow(
        &mut self,
        goal: &Goal,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<Arrival, ArmError> {
        let outcome = self.wait(timeout, stop)?;
        self.measure(goal, outcome)
    }

    /// Where the tool is against `goal`, by the positions read back now,
    /// after a wait that ended `outcome`.
    pub fn measure(&mut self, goal: &Goal, outcome: WaitOutcome) -> Result<Arrival, ArmError> {
        let angles = self.read_angles()?;
        let config = self.config();
        let frames = config.skeleton.forward(&angles);
        let tool = config.ik.effector_frame(&frames);
        let pointer = frames.joint(config.ik.effector).rotation * config.ik.pointer_local;
        Ok(Arrival {
            outcome,
            effector_m: tool.position_m,
            error_m: goal.error_m(tool.position_m, pointer),
            orientation_error_rad: goal
                .orientation()
                .map(|o| o.angle_from(tool.rotation, pointer)),
            resolution_m: resolution_m(config, &angles, tool.position_m),
        })
    }
}
