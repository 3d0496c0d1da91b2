//! Doubled joints: a DOF whose primary servo has a shadow (Interbotix's
//! shoulders and elbows). The shadow follows every packet to its primary's
//! id through its Secondary ID, so goals, profiles and torque go to the
//! primary alone; the arm reads the shadow by its own id for its health and
//! state, and checks at connect that it is set up to follow.

use super::{decoded_in, Arm, ArmError};
use crate::servo::bus::ServoBus;

impl<B: ServoBus> Arm<B> {
    /// Which servo `id` is: its index in the arm and whether it is that
    /// DOF's shadow.
    pub(super) fn who(&self, id: u8) -> Option<(usize, bool)> {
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

    /// How a servo is named in messages: its DOF, or the DOF's shadow.
    pub(super) fn name_of(&self, index: usize, shadow: bool) -> String {
        let dof = &self.servos[index].dof_name;
        if shadow {
            format!("{dof}'s shadow")
        } else {
            dof.clone()
        }
    }

    /// The bus id of servo `index`, or of its shadow.
    pub(super) fn id_of(&self, index: usize, shadow: bool) -> u8 {
        let spec = &self.servos[index].spec;
        match spec.shadow {
            Some(sh) if shadow => sh.id,
            _ => spec.id,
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

    /// Checks each shadow is set up to follow its primary: Secondary ID the
    /// primary's id, Drive Mode its reverse bit (mirrored or not), the
    /// primary's Operating Mode. A shadow set up otherwise would not move
    /// with its primary (or would fight it): refused, with the fix. Reads
    /// one block per shadow; writes nothing.
    pub(super) fn check_shadows(&mut self) -> Result<(), ArmError> {
        let t = self.table;
        let (address, length) = t.settings_block();
        for i in 0..self.servos.len() {
            let s = self.servos[i].clone();
            let Some(sh) = s.spec.shadow else { continue };
            let block = self.retry(
                "read of a shadow's Drive Mode … Secondary ID",
                None,
                |b| b.read(sh.id, address, length),
            )?;
            let wanted = [
                (t.secondary_id, i64::from(s.spec.id)),
                (t.drive_mode, i64::from(sh.drive_mode())),
                (t.operating_mode, i64::from(s.spec.mode.register_value())),
            ];
            for (item, want) in wanted {
                let found = decoded_in(item, sh.id, address, &block.data)?;
                if found != want {
                    return Err(ArmError::ShadowNotSetUp {
                        dof: s.dof_name.clone(),
                        primary: s.spec.id,
                        shadow: sh.id,
                        setting: item.name,
                        found,
                        wanted: want,
                    });
                }
            }
        }
        Ok(())
    }
}
