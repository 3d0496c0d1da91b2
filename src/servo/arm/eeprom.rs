//! Every EEPROM write goes through here, done the way the servo's family
//! needs: where the family has an EEPROM lock (Feetech's Lock item), it is
//! opened for the write and closed again after it, whatever became of the
//! write. Torque must be off (EEPROM takes no write otherwise): the callers
//! check it, with the fix in their error, and read back what they wrote.

use super::{Arm, ArmError};
use crate::servo::bus::ServoBus;
use crate::servo::bus::SyncWrite;

impl<B: ServoBus> Arm<B> {
    /// Writes `data` at `address` of servo `id`'s EEPROM.
    pub(super) fn write_eeprom_one(
        &mut self,
        op: &str,
        id: u8,
        address: u16,
        data: &[u8],
    ) -> Result<(), ArmError> {
        self.with_eeprom_open(&[id], |arm| {
            arm.retry(op, None, |b| b.write(id, address, data))
                .map(|_| ())
        })
    }

    /// Writes each of `ids`' `length` bytes of `wire` at `address` of its
    /// EEPROM, in one Sync Write.
    pub(super) fn sync_write_eeprom(
        &mut self,
        op: &str,
        address: u16,
        length: u16,
        ids: &[u8],
        wire: &[u8],
    ) -> Result<(), ArmError> {
        self.with_eeprom_open(ids, |arm| {
            arm.retry(op, None, |b| {
                b.sync_write(SyncWrite {
                    ids,
                    address,
                    length,
                    data: wire,
                })
            })
        })
    }

    /// Runs `write` with the EEPROM of `ids` unlocked where the family
    /// locks it, and locks it again after, even when the write failed (an
    /// EEPROM left open would keep what a stray packet writes).
    fn with_eeprom_open(
        &mut self,
        ids: &[u8],
        write: impl FnOnce(&mut Self) -> Result<(), ArmError>,
    ) -> Result<(), ArmError> {
        let Some(lock) = self.table.eeprom_lock else {
            return write(self);
        };
        self.set_lock(ids, lock, 0)?;
        let written = write(self);
        let locked = self.set_lock(ids, lock, 1);
        written.and(locked)
    }

    /// Writes the lock item of `ids` ([`crate::servo::eeprom_lock`]), with
    /// the arm's retries.
    fn set_lock(
        &mut self,
        ids: &[u8],
        lock: crate::servo::registers::Register,
        value: i64,
    ) -> Result<(), ArmError> {
        self.retry("write of the EEPROM lock", None, |b| {
            crate::servo::eeprom_lock::write_lock(b, lock, ids, value)
        })
    }
}
