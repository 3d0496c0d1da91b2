//! The arm as a ROS 2 node over zenoh, with no ROS installation: one
//! session after rmw_zenoh's conventions ([`session`], [`node`]), joint
//! states and a status published from each cycle of the library's target
//! loop ([`publishing`], on [`armctl::motion::targets::serve`]), targets
//! decoded and checked as they arrive ([`inbox`]) and filed in the
//! library's mailbox, which wakes the loop.
//!
//! It knows no command line: `armctl serve` parses, connects the arm,
//! calls this, and turns a [`NodeError`] into its exit code. It never
//! writes to a servo itself: every target goes through the library's safe
//! path.

pub mod inbox;
pub mod node;
pub mod publishing;
pub mod session;

pub use inbox::Checker;
pub use node::{Identity, Node};
pub use publishing::Publishing;

/// Why the node could not do what was asked.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// What was given (an endpoint, zenoh's configuration file, a name) is
    /// not right: refused before anything was opened or sent.
    #[error("{0}")]
    BadInput(String),
    /// zenoh failed: a session that would not open, a declaration, a
    /// publication.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A ROS name the node made was refused.
    #[error(transparent)]
    Name(#[from] armctl_ros2::names::NameError),
    /// A message type without a type hash.
    #[error(transparent)]
    Type(#[from] armctl_ros2::type_hash::UnknownType),
    /// The status could not be written as JSON.
    #[error("the status: {0}")]
    Status(#[from] serde_json::Error),
}
