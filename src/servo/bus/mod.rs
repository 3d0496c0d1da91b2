//! What the controller needs of a servo bus, as a trait with two backends:
//! [`super::Dynamixel2Bus`] (a real port, or the simulated chain through a
//! pty) and `FakeBus` (scripted, in memory, for unit tests; feature
//! `test-util`).

use std::fmt;

pub mod capability;

use capability::{FastSyncRead, Reboot};

/// What kind of failure an error is, so callers can tell a timeout from a
/// motor fault without knowing the backend. More kinds may come (a match
/// outside this crate needs a `_` arm).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// No (complete) reply in time: a servo missing, unpowered, or at another baud.
    Timeout,
    /// A reply arrived damaged (CRC, framing): noise on the line.
    Corrupted,
    /// The servo answered with an error code (access, range, limit, …).
    Motor(u8),
    /// The port itself failed (unplugged, permission).
    Io,
    /// The call itself was inconsistent (data that does not fit the ids
    /// and length given); nothing was sent.
    Request,
    /// A system call was interrupted by a signal (Ctrl-C): worth repeating,
    /// after the caller has looked at why.
    Interrupted,
}

impl ErrorKind {
    /// Whether trying again may help.
    pub fn is_transient(self) -> bool {
        matches!(
            self,
            ErrorKind::Timeout | ErrorKind::Corrupted | ErrorKind::Interrupted
        )
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Timeout => f.write_str("no reply (timeout)"),
            ErrorKind::Corrupted => f.write_str("corrupted reply"),
            ErrorKind::Motor(code) => write!(f, "the servo reported {}", motor_error_name(*code)),
            ErrorKind::Io => f.write_str("port failure"),
            ErrorKind::Request => f.write_str("inconsistent request (nothing sent)"),
            ErrorKind::Interrupted => f.write_str("interrupted by a signal"),
        }
    }
}

/// The name of a status packet's error number.
pub fn motor_error_name(code: u8) -> &'static str {
    match code {
        1 => "Result Fail (0x01)",
        2 => "Instruction Error (0x02)",
        3 => "CRC Error (0x03)",
        4 => "Data Range Error (0x04)",
        5 => "Data Length Error (0x05)",
        6 => "Data Limit Error (0x06)",
        7 => "Access Error (0x07)",
        _ => "an unknown error",
    }
}

/// An error of a bus backend.
pub trait BusError: std::error::Error + Send + Sync + 'static {
    /// Its kind.
    fn kind(&self) -> ErrorKind;

    /// The servo it concerns, when the backend knows (in a Sync Read, the
    /// one whose reply was missing).
    fn servo(&self) -> Option<u8> {
        None
    }
}

/// A bus backend's error, kept whole (its own text and `source()` chain
/// down to the port's error) with its kind and servo, and cheap to clone,
/// so the errors of [`super::Arm`] can carry it as their source whatever
/// the backend.
#[derive(Clone)]
pub struct BusFailure {
    kind: ErrorKind,
    servo: Option<u8>,
    error: std::sync::Arc<dyn std::error::Error + Send + Sync>,
}

impl BusFailure {
    /// Keeps `error`.
    pub fn new(error: impl BusError) -> BusFailure {
        BusFailure {
            kind: error.kind(),
            servo: error.servo(),
            error: std::sync::Arc::new(error),
        }
    }

    /// Its kind.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// The servo it concerns, when the backend knew.
    pub fn servo(&self) -> Option<u8> {
        self.servo
    }

    /// The backend's error, as its own type (e.g. [`super::DxlError`]).
    pub fn downcast_ref<E: std::error::Error + 'static>(&self) -> Option<&E> {
        let error: &(dyn std::error::Error + 'static) = &*self.error;
        error.downcast_ref()
    }
}

impl fmt::Debug for BusFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&*self.error, f)
    }
}

impl fmt::Display for BusFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&*self.error, f)
    }
}

impl std::error::Error for BusFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.error.source()
    }
}

impl PartialEq for BusFailure {
    /// The same failure: one error, however many times it was cloned.
    fn eq(&self, other: &BusFailure) -> bool {
        std::sync::Arc::ptr_eq(&self.error, &other.error)
    }
}

/// A reply: who sent it, whether its Alert bit was set, and its data.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status<T> {
    /// The servo's id.
    pub id: u8,
    /// The Alert bit: a hardware error is set (read Hardware Error Status).
    pub alert: bool,
    /// The payload.
    pub data: T,
}

impl<T> Status<T> {
    /// A reply of servo `id` carrying `data`, its Alert bit clear.
    pub fn without_alert(id: u8, data: T) -> Status<T> {
        Status {
            id,
            alert: false,
            data,
        }
    }
}

/// What a ping returns.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PingInfo {
    /// Model number.
    pub model: u16,
    /// Firmware version.
    pub firmware: u8,
}

/// What a broadcast ping heard.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Broadcast<E> {
    /// The replies read, in the order they came (id order).
    pub replies: Vec<Status<PingInfo>>,
    /// A reply that was garbled and cut the listening short: the replies
    /// after it were not read (they may still arrive: settle the line).
    pub cut_short: Option<E>,
}

/// The replies of one Sync Read (or Fast Sync Read), kept in buffers that
/// are cleared and refilled by every read: once they have grown to the
/// arm's size, reading allocates nothing.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SyncReplies {
    /// Per reply: id, Alert bit, and where its data lies in `data`.
    entries: Vec<(u8, bool, std::ops::Range<usize>)>,
    /// Every reply's data, back to back.
    data: Vec<u8>,
}

