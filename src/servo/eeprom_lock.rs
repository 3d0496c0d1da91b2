//! A family's EEPROM lock (Feetech's Lock: EEPROM writes are kept only
//! while it reads 0), written the one way both the arm and `setup` use: one
//! Write for one servo, a Sync Write for several.

use super::bus::ServoBus;
use super::registers::Register;
use crate::servo::bus::SyncWrite;

/// Writes `value` (0 opens, 1 closes) into `lock` of every one of `ids`.
pub(crate) fn write_lock<B: ServoBus>(
    bus: &mut B,
    lock: Register,
    ids: &[u8],
    value: i64,
) -> Result<(), B::Error> {
    let bytes = lock.encode(value);
    match ids {
        [id] => bus.write(*id, lock.address, &bytes).map(|_| ()),
        _ => {
            let wire: Vec<u8> = ids.iter().flat_map(|_| bytes.iter().copied()).collect();
            bus.sync_write(SyncWrite {
                ids,
                address: lock.address,
                length: lock.size,
                data: &wire,
            })
        }
    }
}
