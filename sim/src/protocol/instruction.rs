//! Instruction packets, decoded.

use std::fmt;

/// The broadcast id: every servo executes, none replies (except to Ping,
/// Sync Read and Bulk Read, which name who replies).
pub const BROADCAST_ID: u8 = 0xFE;

/// Instruction codes.
pub mod code {
    /// Ping.
    pub const PING: u8 = 0x01;
    /// Read.
    pub const READ: u8 = 0x02;
    /// Write.
    pub const WRITE: u8 = 0x03;
    /// Reg Write.
    pub const REG_WRITE: u8 = 0x04;
    /// Action.
    pub const ACTION: u8 = 0x05;
    /// Factory Reset.
    pub const FACTORY_RESET: u8 = 0x06;
    /// Reboot.
    pub const REBOOT: u8 = 0x08;
    /// Clear.
    pub const CLEAR: u8 = 0x10;
    /// Status (the reply).
    pub const STATUS: u8 = 0x55;
    /// Sync Read.
    pub const SYNC_READ: u8 = 0x82;
    /// Sync Write.
    pub const SYNC_WRITE: u8 = 0x83;
    /// Fast Sync Read: one status packet for every servo asked.
    pub const FAST_SYNC_READ: u8 = 0x8A;
    /// Bulk Read.
    pub const BULK_READ: u8 = 0x92;
    /// Bulk Write.
    pub const BULK_WRITE: u8 = 0x93;
}

/// What Factory Reset keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResetKind {
    /// 0xFF: reset everything.
    All,
    /// 0x01: everything but the id.
    KeepId,
    /// 0x02: everything but the id and the baud rate.
    KeepIdAndBaud,
}

/// A decoded instruction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Instruction {
    /// Ping.
    Ping,
    /// Read `length` bytes from `address`.
    Read {
        /// Start address.
        address: u16,
        /// Byte count.
        length: u16,
    },
    /// Write `data` at `address`.
    Write {
        /// Start address.
        address: u16,
        /// Bytes.
        data: Vec<u8>,
    },
    /// Write later, on Action.
    RegWrite {
        /// Start address.
        address: u16,
        /// Bytes.
        data: Vec<u8>,
    },
    /// Carry out a registered write.
    Action,
    /// Restore factory settings.
    FactoryReset(ResetKind),
    /// Restart the servo.
    Reboot,
    /// Clear (multi-turn position, or errors).
    Clear(Vec<u8>),
    /// The same read from several servos, replying in the order listed.
    SyncRead {
        /// Start address.
        address: u16,
        /// Byte count.
        length: u16,
        /// Who replies, in order.
        ids: Vec<u8>,
    },
    /// The same read from several servos, answered in one status packet
    /// (X-series firmware 45 and later).
    FastSyncRead {
        /// Start address.
        address: u16,
        /// Byte count.
        length: u16,
        /// Who replies, in order.
        ids: Vec<u8>,
    },
    /// The same-sized write to several servos.
    SyncWrite {
        /// Start address.
        address: u16,
        /// Bytes per servo.
        length: u16,
        /// Each servo's id and bytes.
        writes: Vec<(u8, Vec<u8>)>,
    },
    /// Different reads from several servos, replying in the order listed.
    BulkRead {
        /// (id, address, length) per servo.
        reads: Vec<(u8, u16, u16)>,
    },
    /// Different writes to several servos.
    BulkWrite {
        /// (id, address, bytes) per servo.
        writes: Vec<(u8, u16, Vec<u8>)>,
    },
    /// An instruction code this servo does not know, or known but with
    /// parameters of the wrong shape.
    Invalid {
        /// The code.
        code: u8,
        /// Its parameters.
        params: Vec<u8>,
    },
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

/// A Sync Write's parameters (at least 4 bytes): address, length, then a
/// block of id and data a servo; `None` for a block cut short or no block.
fn sync_write(params: &[u8]) -> Option<Instruction> {
    let address = u16_at(params, 0);
    let length = u16_at(params, 2);
    let chunk = 1 + usize::from(length);
    let rest = &params[4..];
    if length == 0 || rest.is_empty() || rest.len() % chunk != 0 {
        return None;
    }
    let writes = rest
        .chunks(chunk)
        .map(|c| (c[0], c[1..].to_vec()))
        .collect();
    Some(Instruction::SyncWrite {
        address,
        length,
        writes,
    })
}

/// A Bulk Write's parameters: blocks of id, address, length and data;
/// `None` for a block cut short, an empty one, or none.
fn bulk_write(params: &[u8]) -> Option<Instruction> {
    let mut writes = Vec::new();
    let mut rest = params;
    while !rest.is_empty() {
        if rest.len() < 5 {
            return None;
        }
        let len = usize::from(u16_at(rest, 3));
        if len == 0 || rest.len() < 5 + len {
            return None;
        }
        writes.push((rest[0], u16_at(rest, 1), rest[5..5 + len].to_vec()));
        rest = &rest[5 + len..];
    }
    if writes.is_empty() {
        return None;
    }
    Some(Instruction::BulkWrite { writes })
}

