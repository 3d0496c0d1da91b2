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
