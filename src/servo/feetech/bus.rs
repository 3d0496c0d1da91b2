//! The Feetech backend: SCS/STS packets ([`super::packet`]) on a `serial2`
//! port, behind the same [`ServoBus`] as the Dynamixel one: a USB adapter,
//! or the simulated chain through a pseudo-terminal.
//!
//! Two things differ from Dynamixel's protocol and are met here rather
//! than in the controller: a ping's reply carries no model number (it is
//! read from the table after the ping), and a broadcast ping is answered
//! only when one servo is on the line (so the scan asks id by id).

use super::packet::{self, Parsed};
use super::table::{FIRMWARE_MAJOR, ID, MODEL_NUMBER};
use crate::servo::backend_error::BackendError;
use crate::servo::bus::{Broadcast, ErrorKind, PingInfo, ServoBus, Status, SyncReplies};
use crate::servo::bus::{SyncRead, SyncWrite};
use crate::servo::capability::{FastSyncRead, Reboot};
use crate::servo::dynamixel::readable_within;
use crate::servo::What;
use serial2::SerialPort;
use std::fmt;
use std::path::Path;

/// The `log` target of the packets sent and read (trace level), beside
/// dynamixel2's own.
pub const TRACE: &str = "armctl::feetech";
use std::time::{Duration, Instant};

/// The Feetech backend's error.
pub type FeetechError = BackendError;

fn saw(op: &'static str, id: Option<u8>, kind: ErrorKind, what: Option<What>) -> FeetechError {
    BackendError::saw(op, id, kind, what)
}

fn io_err(op: &'static str, id: Option<u8>, e: std::io::Error) -> FeetechError {
    let kind = match e.kind() {
        std::io::ErrorKind::TimedOut => ErrorKind::Timeout,
        std::io::ErrorKind::Interrupted => ErrorKind::Interrupted,
        _ => ErrorKind::Io,
    };
    BackendError::caused(op, id, kind, e)
}

/// How long a reply may take beyond its bytes' wire time: the servo's
/// Return Delay Time (at most 508 µs) and a USB adapter's latency timer
/// (16 ms by default on FTDI and CH340 adapters, twice: out and back).
const REPLY_TIMEOUT: Duration = Duration::from_millis(34);

/// How long a scan waits for one id's ping: no latency timer to wait out
/// twice on a line that already carried the request (a missing id costs
/// this, 253 times a baud).
const SCAN_TIMEOUT: Duration = Duration::from_millis(4);

/// How long the line must stay silent for [`ServoBus::settle`].
const SETTLE_QUIET: Duration = Duration::from_millis(20);

/// The longest [`ServoBus::settle`] waits on a line that keeps talking.
const SETTLE_MAX: Duration = Duration::from_millis(100);

/// The most unanswered bytes' wire time a Sync Write lets queue up.
const MAX_WIRE_BACKLOG: Duration = Duration::from_millis(10);

/// A status packet's bytes beyond its parameters.
const STATUS_OVERHEAD: usize = 6;

/// A Feetech bus.
pub struct FeetechBus {
    port: SerialPort,
    baud: u32,
    /// The descriptor of a port opened (and locked) by [`FeetechBus::open`].
    locked_fd: Option<std::os::unix::io::RawFd>,
    /// When the bytes written without a reply have left on the wire.
    wire_free_at: Instant,
    /// The packet being sent, kept so sending allocates nothing.
    tx: Vec<u8>,
    /// The bytes received and not yet taken.
    rx: Vec<u8>,
    /// A packet's parameters as they are put together.
    params: Vec<u8>,
    /// Servos whose reply came late, after their transaction had given up
    /// (set aside while waiting for another's): a scan asks them again.
    late: Vec<u8>,
}

impl Drop for FeetechBus {
    fn drop(&mut self) {
        if let Some(fd) = self.locked_fd {
            crate::servo::port_lock::release(fd);
        }
    }
}

impl fmt::Debug for FeetechBus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FeetechBus")
            .field("baud", &self.baud)
            .finish()
    }
}

/// One reply as read: who sent it, its error bits, and where its
/// parameters lie in the receive buffer.
struct Reply {
    id: u8,
    error: u8,
    params: std::ops::Range<usize>,
    /// The bytes it took from the buffer, to drop once it is used.
    used: usize,
}

impl FeetechBus {
    /// Opens a serial device at `baud`, for this program alone (as
    /// [`crate::servo::Dynamixel2Bus::open`]).
    pub fn open(path: &Path, baud: u32) -> std::io::Result<FeetechBus> {
        use std::os::unix::io::AsRawFd;
        let port = SerialPort::open(path, baud)?;
        let fd = port.as_raw_fd();
        crate::servo::port_lock::lock(fd, path)?;
        let mut bus = FeetechBus::from_port(port, baud)?;
        bus.locked_fd = Some(fd);
        Ok(bus)
    }

