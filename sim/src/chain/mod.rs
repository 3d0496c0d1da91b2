//! A chain of simulated servos on one bus: it takes the bytes a host sends
//! and returns the replies, each with the time it is complete on the wire.

mod instructions;

use crate::protocol::feetech;
use crate::protocol::{encode_status, Decoder, Discarded, Event, Received, BROADCAST_ID};
use crate::servo::Servo;
use crate::table::Family;
use crate::wire::transfer_time;
use std::fmt;
use std::time::Duration;

/// A reply to send.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reply {
    /// When its last byte is on the wire (chain time).
    pub at: Duration,
    /// The status packet.
    pub bytes: Vec<u8>,
}

/// One entry of the chain's log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Logged {
    /// An instruction packet, decoded.
    Packet(Received),
    /// Bytes thrown away.
    Discarded(Discarded),
}

/// A log entry with its time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogEntry {
    /// Chain time it was received.
    pub at: Duration,
    /// What.
    pub what: Logged,
}

impl fmt::Display for LogEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.at.as_secs_f64();
        match &self.what {
            Logged::Packet(p) => {
                let to = if p.id == BROADCAST_ID {
                    "all".to_string()
                } else {
                    format!("id {}", p.id)
                };
                write!(f, "{t:10.6}  → {to:<6} {}", p.instruction)
            }
            Logged::Discarded(Discarded::BadCrc {
                received, computed, ..
            }) => {
                write!(
                    f,
                    "{t:10.6}  ✗ bad CRC: got {received:04X}, computed {computed:04X}"
                )
            }
            Logged::Discarded(Discarded::BadLength(raw)) => {
                write!(f, "{t:10.6}  ✗ bad length field {raw:02X?}")
            }
            Logged::Discarded(Discarded::Status(raw)) => write!(
                f,
                "{t:10.6}  ✗ a status packet on the bus ({} bytes)",
                raw.len()
            ),
        }
    }
}

/// How many log entries a chain keeps by default (see [`Chain::set_log_limit`]).
pub const DEFAULT_LOG_LIMIT: usize = 65_536;

/// A bus with servos on it.
#[derive(Debug, Clone)]
pub struct Chain {
    servos: Vec<Servo>,
    family: Family,
    decoder: Decoder,
    feetech_decoder: feetech::Decoder,
    now: Duration,
    log: Vec<LogEntry>,
    /// The log keeps at least this many of the newest entries, and never
    /// more than twice as many: a chain served for days stays small.
    log_limit: usize,
    wire_timing: bool,
    /// With wire timing: when the half-duplex line is next free (the end of
    /// the last packet on it, ours or the host's).
    wire_free_at: Duration,
    /// Packets received since the chain was made, counted whether or not
    /// the log still holds them.
    packets_received: u64,
}

/// A reply being assembled.
enum Pending {
    /// One servo's status packet.
    Status {
        slot: usize,
        error: u8,
        params: Vec<u8>,
    },
    /// A Fast Sync Read's one packet for several servos, encoded already;
    /// `slot` is the first servo, whose Return Delay Time it waits.
    Fast { slot: usize, bytes: Vec<u8> },
}

/// The first X-series firmware that answers Fast Sync Read (ROBOTIS: v45).
pub const FAST_SYNC_READ_FIRMWARE: u8 = 45;

impl Default for Chain {
    fn default() -> Chain {
        Chain {
            servos: Vec::new(),
            family: Family::Dynamixel,
            decoder: Decoder::default(),
            feetech_decoder: feetech::Decoder::default(),
            now: Duration::ZERO,
            log: Vec::new(),
            log_limit: DEFAULT_LOG_LIMIT,
            wire_timing: false,
            wire_free_at: Duration::ZERO,
            packets_received: 0,
        }
    }
}

impl Chain {
    /// An empty Dynamixel bus.
    pub fn new() -> Chain {
        Chain::default()
    }

    /// An empty bus whose servos speak `family`'s protocol.
    pub fn for_family(family: Family) -> Chain {
        Chain {
            family,
            ..Chain::default()
        }
    }

    /// The protocol the bus speaks.
    pub fn family(&self) -> Family {
        self.family
    }

    /// Bounds the log: it keeps at least the newest `entries` (at least
    /// one), dropping the oldest half once it holds twice as many, so memory
    /// stays flat however long the chain is served and nobody drains it.
    pub fn set_log_limit(&mut self, entries: usize) {
        self.log_limit = entries.max(1);
        self.trim_log();
    }

