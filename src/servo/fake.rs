//! A scripted in-memory bus for unit tests of the servo layer: each call is
//! checked against the next expectation, answered as scripted (errors
//! included), and [`FakeBus::done`] says whether every expectation was met.

use super::bus::SyncReplies;
use super::bus::{Broadcast, BusError, BusFailure, ErrorKind, PingInfo, ServoBus, Status};
use super::capability::{FastSyncRead, Reboot};
use crate::servo::bus::{SyncRead, SyncWrite};
use std::collections::VecDeque;
use std::fmt;

/// A call on the bus.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Call {
    /// `ping(id)`.
    Ping(u8),
    /// `broadcast_ping()`.
    BroadcastPing,
    /// `read(id, address, length)`.
    Read(u8, u16, u16),
    /// `write(id, address, data)`.
    Write(u8, u16, Vec<u8>),
    /// `sync_write(address, length, writes)`.
    SyncWrite(u16, u16, Vec<(u8, Vec<u8>)>),
    /// `sync_read(ids, address, length)`.
    SyncRead(Vec<u8>, u16, u16),
    /// `fast_sync_read(ids, address, length)`.
    FastSyncRead(Vec<u8>, u16, u16),
    /// `reboot(id)`.
    Reboot(u8),
    /// `set_baud(baud)`.
    SetBaud(u32),
}

/// The scripted answer to a call.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// Success with no data (write, reboot, set baud, sync write).
    Done,
    /// A ping's reply.
    Ping(PingInfo),
    /// A broadcast ping's replies: (id, info) in id order.
    Pings(Vec<(u8, PingInfo)>),
    /// A read's bytes.
    Data(Vec<u8>),
    /// A sync read's bytes, one entry per id.
    SyncData(Vec<Vec<u8>>),
    /// A failure of this kind.
    Fail(ErrorKind),
    /// A failure of this kind that names a servo (in a Sync Read, the one
    /// whose reply was missing).
    FailFrom(u8, ErrorKind),
}

/// An expectation: a call and its answer.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Expect {
    call: Call,
    answer: Answer,
}

/// An error of the fake: a scripted failure, or a call nobody expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FakeError {
    /// The script said this call fails (naming the servo, if it did).
    Scripted(ErrorKind, Option<u8>),
    /// The call was not the one expected next.
    Unexpected {
        /// What came.
        got: Call,
        /// What was expected (None: nothing more was).
        expected: Option<Call>,
    },
}

impl fmt::Display for FakeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FakeError::Scripted(k, _) => write!(f, "scripted failure: {k}"),
            FakeError::Unexpected { got, expected } => {
                write!(f, "unexpected call {got:?}, expected {expected:?}")
            }
        }
    }
}

impl std::error::Error for FakeError {}

impl BusError for FakeError {
    fn kind(&self) -> ErrorKind {
        match self {
            FakeError::Scripted(k, _) => *k,
            FakeError::Unexpected { .. } => ErrorKind::Io,
        }
    }

    fn servo(&self) -> Option<u8> {
        match self {
            FakeError::Scripted(_, id) => *id,
            FakeError::Unexpected { .. } => None,
        }
    }
}

/// The scripted bus.
#[derive(Debug, Clone, Default)]
pub struct FakeBus {
    script: VecDeque<Expect>,
    calls: Vec<Call>,
    unexpected: Vec<FakeError>,
    baud: u32,
    settles: usize,
}

impl FakeBus {
    /// A bus at `baud` with an empty script.
    pub fn new(baud: u32) -> FakeBus {
        FakeBus {
            baud,
            ..FakeBus::default()
        }
    }

    /// Adds an expectation.
    pub fn expect(mut self, call: Call, answer: Answer) -> FakeBus {
        self.script.push_back(Expect { call, answer });
        self
    }

    /// Every call made, in order.
    pub fn calls(&self) -> &[Call] {
        &self.calls
    }

    /// How many times [`ServoBus::settle`] was called.
    pub fn settles(&self) -> usize {
        self.settles
    }

    /// `Ok` when every expectation was met and nothing unexpected came.
    pub fn done(&self) -> Result<(), String> {
        if let Some(u) = self.unexpected.first() {
            return Err(u.to_string());
        }
        match self.script.front() {
            Some(e) => Err(format!(
                "{} expected calls never came, the first {:?}",
                self.script.len(),
                e.call
            )),
            None => Ok(()),
        }
    }

