//! A control table's items as any family has them: where an item lives
//! (area, access), its address and size, its byte order and its encoding.
//! Each family's own items are in its folder (`dynamixel/registers.rs`,
//! `feetech/table.rs`).

/// Where an item lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Area {
    /// Kept across power cycles; writable only with torque off.
    Eeprom,
    /// Reset at power-up and reboot.
    Ram,
}

/// Who may write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Read only.
    Read,
    /// Read and write.
    ReadWrite,
}

/// One control-table item: where it lies and how its bytes hold a number.
///
/// ```
/// use armctl::servo::{dynamixel, feetech};
///
/// // The X series' Goal Position: four bytes, little-endian, two's complement.
/// let x = dynamixel::registers::GOAL_POSITION;
/// assert_eq!(x.encode(-2), [0xFE, 0xFF, 0xFF, 0xFF]);
/// // Feetech's: two bytes, sign and magnitude at bit 15.
/// let goal = feetech::table::GOAL_POSITION;
/// assert_eq!(goal.encode(-300), [0x2C, 0x81]);
/// assert_eq!(goal.decode(&[0x2C, 0x81]), Some(-300));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Register {
    /// The e-Manual's name.
    pub name: &'static str,
    /// First byte.
    pub address: u16,
    /// Bytes.
    pub size: u16,
    /// EEPROM or RAM.
    pub area: Area,
    /// Read-only or read-write.
    pub access: Access,
    /// How its bytes hold a number: unsigned, two's complement (the X
    /// series' Present Position, negative in extended position mode), or
    /// sign and magnitude (Feetech's positions and speeds).
    pub encoding: Encoding,
    /// The order of its bytes.
    pub byte_order: ByteOrder,
}

/// How an item's bytes hold a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// 0 and up.
    Unsigned,
    /// Two's complement, as wide as the item.
    TwosComplement,
    /// The magnitude in the bits below `sign_bit`, that bit set for a
    /// negative value.
    SignMagnitude {
        /// The bit (from 0, least significant) that says negative.
        sign_bit: u8,
    },
}

/// The order of an item's bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    /// Least significant byte first (Dynamixel, Feetech STS).
    Little,
    /// Most significant byte first (Feetech SCS).
    Big,
}

impl Register {
    /// The values its bytes can hold: the smallest and the largest.
    pub fn encoded_range(&self) -> (i64, i64) {
        let bits = u32::from(self.size.min(7)) * 8;
        match self.encoding {
            Encoding::Unsigned => (0, (1i64 << bits) - 1),
            Encoding::TwosComplement => (-(1i64 << (bits - 1)), (1i64 << (bits - 1)) - 1),
            Encoding::SignMagnitude { sign_bit } => {
                let max = (1i64 << sign_bit) - 1;
                (-max, max)
            }
        }
    }

    /// Whether the item holds negative values.
    pub fn is_signed(&self) -> bool {
        self.encoding != Encoding::Unsigned
    }

    /// The value in `bytes` (exactly `size` long, at most 4, in the item's
    /// byte order and encoding); `None` for bytes of another length.
    pub fn decode(&self, bytes: &[u8]) -> Option<i64> {
        let n = bytes.len();
        if n != usize::from(self.size) || n > 4 {
            return None;
        }
        let mut raw = [0u8; 4];
        match self.byte_order {
            ByteOrder::Little => raw[..n].copy_from_slice(bytes),
            ByteOrder::Big => {
                for (k, b) in bytes.iter().rev().enumerate() {
                    raw[k] = *b;
                }
            }
        }
        let u = u32::from_le_bytes(raw);
        Some(match (self.encoding, n) {
            (Encoding::Unsigned, _) => i64::from(u),
            (Encoding::TwosComplement, 1) => i64::from(u as u8 as i8),
            (Encoding::TwosComplement, 2) => i64::from(u as u16 as i16),
            (Encoding::TwosComplement, _) => i64::from(u as i32),
            (Encoding::SignMagnitude { sign_bit }, _) => {
                let sign = 1u32.checked_shl(u32::from(sign_bit)).unwrap_or(0);
                let magnitude = i64::from(u & sign.wrapping_sub(1));
                if u & sign != 0 {
                    -magnitude
                } else {
                    magnitude
                }
            }
        })
    }

    /// `value` as the item's bytes, `size` long, in its byte order and
    /// encoding (two's complement: the low bytes; sign and magnitude: the
    /// magnitude's low bits and the sign bit; callers clamp to the item's
    /// range).
    pub fn encode(&self, value: i64) -> Vec<u8> {
        let mut out = Vec::with_capacity(usize::from(self.size));
        self.encode_into(value, &mut out);
        out
    }

    /// [`Register::encode`], appended to `out` (no allocation once `out`
    /// has room).
    pub fn encode_into(&self, value: i64, out: &mut Vec<u8>) {
        let word = match self.encoding {
            Encoding::Unsigned | Encoding::TwosComplement => value,
            Encoding::SignMagnitude { sign_bit } => {
                let sign = 1i64.checked_shl(u32::from(sign_bit)).unwrap_or(0);
                let magnitude = value.unsigned_abs().min((sign - 1).max(0) as u64) as i64;
                if value < 0 {
                    magnitude | sign
                } else {
                    magnitude
                }
            }
        };
        let n = usize::from(self.size).min(8);
        let le = word.to_le_bytes();
        match self.byte_order {
            ByteOrder::Little => out.extend_from_slice(&le[..n]),
            ByteOrder::Big => out.extend(le[..n].iter().rev()),
        }
    }
}

/// The names of the bits of `bits` set in `flags`.
pub fn names_of(bits: &[(u8, &'static str)], flags: u8) -> Vec<&'static str> {
    bits.iter()
        .filter(|(b, _)| flags & b != 0)
        .map(|(_, n)| *n)
        .collect()
}
