//! Instructions a family has or lacks: Fast Sync Read and Reboot are
//! Dynamixel Protocol 2.0's, and Feetech's STS protocol has neither. A bus
//! offers each through [`ServoBus::as_fast_sync_read`] and
//! [`ServoBus::as_reboot`] (`None` where its family lacks it), so the
//! neutral trait holds no method one family must refuse, and a caller asks
//! before it plans on one.
//!
//! Their errors are [`BusFailure`]s (the backend's error, kept whole): a
//! capability is a trait object, the same for every backend's error type.
//!
//! [`ServoBus::as_fast_sync_read`]: super::ServoBus::as_fast_sync_read
//! [`ServoBus::as_reboot`]: super::ServoBus::as_reboot

use super::{BusError, BusFailure, ErrorKind, Status, SyncRead, SyncReplies};

/// Fast Sync Read (Dynamixel Protocol 2.0, instruction 0x8A; X-series
/// firmware 45 and later): the same item from several servos in one status
/// packet.
pub trait FastSyncRead {
    /// Reads `read` from every id into `out` (cleared first). Every id must
    /// answer, as for [`super::ServoBus::sync_read`].
    fn fast_sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), BusFailure>;
}

/// Reboot (Dynamixel Protocol 2.0, instruction 0x08): the servo restarts,
/// which clears its hardware errors (torque comes back off).
pub trait Reboot {
    /// Reboots servo `id`.
    fn reboot(&mut self, id: u8) -> Result<Status<()>, BusFailure>;
}

/// The failure of an instruction the bus does not have: nothing was sent.
/// For a wrapper bus whose inner bus turned out to lack it.
pub fn lacking(instruction: &'static str) -> BusFailure {
    BusFailure::new(Lacking { instruction })
}

/// An instruction the bus's family does not have.
#[derive(Debug)]
struct Lacking {
    instruction: &'static str,
}

impl std::fmt::Display for Lacking {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "this bus has no {} instruction (nothing sent)",
            self.instruction
        )
    }
}

impl std::error::Error for Lacking {}

impl BusError for Lacking {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Request
    }
}
