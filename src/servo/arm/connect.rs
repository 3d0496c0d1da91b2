//! Connecting: every configured servo found, checked and set up in a few
//! transfers, however many servos there are. One Sync Read of Model Number
//! … Homing Offset (each answers, is the configured model, and has the
//! settings armctl keeps, shadows included), one of Torque Enable …
//! Hardware Error Status (faults, and whether an EEPROM write may go ahead),
//! one of the position limits; then one Sync Write per item that must
//! change (torque off), read back in one Sync Read, one Sync Write of the
//! limits where they differ, and one of the motion profile.

use super::{decoded_in, Arm, ArmError, ArmOptions, ArmServo};
use crate::servo::bus::{ServoBus, SyncReplies};
use crate::servo::registers::Register;
use crate::servo::{ControlTable, ServoSpec};

/// A servo whose EEPROM settings connect keeps: its id, what it drives (for
/// messages) and its spec.
pub(super) struct Kept {
    pub(super) id: u8,
    pub(super) name: String,
    pub(super) spec: ServoSpec,
}

/// One Sync Read's replies and where the block they hold starts: the
/// values connect decides from.
pub(super) struct Block {
    start: u16,
    replies: SyncReplies,
}

impl Block {
    /// `item` of servo `id`, from its reply.
    pub(super) fn value(&self, id: u8, item: Register) -> Result<i64, ArmError> {
        let data = self
            .replies
            .iter()
            .find(|r| r.id == id)
            .map(|r| r.data)
            .ok_or(ArmError::ShortReply {
                id,
                what: item.name,
                expected: usize::from(item.address + item.size - self.start),
                got: 0,
            })?;
        decoded_in(item, id, self.start, data)
    }
}

impl<B: ServoBus> Arm<B> {
    /// Connects: checks that every configured servo answers and is its
    /// model, reads hardware errors (kept: [`Arm::command`] refuses while
    /// any is set), checks each shadow is set up, makes each servo's Drive
    /// Mode, Operating Mode and Homing Offset what armctl keeps and its
    /// Min/Max Position Limit its joint limits (EEPROM: written only while
    /// torque is off, refused with the fix otherwise; values already right
    /// are left alone), and writes Profile Velocity/Acceleration so moves
    /// are smooth. Four transfers on an arm set up already, whatever its
    /// number of servos (five where the limits must be written).
    pub fn connect(bus: B, servos: Vec<ArmServo>, options: ArmOptions) -> Result<Arm<B>, ArmError> {
        Arm::connect_with(bus, servos, options, false)
    }

    /// [`Arm::connect`], the settings that differ while torque is on left
    /// pending when `defer` says so.
    fn connect_with(
        bus: B,
        servos: Vec<ArmServo>,
        options: ArmOptions,
        defer: bool,
    ) -> Result<Arm<B>, ArmError> {
        let mut arm = Arm::unchecked(bus, servos, options);
        arm.defer_settings = defer;
        let identity = arm.check_presence()?;
        arm.use_fast_sync_read(true);
        arm.refresh_faults()?;
        arm.check_shadows(&identity)?;
        arm.settle_settings(&identity)?;
        arm.write_profiles()?;
        Ok(arm)
    }

    /// Connects as [`Arm::connect`] does, except that an EEPROM setting
    /// (Drive Mode, Operating Mode, Homing Offset, the position limits)
    /// that differs from the config while its servo's torque is on is not
    /// refused: it is left as it is and listed in
    /// [`Arm::pending_settings`]. For the commands that must work whatever
    /// the servos hold (reading their status, switching torque off): after
    /// torque goes off, [`Arm::write_pending_settings`] writes them. A
    /// command that moves connects with [`Arm::connect`] and is refused,
    /// with what would be written, until then.
    pub fn connect_deferring_settings(
        bus: B,
        servos: Vec<ArmServo>,
        options: ArmOptions,
    ) -> Result<Arm<B>, ArmError> {
        Arm::connect_with(bus, servos, options, true)
    }

