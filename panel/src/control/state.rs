//! The state every page shares, published each cycle: the servos' motion
//! and health, the arm's joints and tool, what is under way.

use super::super::calibrating::Calibrating;
use super::super::protocol::{self, ServoState, State, Tool};
use super::{ArmIo, Loop};
use armctl::config::ArmConfig;
use armctl::skeleton::JointAngles;
use glam::DVec3;

/// Below this speed (every servo) the arm is at rest, degrees per second.
const AT_REST_DEG_S: f64 = 0.5;

impl Loop<'_, '_> {
    pub(super) fn servo_states(&self, io: &ArmIo<'_, '_>) -> Vec<ServoState> {
        let arm = io.mover().arm();
        let holding = arm.holding();
        let faults = arm.faults();
        let error_of = |id: u8| {
            faults
                .iter()
                .find(|f| f.id == id)
                .map(|f| f.names.join(", "))
        };
        let mut out = Vec::with_capacity(arm.servos().len() + 1);
        for (i, s) in arm.servos().iter().enumerate() {
            let p = self.motion.position_rad.get(i).copied().unwrap_or(f64::NAN);
            let (lo, hi) = (s.joint_limits.min_rad, s.joint_limits.max_rad);
            out.push(ServoState {
                id: s.spec.id,
                position_deg: p.to_degrees(),
                velocity_deg_s: self
                    .motion
                    .velocity_rad_s
                    .get(i)
                    .copied()
                    .unwrap_or(0.0)
                    .to_degrees(),
                current_ma: self
                    .motion
                    .current_a
                    .get(i)
                    .copied()
                    .flatten()
                    .map(|a| a * 1e3),
                temperature_c: self.vitals.temperature_c.get(i).copied(),
                voltage_v: self.vitals.voltage_v.get(i).copied(),
                torque: holding.get(i).copied().unwrap_or(false),
                error: error_of(s.spec.id),
                at_limit: (p - lo).abs() < 0.5f64.to_radians()
                    || (hi - p).abs() < 0.5f64.to_radians(),
                voltage_low: false,
            });
        }
        if let (Some(g), Some(m)) = (arm.gripper(), self.motion.gripper) {
            let i = arm.servos().len();
            out.push(ServoState {
                id: g.spec.id,
                position_deg: m.position_rad.to_degrees(),
                velocity_deg_s: m.velocity_rad_s.to_degrees(),
                current_ma: m.current_a.map(|a| a * 1e3),
                temperature_c: self.vitals.temperature_c.get(i).copied(),
                voltage_v: self.vitals.voltage_v.get(i).copied(),
                torque: holding.get(i).copied().unwrap_or(false),
                error: error_of(g.spec.id),
                ..ServoState::default()
            });
        }
        out
    }

    pub(super) fn publish(&mut self, io: &ArmIo<'_, '_>) {
        let arm = io.mover().arm();
        let mut pose = io.sent().clone();
        for (s, p) in arm.servos().iter().zip(&self.motion.position_rad) {
            pose.set(s.dof, *p);
        }
        let servos = self.servo_states(io);
        self.moving = servos
            .iter()
            .any(|s| s.velocity_deg_s.abs() > AT_REST_DEG_S);
        let mut angles = serde_json::Map::new();
        for s in arm.servos() {
            angles.insert(s.dof_name.clone(), pose.get(s.dof).to_degrees().into());
        }
        let (points, tool) = points(self.config, &pose);
        let state = State {
            kind: "state",
            t_s: self.started.elapsed().as_secs_f64(),
            servos,
            angles_deg: angles,
            points,
            tool,
            target: self.target,
            clamps: self.clamps,
            moving: self.moving,
            fault: self.fault.clone(),
            controlled: self.hub.controlled(),
            recording: self.taking.as_ref().map(|t| protocol::Taking {
                file: t.file.clone(),
                frames: t.frames,
                seconds: t.seconds(),
            }),
            replaying: self.replaying.as_ref().map(|r| r.file.clone()),
            notice: self.notice.clone(),
            calibration: self.calibrating.as_ref().map(|c| match c {
                Calibrating::Limp => protocol::CalibrationState {
                    step: "limp",
                    rows: Vec::new(),
                },
                Calibrating::Sweeping(t) => protocol::CalibrationState {
                    step: "sweeping",
                    rows: Calibrating::sweep_rows(t, arm),
                },
                Calibrating::Measured(_) => protocol::CalibrationState {
                    step: "measured",
                    rows: Vec::new(),
                },
            }),
            recalibrated: self.recalibrated,
        };
        self.hub
            .publish(serde_json::to_string(&state).unwrap_or_default());
    }
}

/// Every joint's position and the tool's for `pose`, metres; the tool frame.
pub(crate) fn points(config: &ArmConfig, pose: &JointAngles) -> (Vec<[f64; 3]>, Tool) {
    let frames = config.skeleton.forward(pose);
    let mut points: Vec<[f64; 3]> = frames
        .all()
        .iter()
        .map(|f| f.position_m.to_array())
        .collect();
    let tool = config.ik.effector_frame(&frames);
    points.push(tool.position_m.to_array());
    let axes = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| (tool.rotation * a).to_array());
    (
        points,
        Tool {
            position: tool.position_m.to_array(),
            axes,
        },
    )
}