    fn next(&mut self, call: Call) -> Result<Answer, FakeError> {
        self.calls.push(call.clone());
        match self.script.front() {
            Some(e) if e.call == call => {
                let e = self.script.pop_front().ok_or(FakeError::Unexpected {
                    got: call,
                    expected: None,
                })?;
                match e.answer {
                    Answer::Fail(k) => Err(FakeError::Scripted(k, None)),
                    Answer::FailFrom(id, k) => Err(FakeError::Scripted(k, Some(id))),
                    a => Ok(a),
                }
            }
            other => {
                let err = FakeError::Unexpected {
                    got: call,
                    expected: other.map(|e| e.call.clone()),
                };
                self.unexpected.push(err.clone());
                Err(err)
            }
        }
    }

    /// Puts a scripted sync read's data into `out`, one entry per id.
    fn fill(answer: Answer, ids: &[u8], out: &mut SyncReplies) -> Option<()> {
        out.clear();
        match answer {
            Answer::SyncData(d) if d.len() == ids.len() => {
                for (&id, data) in ids.iter().zip(&d) {
                    out.push(id, false, data);
                }
                Some(())
            }
            _ => None,
        }
    }

    fn mismatch(call: Call) -> FakeError {
        FakeError::Unexpected {
            got: call,
            expected: None,
        }
    }
}

impl ServoBus for FakeBus {
    type Error = FakeError;

    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, FakeError> {
        match self.next(Call::Ping(id))? {
            Answer::Ping(p) => Ok(Status::without_alert(id, p)),
            _ => Err(FakeBus::mismatch(Call::Ping(id))),
        }
    }

    fn broadcast_ping(&mut self) -> Result<Broadcast<FakeError>, FakeError> {
        match self.next(Call::BroadcastPing)? {
            Answer::Pings(p) => Ok(Broadcast {
                replies: p
                    .into_iter()
                    .map(|(id, data)| Status::without_alert(id, data))
                    .collect(),
                cut_short: None,
            }),
            _ => Err(FakeBus::mismatch(Call::BroadcastPing)),
        }
    }

    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        match self.next(Call::Read(id, address, length))? {
            Answer::Data(d) => Ok(Status::without_alert(id, d)),
            _ => Err(FakeBus::mismatch(Call::Read(id, address, length))),
        }
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, FakeError> {
        self.next(Call::Write(id, address, data.to_vec()))?;
        Ok(Status::without_alert(id, ()))
    }

    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let (ids, address, length, data) = (write.ids, write.address, write.length, write.data);
        if !write.fits() {
            return Err(FakeError::Scripted(ErrorKind::Request, None));
        }
        let writes = ids
            .iter()
            .zip(data.chunks_exact(usize::from(length)))
            .map(|(&id, d)| (id, d.to_vec()))
            .collect();
        self.next(Call::SyncWrite(address, length, writes))
            .map(|_| ())
    }

    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        let call = Call::SyncRead(ids.to_vec(), address, length);
        let answer = self.next(call.clone())?;
        FakeBus::fill(answer, ids, out).ok_or(FakeBus::mismatch(call))
    }

    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        Some(self)
    }

    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        Some(self)
    }

    fn baud(&self) -> u32 {
        self.baud
    }

    fn set_baud(&mut self, baud: u32) -> Result<(), FakeError> {
        self.next(Call::SetBaud(baud))?;
        self.baud = baud;
        Ok(())
    }

    fn settle(&mut self) -> Result<(), FakeError> {
        // A scripted bus answers each call at once: nothing can come late,
        // so there is nothing to drop; count the call for the tests.
        self.settles += 1;
        Ok(())
    }
}

impl FastSyncRead for FakeBus {
    fn fast_sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), BusFailure> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        let call = Call::FastSyncRead(ids.to_vec(), address, length);
        let answer = self.next(call.clone()).map_err(BusFailure::new)?;
        FakeBus::fill(answer, ids, out).ok_or_else(|| BusFailure::new(FakeBus::mismatch(call)))
    }
}

impl Reboot for FakeBus {
    fn reboot(&mut self, id: u8) -> Result<Status<()>, BusFailure> {
        self.next(Call::Reboot(id)).map_err(BusFailure::new)?;
        Ok(Status::without_alert(id, ()))
    }
}
