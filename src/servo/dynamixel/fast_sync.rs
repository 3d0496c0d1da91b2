//! Fast Sync Read (instruction 0x8A) on the host's side: the request, and
//! the one status packet every servo asked answers into. dynamixel2 0.9.1
//! has no such instruction, so it is built beside it: the request goes out
//! through dynamixel2's raw instruction writer, and the reply is parsed
//! here.
//!
//! The reply, as ROBOTIS's SDK reads it: `FF FF FD 00 FE LEN_L LEN_H 55`,
//! then per servo in the order asked: error, id, the data, and a CRC of
//! every byte so far (the last of them is the packet's CRC). The length
//! field counts every servo asked. A servo that does not answer ends the
//! packet there; the blocks before it still carry valid CRCs, so what came
//! is kept and the silent servo named.

use crate::servo::bus::{ErrorKind, SyncReplies};

/// The instruction code.
pub(crate) const INSTRUCTION: u8 = 0x8A;

/// Header bytes before the first servo's block.
const HEADER_BYTES: usize = 8;

/// Bytes a Fast Sync Read of `length` bytes from `servos` servos takes on
/// the wire: the request, and the reply.
pub(crate) fn wire_bytes(servos: usize, length: u16) -> (usize, usize) {
    (14 + servos, HEADER_BYTES + servos * block_bytes(length))
}

fn block_bytes(length: u16) -> usize {
    usize::from(length) + 4
}

/// The request's parameter count.
pub(crate) fn request_len(ids: &[u8]) -> usize {
    4 + ids.len()
}

/// Writes the request's parameters (address, length, the ids) into `buf`,
/// which is [`request_len`] bytes.
pub(crate) fn encode_request(address: u16, length: u16, ids: &[u8], buf: &mut [u8]) {
    buf[0..2].copy_from_slice(&address.to_le_bytes());
    buf[2..4].copy_from_slice(&length.to_le_bytes());
    buf[4..].copy_from_slice(ids);
}

/// What was wrong with a reply, where it stopped being read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyError {
    /// No status packet (yet).
    NoReply,
    /// The packet ended inside its header.
    CutInHeader,
    /// A packet, but not the status packet of this Fast Sync Read.
    NotThisPacket,
    /// The packet ended before this servo's block.
    PacketEnded,
    /// This servo's block has a wrong CRC.
    WrongCrc,
    /// Another servo's block stood in this one's place.
    WrongId(u8),
    /// The servo's block carries an error number.
    Motor(u8),
}

impl std::fmt::Display for ReplyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReplyError::NoReply => f.write_str("no reply"),
            ReplyError::CutInHeader => f.write_str("the reply was cut short in its header"),
            ReplyError::NotThisPacket => {
                f.write_str("not the status packet of this Fast Sync Read")
            }
            ReplyError::PacketEnded => f.write_str("no reply (the packet ended before its part)"),
            ReplyError::WrongCrc => f.write_str("a wrong CRC"),
            ReplyError::WrongId(other) => write!(f, "servo {other} answered in its place"),
            ReplyError::Motor(code) => write!(f, "the servo reported error 0x{code:02X}"),
        }
    }
}

/// Why a reply stopped being read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stopped {
    /// The first servo not read.
    pub id: u8,
    /// Timeout (its block never came), Corrupted (it came damaged) or the
    /// servo's error number.
    pub kind: ErrorKind,
    /// What was wrong.
    pub reason: ReplyError,
}

/// The CRC-16 of Protocol 2.0 (polynomial 0x8005, as the e-Manual gives).
fn crc16(bytes: &[u8]) -> u16 {
    bytes.iter().fold(0u16, |mut crc, &b| {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
        crc
    })
}

