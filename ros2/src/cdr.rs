//! CDR, the serialization ROS 2 uses on the wire (OMG CDR, XCDR version 1):
//! a 4-byte encapsulation header, then each primitive at an offset that is a
//! multiple of its size (counted from after the header), strings as a
//! 32-bit length that includes the terminating NUL, sequences as a 32-bit
//! count and their elements.
//!
//! [`CdrWriter`] writes little-endian, as rmw_zenoh does. [`CdrReader`]
//! reads either byte order and refuses, with the offset, whatever does not
//! fit: a payload cut short, a bad header, a string without its NUL or not
//! UTF-8, a count larger than the bytes left could hold.

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a payload could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Fewer than the 4 bytes of the encapsulation header.
    #[error("{0} bytes: too short for the CDR encapsulation header")]
    TooShort(usize),
    /// An encapsulation other than plain CDR (big- or little-endian).
    #[error("encapsulation {0:02x} {1:02x} is not plain CDR (00 00 or 00 01)")]
    BadHeader(u8, u8),
    /// The payload ends inside a value.
    #[error("the payload ends inside {what} at byte {at}")]
    Truncated {
        /// What was being read.
        what: &'static str,
        /// Its offset in the payload, bytes.
        at: usize,
    },
    /// A string without its terminating NUL, or not UTF-8.
    #[error("the string at byte {at} is {why}")]
    BadString {
        /// Its offset in the payload, bytes.
        at: usize,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A sequence count the rest of the payload cannot hold.
    #[error("a sequence of {count} at byte {at} is longer than the payload")]
    TooLong {
        /// The count read.
        count: u32,
        /// Its offset in the payload, bytes.
        at: usize,
    },
}

/// Writes a little-endian CDR payload, header first.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        CdrWriter::new()
    }
}

impl CdrWriter {
    /// A payload with only its header.
    pub fn new() -> CdrWriter {
        CdrWriter {
            buf: CDR_LE_HEADER.to_vec(),
        }
    }

