//! The error of a wire backend (Dynamixel's, Feetech's): the operation,
//! the servo, the kind, what the backend saw beyond the kind, and the
//! underlying error (the protocol crate's or the port's) as the source.
//! One type for every backend, so [`super::FamilyBus`] passes it through.

use super::bus::{BusError, ErrorKind, SyncWrite};
use super::dynamixel::fast_sync::ReplyError;
use std::fmt;
use std::sync::Arc;

/// An error of a wire backend: the operation, the servo, the kind, what
/// armctl saw beyond the kind, and the underlying error as the
/// [`source`](std::error::Error::source).
#[derive(Debug, Clone)]
pub struct BackendError {
    /// The operation, e.g. `read`.
    pub op: &'static str,
    /// The servo, if the operation addressed one.
    pub id: Option<u8>,
    /// The kind of failure.
    pub kind: ErrorKind,
    /// What armctl saw, when there is more to say than the kind.
    pub what: Option<What>,
    /// Why the protocol refuses an operation it does not have.
    pub refusal: Option<&'static str>,
    /// The protocol crate's (or the port's) error, when one caused it.
    source: Option<Arc<dyn std::error::Error + Send + Sync>>,
}

impl BackendError {
    /// An error caused by `cause`.
    pub(crate) fn caused(
        op: &'static str,
        id: Option<u8>,
        kind: ErrorKind,
        cause: impl std::error::Error + Send + Sync + 'static,
    ) -> BackendError {
        BackendError {
            op,
            id,
            kind,
            what: None,
            refusal: None,
            source: Some(Arc::new(cause)),
        }
    }

    /// An error armctl found itself; `what`, if any, says what.
    pub(crate) fn saw(
        op: &'static str,
        id: Option<u8>,
        kind: ErrorKind,
        what: Option<What>,
    ) -> BackendError {
        BackendError {
            op,
            id,
            kind,
            what,
            refusal: None,
            source: None,
        }
    }

    /// A Sync Write whose data does not fit its ids and length (or of no
    /// bytes a servo), refused before the wire.
    pub(crate) fn check_sync_write(write: &SyncWrite) -> Result<(), BackendError> {
        if write.fits() {
            return Ok(());
        }
        let SyncWrite {
            ids, length, data, ..
        } = *write;
        Err(BackendError::saw(
            "sync write",
            None,
            ErrorKind::Request,
            Some(What::DataSize {
                bytes: data.len(),
                servos: ids.len(),
                length,
            }),
        ))
    }

    /// An operation the protocol does not have, refused before the wire.
    pub(crate) fn refused(op: &'static str, id: Option<u8>, why: &'static str) -> BackendError {
        BackendError {
            refusal: Some(why),
            ..BackendError::saw(op, id, ErrorKind::Request, None)
        }
    }
}

/// What the backend saw, beyond an error's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum What {
    /// Another servo's reply came in this one's place.
    ReplyFrom(u8),
    /// Fewer replies came than servos were asked.
    NoReply,
    /// A Fast Sync Read's status packet stopped being read here.
    FastSync(ReplyError),
    /// A Sync Write's data did not fit its ids and length.
    DataSize {
        /// Bytes given.
        bytes: usize,
        /// Servos given.
        servos: usize,
        /// Bytes per servo.
        length: u16,
    },
}

impl fmt::Display for What {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            What::ReplyFrom(other) => write!(f, "reply from servo {other} in its place"),
            What::NoReply => f.write_str("no reply"),
            What::FastSync(reason) => reason.fmt(f),
            What::DataSize {
                bytes,
                servos,
                length,
            } => write!(
                f,
                "{bytes} bytes of data for {servos} servo(s) of {length} bytes each"
            ),
        }
    }
}

impl fmt::Display for BackendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.op)?;
        if let Some(id) = self.id {
            write!(f, " of servo {id}")?;
        }
        if let Some(refusal) = self.refusal {
            return write!(f, ": {refusal}");
        }
        write!(f, ": {}", self.kind)?;
        match self.what {
            // A timeout says "no reply" already.
            Some(What::NoReply) if self.kind == ErrorKind::Timeout => {}
            Some(what) => write!(f, " ({what})")?,
            None => {}
        }
        Ok(())
    }
}

impl std::error::Error for BackendError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source
            .as_deref()
            .map(|e| e as &(dyn std::error::Error + 'static))
    }
}

impl BusError for BackendError {
    fn kind(&self) -> ErrorKind {
        self.kind
    }

    fn servo(&self) -> Option<u8> {
        self.id
    }
}
