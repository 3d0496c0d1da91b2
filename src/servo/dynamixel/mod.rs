//! The Dynamixel family (the X series on Protocol 2.0): its control table
//! (`registers`, `table`), every item by name (`items`), its bus backend on
//! the `dynamixel2` crate (`bus`) and its Fast Sync Read (`fast_sync`).
//! What no other family has (Fast Sync Read, reboot) is here, behind the
//! neutral [`crate::servo::ServoBus`].

mod bus;
pub(crate) mod fast_sync;
pub(crate) mod items;
pub mod registers;
mod table;

pub(crate) use bus::readable_within;
pub use bus::{DxlError, Dynamixel2Bus, FactoryReset, What};
pub use table::X_SERIES;