impl Instruction {
    /// Decodes an instruction code and its (unstuffed) parameters.
    pub fn decode(code: u8, params: &[u8]) -> Instruction {
        let invalid = || Instruction::Invalid {
            code,
            params: params.to_vec(),
        };
        match code {
            code::PING if params.is_empty() => Instruction::Ping,
            code::READ if params.len() == 4 => Instruction::Read {
                address: u16_at(params, 0),
                length: u16_at(params, 2),
            },
            code::WRITE if params.len() >= 3 => Instruction::Write {
                address: u16_at(params, 0),
                data: params[2..].to_vec(),
            },
            code::REG_WRITE if params.len() >= 3 => Instruction::RegWrite {
                address: u16_at(params, 0),
                data: params[2..].to_vec(),
            },
            code::ACTION if params.is_empty() => Instruction::Action,
            code::FACTORY_RESET if params.len() == 1 => match params[0] {
                0xFF => Instruction::FactoryReset(ResetKind::All),
                0x01 => Instruction::FactoryReset(ResetKind::KeepId),
                0x02 => Instruction::FactoryReset(ResetKind::KeepIdAndBaud),
                _ => invalid(),
            },
            code::REBOOT if params.is_empty() => Instruction::Reboot,
            code::CLEAR => Instruction::Clear(params.to_vec()),
            code::SYNC_READ if params.len() >= 5 => Instruction::SyncRead {
                address: u16_at(params, 0),
                length: u16_at(params, 2),
                ids: params[4..].to_vec(),
            },
            code::FAST_SYNC_READ if params.len() >= 5 => Instruction::FastSyncRead {
                address: u16_at(params, 0),
                length: u16_at(params, 2),
                ids: params[4..].to_vec(),
            },
            code::SYNC_WRITE if params.len() >= 4 => sync_write(params).unwrap_or_else(invalid),
            code::BULK_READ if !params.is_empty() && params.len() % 5 == 0 => {
                Instruction::BulkRead {
                    reads: params
                        .chunks(5)
                        .map(|c| (c[0], u16_at(c, 1), u16_at(c, 3)))
                        .collect(),
                }
            }
            code::BULK_WRITE => bulk_write(params).unwrap_or_else(invalid),
            _ => invalid(),
        }
    }

    /// The instruction's name as the e-Manual writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Instruction::Ping => "Ping",
            Instruction::Read { .. } => "Read",
            Instruction::Write { .. } => "Write",
            Instruction::RegWrite { .. } => "Reg Write",
            Instruction::Action => "Action",
            Instruction::FactoryReset(_) => "Factory Reset",
            Instruction::Reboot => "Reboot",
            Instruction::Clear(_) => "Clear",
            Instruction::SyncRead { .. } => "Sync Read",
            Instruction::FastSyncRead { .. } => "Fast Sync Read",
            Instruction::SyncWrite { .. } => "Sync Write",
            Instruction::BulkRead { .. } => "Bulk Read",
            Instruction::BulkWrite { .. } => "Bulk Write",
            Instruction::Invalid { .. } => "Invalid",
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl fmt::Display for Instruction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Instruction::Ping | Instruction::Action | Instruction::Reboot => {
                f.write_str(self.name())
            }
            Instruction::Read { address, length } => write!(f, "Read @{address} ×{length}"),
            Instruction::Write { address, data } | Instruction::RegWrite { address, data } => {
                write!(f, "{} @{address} [{}]", self.name(), hex(data))
            }
            Instruction::FactoryReset(kind) => write!(f, "Factory Reset ({kind:?})"),
            Instruction::Clear(p) => write!(f, "Clear [{}]", hex(p)),
            Instruction::SyncRead {
                address,
                length,
                ids,
            }
            | Instruction::FastSyncRead {
                address,
                length,
                ids,
            } => {
                write!(f, "{} @{address} ×{length} ids {ids:?}", self.name())
            }
            Instruction::SyncWrite {
                address,
                length,
                writes,
            } => {
                write!(f, "Sync Write @{address} ×{length}")?;
                for (id, d) in writes {
                    write!(f, " {id}:[{}]", hex(d))?;
                }
                Ok(())
            }
            Instruction::BulkRead { reads } => {
                f.write_str("Bulk Read")?;
                for (id, a, l) in reads {
                    write!(f, " {id}:@{a}×{l}")?;
                }
                Ok(())
            }
            Instruction::BulkWrite { writes } => {
                f.write_str("Bulk Write")?;
                for (id, a, d) in writes {
                    write!(f, " {id}:@{a}[{}]", hex(d))?;
                }
                Ok(())
            }
            Instruction::Invalid { code, params } => {
                write!(f, "Invalid 0x{code:02X} [{}]", hex(params))
            }
        }
    }
}
