//! The real backend: `dynamixel2` on a `serial2` port — a USB adapter, or
//! the simulated chain through a pseudo-terminal.
//!
//! Facts about dynamixel2 0.9.1 this backend works around: `bulk_read` with
//! two or more servos sends a malformed packet (not used here); `sync_read`
//! drops missing replies silently (the `_cb` variant is used and every id is
//! checked); the Alert bit shows only in `Response::alert`; `Bus::new` takes
//! the baud the port reports (38,400 on a fresh pty), so the baud is set
//! explicitly to make timeouts match the configured bus.

use super::fast_sync;
use crate::servo::backend_error::BackendError;
pub use crate::servo::backend_error::What;
use crate::servo::bus::SyncReplies;
use crate::servo::bus::{Broadcast, BusFailure, ErrorKind, PingInfo, ServoBus, Status};
use crate::servo::bus::{SyncRead, SyncWrite};
use crate::servo::capability::{FastSyncRead, Reboot};
use dynamixel2::{InvalidMessage, ReadError, TransferError, WriteError};
use serial2::SerialPort;
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

/// The dynamixel2 backend's error.
pub type DxlError = BackendError;

fn read_kind(e: &ReadError) -> ErrorKind {
    match e {
        ReadError::Io(io) if io.kind() == std::io::ErrorKind::TimedOut => ErrorKind::Timeout,
        ReadError::Io(io) if io.kind() == std::io::ErrorKind::Interrupted => ErrorKind::Interrupted,
        ReadError::Io(_) => ErrorKind::Io,
        ReadError::InvalidMessage(_) | ReadError::BufferFull(_) => ErrorKind::Corrupted,
        ReadError::MotorError(m) => ErrorKind::Motor(m.error_number()),
    }
}

fn write_kind(e: &WriteError) -> ErrorKind {
    match e {
        WriteError::Write(io) | WriteError::DiscardBuffer(io)
            if io.kind() == std::io::ErrorKind::Interrupted =>
        {
            ErrorKind::Interrupted
        }
        _ => ErrorKind::Io,
    }
}

fn transfer_kind(e: &TransferError) -> ErrorKind {
    match e {
        TransferError::ReadError(r) => read_kind(r),
        TransferError::WriteError(w) => write_kind(w),
    }
}

/// An error caused by dynamixel2's (or the port's) error `cause`.
fn err(
    op: &'static str,
    id: Option<u8>,
    kind: ErrorKind,
    cause: impl std::error::Error + Send + Sync + 'static,
) -> DxlError {
    BackendError::caused(op, id, kind, cause)
}

/// An error armctl found itself: `what` says what.
fn saw(op: &'static str, id: Option<u8>, kind: ErrorKind, what: What) -> DxlError {
    BackendError::saw(op, id, kind, Some(what))
}

/// How long the line must stay silent for [`ServoBus::settle`] to return.
/// Servos answer within their Return Delay Time (at most 508 µs) plus the
/// reply's bytes; 20 ms is well past that at any baud from 57,600 up,
/// and leaves room for a host that is slow to hand the bytes over.
const SETTLE_QUIET: Duration = Duration::from_millis(20);

/// The longest [`ServoBus::settle`] waits on a line that keeps talking.
const SETTLE_MAX: Duration = Duration::from_millis(100);

/// The most unanswered bytes' wire time [`ServoBus::sync_write`] lets queue
/// up before it waits for the wire.
const MAX_WIRE_BACKLOG: Duration = Duration::from_millis(10);

/// A dynamixel2 bus.
pub struct Dynamixel2Bus {
    bus: dynamixel2::Bus<Vec<u8>, Vec<u8>>,
    /// The descriptor of a port opened (and locked) by [`Dynamixel2Bus::open`].
    locked_fd: Option<std::os::unix::io::RawFd>,
    /// When the bytes written without a reply (Sync Writes) have left on
    /// the wire, as far as the baud rate tells.
    wire_free_at: Instant,
    /// The bytes of a Fast Sync Read's reply as they arrive, kept between
    /// reads so reading allocates nothing.
    fast_reply: Vec<u8>,
}