    fn trim_log(&mut self) {
        if self.log.len() >= 2 * self.log_limit {
            let drop = self.log.len() - self.log_limit;
            self.log.drain(..drop);
        }
    }

    fn record(&mut self, entry: LogEntry) {
        if matches!(entry.what, Logged::Packet(_)) {
            self.packets_received += 1;
        }
        self.log.push(entry);
        self.trim_log();
    }

    /// Adds a servo to the bus (attaching it at run time works the same).
    pub fn attach(&mut self, servo: Servo) {
        self.servos.push(servo);
    }

    /// Removes the first servo answering to `id` from the bus.
    pub fn detach(&mut self, id: u8) -> Option<Servo> {
        let i = self.servos.iter().position(|s| s.id() == id)?;
        Some(self.servos.remove(i))
    }

    /// Switches the bus's power off and on: every servo starts again as at
    /// power-on (RAM items at their defaults, so torque off, no hardware
    /// error, no goal), its EEPROM and its shaft where they were.
    pub fn power_cycle(&mut self) {
        for s in &mut self.servos {
            s.reboot();
        }
    }

    /// The servos, in the order attached.
    pub fn servos(&self) -> &[Servo] {
        &self.servos
    }

    /// The servos, mutable.
    pub fn servos_mut(&mut self) -> &mut [Servo] {
        &mut self.servos
    }

    /// The first servo answering to `id`.
    pub fn servo(&self, id: u8) -> Option<&Servo> {
        self.servos.iter().find(|s| s.id() == id)
    }

    /// The first servo answering to `id`, mutable.
    pub fn servo_mut(&mut self, id: u8) -> Option<&mut Servo> {
        self.servos.iter_mut().find(|s| s.id() == id)
    }

    /// Models the time bytes take on the wire and the servos' Return Delay
    /// Time (off by default, for fast tests).
    pub fn set_wire_timing(&mut self, on: bool) {
        self.wire_timing = on;
    }

    /// Whether wire timing is modelled.
    pub fn wire_timing(&self) -> bool {
        self.wire_timing
    }

    /// Chain time.
    pub fn now(&self) -> Duration {
        self.now
    }

    /// Lets `dt` pass.
    pub fn advance(&mut self, dt: Duration) {
        self.now += dt;
        for s in &mut self.servos {
            s.advance(dt);
        }
    }

    /// Lets time pass up to `now` (no-op if it is earlier).
    pub fn advance_to(&mut self, now: Duration) {
        if let Some(dt) = now.checked_sub(self.now) {
            self.advance(dt);
        }
    }

    /// What was received, oldest first: everything since the last
    /// [`Chain::take_log`], or the newest entries when that is more than the
    /// log limit.
    pub fn log(&self) -> &[LogEntry] {
        &self.log
    }

    /// Takes the log, leaving it empty.
    pub fn take_log(&mut self) -> Vec<LogEntry> {
        std::mem::take(&mut self.log)
    }

    /// How many instruction packets the chain has received since it was
    /// made (the log may have let the oldest go; this counts them all).
    pub fn packets_received(&self) -> u64 {
        self.packets_received
    }

    /// The instruction packets received so far, without discarded frames.
    pub fn packets(&self) -> Vec<&Received> {
        self.log
            .iter()
            .filter_map(|e| match &e.what {
                Logged::Packet(p) => Some(p),
                Logged::Discarded(_) => None,
            })
            .collect()
    }

    /// Takes bytes the host sent at `line_baud` and returns the replies.
    pub fn receive(&mut self, bytes: &[u8], line_baud: u32) -> Vec<Reply> {
        let mut replies = Vec::new();
        let events = match self.family {
            Family::Dynamixel => self.decoder.feed(bytes),
            Family::Feetech => self.feetech_decoder.feed(bytes),
        };
        for event in events {
            match event {
                Event::Discarded(d) => self.record(LogEntry {
                    at: self.now,
                    what: Logged::Discarded(d),
                }),
                Event::Packet(p) => {
                    self.record(LogEntry {
                        at: self.now,
                        what: Logged::Packet(p.clone()),
                    });
                    let arrived = if self.wire_timing {
                        self.wire_free_at.max(self.now) + transfer_time(p.raw.len(), line_baud)
                    } else {
                        self.now
                    };
                    let pending = self.execute(&p, line_baud);
                    self.wire_free_at = self.schedule(pending, arrived, line_baud, &mut replies);
                }
            }
        }
        replies
    }

