//! A simulated chain of Dynamixel X-series servos speaking Protocol 2.0.
//!
//! It behaves like the real chain down to the bytes on the wire, so that a
//! standard Protocol 2.0 client works against it unchanged: control tables
//! per model ([`table`]) with EEPROM and RAM areas, access and range rules;
//! every instruction with byte stuffing and CRC ([`protocol`]); a motion
//! model that follows Profile Velocity and Profile Acceleration
//! ([`servo::motion`]); injected faults; an optional wire-timing model; and a
//! log of every packet received. [`Chain`] is the bus itself, driven by
//! bytes; [`serve`] puts it on a serial port (a pseudo-terminal pair in
//! tests, a pty path for other programs), and [`console`] is the command
//! language for moving limp servos and injecting faults by hand.
#![warn(missing_docs)]

mod chain;
pub mod console;
pub mod protocol;
pub mod serve;
pub mod servo;
pub mod state;
pub mod table;
pub mod wire;

pub use chain::{Chain, LogEntry, Logged, Reply};
pub use servo::{Fault, ReplyFaults, Servo, ServoSnapshot};
pub use table::Model;