    /// The EEPROM settings left as they were because torque was on
    /// ([`Arm::connect_deferring_settings`]): each says the servo, the
    /// item, what it holds and what the config wants.
    pub fn pending_settings(&self) -> &[ArmError] {
        &self.pending_settings
    }

    /// Writes the pending settings of the servos whose torque is off now
    /// (read again first; those still holding stay pending) and returns
    /// the ones written.
    pub fn write_pending_settings(&mut self) -> Result<Vec<ArmError>, ArmError> {
        if self.pending_settings.is_empty() {
            return Ok(Vec::new());
        }
        // The gripper's are settled when it is attached: they stay.
        let (before, gripper): (Vec<ArmError>, Vec<ArmError>) =
            std::mem::take(&mut self.pending_settings)
                .into_iter()
                .partition(|p| p.servo_id().is_some_and(|id| self.ids.contains(&id)));
        self.pending_settings = gripper;
        self.refresh_faults()?;
        let identity = self.check_presence()?;
        self.settle_settings(&identity)?;
        let still = &self.pending_settings;
        Ok(before.into_iter().filter(|p| !still.contains(p)).collect())
    }

    /// The arm servos' kept settings and position limits made the config's
    /// (or left pending, where the arm defers them).
    fn settle_settings(&mut self, identity: &Block) -> Result<(), ArmError> {
        let kept: Vec<Kept> = self
            .servos
            .iter()
            .map(|s| Kept {
                id: s.spec.id,
                name: s.dof_name.clone(),
                spec: s.spec.clone(),
            })
            .collect();
        self.ensure_settings(&kept, identity)?;
        let limits = self.read_watched(
            "sync read of Max/Min Position Limit",
            self.table.limits_block(),
        )?;
        self.write_limits(&limits)
    }

    /// Checks every watched servo answers and is its configured model: one
    /// Sync Read of the identity block (the firmware decides Fast Sync
    /// Read), given back for the settings it holds. A servo that does not
    /// answer is named as missing.
    pub(super) fn check_presence(&mut self) -> Result<Block, ArmError> {
        let t = self.table;
        let (address, length) = t.identity_block();
        let watched = std::mem::take(&mut self.watched);
        let read = self.sync_read_of(
            "sync read of Model Number … Homing Offset",
            &watched,
            address,
            length,
        );
        self.watched = watched;
        if let Err(e) = read {
            return Err(self.as_missing(e));
        }
        for (w, r) in self.replies.iter().enumerate() {
            let Some((i, shadow)) = self.who(r.id) else {
                continue;
            };
            // The gripper, watched once attached, was checked then.
            let Some(s) = self.servos.get(i) else {
                continue;
            };
            let model = match s.spec.shadow {
                Some(sh) if shadow => sh.model,
                _ => s.spec.model,
            };
            let found = decoded_in(t.model_number, r.id, address, r.data)?;
            let firmware = decoded_in(t.firmware_version, r.id, address, r.data)?;
            if let Some(f) = self.firmware.get_mut(w) {
                *f = firmware as u8;
            }
            if found != i64::from(model.model_number()) {
                return Err(ArmError::ModelMismatch {
                    id: r.id,
                    dof: self.name_of(i, shadow),
                    expected: model.name().to_string(),
                    expected_number: model.model_number(),
                    found: found as u16,
                });
            }
        }
        Ok(Block {
            start: address,
            replies: self.replies.clone(),
        })
    }

    /// One Sync Read of `(address, length)` of every watched servo.
    fn read_watched(&mut self, what: &str, block: (u16, u16)) -> Result<Block, ArmError> {
        let watched = std::mem::take(&mut self.watched);
        let read = self.read_block_of(what, &watched, block);
        self.watched = watched;
        read
    }

    /// One Sync Read of `(address, length)` of the servos `ids`.
    pub(super) fn read_block_of(
        &mut self,
        what: &str,
        ids: &[u8],
        (address, length): (u16, u16),
    ) -> Result<Block, ArmError> {
        self.sync_read_of(what, ids, address, length)?;
        Ok(Block {
            start: address,
            replies: self.replies.clone(),
        })
    }