    /// Slots of the servos that hear a packet at `line_baud` (present, at
    /// that baud), in id order.
    fn listening(&self, line_baud: u32) -> Vec<usize> {
        let mut slots: Vec<usize> = (0..self.servos.len())
            .filter(|&i| !self.servos[i].reply_faults.absent && self.servos[i].baud() == line_baud)
            .collect();
        slots.sort_by_key(|&i| self.servos[i].id());
        slots
    }

    fn addressed(&self, id: u8, line_baud: u32) -> Vec<usize> {
        self.listening(line_baud)
            .into_iter()
            .filter(|&i| id == BROADCAST_ID || self.servos[i].id() == id)
            .collect()
    }

    /// The servos that follow packets to `id` through their Secondary ID
    /// (and are not `id` themselves: ID comes first, the e-Manual says).
    /// They carry such a packet out but never answer it.
    fn shadows_of(&self, id: u8, line_baud: u32) -> Vec<usize> {
        if id == BROADCAST_ID {
            return Vec::new();
        }
        self.listening(line_baud)
            .into_iter()
            .filter(|&i| self.servos[i].id() != id && self.servos[i].secondary_id() == Some(id))
            .collect()
    }

    /// Of the `listening` slots, those answering to `id`.
    fn with_id(&self, listening: &[usize], id: u8) -> Vec<usize> {
        listening
            .iter()
            .copied()
            .filter(|&i| self.servos[i].id() == id)
            .collect()
    }

    /// Turns pending replies into timed packets, applying reply faults.
    /// Returns when the bus is free again.
    fn schedule(
        &mut self,
        pending: Vec<Pending>,
        arrived: Duration,
        line_baud: u32,
        replies: &mut Vec<Reply>,
    ) -> Duration {
        let mut free = arrived;
        for p in pending {
            let (slot, bytes) = match p {
                Pending::Status {
                    slot,
                    error,
                    params,
                } => {
                    let servo = &mut self.servos[slot];
                    let mut bytes = match self.family {
                        Family::Dynamixel => encode_status(servo.id(), error, &params),
                        // Feetech's status byte is the servo's error bits;
                        // a refused write is not answered with a code.
                        Family::Feetech => {
                            feetech::encode_status(servo.id(), servo.hardware_error(), &params)
                        }
                    };
                    let faults = &mut servo.reply_faults;
                    if faults.drop > 0 {
                        faults.drop -= 1;
                        continue;
                    }
                    if faults.corrupt > 0 {
                        faults.corrupt -= 1;
                        let n = bytes.len();
                        bytes[n - 1] ^= 0xA5;
                    }
                    (slot, bytes)
                }
                // Its servos' drops and corruptions are in it already.
                Pending::Fast { slot, bytes } => (slot, bytes),
            };
            let servo = &mut self.servos[slot];
            let mut at = if self.wire_timing {
                free + servo.return_delay() + transfer_time(bytes.len(), line_baud)
            } else {
                arrived
            };
            if self.wire_timing {
                free = at;
            }
            let faults = &mut servo.reply_faults;
            if faults.delay.0 > 0 {
                faults.delay.0 -= 1;
                at += faults.delay.1;
            }
            replies.push(Reply { at, bytes });
        }
        free
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::encode;
    use crate::table::XM430_W350;

    #[test]
    fn factory_reset_keeping_id_and_baud_answers() {
        let mut c = Chain::new();
        c.attach(Servo::new(XM430_W350, 2, 1_000_000, 0));
        let r = c.receive(&encode(2, 0x06, &[0x02]), 1_000_000);
        assert_eq!(r.len(), 1, "{:?}", c.log());
        assert_eq!(c.servo(2).map(|s| s.baud()), Some(1_000_000));
    }

    #[test]
    fn the_log_stays_bounded_over_a_million_packets() {
        let mut c = Chain::new();
        c.attach(Servo::new(XM430_W350, 1, 1_000_000, 2048));
        c.set_log_limit(1000);
        // Sync Write of Goal Position (116, 4 bytes) to servo 1.
        let mut params = vec![116, 0, 4, 0];
        params.extend_from_slice(&[1, 0, 8, 0, 0]);
        let packet = encode(BROADCAST_ID, 0x83, &params);
        let mut most = 0;
        for _ in 0..1_000_000 {
            c.receive(&packet, 1_000_000);
            most = most.max(c.log().len());
        }
        assert!(most <= 2000, "the log grew to {most}");
        assert!(c.log().len() >= 1000, "the newest entries are kept");
        assert_eq!(c.servo(1).map(|s| s.goal_position()), Some(2048));
    }
}