impl SyncReplies {
    /// No replies, no buffers yet.
    pub fn new() -> SyncReplies {
        SyncReplies::default()
    }

    /// No replies, with room for `servos` replies of `length` bytes.
    pub fn with_capacity(servos: usize, length: u16) -> SyncReplies {
        SyncReplies {
            entries: Vec::with_capacity(servos),
            data: Vec::with_capacity(servos * usize::from(length)),
        }
    }

    /// Forgets every reply, keeping the buffers.
    pub fn clear(&mut self) {
        self.entries.clear();
        self.data.clear();
    }

    /// Adds one servo's reply.
    pub fn push(&mut self, id: u8, alert: bool, data: &[u8]) {
        let start = self.data.len();
        self.data.extend_from_slice(data);
        self.entries.push((id, alert, start..self.data.len()));
    }

    /// How many replies there are.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The `i`-th reply, in the order the ids were asked.
    pub fn get(&self, i: usize) -> Option<Status<&[u8]>> {
        let (id, alert, range) = self.entries.get(i)?;
        Some(Status {
            id: *id,
            alert: *alert,
            data: self.data.get(range.clone())?,
        })
    }

    /// Every reply, in the order the ids were asked.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Status<&[u8]>> + '_ {
        self.entries.iter().map(|(id, alert, range)| Status {
            id: *id,
            alert: *alert,
            data: &self.data[range.clone()],
        })
    }
}

/// One Sync Read (or Fast Sync Read): the same `length` bytes at
/// `address` from each of `ids`, in that order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncRead<'a> {
    /// The servos, in the order their replies are wanted.
    pub ids: &'a [u8],
    /// The first byte of the block, in the family's control table.
    pub address: u16,
    /// The block's bytes per servo.
    pub length: u16,
}

/// One Sync Write: the same `length` bytes at `address` for each of
/// `ids`; `data` holds each id's bytes in turn. Borrowed, so a control
/// cycle need not allocate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncWrite<'a> {
    /// The servos written.
    pub ids: &'a [u8],
    /// The first byte of the block, in the family's control table.
    pub address: u16,
    /// The block's bytes per servo.
    pub length: u16,
    /// `ids.len() * length` bytes: each servo's, in the order of `ids`.
    pub data: &'a [u8],
}

impl SyncWrite<'_> {
    /// Whether `data` holds `length` bytes (at least one) for each of
    /// `ids`, as the wire needs.
    pub fn fits(&self) -> bool {
        self.length > 0 && self.data.len() == self.ids.len() * usize::from(self.length)
    }
}

/// The operations the controller performs on a bus. A backend implements
/// them for one protocol; `FakeBus` (feature `test-util`) scripts them for tests, and
/// `examples/logging_bus.rs` wraps another backend.
///
/// ```
/// use armctl::servo::{Answer, Call, FakeBus, ServoBus};
///
/// // A scripted bus: each call it expects, and its answer.
/// let mut bus = FakeBus::new(1_000_000)
///     .expect(Call::Read(1, 132, 4), Answer::Data(2048u32.to_le_bytes().to_vec()));
/// let reply = bus.read(1, 132, 4)?;
/// assert_eq!(reply.data, [0x00, 0x08, 0, 0]);
/// assert_eq!(bus.done(), Ok(()));
/// # Ok::<(), armctl::servo::FakeError>(())
/// ```
pub trait ServoBus {
    /// The backend's error.
    type Error: BusError;

    /// Pings one servo.
    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, Self::Error>;

    /// Pings every servo at once (broadcast); replies come in id order. An
    /// error is a failure to send; a garbled reply ends the listening and
    /// is in [`Broadcast::cut_short`].
    fn broadcast_ping(&mut self) -> Result<Broadcast<Self::Error>, Self::Error>;

    /// Reads `length` bytes at `address` of one servo.
    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error>;

    /// Writes `data` at `address` of one servo.
    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, Self::Error>;

    /// One Sync Write: the same item for several servos ([`SyncWrite`]; a
    /// write that does not [`fit`](SyncWrite::fits) is an error of kind
    /// [`ErrorKind::Request`], nothing sent).
    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error>;

    /// One Sync Read: the same item from several servos, into `out`
    /// (cleared first). Every id must answer: a missing reply is an error
    /// naming it.
    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error>;

    /// Fast Sync Read, where this bus's family has it (`None` where it
    /// lacks it: [`capability`]). A wrapper bus forwards it, through
    /// its own wrapping where it watches every call.
    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead>;

    /// Reboot, where this bus's family has it (`None` where it lacks it).
    fn as_reboot(&mut self) -> Option<&mut dyn Reboot>;

    /// The bus's baud rate.
    fn baud(&self) -> u32;

    /// Changes the bus's baud rate.
    fn set_baud(&mut self, baud: u32) -> Result<(), Self::Error>;

    /// Waits for the line to go quiet, dropping whatever arrives: after an
    /// attempt timed out, its replies may still come, and the next attempt
    /// would take them for its own.
    fn settle(&mut self) -> Result<(), Self::Error>;

    /// How many servos answer a ping of `id`: every reply heard in the
    /// whole reply window, a garbled one counted as two (replies that
    /// overlap). For a family without a broadcast ping, the one way to
    /// find two servos sharing an id before anything is written to them; by
    /// default a ping, answered or not.
    fn answers_to(&mut self, id: u8) -> Result<usize, Self::Error> {
        match self.ping(id) {
            Ok(_) => Ok(1),
            Err(e) if e.kind() == ErrorKind::Timeout => Ok(0),
            Err(e) if e.kind() == ErrorKind::Corrupted => Ok(2),
            Err(e) => Err(e),
        }
    }
}