    /// Whether servo `id` holds torque, as the last health read found it.
    pub(super) fn torque_on(&self, id: u8) -> bool {
        self.health
            .iter()
            .any(|h| h.torque_on && self.id_of(h.index, h.shadow) == id)
    }

    /// Checks each shadow follows its primary (Secondary ID, Drive Mode's
    /// reverse bit, Operating Mode), from the identity block read.
    fn check_shadows(&self, identity: &Block) -> Result<(), ArmError> {
        let t = self.table;
        for s in &self.servos {
            let Some(sh) = s.spec.shadow else { continue };
            let (Some(secondary_id), Some(drive_mode)) = (t.secondary_id, t.drive_mode) else {
                return Err(ArmError::ItemNotInFamily {
                    id: sh.id,
                    dof: s.dof_name.clone(),
                    family: t.family,
                    item: "Secondary ID and Drive Mode",
                    what: "a doubled joint's shadow",
                });
            };
            let wanted = [
                (secondary_id, i64::from(s.spec.id)),
                (drive_mode, i64::from(sh.drive_mode())),
                (t.operating_mode, mode_value(t, &s.spec, &s.dof_name)?),
            ];
            for (item, want) in wanted {
                let found = identity.value(sh.id, item)?;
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

    /// The EEPROM settings armctl keeps on each of `servos`: Drive Mode 0
    /// (armctl reverses in software, profiles velocity-based), the
    /// configured Operating Mode and the calibrated Homing Offset, as found
    /// in `found_in`. Those that differ are written with torque off (refused,
    /// with the fix, while torque is on), one Sync Write per item, and read
    /// back in one Sync Read.
    pub(super) fn ensure_settings(
        &mut self,
        servos: &[Kept],
        found_in: &Block,
    ) -> Result<(), ArmError> {
        let t = self.table;
        // Each servo's settings with their values, the same items for all.
        let wanted: Vec<Vec<(Register, i64)>> = servos
            .iter()
            .map(|s| {
                Ok(t.kept_settings(
                    mode_value(t, &s.spec, &s.name)?,
                    i64::from(s.spec.homing_offset_ticks),
                ))
            })
            .collect::<Result<_, ArmError>>()?;
        let items: Vec<Register> = wanted
            .first()
            .map(|w| w.iter().map(|(item, _)| *item).collect())
            .unwrap_or_default();
        let mut changed: Vec<u8> = Vec::new();
        for (k, item) in items.into_iter().enumerate() {
            let mut ids = Vec::new();
            let mut wire = Vec::new();
            for (s, w) in servos.iter().zip(&wanted) {
                let Some(&(_, value)) = w.get(k) else {
                    continue;
                };
                let found = found_in.value(s.id, item)?;
                if found == value {
                    continue;
                }
                if self.torque_on(s.id) {
                    let e = ArmError::SettingNeedsTorqueOff {
                        id: s.id,
                        dof: s.name.clone(),
                        setting: item.name,
                        found,
                        wanted: value,
                    };
                    if !self.defer_settings {
                        return Err(e);
                    }
                    self.pending_settings.push(e);
                    continue;
                }
                ids.push(s.id);
                item.encode_into(value, &mut wire);
            }
            if ids.is_empty() {
                continue;
            }
            self.sync_write_eeprom(
                "sync write of a setting",
                item.address,
                item.size,
                &ids,
                &wire,
            )?;
            for id in ids {
                if !changed.contains(&id) {
                    changed.push(id);
                }
            }
        }
        if changed.is_empty() {
            return Ok(());
        }
        self.check_settings_took(servos, &wanted, &changed)
    }

    /// Each setting written to `changed` took: the settings block read
    /// back in one Sync Read, every value of `wanted` (a list a servo of
    /// `servos`) as written.
    fn check_settings_took(
        &mut self,
        servos: &[Kept],
        wanted: &[Vec<(Register, i64)>],
        changed: &[u8],
    ) -> Result<(), ArmError> {
        let t = self.table;
        // Each one took: read back in one.
        let (address, length) = t.settings_block();
        self.sync_read_of(
            "sync read of the settings written",
            changed,
            address,
            length,
        )?;
        let replies = self.replies.clone();
        for (s, w) in servos.iter().zip(wanted) {
            if !changed.contains(&s.id) {
                continue;
            }
            let data = replies
                .iter()
                .find(|r| r.id == s.id)
                .map_or(&[][..], |r| r.data);
            for &(item, value) in w {
                let now = decoded_in(item, s.id, address, data)?;
                if now != value {
                    return Err(ArmError::SettingNotTaken {
                        id: s.id,
                        dof: s.name.clone(),
                        setting: item.name,
                        found: now,
                        wanted: value,
                    });
                }
            }
        }
        Ok(())
    }

    /// Min/Max Position Limit of every servo that honours them made its
    /// joint limits: those that differ in `found` are written in one Sync
    /// Write (one per run of adjacent items: one in the X series; torque
    /// off; refused with the fix while torque is on).
    fn write_limits(&mut self, found: &Block) -> Result<(), ArmError> {
        let t = self.table;
        let mut ids = Vec::new();
        // Per write of the limits (the same for every servo of the
        // table), every chosen servo's bytes for it, in id order.
        let mut runs: Vec<(u16, u16, Vec<u8>)> = Vec::new();
        let honoured: Vec<(u8, String, (i64, i64))> = self
            .servos
            .iter()
            // Extended position mode ignores the limits (and they could not
            // hold its range): armctl's clamps are all there is.
            .filter(|s| s.spec.mode.honours_position_limits())
            .map(|s| (s.spec.id, s.dof_name.clone(), s.limits_ticks))
            .collect();
        for (id, name, limits_ticks) in honoured {
            if !self.limits_differ(found, id, &name, limits_ticks)? {
                continue;
            }
            ids.push(id);
            for (k, (address, data)) in t.limits_writes(limits_ticks).into_iter().enumerate() {
                match runs.get_mut(k) {
                    Some((_, _, wire)) => wire.extend_from_slice(&data),
                    None => runs.push((address, data.len() as u16, data)),
                }
            }
        }
        for (address, length, wire) in &runs {
            self.sync_write_eeprom(
                "sync write of the position limits",
                *address,
                *length,
                &ids,
                wire,
            )?;
        }
        Ok(())
    }

    /// Whether servo `id`'s Min/Max Position Limit, as `found` holds them,
    /// must be written to become `wanted`: not when they are already; an
    /// error (with the fix) when they differ while its torque is on, since
    /// EEPROM takes no write then.
    pub(super) fn limits_differ(
        &mut self,
        found: &Block,
        id: u8,
        name: &str,
        wanted: (i64, i64),
    ) -> Result<bool, ArmError> {
        let t = self.table;
        let now = (
            found.value(id, t.min_position_limit)?,
            found.value(id, t.max_position_limit)?,
        );
        if now == wanted {
            return Ok(false);
        }
        if self.torque_on(id) {
            let e = ArmError::LimitsNeedTorqueOff {
                id,
                dof: name.to_string(),
                found: now,
                wanted,
            };
            if !self.defer_settings {
                return Err(e);
            }
            self.pending_settings.push(e);
            return Ok(false);
        }
        Ok(true)
    }

    /// Profile Acceleration then Profile Velocity of every arm servo: one
    /// Sync Write.
    pub(super) fn write_profiles(&mut self) -> Result<(), ArmError> {
        let ids = self.ids.clone();
        self.sync_write_profiles(&ids)?;
        self.profile_pending = false;
        Ok(())
    }
}

/// The value of Operating Mode for `spec`'s mode in the family of `table`;
/// a mode the family does not have is refused, naming the servo.
fn mode_value(table: &ControlTable, spec: &ServoSpec, dof: &str) -> Result<i64, ArmError> {
    table
        .mode_value(spec.mode)
        .map(i64::from)
        .ok_or_else(|| ArmError::ModeNotInFamily {
            id: spec.id,
            dof: dof.to_string(),
            family: table.family,
            mode: spec.mode,
        })
}
