//! The Feetech family: its control table ([`table`]), its packets
//! ([`packet`]) and the bus backend that speaks them ([`FeetechBus`]).

mod bus;
pub(crate) mod items;
pub mod packet;
pub mod table;

pub use bus::{FeetechBus, FeetechError, TRACE};
pub use table::STS_SERIES;
