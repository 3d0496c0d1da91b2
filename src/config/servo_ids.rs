//! The servos a person names by their DOFs (and the gripper by its name),
//! for the commands that act on some servos of an arm: torque, reboot,
//! clearing a fault.

use super::ArmConfig;

/// A name no servo of the config drives.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no servo drives a DOF named `{}` (servo DOFs: {})", crate::text::quoted(.name), .known.join(", "))]
pub struct NoServoFor {
    /// The name given.
    pub name: String,
    /// The names that are servos' (the arm's DOFs, then the gripper).
    pub known: Vec<String>,
}

impl ArmConfig {
    /// The ids of the servos that drive `names`: the arm's DOFs by name,
    /// the gripper by its name, in the order given.
    pub fn servo_ids_of(&self, names: &[String]) -> Result<Vec<u8>, NoServoFor> {
        let servos = self.arm_servos();
        let gripper = self
            .gripper
            .as_ref()
            .map(|g| (&g.servo.name, g.servo.spec.id));
        names
            .iter()
            .map(|name| {
                servos
                    .iter()
                    .find(|s| &s.dof_name == name)
                    .map(|s| s.spec.id)
                    .or_else(|| gripper.filter(|(n, _)| *n == name).map(|(_, id)| id))
                    .ok_or_else(|| NoServoFor {
                        name: name.clone(),
                        known: servos
                            .iter()
                            .map(|s| s.dof_name.clone())
                            .chain(gripper.map(|(n, _)| n.clone()))
                            .collect(),
                    })
            })
            .collect()
    }
}

/// A servo of the config as a person names it: by its id, or by the DOF it
/// drives (`DOF (shadow)` for a doubled joint's second servo, the gripper by
/// its name).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedServo {
    /// Its id.
    pub id: u8,
    /// The DOF (or gripper) it drives, as above.
    pub name: String,
    /// Its model.
    pub model: crate::servo::ServoModel,
    /// The position range the config gives it (Min/Max Position Limit),
    /// ticks.
    pub limits_ticks: (i64, i64),
}

impl ArmConfig {
    /// Every servo of the config: the arm's in DOF order, each doubled
    /// joint's shadow after its primary, the gripper last.
    pub fn named_servos(&self) -> Vec<NamedServo> {
        let mut all = Vec::new();
        for s in self.arm_servos() {
            all.push(NamedServo {
                id: s.spec.id,
                name: s.dof_name.clone(),
                model: s.spec.model,
                limits_ticks: s.limits_ticks,
            });
            if let Some(sh) = s.spec.shadow {
                all.push(NamedServo {
                    id: sh.id,
                    name: format!("{} (shadow)", s.dof_name),
                    model: sh.model,
                    limits_ticks: s.limits_ticks,
                });
            }
        }
        if let Some(g) = &self.gripper {
            all.push(NamedServo {
                id: g.servo.spec.id,
                name: g.servo.name.clone(),
                model: g.servo.spec.model,
                limits_ticks: g.servo.range_ticks(),
            });
        }
        all
    }

    /// The servo `which` names: an id, or a name of [`ArmConfig::named_servos`].
    pub fn named_servo(&self, which: &str) -> Option<NamedServo> {
        let all = self.named_servos();
        let id = which.parse::<u8>().ok();
        all.into_iter()
            .find(|s| Some(s.id) == id || s.name == which)
    }
}
