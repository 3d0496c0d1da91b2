//! Framing: the header, the length, the CRC; encoding status packets and
//! finding instruction packets in a byte stream.

use super::crc::crc16;
use super::instruction::{code, Instruction};
use super::stuffing::{stuff, unstuff};

/// Every packet starts with these four bytes.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];

/// The largest length field accepted; anything longer is treated as noise
/// (no X-series servo buffers more).
pub const MAX_LENGTH: usize = 4096;

/// Encodes a packet: header, id, length, `instruction` and its stuffed
/// parameters, CRC.
pub fn encode(id: u8, instruction: u8, params: &[u8]) -> Vec<u8> {
    let mut body = Vec::with_capacity(params.len() + 1);
    body.push(instruction);
    body.extend_from_slice(params);
    let body = stuff(&body);
    let length = (body.len() + 2) as u16;
    let mut out = Vec::with_capacity(body.len() + 9);
    out.extend_from_slice(&HEADER);
    out.push(id);
    out.extend_from_slice(&length.to_le_bytes());
    out.extend_from_slice(&body);
    let crc = crc16(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Encodes a status packet (instruction 0x55) with `error` and `params`.
pub fn encode_status(id: u8, error: u8, params: &[u8]) -> Vec<u8> {
    let mut p = Vec::with_capacity(params.len() + 1);
    p.push(error);
    p.extend_from_slice(params);
    encode(id, code::STATUS, &p)
}

/// The one status packet of a Fast Sync Read: its length field counts all
/// `servos` asked (each `length` bytes of data), then per servo that
/// answered, in order: error, id, data, and a CRC of every byte so far; the
/// last servo's CRC is the packet's. It is not byte-stuffed (ROBOTIS's SDK
/// reads it unstuffed). `answered` shorter than `servos` is a truncated
/// packet: a servo that did not answer stops the chain there.
pub fn encode_fast_status(answered: &[(u8, u8, Vec<u8>)], servos: usize, length: u16) -> Vec<u8> {
    let block = usize::from(length) + 4;
    let len_field = (1 + servos * block) as u16;
    let mut out = Vec::with_capacity(8 + answered.len() * block);
    out.extend_from_slice(&HEADER);
    out.push(crate::protocol::BROADCAST_ID);
    out.extend_from_slice(&len_field.to_le_bytes());
    out.push(code::STATUS);
    for (id, error, data) in answered {
        out.push(*error);
        out.push(*id);
        out.extend_from_slice(data);
        let crc = crc16(&out);
        out.extend_from_slice(&crc.to_le_bytes());
    }
    out
}

/// An instruction packet found in the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Received {
    /// The packet exactly as it came, stuffing and CRC included.
    pub raw: Vec<u8>,
    /// The id it is addressed to.
    pub id: u8,
    /// The decoded instruction.
    pub instruction: Instruction,
}

/// Why bytes were thrown away.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Discarded {
    /// A complete frame whose CRC did not match.
    BadCrc {
        /// The frame.
        raw: Vec<u8>,
        /// The CRC it carried.
        received: u16,
        /// The CRC of its bytes.
        computed: u16,
    },
    /// A frame with an impossible length field.
    BadLength(Vec<u8>),
    /// A status packet (another device talking), ignored by servos.
    Status(Vec<u8>),
}

/// What the decoder produced from the bytes fed so far.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    /// A good instruction packet.
    Packet(Received),
    /// A frame thrown away.
    Discarded(Discarded),
}

/// Finds instruction packets in a byte stream. Garbage between packets,
/// truncated packets and bad CRCs never stop it from finding the next good
/// packet: a frame still waiting for bytes does not hide a complete, valid
/// frame that starts inside it.
#[derive(Debug, Clone, Default)]
pub struct Decoder {
    buffer: Vec<u8>,
}

/// The state of the frame at one header position.
enum Frame {
    /// Not all of it has arrived.
    Incomplete,
    /// Impossible length: throw away the header.
    BadLength,
    /// Complete, `total` bytes long.
    Complete(usize),
}

