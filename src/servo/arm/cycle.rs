//! The control cycle: clamped goals out in one Sync Write, positions in
//! with one (Fast) Sync Read, torque switched on where the arm stands,
//! and reboots.

use super::settings::ArmServo;
use super::{decoded, Arm, ArmError, HardwareFault};
use crate::servo::bus::{ErrorKind, ServoBus};
use crate::servo::limits::{clamp_goal, ClampedGoal};
use crate::servo::FaultClearing;
use crate::skeleton::JointAngles;
use std::time::Duration;

/// What one command sent: per servo, in arm order, the servo and its goal.
/// Borrowed from the arm, so commanding allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandReport<'a> {
    servos: &'a [ArmServo],
    goals: &'a [ClampedGoal],
}

impl<'a> CommandReport<'a> {
    /// The goals, in arm order.
    pub fn goals(&self) -> &'a [ClampedGoal] {
        self.goals
    }

    /// Each servo with its goal, in arm order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&'a ArmServo, &'a ClampedGoal)> + 'a {
        self.servos.iter().zip(self.goals)
    }
}

impl<B: ServoBus> Arm<B> {
    /// Present positions as a pose (one Sync Read); DOFs without a servo
    /// keep their value in `base`.
    pub fn read_angles(&mut self, base: &JointAngles) -> Result<JointAngles, ArmError> {
        let mut pose = base.clone();
        self.read_angles_into(&mut pose)?;
        Ok(pose)
    }

    /// [`Arm::read_angles`] into `pose`: the servos' DOFs are overwritten,
    /// the others kept. Allocates nothing (a control cycle's read).
    pub fn read_angles_into(&mut self, pose: &mut JointAngles) -> Result<(), ArmError> {
        let item = self.table.present_position;
        self.read_all("sync read of Present Position", item.address, item.size)?;
        for (s, r) in self.servos.iter().zip(self.replies.iter()) {
            let ticks = decoded(item, r.id, r.data)?;
            pose.set(s.dof, s.spec.angle_of(ticks));
        }
        Ok(())
    }

    /// Turns torque on or off on the servos with these ids (all if `None`).
    /// Switching on starts safe: each servo's Goal Position is first set to
    /// where it stands (within its limits), so a servo turned by hand while
    /// limp holds there instead of snapping back to an old goal. It is
    /// checked too: a servo whose Torque Enable still reads 0 afterwards (a
    /// hardware error's shutdown refuses it) is reported, never taken as
    /// holding.
    pub fn set_torque(&mut self, on: bool, ids: Option<&[u8]>) -> Result<(), ArmError> {
        self.switch_torque(on, ids, None)
    }

    /// Turns torque on on every driven servo as [`Arm::set_torque`] does,
    /// and returns the pose the arm stands in: the present positions read
    /// for the safe start (DOFs without a servo keep their value in
    /// `base`). What [`Arm::read_angles`] then `set_torque(true, None)` give,
    /// in one read fewer.
    pub fn torque_on_here(&mut self, base: &JointAngles) -> Result<JointAngles, ArmError> {
        let mut pose = base.clone();
        self.switch_torque(true, None, Some(&mut pose))?;
        Ok(pose)
    }

    /// [`Arm::set_torque`], the present pose read into `pose` when given.
    /// Torque on is refused, and nothing written, while a chosen servo (or
    /// its shadow) reports a hardware error: on a family whose servos clear
    /// an error when torque is switched on again (Feetech), a command that
    /// is going to be refused must not clear it unseen, and on the others
    /// the servo would refuse it anyway.
    fn switch_torque(
        &mut self,
        on: bool,
        ids: Option<&[u8]>,
        pose: Option<&mut JointAngles>,
    ) -> Result<(), ArmError> {
        if on {
            let known: Vec<HardwareFault> = self
                .faults
                .iter()
                .filter(|f| {
                    ids.is_none_or(|w| {
                        self.who(f.id)
                            .is_some_and(|(i, _)| w.contains(&self.id_of(i, false)))
                    })
                })
                .cloned()
                .collect();
            if !known.is_empty() {
                return Err(ArmError::Hardware(known));
            }
        }
        self.switch_torque_despite_faults(on, ids, pose)
    }

    /// [`Arm::switch_torque`] without the refusal: what clearing a fault by
    /// torque uses.
    fn switch_torque_despite_faults(
        &mut self,
        on: bool,
        ids: Option<&[u8]>,
        pose: Option<&mut JointAngles>,
    ) -> Result<(), ArmError> {
        let chosen: Vec<u8> = self
            .driven_ids()
            .into_iter()
            .filter(|id| ids.is_none_or(|w| w.contains(id)))
            .collect();
        if on && !chosen.is_empty() {
            let missed = self.hold(&chosen, pose)?;
            if let Some(&id) = missed.first() {
                // It cannot be read: torque on could move it anywhere.
                return Err(self.as_missing(ArmError::Bus {
                    op: "sync read of Present Position before torque on".into(),
                    id: Some(id),
                    dof: self.dof_of(id),
                    kind: ErrorKind::Timeout,
                    attempts: self.options.retries + 1,
                    source: None,
                }));
            }
        }
        let item = self.table.torque_enable;
        self.wire.clear();
        for _ in &chosen {
            item.encode_into(i64::from(on), &mut self.wire);
        }
        self.sync_write_all(
            "sync write of Torque Enable",
            item.address,
            item.size,
            &chosen,
        )?;
        for (i, holding) in self.holding.iter_mut().enumerate() {
            let id = match self.servos.get(i) {
                Some(s) => Some(s.spec.id),
                None => self.gripper.as_ref().map(|g| g.spec.id),
            };
            if id.is_some_and(|id| chosen.contains(&id)) {
                *holding = on;
            }
        }
        if on {
            self.verify_torque_on(&chosen)?;
        }
        Ok(())
    }

