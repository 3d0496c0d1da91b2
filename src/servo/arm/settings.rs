//! What the arm keeps in each servo: the configured servos and the
//! options they are driven with, the position limits and Homing Offsets
//! written to them, and the motion profile.

use super::{decoded_in, Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::ControlTable;
use crate::servo::ServoSpec;
use crate::skeleton::{DofId, Limits};

/// One servo of the arm, with what the controller needs of its DOF.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct ArmServo {
    /// The DOF it drives.
    pub dof: DofId,
    /// The DOF's name.
    pub dof_name: String,
    /// The joint's name.
    pub joint: String,
    /// The servo.
    pub spec: ServoSpec,
    /// The DOF's joint limits.
    pub joint_limits: Limits,
    /// Min/Max Position Limit, ticks: the joint range in whole ticks.
    pub limits_ticks: (i64, i64),
}

/// How the arm is driven.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArmOptions {
    /// Extra attempts after a timeout or a corrupted reply.
    pub retries: u32,
    /// Profile Velocity written to every servo, in its family's units
    /// (the X series' 0.229 rev/min, the STS's 0.732 rev/min: the table's
    /// `rpm_per_velocity_unit`).
    pub profile_velocity: u32,
    /// Profile Acceleration written to every servo, in its family's units
    /// (the table's `rev_per_min2_per_acceleration_unit`).
    pub profile_acceleration: u32,
    /// The deceleration of a controlled stop ([`Arm::stop`]), Profile
    /// Acceleration units.
    pub stop_deceleration: u32,
}

impl ArmOptions {
    /// The stop deceleration, Profile Acceleration units of `t`'s family,
    /// that brings a servo from `profile_velocity` (its units) to rest
    /// within `within_s` seconds: rounded up, at least 1.
    pub fn stop_deceleration_for(t: &ControlTable, profile_velocity: u32, within_s: f64) -> u32 {
        let dps = f64::from(profile_velocity) * t.dps_per_velocity_unit();
        let units = dps / within_s.max(1e-3) / t.dps2_per_acceleration_unit();
        (units.ceil() as u32).clamp(1, t.profile_acceleration_max_units)
    }
}

impl ArmOptions {
    /// What a config that says nothing gets, in `t`'s family's units: 2
    /// retries, about 90 °/s and 360 °/s², and a stop from that velocity
    /// to rest within 100 ms (on the X series: 66, 17 and 43).
    pub fn for_table(t: &ControlTable) -> ArmOptions {
        let units = |v: f64, per: f64, max: u32| ((v / per).round() as u32).clamp(1, max.max(1));
        let profile_velocity = units(90.0, t.dps_per_velocity_unit(), u32::MAX);
        ArmOptions {
            retries: 2,
            profile_velocity,
            profile_acceleration: units(
                360.0,
                t.dps2_per_acceleration_unit(),
                t.profile_acceleration_max_units,
            ),
            stop_deceleration: ArmOptions::stop_deceleration_for(t, profile_velocity, 0.1),
        }
    }
}

/// A servo and the Min/Max Position Limit read back after writing, ticks.
pub type WrittenLimits = (ArmServo, (i64, i64));

impl<B: ServoBus> Arm<B> {
    /// Writes one servo's Min and Max Position Limit from its joint limits
    /// (one write where they lie together, as in the X series).
    fn write_limits_of(&mut self, s: &ArmServo) -> Result<(), ArmError> {
        let id = s.spec.id;
        for (address, data) in self.table.limits_writes(s.limits_ticks) {
            self.write_eeprom_one("write of the position limits", id, address, &data)?;
        }
        Ok(())
    }

    /// One servo's (Min, Max) Position Limit, ticks, in one read.
    fn read_limits_of(&mut self, s: &ArmServo) -> Result<(i64, i64), ArmError> {
        let t = self.table;
        let (address, length) = t.limits_block();
        let id = s.spec.id;
        let r = self.retry("read of the position limits", Some(id), |b| {
            b.read(id, address, length)
        })?;
        Ok((
            decoded_in(t.min_position_limit, id, address, &r.data)?,
            decoded_in(t.max_position_limit, id, address, &r.data)?,
        ))
    }

    /// Each servo's Homing Offset, ticks (one read per servo).
    pub fn homing_offsets(&mut self) -> Result<Vec<i64>, ArmError> {
        let item = self.table.homing_offset;
        let ids: Vec<u8> = self.servos.iter().map(|s| s.spec.id).collect();
        ids.into_iter()
            .map(|id| self.read_item(id, "read of Homing Offset", item))
            .collect()
    }

    /// The Homing Offset range position control honours, ticks.
    pub fn homing_offset_max_ticks(&self) -> i64 {
        self.table.homing_offset_max_ticks
    }

    /// Writes Min/Max Position Limit of every servo from the (calibrated)
    /// joint limits, with torque off, and reads them back.
    pub fn write_position_limits(&mut self) -> Result<Vec<WrittenLimits>, ArmError> {
        self.set_torque(false, None)?;
        let mut out = Vec::new();
        for s in self.servos.clone() {
            if !s.spec.mode.honours_position_limits() {
                continue;
            }
            self.write_limits_of(&s)?;
            let read_back = self.read_limits_of(&s)?;
            out.push((s, read_back));
        }
        Ok(out)
    }

    /// Writes the motion profile where it may not be in the servos: none
    /// written yet (an arm not connected), or a stop left its deceleration
    /// in a servo still moving (see [`Arm::stop`]); nothing otherwise.
    pub(super) fn restore_profiles(&mut self) -> Result<(), ArmError> {
        if !self.profile_pending {
            return Ok(());
        }
        let ids = self.driven_ids();
        self.sync_write_profiles(&ids)?;
        self.profile_pending = false;
        Ok(())
    }

    /// The motion profile of the options written to every one of `ids`:
    /// one Sync Write per write of [`ControlTable::profile_writes`] (one in
    /// the X series).
    pub(super) fn sync_write_profiles(&mut self, ids: &[u8]) -> Result<(), ArmError> {
        for (address, data) in self.profile_writes() {
            self.wire.clear();
            for _ in ids {
                self.wire.extend_from_slice(&data);
            }
            let length = u16::try_from(data.len()).unwrap_or(u16::MAX);
            self.sync_write_all("sync write of the motion profile", address, length, ids)?;
        }
        Ok(())
    }

    /// One servo's motion profile as written, from the options: the
    /// writes of Profile Acceleration and Profile Velocity.
    pub(super) fn profile_writes(&self) -> Vec<(u16, Vec<u8>)> {
        self.table.profile_writes(
            i64::from(self.options.profile_acceleration),
            i64::from(self.options.profile_velocity),
        )
    }
}

#[cfg(test)]
mod option_tests {
    use super::*;
    use crate::servo::{STS_SERIES, X_SERIES};

    #[test]
    fn the_defaults_are_the_same_motion_in_each_familys_units() {
        let x = ArmOptions::for_table(&X_SERIES);
        assert_eq!(
            (
                x.retries,
                x.profile_velocity,
                x.profile_acceleration,
                x.stop_deceleration
            ),
            (2, 66, 17, 43)
        );
        let s = ArmOptions::for_table(&STS_SERIES);
        // About 90 °/s in the STS's own units, not the X series' 66.
        let dps = f64::from(s.profile_velocity) * STS_SERIES.dps_per_velocity_unit();
        assert!((dps - 90.0).abs() < 5.0, "{dps} °/s");
        assert_ne!(s.profile_velocity, x.profile_velocity);
    }
}
