//! The servos `armctl setup` gives their ids, baud and Return Delay Time,
//! as a config names them.

use super::ArmConfig;
use crate::servo::setup::{Follows, SetupTarget};

impl ArmConfig {
    /// Every servo to set up, in config order; a doubled joint's shadow right
    /// after its primary (named `DOF's shadow`; `--dof DOF` takes both); the
    /// gripper last (`--dof gripper`), as `armctl setup` and the panel take them.
    pub fn setup_targets(&self) -> Vec<SetupTarget> {
        let mut out = Vec::new();
        for a in &self.actuators {
            let dof = self.skeleton.dof(a.dof).name.clone();
            if let Some(sh) = a.servo.shadow {
                out.push(SetupTarget {
                    dof: dof.clone(),
                    id: a.servo.id,
                    model: a.servo.model,
                    baud: self.bus.baud,
                    return_delay_us: a.servo.return_delay_us,
                    follows: None,
                });
                out.push(SetupTarget {
                    dof: format!("{dof}'s shadow"),
                    id: sh.id,
                    model: sh.model,
                    baud: self.bus.baud,
                    return_delay_us: a.servo.return_delay_us,
                    follows: Some(Follows {
                        primary: a.servo.id,
                        drive_mode: sh.drive_mode(),
                        operating_mode: a.servo.mode,
                    }),
                });
            } else {
                out.push(SetupTarget {
                    dof,
                    id: a.servo.id,
                    model: a.servo.model,
                    baud: self.bus.baud,
                    return_delay_us: a.servo.return_delay_us,
                    follows: None,
                });
            }
        }
        if let Some(g) = &self.gripper {
            out.push(SetupTarget {
                dof: g.servo.name.clone(),
                id: g.servo.spec.id,
                model: g.servo.spec.model,
                baud: self.bus.baud,
                return_delay_us: self.bus.return_delay_us,
                follows: None,
            });
        }
        out
    }
}