    /// Clamps every goal of `angles`, encodes it, and sends all in one Sync
    /// Write. Refuses while a servo reports a hardware error.
    /// Allocates nothing: the report borrows the arm's buffers.
    pub fn command(&mut self, angles: &JointAngles) -> Result<CommandReport<'_>, ArmError> {
        if !self.faults.is_empty() {
            return Err(ArmError::Hardware(self.faults.clone()));
        }
        self.restore_profiles()?;
        let item = self.table.goal_position;
        self.goals.clear();
        self.wire.clear();
        for s in &self.servos {
            let angle = angles.get(s.dof);
            let Some(g) = clamp_goal(angle, s.joint_limits, &s.spec, s.limits_ticks) else {
                self.goals.clear();
                return Err(ArmError::BadGoal {
                    dof: s.dof_name.clone(),
                    angle_rad: angle,
                });
            };
            item.encode_into(g.ticks, &mut self.wire);
            self.goals.push(g);
        }
        let ids = std::mem::take(&mut self.ids);
        let sent =
            self.sync_write_all("sync write of Goal Position", item.address, item.size, &ids);
        self.ids = ids;
        sent?;
        Ok(self.last_command())
    }

    /// The goals of the last [`Arm::command`] that was sent (empty before
    /// the first).
    pub fn last_command(&self) -> CommandReport<'_> {
        CommandReport {
            servos: &self.servos,
            goals: &self.goals,
        }
    }

    /// Reboots the servos with these ids (all if `None`) and clears the
    /// faults seen.
    /// A family without the Reboot instruction ([`crate::servo::capability`])
    /// is refused before anything is sent, with how it clears a fault
    /// instead ([`Arm::clear_faults`] does it either way).
    pub fn reboot(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        if self.bus.as_reboot().is_none() {
            return Err(ArmError::InstructionNotInFamily {
                family: self.table.family,
                instruction: "reboot",
                clearing: self.table.fault_clearing,
            });
        }
        let chosen: Vec<u8> = self
            .servos
            .iter()
            .map(|s| s.spec.id)
            .filter(|id| ids.is_none_or(|w| w.contains(id)))
            .collect();
        for id in chosen {
            self.retry("reboot", Some(id), |b| match b.as_reboot() {
                Some(reboot) => reboot.reboot(id),
                None => Err(crate::servo::capability::lacking("reboot")),
            })?;
        }
        // The firmware takes a moment to come back.
        std::thread::sleep(Duration::from_millis(50));
        self.refresh_faults()?;
        Ok(())
    }

    /// Clears the hardware errors of the servos with these ids (all if
    /// `None`) the way their family does ([`FaultClearing`]) and reads
    /// again: [`Arm::faults`] then holds the errors whose cause is still
    /// there. Torque is off afterwards on the servos cleared, as after a
    /// reboot (a Feetech servo's torque is switched on to clear it, each
    /// holding where it stands, then off again): a caller switches it on.
    pub fn clear_faults(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        match self.table.fault_clearing {
            FaultClearing::Reboot => self.reboot(ids),
            FaultClearing::TorqueReenable => {
                let faulty: Vec<u8> = self
                    .refresh_faults()?
                    .iter()
                    .map(|f| f.id)
                    .filter(|id| ids.is_none_or(|w| w.contains(id)))
                    .collect();
                // A shadow takes its torque from its primary's packet.
                let mut primaries: Vec<u8> = faulty
                    .iter()
                    .filter_map(|&id| self.who(id).map(|(i, _)| self.id_of(i, false)))
                    .collect();
                primaries.dedup();
                if primaries.is_empty() {
                    return Ok(());
                }
                // Torque on holds each where it stands (goal := present
                // first); a servo whose cause is still there stays limp,
                // which is not an error here: the read after says so.
                match self.switch_torque_despite_faults(true, Some(&primaries), None) {
                    Ok(()) | Err(ArmError::TorqueOff { .. } | ArmError::Hardware(_)) => {}
                    Err(e) => return Err(e),
                }
                self.switch_torque(false, Some(&primaries), None)?;
                // Read after: the errors whose cause stays, and a round
                // trip that has the torque-off write taken before the
                // caller goes on (or closes the bus).
                self.refresh_faults().map(|_| ())
            }
        }
    }
}
