//! Holding at a current: a leader arm's servos in current-based position
//! control carry its weight with a small current, and a hand overpowers
//! them.

use super::{Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::OperatingMode;

impl<B: ServoBus> Arm<B> {
    /// Sets every DOF servo in current-based position mode (and its
    /// shadow) to hold with at most `current_ma` (its Goal Current, in
    /// each model's units, at least one unit). A servo in another mode, and
    /// the gripper, are left as they are.
    pub fn set_hold_current_ma(&mut self, current_ma: f64) -> Result<(), ArmError> {
        let held: Vec<(u8, String, f64)> = self
            .servos
            .iter()
            .filter(|s| s.spec.mode == OperatingMode::CurrentPosition)
            .flat_map(|s| {
                let shadow = s.spec.shadow.map(|sh| (sh.id, sh.model));
                std::iter::once((s.spec.id, s.spec.model))
                    .chain(shadow)
                    .filter_map(|(id, model)| {
                        Some((id, s.dof_name.clone(), model.current_ma_per_unit()?))
                    })
            })
            .collect();
        for (id, dof, per_unit) in held {
            let units = ((current_ma / per_unit).round() as i64).max(1);
            self.write_goal_current_of(id, &dof, units)?;
        }
        Ok(())
    }

    /// The ids of the DOFs' servos and their shadows (not the gripper's).
    pub fn dof_servo_ids(&self) -> Vec<u8> {
        self.servos
            .iter()
            .flat_map(|s| std::iter::once(s.spec.id).chain(s.spec.shadow.map(|sh| sh.id)))
            .collect()
    }
}
