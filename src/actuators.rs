//! The actuator map: which servo drives which DOF. The skeleton is pure
//! kinematics and knows nothing of servos; the servo layer knows nothing of
//! configs. The config builds this map beside the skeleton, and everything
//! that joins the two (the arm's servo list, the simulated chain, set-up)
//! reads it.

use crate::servo::ServoSpec;
use crate::skeleton::DofId;

/// One DOF and the servo that drives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    /// The DOF.
    pub dof: DofId,
    /// Its servo.
    pub servo: ServoSpec,
}

/// Every servo-driven DOF, in DOF order; each DOF and each servo id once
/// (the config checks it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Actuators {
    by_dof: Vec<Actuator>,
}

impl Actuators {
    /// The map, sorted into DOF order.
    pub fn new(mut actuators: Vec<Actuator>) -> Actuators {
        actuators.sort_by_key(|a| a.dof.0);
        Actuators { by_dof: actuators }
    }

    /// The servo driving `dof`, if one does.
    pub fn servo_of(&self, dof: DofId) -> Option<&ServoSpec> {
        self.by_dof
            .binary_search_by_key(&dof.0, |a| a.dof.0)
            .ok()
            .map(|i| &self.by_dof[i].servo)
    }

    /// Every actuator, in DOF order.
    pub fn iter(&self) -> std::slice::Iter<'_, Actuator> {
        self.by_dof.iter()
    }

    /// How many DOFs have a servo.
    pub fn len(&self) -> usize {
        self.by_dof.len()
    }

    /// Whether no DOF has a servo (a simulated body).
    pub fn is_empty(&self) -> bool {
        self.by_dof.is_empty()
    }
}

impl<'a> IntoIterator for &'a Actuators {
    type Item = &'a Actuator;
    type IntoIter = std::slice::Iter<'a, Actuator>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}