    /// Wraps an open port (e.g. one end of `SerialPort::pair()`), setting
    /// its baud.
    pub fn from_port(port: SerialPort, baud: u32) -> std::io::Result<FeetechBus> {
        let mut bus = FeetechBus {
            port,
            baud,
            locked_fd: None,
            wire_free_at: Instant::now(),
            tx: Vec::with_capacity(512),
            rx: Vec::with_capacity(512),
            params: Vec::with_capacity(512),
            late: Vec::new(),
        };
        bus.apply_baud(baud)?;
        Ok(bus)
    }

    /// The port it talks through.
    pub(crate) fn port(&self) -> &SerialPort {
        &self.port
    }

    fn apply_baud(&mut self, baud: u32) -> std::io::Result<()> {
        let mut settings = self.port.get_configuration()?;
        settings.set_baud_rate(baud)?;
        self.port.set_configuration(&settings)?;
        self.baud = baud;
        Ok(())
    }

    /// How long `bytes` take on the wire (10 bits a byte).
    fn wire_time(&self, bytes: usize) -> Duration {
        Duration::from_secs_f64(bytes as f64 * 10.0 / f64::from(self.baud.max(1)))
    }

    /// Sends one instruction packet (after dropping whatever stale bytes
    /// wait), returning when it will have left the wire.
    fn send(
        &mut self,
        op: &'static str,
        id: u8,
        instruction: u8,
        params: &[u8],
    ) -> Result<Instant, FeetechError> {
        self.tx.clear();
        if !packet::encode_into(id, instruction, params, &mut self.tx) {
            return Err(saw(op, Some(id), ErrorKind::Request, None));
        }
        self.rx.clear();
        let _ = self.port.discard_input_buffer();
        log::trace!(target: TRACE, "sending instruction: {:02X?}", self.tx);
        self.port
            .write_all(&self.tx)
            .map_err(|e| io_err(op, Some(id).filter(|&i| i != packet::BROADCAST), e))?;
        let leaves = self.wire_free_at.max(Instant::now()) + self.wire_time(self.tx.len());
        self.wire_free_at = leaves;
        Ok(leaves)
    }

    /// Sends a packet without a reply, pacing a stream to the wire.
    fn send_unanswered(
        &mut self,
        op: &'static str,
        instruction: u8,
        params: &[u8],
    ) -> Result<(), FeetechError> {
        if let Some(wait) = self
            .wire_free_at
            .checked_duration_since(Instant::now() + MAX_WIRE_BACKLOG)
        {
            std::thread::sleep(wait);
        }
        self.tx.clear();
        if !packet::encode_into(packet::BROADCAST, instruction, params, &mut self.tx) {
            return Err(saw(op, None, ErrorKind::Request, None));
        }
        log::trace!(target: TRACE, "sending instruction: {:02X?}", self.tx);
        self.port
            .write_all(&self.tx)
            .map_err(|e| io_err(op, None, e))?;
        self.wire_free_at = self.wire_free_at.max(Instant::now()) + self.wire_time(self.tx.len());
        Ok(())
    }

