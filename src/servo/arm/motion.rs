//! Reading how the arm moves: each servo's position, velocity and current
//! (the gripper's too) from one multi-servo read of Present Current (or
//! Load) through Present Position, as a joint-state publisher needs it
//! every cycle.

use super::{decoded_in, Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::{ControlTable, ServoSpec};
use std::f64::consts::TAU;

/// Each servo's motion, in the order of [`Arm::servos`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionReading {
    /// Present Position as the DOF's angle, radians.
    pub position_rad: Vec<f64>,
    /// Present Velocity as the DOF's rate, radians per second.
    pub velocity_rad_s: Vec<f64>,
    /// Present Current, amperes, where the model senses current (`None`
    /// for a model whose register there is Present Load).
    pub current_a: Vec<Option<f64>>,
    /// The gripper's, when one is attached: its servo's angle, rate and
    /// current, read in the same transfer.
    pub gripper: Option<ServoMotionReading>,
}

/// One servo's motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ServoMotionReading {
    /// Present Position as the servo's angle (its direction and zero
    /// applied), radians.
    pub position_rad: f64,
    /// Present Velocity, radians per second.
    pub velocity_rad_s: f64,
    /// Present Current, amperes (`None` where the model reports Load).
    pub current_a: Option<f64>,
}

/// Each servo's temperature and supply, read with its motion by
/// [`Arm::read_live_into`], in the order of [`Arm::servos`] and the
/// gripper's last.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Vitals {
    /// Present Temperature, °C.
    pub temperature_c: Vec<f64>,
    /// Present Input Voltage, volts.
    pub voltage_v: Vec<f64>,
}

impl<B: ServoBus> Arm<B> {
    /// Reads every servo's [`MotionReading`], and the gripper's, in one Sync (or
    /// Fast Sync) Read into `out`, reusing its buffers.
    pub fn read_motion_into(&mut self, out: &mut MotionReading) -> Result<(), ArmError> {
        self.read_into(out, None)
    }

    /// As [`Arm::read_motion_into`], with each servo's temperature and
    /// input voltage in the same transfer (it reaches a few bytes further):
    /// what a live view shows every cycle.
    pub fn read_live_into(
        &mut self,
        out: &mut MotionReading,
        vitals: &mut Vitals,
    ) -> Result<(), ArmError> {
        self.read_into(out, Some(vitals))
    }

    fn read_into(
        &mut self,
        out: &mut MotionReading,
        vitals: Option<&mut Vitals>,
    ) -> Result<(), ArmError> {
        let t = self.table;
        let (address, length) = match vitals {
            Some(_) => ControlTable::covering(&[
                t.present_load,
                t.present_position,
                t.present_input_voltage,
                t.present_temperature,
            ]),
            None => ControlTable::span(t.present_load, t.present_position),
        };
        let gripper_id = self.gripper.as_ref().map(|g| g.spec.id);
        // The arm's ids and the gripper's, in one transfer; the list keeps
        // its capacity, so this allocates only the first time.
        let mut ids = std::mem::take(&mut self.ids);
        ids.extend(gripper_id);
        let read = self.sync_read_of(
            "sync read of Present Current..Present Position",
            &ids,
            address,
            length,
        );
        if gripper_id.is_some() {
            ids.pop();
        }
        self.ids = ids;
        read?;
        out.position_rad.clear();
        out.velocity_rad_s.clear();
        out.current_a.clear();
        out.gripper = None;
        for (s, r) in self.servos.iter().zip(self.replies.iter()) {
            let m = servo_motion(t, &s.spec, r.id, address, r.data)?;
            out.position_rad.push(m.position_rad);
            out.velocity_rad_s.push(m.velocity_rad_s);
            out.current_a.push(m.current_a);
        }
        let gripper_data = self.gripper.as_ref().map(|g| {
            let r = self.replies.iter().find(|r| r.id == g.spec.id);
            (g, r.map_or(&[][..], |r| r.data))
        });
        if let Some((g, data)) = gripper_data {
            out.gripper = Some(servo_motion(t, &g.spec, g.spec.id, address, data)?);
        }
        if let Some(v) = vitals {
            v.temperature_c.clear();
            v.voltage_v.clear();
            let gripper = gripper_data.map(|(g, data)| (g.spec.id, data));
            let replies = self
                .replies
                .iter()
                .take(self.servos.len())
                .map(|r| (r.id, r.data));
            for (id, data) in replies.chain(gripper) {
                let temperature = decoded_in(t.present_temperature, id, address, data)?;
                let voltage = decoded_in(t.present_input_voltage, id, address, data)?;
                v.temperature_c.push(temperature as f64);
                v.voltage_v.push(voltage as f64 * t.voltage_v_per_unit);
            }
        }
        Ok(())
    }
}

/// Decodes one servo's Present Current..Present Position block.
fn servo_motion(
    t: &ControlTable,
    spec: &ServoSpec,
    id: u8,
    address: u16,
    data: &[u8],
) -> Result<ServoMotionReading, ArmError> {
    let ticks = decoded_in(t.present_position, id, address, data)?;
    let velocity = decoded_in(t.present_velocity, id, address, data)?;
    let load = decoded_in(t.present_load, id, address, data)?;
    let sign = spec.direction.sign();
    let rad_s_per_unit = t.rpm_per_velocity_unit * TAU / 60.0;
    Ok(ServoMotionReading {
        position_rad: spec.angle_of(ticks),
        velocity_rad_s: sign * velocity as f64 * rad_s_per_unit,
        current_a: spec
            .model
            .current_ma_per_unit()
            .map(|ma| sign * load as f64 * ma / 1000.0),
    })
}
