//! ROS 2 messages as rmw_zenoh puts them on the wire: CDR payloads
//! ([`cdr`]), the messages armctl speaks ([`msg`]), their RIHS01 type hashes
//! ([`type_hash`], REP 2016), and the key expressions, liveliness tokens and
//! attachments of rmw_zenoh's design ([`names`]), and recordings of joint
//! states as MCAP files with the ROS 2 profile ([`bag`]).
//!
//! Nothing here opens a network connection: the zenoh session is the
//! command line's (`armctl serve`). This is the part a program can test
//! byte for byte.

#![warn(missing_docs)]
#![warn(unreachable_pub)]

pub mod bag;
pub mod cdr;
pub mod msg;
pub mod names;
pub mod type_hash;