    /// Pads with zeros to a multiple of `n` past the header.
    fn align(&mut self, n: usize) {
        let body = self.buf.len() - CDR_LE_HEADER.len();
        let pad = (n - body % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A 32-bit signed integer.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A 32-bit unsigned integer.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A 64-bit float.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A sequence's count (saturating at `u32::MAX`, which no message here
    /// comes near).
    pub fn count(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// A string: its length with the NUL, its bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.count(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A sequence of strings.
    pub fn strings(&mut self, v: &[String]) {
        self.count(v.len());
        for s in v {
            self.string(s);
        }
    }

    /// A sequence of 64-bit floats.
    pub fn f64s(&mut self, v: &[f64]) {
        self.count(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// The payload.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads a CDR payload of either byte order.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    /// A reader past the payload's encapsulation header.
    pub fn new(data: &'a [u8]) -> Result<CdrReader<'a>, CdrError> {
        let [a, b, _, _, ..] = *data else {
            return Err(CdrError::TooShort(data.len()));
        };
        let little = match (a, b) {
            (0x00, 0x01) => true,
            (0x00, 0x00) => false,
            _ => return Err(CdrError::BadHeader(a, b)),
        };
        Ok(CdrReader {
            data,
            pos: CDR_LE_HEADER.len(),
            little,
        })
    }

    /// The next `n` bytes, aligned to `n` first.
    fn take<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], CdrError> {
        let body = self.pos - CDR_LE_HEADER.len();
        let start = self.pos + (N - body % N) % N;
        let bytes = self
            .data
            .get(start..start + N)
            .ok_or(CdrError::Truncated { what, at: start })?;
        self.pos = start + N;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        if !self.little {
            out.reverse();
        }
        Ok(out)
    }

    /// A 32-bit signed integer.
    pub fn i32(&mut self, what: &'static str) -> Result<i32, CdrError> {
        self.take::<4>(what).map(i32::from_le_bytes)
    }

    /// A 32-bit unsigned integer.
    pub fn u32(&mut self, what: &'static str) -> Result<u32, CdrError> {
        self.take::<4>(what).map(u32::from_le_bytes)
    }

    /// A 64-bit float.
    pub fn f64(&mut self, what: &'static str) -> Result<f64, CdrError> {
        self.take::<8>(what).map(f64::from_le_bytes)
    }

    /// A sequence's count, checked against the bytes left: each element
    /// takes at least `min_size` bytes.
    pub fn count(&mut self, what: &'static str, min_size: usize) -> Result<usize, CdrError> {
        let at = self.pos;
        let count = self.u32(what)?;
        let left = self.data.len().saturating_sub(self.pos);
        let n = count as usize;
        if n.saturating_mul(min_size.max(1)) > left {
            return Err(CdrError::TooLong { count, at });
        }
        Ok(n)
    }

    /// A string.
    pub fn string(&mut self, what: &'static str) -> Result<String, CdrError> {
        let len = self.count(what, 1)?;
        let at = self.pos;
        if len == 0 {
            return Err(CdrError::BadString {
                at,
                why: "of length 0 (no room for its NUL)",
            });
        }
        let bytes = &self.data[at..at + len];
        self.pos = at + len;
        let (text, nul) = bytes.split_at(len - 1);
        if nul != [0] {
            return Err(CdrError::BadString {
                at,
                why: "not terminated by a NUL",
            });
        }
        String::from_utf8(text.to_vec()).map_err(|_| CdrError::BadString {
            at,
            why: "not UTF-8",
        })
    }

    /// A sequence of strings.
    pub fn strings(&mut self, what: &'static str) -> Result<Vec<String>, CdrError> {
        // Each string takes at least its 4-byte length and its NUL.
        let n = self.count(what, 5)?;
        (0..n).map(|_| self.string(what)).collect()
    }

    /// A sequence of 64-bit floats.
    pub fn f64s(&mut self, what: &'static str) -> Result<Vec<f64>, CdrError> {
        let n = self.count(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_are_aligned_from_after_the_header() {
        let mut w = CdrWriter::new();
        w.u32(1);
        w.f64(2.0);
        let b = w.into_bytes();
        // Header, u32 at 0, pad to 8, f64 at 8.
        assert_eq!(b.len(), 4 + 4 + 4 + 8);
        assert_eq!(&b[4..8], &[1, 0, 0, 0]);
        assert_eq!(&b[8..12], &[0, 0, 0, 0]);
        let mut r = CdrReader::new(&b).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.u32("a"), Ok(1));
        assert_eq!(r.f64("b"), Ok(2.0));
        assert!(matches!(
            r.u32("c"),
            Err(CdrError::Truncated { what: "c", .. })
        ));
    }

    #[test]
    fn strings_carry_their_nul_and_bad_ones_are_refused() {
        let mut w = CdrWriter::new();
        w.string("ab");
        let b = w.into_bytes();
        assert_eq!(&b[4..], &[3, 0, 0, 0, b'a', b'b', 0]);
        let mut r = CdrReader::new(&b).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.string("s").as_deref(), Ok("ab"));
        // Without the NUL.
        let mut bad = b.clone();
        bad[10] = b'c';
        let mut r = CdrReader::new(&bad).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(r.string("s"), Err(CdrError::BadString { .. })));
        // A length far past the end.
        let mut long = b;
        long[4..8].copy_from_slice(&1000u32.to_le_bytes());
        let mut r = CdrReader::new(&long).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            r.string("s"),
            Err(CdrError::TooLong { count: 1000, .. })
        ));
    }

    #[test]
    fn headers_and_byte_order() {
        assert_eq!(CdrReader::new(&[0, 1]).err(), Some(CdrError::TooShort(2)));
        assert_eq!(
            CdrReader::new(&[0, 7, 0, 0]).err(),
            Some(CdrError::BadHeader(0, 7))
        );
        // Big-endian CDR reads the same value.
        let be = [0, 0, 0, 0, 0, 0, 0, 5];
        let mut r = CdrReader::new(&be).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.u32("x"), Ok(5));
    }
}
