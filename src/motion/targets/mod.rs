//! Targets that arrive while an arm runs (from the network, a page, a
//! pipe): each checked before it is filed (finite numbers, known joints
//! within their limits, the gripper inside its range), the newest waiting
//! target replacing an older one so nothing queues up, and the loop that
//! sends each one through the safe path the moment it arrives, on the one
//! control cycle ([`serve`]). What a front end adds is only where targets
//! come from and what it publishes each cycle.

mod checks;
mod gripper_joint;
mod inbox;
mod latency;
mod serve;

pub use checks::TargetChecks;
pub use gripper_joint::GripperJoint;
pub use inbox::{Inbox, Mailbox, TargetCounts};
pub use latency::{Latencies, LatencySummary};
pub use serve::{serve, unix_now_ns, Outlet};

use crate::skeleton::DofId;
use glam::{DQuat, DVec3};

/// A checked target.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Reach this point, base frame, metres.
    Point(DVec3),
    /// Reach this pose, base frame (a unit quaternion).
    Pose(DVec3, DQuat),
    /// Move these DOFs to these angles, radians (the others stay where
    /// they were sent), and the gripper to this Goal Position (ticks) if
    /// one was named.
    Joints {
        /// The DOFs named, with their angles.
        angles: Vec<(DofId, f64)>,
        /// The gripper's Goal Position, ticks.
        gripper_ticks: Option<i64>,
    },
}

/// Why a target was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// The reason's key in the counts (`outside_limits`, `too_far`, ...).
    pub reason: &'static str,
    /// What was wrong, for people.
    pub text: String,
}

impl Rejection {
    /// A refusal for `reason`, said as `text`.
    pub fn new(reason: &'static str, text: impl Into<String>) -> Rejection {
        Rejection {
            reason,
            text: text.into(),
        }
    }
}