    /// Reads the next status packet before `deadline`: from one of
    /// `from` (any servo when it is empty). A reply from another servo is a
    /// late one, from a transaction that gave up on it: set aside (its
    /// sender noted in `late`), the wait goes on.
    fn receive(
        &mut self,
        op: &'static str,
        id: Option<u8>,
        from: &[u8],
        deadline: Instant,
    ) -> Result<Reply, FeetechError> {
        let mut chunk = [0u8; 256];
        loop {
            match packet::parse_status(&self.rx) {
                Parsed::Packet(p, used) if !from.is_empty() && !from.contains(&p.id) => {
                    log::trace!(target: TRACE, "read packet (late): {:02X?}", &self.rx[..used]);
                    if !self.late.contains(&p.id) {
                        self.late.push(p.id);
                    }
                    self.rx.drain(..used);
                    continue;
                }
                Parsed::Packet(p, used) => {
                    log::trace!(target: TRACE, "read packet: {:02X?}", &self.rx[..used]);
                    let start = p.params.as_ptr() as usize - self.rx.as_ptr() as usize;
                    return Ok(Reply {
                        id: p.id,
                        error: p.error,
                        params: start..start + p.params.len(),
                        used,
                    });
                }
                Parsed::BadChecksum(used) => {
                    self.rx.drain(..used);
                    return Err(saw(op, id, ErrorKind::Corrupted, None));
                }
                Parsed::Incomplete => {}
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(saw(op, id, ErrorKind::Timeout, Some(What::NoReply)));
            }
            if !readable_within(&self.port, deadline - now) {
                continue;
            }
            match std::io::Read::read(&mut &self.port, &mut chunk) {
                Ok(n) => self.rx.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) => return Err(io_err(op, id, e)),
            }
        }
    }

    /// One instruction to one servo and its status packet, whose
    /// parameters are `reply_params` long; the reply's id and error bits,
    /// its parameters left at the front of `self.rx`.
    fn transact(
        &mut self,
        op: &'static str,
        id: u8,
        instruction: u8,
        params: &[u8],
        reply_params: usize,
        timeout: Duration,
    ) -> Result<(u8, u8, std::ops::Range<usize>), FeetechError> {
        let leaves = self.send(op, id, instruction, params)?;
        let deadline = leaves + self.wire_time(STATUS_OVERHEAD + reply_params) + timeout;
        // A write of ID is answered by the servo under its new id.
        let new_id = (instruction == packet::WRITE && params.first() == Some(&(ID.address as u8)))
            .then(|| params.get(1).copied())
            .flatten();
        let from = [id, new_id.unwrap_or(id)];
        let reply = self.receive(op, Some(id), &from, deadline)?;
        self.wire_free_at = Instant::now();
        if reply.params.len() != reply_params {
            return Err(saw(op, Some(id), ErrorKind::Corrupted, None));
        }
        Ok((reply.id, reply.error, reply.params))
    }

    /// One id of a scan: its reply kept, a garbled one noted, silence
    /// passed over; a port failure ends the scan.
    fn scan_one(
        &mut self,
        id: u8,
        timeout: Duration,
        out: &mut Broadcast<FeetechError>,
    ) -> Result<(), FeetechError> {
        match self.ping_within(id, timeout) {
            Ok(r) => out.replies.push(r),
            Err(e) if e.kind == ErrorKind::Io || e.kind == ErrorKind::Interrupted => return Err(e),
            Err(e) if e.kind == ErrorKind::Corrupted => {
                out.cut_short.get_or_insert(e);
                self.settle()?;
            }
            Err(_) => {}
        }
        Ok(())
    }

    /// A ping of `id` waiting `timeout`, then its model and firmware read.
    fn ping_within(&mut self, id: u8, timeout: Duration) -> Result<Status<PingInfo>, FeetechError> {
        let (_, error, _) = self.transact("ping", id, packet::PING, &[], 0, timeout)?;
        let length = MODEL_NUMBER.address + MODEL_NUMBER.size;
        let (_, _, range) = self.transact(
            "ping (read of Model Number)",
            id,
            packet::READ,
            &[0, length as u8],
            usize::from(length),
            REPLY_TIMEOUT,
        )?;
        let data = &self.rx[range];
        let at = |item: crate::servo::registers::Register| {
            let from = usize::from(item.address);
            data.get(from..from + usize::from(item.size))
                .and_then(|b| item.decode(b))
        };
        let (Some(model), Some(firmware)) = (at(MODEL_NUMBER), at(FIRMWARE_MAJOR)) else {
            return Err(saw("ping", Some(id), ErrorKind::Corrupted, None));
        };
        Ok(Status {
            id,
            alert: error != 0,
            data: PingInfo {
                model: model as u16,
                firmware: firmware as u8,
            },
        })
    }
}

/// A Feetech item's address or length as its one byte on the wire.
fn byte(op: &'static str, id: Option<u8>, value: u16) -> Result<u8, FeetechError> {
    u8::try_from(value).map_err(|_| saw(op, id, ErrorKind::Request, None))
}

impl ServoBus for FeetechBus {
    type Error = FeetechError;

    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, FeetechError> {
        self.ping_within(id, REPLY_TIMEOUT)
    }