/// Parses what arrived for a Fast Sync Read of `length` bytes from `ids`
/// (anything before the header is skipped) into `out` (cleared first): the
/// servos read, in order. Returns why the rest were not read, `None` when
/// every servo asked was.
pub(crate) fn parse(
    bytes: &[u8],
    ids: &[u8],
    length: u16,
    out: &mut SyncReplies,
) -> Option<Stopped> {
    out.clear();
    let stop = |i: usize, kind, reason| ids.get(i).map(|&id| Stopped { id, kind, reason });
    let Some(start) = bytes
        .windows(5)
        .position(|w| w == [0xFF, 0xFF, 0xFD, 0x00, 0xFE])
    else {
        return stop(0, ErrorKind::Timeout, ReplyError::NoReply);
    };
    let packet = &bytes[start..];
    if packet.len() < HEADER_BYTES {
        return stop(0, ErrorKind::Timeout, ReplyError::CutInHeader);
    }
    let len_field = usize::from(u16::from_le_bytes([packet[5], packet[6]]));
    if packet[7] != 0x55 || len_field != 1 + ids.len() * block_bytes(length) {
        return stop(0, ErrorKind::Corrupted, ReplyError::NotThisPacket);
    }
    for (i, &id) in ids.iter().enumerate() {
        let at = HEADER_BYTES + i * block_bytes(length);
        let end = at + block_bytes(length);
        let Some(block) = packet.get(at..end) else {
            return stop(i, ErrorKind::Timeout, ReplyError::PacketEnded);
        };
        let crc = u16::from_le_bytes([block[block.len() - 2], block[block.len() - 1]]);
        if block[1] != id {
            return stop(i, ErrorKind::Corrupted, ReplyError::WrongId(block[1]));
        }
        if crc != crc16(&packet[..end - 2]) {
            return stop(i, ErrorKind::Corrupted, ReplyError::WrongCrc);
        }
        let error = block[0];
        if error & 0x7F != 0 {
            return stop(
                i,
                ErrorKind::Motor(error & 0x7F),
                ReplyError::Motor(error & 0x7F),
            );
        }
        out.push(id, error & 0x80 != 0, &block[2..2 + usize::from(length)]);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reply as the chain builds it, from (id, error, data) blocks.
    fn reply(blocks: &[(u8, u8, [u8; 4])], asked: usize) -> Vec<u8> {
        let mut out = vec![0xFF, 0xFF, 0xFD, 0x00, 0xFE];
        out.extend_from_slice(&((1 + asked * 8) as u16).to_le_bytes());
        out.push(0x55);
        for (id, error, data) in blocks {
            out.push(*error);
            out.push(*id);
            out.extend_from_slice(data);
            let crc = crc16(&out);
            out.extend_from_slice(&crc.to_le_bytes());
        }
        out
    }

    #[test]
    fn the_crc_is_the_e_manuals() {
        // The e-Manual's Sync Read example: ID 1's status packet ends 8C C0.
        let packet = [
            0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00, 0xA6, 0x00, 0x00, 0x00,
        ];
        assert_eq!(crc16(&packet).to_le_bytes(), [0x8C, 0xC0]);
    }

    #[test]
    fn a_whole_reply_gives_every_servo_in_order() {
        let bytes = reply(&[(3, 0, [1, 0, 0, 0]), (1, 0x80, [2, 0, 0, 0])], 2);
        let mut out = SyncReplies::new();
        assert_eq!(parse(&bytes, &[3, 1], 4, &mut out), None);
        assert_eq!(out.len(), 2);
        let second = out.get(1).unwrap_or_else(|| panic!("no second reply"));
        assert_eq!((second.id, second.alert), (1, true));
        assert_eq!(second.data, [2, 0, 0, 0]);
        assert_eq!(wire_bytes(2, 4), (16, bytes.len()));
    }

    #[test]
    fn a_cut_reply_keeps_what_came_and_names_the_first_missing() {
        let bytes = reply(&[(1, 0, [9, 0, 0, 0])], 3);
        let mut out = SyncReplies::new();
        let stopped = parse(&bytes, &[1, 2, 3], 4, &mut out);
        assert_eq!(out.len(), 1);
        let stopped = stopped.unwrap_or_else(|| panic!("not stopped"));
        assert_eq!((stopped.id, stopped.kind), (2, ErrorKind::Timeout));
        assert_eq!(stopped.reason, ReplyError::PacketEnded);
        // Half a block: the same.
        let stopped = parse(&bytes[..bytes.len() - 3], &[1, 2, 3], 4, &mut out);
        assert_eq!(stopped.map(|s| s.id), Some(1));
        assert_eq!(
            parse(&[], &[1], 4, &mut out).map(|s| (s.kind, s.reason)),
            Some((ErrorKind::Timeout, ReplyError::NoReply))
        );
    }

    #[test]
    fn a_damaged_block_is_corrupted_and_later_ones_are_not_trusted() {
        let mut bytes = reply(&[(1, 0, [9, 0, 0, 0]), (2, 0, [8, 0, 0, 0])], 2);
        bytes[8 + 8 + 3] ^= 0xFF;
        let mut out = SyncReplies::new();
        let stopped = parse(&bytes, &[1, 2], 4, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(
            stopped.map(|s| (s.id, s.kind, s.reason)),
            Some((2, ErrorKind::Corrupted, ReplyError::WrongCrc))
        );
        // Garbage before the header is skipped.
        let mut noisy = vec![0x00, 0x13];
        noisy.extend(reply(&[(1, 0, [9, 0, 0, 0])], 1));
        assert_eq!(parse(&noisy, &[1], 4, &mut out), None);
        assert_eq!(out.len(), 1);
    }
}