impl Drop for Dynamixel2Bus {
    fn drop(&mut self) {
        if let Some(fd) = self.locked_fd {
            crate::servo::port_lock::release(fd);
        }
    }
}

impl fmt::Debug for Dynamixel2Bus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Dynamixel2Bus")
            .field("baud", &self.bus.baud_rate())
            .finish()
    }
}

/// Whether `port` has bytes to read within `wait` (rounded up to a ms).
pub(crate) fn readable_within(port: &SerialPort, wait: Duration) -> bool {
    use std::os::unix::io::AsRawFd;
    let mut fds = libc::pollfd {
        fd: port.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = i32::try_from(wait.as_micros().div_ceil(1000)).unwrap_or(i32::MAX);
    // SAFETY: one pollfd, valid for the call.
    unsafe { libc::poll(&mut fds, 1, ms) > 0 }
}

/// Buffer size: room for a status block read and long sync writes.
const BUFFER_BYTES: usize = 1024;

impl Dynamixel2Bus {
    /// Opens a serial device at `baud`, for this program alone: a port
    /// another program has open through armctl (or any tool that locks) is
    /// an error of kind `ResourceBusy` carrying
    /// [`PortBusy`](crate::servo::port_lock::PortBusy), which names the holder.
    pub fn open(path: &Path, baud: u32) -> std::io::Result<Dynamixel2Bus> {
        use std::os::unix::io::AsRawFd;
        let port = SerialPort::open(path, baud)?;
        let fd = port.as_raw_fd();
        crate::servo::port_lock::lock(fd, path)?;
        let mut bus = Dynamixel2Bus::from_port(port, baud)?;
        bus.locked_fd = Some(fd);
        Ok(bus)
    }

    /// Wraps an open port (e.g. one end of `SerialPort::pair()`), setting its baud.
    pub fn from_port(port: SerialPort, baud: u32) -> std::io::Result<Dynamixel2Bus> {
        let mut bus =
            dynamixel2::Bus::with_buffers(port, vec![0; BUFFER_BYTES], vec![0; BUFFER_BYTES])
                .map_err(|e| std::io::Error::other(e.to_string()))?;
        bus.set_baud_rate(baud)?;
        Ok(Dynamixel2Bus {
            bus,
            locked_fd: None,
            wire_free_at: Instant::now(),
            fast_reply: Vec::with_capacity(BUFFER_BYTES),
        })
    }
}

impl Dynamixel2Bus {
    /// The port it talks through.
    pub(crate) fn port(&self) -> &SerialPort {
        self.bus.serial_port()
    }

    /// Protocol 2.0's Factory Reset of servo `id`: its control table back
    /// to the factory's, keeping what `kind` says.
    pub fn factory_reset(&mut self, id: u8, kind: FactoryReset) -> Result<Status<()>, DxlError> {
        use dynamixel2::instructions::FactoryResetKind as K;
        let k = match kind {
            FactoryReset::All => K::ResetAll,
            FactoryReset::KeepId => K::KeepId,
            FactoryReset::KeepIdAndBaud => K::KeepIdAndBaudRate,
        };
        let r = self
            .bus
            .factory_reset(id, k)
            .map_err(|e| err("factory reset", Some(id), transfer_kind(&e), e))?;
        Ok(Status {
            id: r.motor_id,
            alert: r.alert,
            data: (),
        })
    }

    /// How long `bytes` take on the wire (10 bits a byte).
    fn wire_time(&self, bytes: usize) -> Duration {
        Duration::from_secs_f64(bytes as f64 * 10.0 / f64::from(self.bus.baud_rate().max(1)))
    }
}

/// What a factory reset keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactoryReset {
    /// Nothing: the servo answers as a new one (id 1, its factory rate).
    All,
    /// Its id.
    KeepId,
    /// Its id and baud rate (it stays on the bus as it was).
    KeepIdAndBaud,
}

