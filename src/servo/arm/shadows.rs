//! Doubled joints: a DOF whose primary servo has a shadow (Interbotix's
//! shoulders and elbows). The shadow follows every packet to its primary's
//! id through its Secondary ID, so goals, profiles and torque go to the
//! primary alone; the arm reads the shadow by its own id for its health and
//! state, and checks at connect that it is set up to follow.

use super::Arm;
use crate::servo::bus::ServoBus;

impl<B: ServoBus> Arm<B> {
    /// Which servo `id` is: its index in the arm and whether it is that
    /// DOF's shadow. The gripper's index is one past the arm's servos.
    pub(super) fn who(&self, id: u8) -> Option<(usize, bool)> {
        if self.gripper.as_ref().is_some_and(|g| g.spec.id == id) {
            return Some((self.servos.len(), false));
        }
        self.servos.iter().enumerate().find_map(|(i, s)| {
            if s.spec.id == id {
                Some((i, false))
            } else if s.spec.shadow.is_some_and(|sh| sh.id == id) {
                Some((i, true))
            } else {
                None
            }
        })
    }

    /// How a servo is named in messages: its DOF, the DOF's shadow, or the
    /// gripper.
    pub(super) fn name_of(&self, index: usize, shadow: bool) -> String {
        let Some(s) = self.servos.get(index) else {
            return self
                .gripper
                .as_ref()
                .map_or_else(|| "gripper".to_string(), |g| g.name.clone());
        };
        if shadow {
            format!("{}'s shadow", s.dof_name)
        } else {
            s.dof_name.clone()
        }
    }

    /// The bus id of servo `index`, of its shadow, or of the gripper.
    pub(super) fn id_of(&self, index: usize, shadow: bool) -> u8 {
        let Some(s) = self.servos.get(index) else {
            return self.gripper.as_ref().map_or(0, |g| g.spec.id);
        };
        match s.spec.shadow {
            Some(sh) if shadow => sh.id,
            _ => s.spec.id,
        }
    }

    /// The Min/Max Position Limit goals are clamped into for servo `id`
    /// (an arm servo's, or the gripper's range), ticks.
    pub(super) fn limits_of(&self, id: u8) -> Option<(i64, i64)> {
        match self.who(id) {
            Some((i, false)) if i < self.servos.len() => Some(self.servos[i].limits_ticks),
            Some((_, false)) => self.gripper.as_ref().map(|g| g.range_ticks()),
            _ => None,
        }
    }

    /// `ids` and the shadows of the servos among them: what a read of
    /// their health must cover.
    pub(super) fn with_shadows(&self, ids: &[u8]) -> Vec<u8> {
        let mut all = ids.to_vec();
        all.extend(
            self.servos
                .iter()
                .filter(|s| ids.contains(&s.spec.id))
                .filter_map(|s| s.spec.shadow.map(|sh| sh.id)),
        );
        all
    }
}
