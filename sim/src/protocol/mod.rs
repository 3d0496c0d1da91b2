//! Protocol 2.0 on the wire: CRC, byte stuffing, framing, instructions.

pub mod crc;
pub mod errors;
mod instruction;
mod packet;
pub mod stuffing;

pub use instruction::{code, Instruction, ResetKind, BROADCAST_ID};
pub use packet::{
    encode, encode_fast_status, encode_status, Decoder, Discarded, Event, Received, HEADER,
    MAX_LENGTH,
};