impl ServoBus for Dynamixel2Bus {
    type Error = DxlError;

    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, DxlError> {
        let r = self
            .bus
            .ping(id)
            .map_err(|e| err("ping", Some(id), transfer_kind(&e), e))?;
        Ok(Status {
            id: r.motor_id,
            alert: r.alert,
            data: PingInfo {
                model: r.data.model,
                firmware: r.data.firmware,
            },
        })
    }

    fn broadcast_ping(&mut self) -> Result<Broadcast<DxlError>, DxlError> {
        let replies = self
            .bus
            .scan()
            .map_err(|e| err("broadcast ping", None, write_kind(&e), e))?;
        let mut out = Broadcast {
            replies: Vec::with_capacity(replies.len()),
            cut_short: None,
        };
        for r in replies {
            match r {
                Ok(r) => out.replies.push(Status {
                    id: r.motor_id,
                    alert: r.alert,
                    data: PingInfo {
                        model: r.data.model,
                        firmware: r.data.firmware,
                    },
                }),
                // dynamixel2 stops listening at the first bad reply.
                Err(e) => out.cut_short = Some(err("broadcast ping", None, read_kind(&e), e)),
            }
        }
        Ok(out)
    }

    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        let r = self
            .bus
            .read(id, address, length)
            .map_err(|e| err("read", Some(id), transfer_kind(&e), e))?;
        Ok(Status {
            id: r.motor_id,
            alert: r.alert,
            data: r.data,
        })
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, DxlError> {
        let r = self
            .bus
            .write(id, address, data)
            .map_err(|e| err("write", Some(id), transfer_kind(&e), e))?;
        Ok(Status {
            id: r.motor_id,
            alert: r.alert,
            data: (),
        })
    }

    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let (ids, address, length, data) = (write.ids, write.address, write.length, write.data);
        BackendError::check_sync_write(&write)?;
        // Writing faster than the wire carries would queue goals ever later
        // behind each other: wait, as a full UART buffer would block, until
        // the backlog is short.
        if let Some(wait) = self
            .wire_free_at
            .checked_duration_since(Instant::now() + MAX_WIRE_BACKLOG)
        {
            std::thread::sleep(wait);
        }
        let writes = ids
            .iter()
            .zip(data.chunks_exact(usize::from(length)))
            .map(|(&motor_id, data)| dynamixel2::instructions::SyncWriteData { motor_id, data });
        self.bus
            .sync_write(address, length, writes)
            .map_err(|e| err("sync write", None, write_kind(&e), e))?;
        // No reply to wait for: the packet is still going out.
        let bytes = 14 + ids.len() * (1 + usize::from(length));
        self.wire_free_at = self.wire_free_at.max(Instant::now()) + self.wire_time(bytes);
        Ok(())
    }

    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        out.clear();
        // Replies come in the order asked; the first failure stops the rest
        // (they would arrive at the wrong time), so it names the first id
        // missing.
        let mut failed: Option<DxlError> = None;
        self.bus
            .sync_read_cb(ids, address, length, |r| {
                if failed.is_some() {
                    return;
                }
                let Some(&asked) = ids.get(out.len()) else {
                    return;
                };
                match r {
                    Ok(r) if r.motor_id == asked => out.push(asked, r.alert, r.data),
                    Ok(r) => {
                        failed = Some(saw(
                            "sync read",
                            Some(asked),
                            ErrorKind::Corrupted,
                            What::ReplyFrom(r.motor_id),
                        ))
                    }
                    // Another servo's reply where this one's belonged: this
                    // one never answered.
                    Err(e @ ReadError::InvalidMessage(InvalidMessage::InvalidPacketId(_))) => {
                        failed = Some(err("sync read", Some(asked), ErrorKind::Timeout, e))
                    }
                    Err(e) => failed = Some(err("sync read", Some(asked), read_kind(&e), e)),
                }
            })
            .map_err(|e| err("sync read", None, write_kind(&e), e))?;
        if let Some(e) = failed {
            return Err(e);
        }
        match ids.get(out.len()) {
            Some(&missing) => Err(saw(
                "sync read",
                Some(missing),
                ErrorKind::Timeout,
                What::NoReply,
            )),
            None => Ok(()),
        }
    }

    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        Some(self)
    }

    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        Some(self)
    }

    fn baud(&self) -> u32 {
        self.bus.baud_rate()
    }

    fn set_baud(&mut self, baud: u32) -> Result<(), DxlError> {
        self.bus
            .set_baud_rate(baud)
            .map_err(|e| err("set baud", None, ErrorKind::Io, e))
    }

    fn settle(&mut self) -> Result<(), DxlError> {
        let began = Instant::now();
        while began.elapsed() < SETTLE_MAX {
            match self
                .bus
                .read_status_response_deadline(Instant::now() + SETTLE_QUIET)
            {
                // A reply that came too late for the attempt that gave up on it.
                Ok(_) => {}
                Err(e) => match read_kind(&e) {
                    ErrorKind::Timeout => return Ok(()),
                    ErrorKind::Corrupted | ErrorKind::Interrupted => {}
                    kind => return Err(err("settle", None, kind, e)),
                },
            }
        }
        Ok(())
    }
}