impl Decoder {
    /// A decoder with an empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    fn headers(&self) -> Vec<usize> {
        self.buffer
            .windows(4)
            .enumerate()
            .filter(|(_, w)| *w == HEADER)
            .map(|(i, _)| i)
            .collect()
    }

    fn frame_at(&self, start: usize) -> Frame {
        let b = &self.buffer[start..];
        if b.len() < 7 {
            return Frame::Incomplete;
        }
        let length = usize::from(u16::from_le_bytes([b[5], b[6]]));
        if !(3..=MAX_LENGTH).contains(&length) {
            return Frame::BadLength;
        }
        let total = 7 + length;
        if b.len() < total {
            Frame::Incomplete
        } else {
            Frame::Complete(total)
        }
    }

    /// Feeds bytes and returns every event they complete, in order.
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Event> {
        self.buffer.extend_from_slice(bytes);
        let mut events = Vec::new();
        'scan: loop {
            let headers = self.headers();
            if headers.is_empty() {
                // Keep a tail that may be the start of a header.
                let keep = self.buffer.len().min(3);
                self.buffer.drain(..self.buffer.len() - keep);
                break;
            }
            for (n, &start) in headers.iter().enumerate() {
                match self.frame_at(start) {
                    Frame::Incomplete => continue,
                    Frame::BadLength => {
                        let raw = self.buffer[start..(start + 7).min(self.buffer.len())].to_vec();
                        self.buffer.drain(..start + 4);
                        events.push(Event::Discarded(Discarded::BadLength(raw)));
                        continue 'scan;
                    }
                    Frame::Complete(total) => {
                        let raw = self.buffer[start..start + total].to_vec();
                        let received = u16::from_le_bytes([raw[total - 2], raw[total - 1]]);
                        let computed = crc16(&raw[..total - 2]);
                        if received != computed {
                            // Only the header is dropped: a good packet may
                            // start inside this frame.
                            self.buffer.drain(..start + 4);
                            events.push(Event::Discarded(Discarded::BadCrc {
                                raw,
                                received,
                                computed,
                            }));
                            continue 'scan;
                        }
                        self.buffer.drain(..start + total);
                        let _ = n;
                        let body = unstuff(&raw[7..total - 2]);
                        let code = body[0];
                        if code == super::instruction::code::STATUS {
                            events.push(Event::Discarded(Discarded::Status(raw)));
                        } else {
                            events.push(Event::Packet(Received {
                                id: raw[4],
                                instruction: Instruction::decode(code, &body[1..]),
                                raw,
                            }));
                        }
                        continue 'scan;
                    }
                }
            }
            // Every header is waiting for more bytes: keep from the first.
            let first = headers[0];
            self.buffer.drain(..first);
            break;
        }
        events
    }

    /// Bytes held while waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buffer.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const READ: [u8; 14] = [
        0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15,
    ];

    fn packets(events: Vec<Event>) -> Vec<Received> {
        events
            .into_iter()
            .filter_map(|e| match e {
                Event::Packet(p) => Some(p),
                Event::Discarded(_) => None,
            })
            .collect()
    }

    #[test]
    fn finds_a_packet_split_anywhere() {
        for split in 0..READ.len() {
            let mut d = Decoder::new();
            let mut got = packets(d.feed(&READ[..split]));
            got.extend(packets(d.feed(&READ[split..])));
            assert_eq!(got.len(), 1, "split at {split}");
            assert_eq!(
                got[0].instruction,
                Instruction::Read {
                    address: 132,
                    length: 4
                }
            );
        }
    }

    #[test]
    fn a_truncated_packet_does_not_hide_the_next() {
        let mut stream = READ[..9].to_vec();
        stream.extend_from_slice(&READ);
        let mut d = Decoder::new();
        assert_eq!(packets(d.feed(&stream)).len(), 1);
    }

    #[test]
    fn a_huge_length_field_is_noise() {
        let mut stream = vec![0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF];
        stream.extend_from_slice(&READ);
        let mut d = Decoder::new();
        assert_eq!(packets(d.feed(&stream)).len(), 1);
        assert_eq!(d.pending(), 0);
    }

    #[test]
    fn encode_round_trips_with_stuffing() {
        let raw = encode(3, code::READ, &[0xFF, 0xFF, 0xFD]);
        assert_eq!(
            raw,
            vec![
                0xFF, 0xFF, 0xFD, 0x00, 0x03, 0x07, 0x00, 0x02, 0xFF, 0xFF, 0xFD, 0xFD, 0x0B, 0x71
            ]
        );
        let mut d = Decoder::new();
        let got = packets(d.feed(&raw));
        assert_eq!(
            got[0].instruction,
            Instruction::Invalid {
                code: code::READ,
                params: vec![0xFF, 0xFF, 0xFD]
            }
        );
    }
}
