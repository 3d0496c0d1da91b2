//! Reading how the arm moves: each servo's position, velocity and current
//! from one multi-servo read of Present Current (or Load) through Present
//! Position, as a joint-state publisher needs it every cycle.

use super::{decoded_in, Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::ticks::ticks_to_angle;
use crate::servo::ControlTable;
use std::f64::consts::TAU;

/// Each servo's motion, in the order of [`Arm::servos`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Motion {
    /// Present Position as the DOF's angle, radians.
    pub position_rad: Vec<f64>,
    /// Present Velocity as the DOF's rate, radians per second.
    pub velocity_rad_s: Vec<f64>,
    /// Present Current, amperes, where the model senses current (`None`
    /// for a model whose register there is Present Load).
    pub current_a: Vec<Option<f64>>,
}

impl<B: ServoBus> Arm<B> {
    /// Reads every servo's [`Motion`] in one Sync (or Fast Sync) Read into
    /// `out`, reusing its buffers.
    pub fn read_motion_into(&mut self, out: &mut Motion) -> Result<(), ArmError> {
        let t = self.table;
        let (address, length) = ControlTable::span(t.present_load, t.present_position);
        self.read_all(
            "sync read of Present Current..Present Position",
            address,
            length,
        )?;
        out.position_rad.clear();
        out.velocity_rad_s.clear();
        out.current_a.clear();
        let rad_s_per_unit = t.rpm_per_velocity_unit * TAU / 60.0;
        for (s, r) in self.servos.iter().zip(self.replies.iter()) {
            let ticks = decoded_in(t.present_position, r.id, address, r.data)?;
            let velocity = decoded_in(t.present_velocity, r.id, address, r.data)?;
            let load = decoded_in(t.present_load, r.id, address, r.data)?;
            let sign = s.spec.direction.sign();
            out.position_rad.push(ticks_to_angle(
                ticks,
                s.spec.direction,
                s.spec.zero_offset_ticks,
            ));
            out.velocity_rad_s
                .push(sign * velocity as f64 * rad_s_per_unit);
            out.current_a.push(
                s.spec
                    .model
                    .current_ma_per_unit()
                    .map(|ma| sign * load as f64 * ma / 1000.0),
            );
        }
        Ok(())
    }
}