/// Protocol 2.0's own instructions, beyond the neutral bus's.
impl Dynamixel2Bus {
    /// One Fast Sync Read (0x8A): the same item from several servos in
    /// one status packet, into `out`; X-series firmware 45 and later. Every
    /// id must answer, as for [`ServoBus::sync_read`].
    pub fn fast_sync_read(
        &mut self,
        read: SyncRead,
        out: &mut SyncReplies,
    ) -> Result<(), DxlError> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        out.clear();
        self.bus
            .write_instruction(
                0xFE,
                fast_sync::INSTRUCTION,
                fast_sync::request_len(ids),
                |buf| fast_sync::encode_request(address, length, ids, buf),
            )
            .map_err(|e| err("fast sync read", None, write_kind(&e), e))?;
        // The request leaves once the goals written before it have (a
        // stream writes faster than the wire carries); then the reply takes
        // its wire time, plus the 34 ms ROBOTIS's SDK allows a reply.
        let (request, expected) = fast_sync::wire_bytes(ids.len(), length);
        let leaves = self.wire_free_at.max(Instant::now());
        let deadline = leaves + self.wire_time(request + expected) + Duration::from_millis(34);
        let got = &mut self.fast_reply;
        got.clear();
        let mut chunk = [0u8; 256];
        let port = self.bus.serial_port();
        loop {
            // Complete once the header and every block are in.
            let Some(stopped) = fast_sync::parse(got, ids, length, out) else {
                self.wire_free_at = Instant::now();
                return Ok(());
            };
            let now = Instant::now();
            if now >= deadline || stopped.kind != ErrorKind::Timeout {
                return Err(saw(
                    "fast sync read",
                    Some(stopped.id),
                    stopped.kind,
                    What::FastSync(stopped.reason),
                ));
            }
            // dynamixel2 owns the port's timeout setting: wait here instead.
            if !readable_within(port, deadline - now) {
                continue;
            }
            match std::io::Read::read(&mut &*port, &mut chunk) {
                Ok(n) => got.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                    return Err(err("fast sync read", None, ErrorKind::Interrupted, e))
                }
                Err(e) => return Err(err("fast sync read", None, ErrorKind::Io, e)),
            }
        }
    }

    /// Reboots one servo (clears its hardware errors; torque comes back
    /// off).
    pub fn reboot(&mut self, id: u8) -> Result<Status<()>, DxlError> {
        let r = self
            .bus
            .reboot(id)
            .map_err(|e| err("reboot", Some(id), transfer_kind(&e), e))?;
        Ok(Status {
            id: r.motor_id,
            alert: r.alert,
            data: (),
        })
    }
}

impl FastSyncRead for Dynamixel2Bus {
    fn fast_sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), BusFailure> {
        Dynamixel2Bus::fast_sync_read(self, read, out).map_err(BusFailure::new)
    }
}

impl Reboot for Dynamixel2Bus {
    fn reboot(&mut self, id: u8) -> Result<Status<()>, BusFailure> {
        Dynamixel2Bus::reboot(self, id).map_err(BusFailure::new)
    }
}