    /// Every reply to one ping, heard to the end of the reply window: two
    /// servos sharing an id both answer (in turn, or garbling each other).
    fn answers_to(&mut self, id: u8) -> Result<usize, FeetechError> {
        self.settle()?;
        let leaves = self.send("ping", id, packet::PING, &[])?;
        let deadline = leaves + self.wire_time(2 * STATUS_OVERHEAD) + REPLY_TIMEOUT;
        let mut heard = 0;
        loop {
            match self.receive("ping", Some(id), &[id], deadline) {
                Ok(reply) => {
                    heard += 1;
                    self.rx.drain(..reply.used);
                }
                Err(e) if e.kind == ErrorKind::Timeout => break,
                Err(e) if e.kind == ErrorKind::Corrupted => {
                    heard = heard.max(2);
                    self.settle()?;
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        self.wire_free_at = Instant::now();
        Ok(heard)
    }

    /// Asks every id in turn (a broadcast ping is answered only by a servo
    /// alone on the line).
    fn broadcast_ping(&mut self) -> Result<Broadcast<FeetechError>, FeetechError> {
        let mut out = Broadcast {
            replies: Vec::new(),
            cut_short: None,
        };
        self.late.clear();
        for id in 0..packet::BROADCAST {
            self.scan_one(id, SCAN_TIMEOUT, &mut out)?;
        }
        // A servo slower than the scan's short wait answered while the
        // next was asked: it is there; asked again with the full wait.
        self.settle()?;
        let late = std::mem::take(&mut self.late);
        for id in late {
            if id < packet::BROADCAST && !out.replies.iter().any(|r| r.id == id) {
                self.scan_one(id, REPLY_TIMEOUT, &mut out)?;
            }
        }
        out.replies.sort_by_key(|r| r.id);
        Ok(out)
    }

    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        let params = [
            byte("read", Some(id), address)?,
            byte("read", Some(id), length)?,
        ];
        let (id, error, range) = self.transact(
            "read",
            id,
            packet::READ,
            &params,
            usize::from(length),
            REPLY_TIMEOUT,
        )?;
        Ok(Status {
            id,
            alert: error != 0,
            data: self.rx[range].to_vec(),
        })
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, FeetechError> {
        let mut params = Vec::with_capacity(1 + data.len());
        params.push(byte("write", Some(id), address)?);
        params.extend_from_slice(data);
        let (id, error, _) =
            self.transact("write", id, packet::WRITE, &params, 0, REPLY_TIMEOUT)?;
        Ok(Status {
            id,
            alert: error != 0,
            data: (),
        })
    }

    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let (ids, address, length, data) = (write.ids, write.address, write.length, write.data);
        BackendError::check_sync_write(&write)?;
        let mut params = std::mem::take(&mut self.params);
        params.clear();
        params.push(byte("sync write", None, address)?);
        params.push(byte("sync write", None, length)?);
        for (&id, bytes) in ids.iter().zip(data.chunks_exact(usize::from(length))) {
            params.push(id);
            params.extend_from_slice(bytes);
        }
        let sent = self.send_unanswered("sync write", packet::SYNC_WRITE, &params);
        self.params = params;
        sent
    }

    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        out.clear();
        let mut params = std::mem::take(&mut self.params);
        params.clear();
        params.push(byte("sync read", None, address)?);
        params.push(byte("sync read", None, length)?);
        params.extend_from_slice(ids);
        let sent = self.send("sync read", packet::BROADCAST, packet::SYNC_READ, &params);
        self.params = params;
        let leaves = sent?;
        let per_reply = self.wire_time(STATUS_OVERHEAD + usize::from(length));
        let deadline = leaves + per_reply * ids.len() as u32 + REPLY_TIMEOUT;
        // The replies come in the order asked; the first that is missing
        // or garbled is named.
        for &asked in ids {
            // Any of the servos asked: one in another's slot means that
            // one was silent.
            let reply = self.receive("sync read", Some(asked), ids, deadline)?;
            let used = reply.used;
            if reply.id != asked {
                // This one was silent and the next answered in its slot.
                return Err(saw(
                    "sync read",
                    Some(asked),
                    ErrorKind::Timeout,
                    Some(What::ReplyFrom(reply.id)),
                ));
            }
            if reply.params.len() != usize::from(length) {
                return Err(saw("sync read", Some(asked), ErrorKind::Corrupted, None));
            }
            out.push(asked, reply.error != 0, &self.rx[reply.params.clone()]);
            self.rx.drain(..used);
        }
        self.wire_free_at = Instant::now();
        Ok(())
    }

    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        None
    }

    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        // Its servos clear a fault with torque switched on again, or a
        // power cycle (the table's `fault_clearing`).
        None
    }

    fn baud(&self) -> u32 {
        self.baud
    }

    fn set_baud(&mut self, baud: u32) -> Result<(), FeetechError> {
        self.apply_baud(baud)
            .map_err(|e| io_err("set baud", None, e))
    }

    fn settle(&mut self) -> Result<(), FeetechError> {
        let began = Instant::now();
        let mut chunk = [0u8; 256];
        while began.elapsed() < SETTLE_MAX {
            if !readable_within(&self.port, SETTLE_QUIET) {
                break;
            }
            match std::io::Read::read(&mut &self.port, &mut chunk) {
                Ok(n) => self.rx.extend_from_slice(&chunk[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(io_err("settle", None, e)),
            }
        }
        // What came is dropped; whose it was is noted (a scan asks again).
        let mut at = 0;
        while let Parsed::Packet(p, used) = packet::parse_status(&self.rx[at..]) {
            if !self.late.contains(&p.id) {
                self.late.push(p.id);
            }
            at += used;
        }
        self.rx.clear();
        Ok(())
    }
}
