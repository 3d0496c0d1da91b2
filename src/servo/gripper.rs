//! A gripper: one servo, not a DOF of the skeleton, that opens and closes.
//! In current-based position control (Operating Mode 5) its Goal Current
//! bounds the force: closing on an object it stops there, pressing at that
//! current — holding, which is what a grip is for, not a fault.

use super::ServoSpec;

/// The gripper's servo, as the arm drives it.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct GripperServo {
    /// Its name in messages (`gripper`).
    pub name: String,
    /// The servo (its `mode` current-based position where it senses current).
    pub spec: ServoSpec,
    /// Goal Position when open, ticks.
    pub open_ticks: i64,
    /// Goal Position when closed, ticks.
    pub closed_ticks: i64,
    /// Goal Current, the model's units: the force it grips with (current-
    /// based position control only).
    pub current_limit_units: Option<i64>,
}

impl GripperServo {
    /// The ticks between closed and open, low first: every goal is clamped
    /// into them, and they are its Min/Max Position Limit.
    pub fn range_ticks(&self) -> (i64, i64) {
        (
            self.open_ticks.min(self.closed_ticks),
            self.open_ticks.max(self.closed_ticks),
        )
    }
}

/// How a grip ended.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GripOutcome {
    /// At the open position.
    Open,
    /// At the closed position: nothing was in the way.
    Closed,
    /// At the goal between the two.
    Arrived,
    /// Stopped short of its goal against an object, pressing on it at the
    /// current limit.
    Holding {
        /// Where it stopped, ticks.
        position_ticks: i64,
        /// Present Current (or Present Load), the model's units.
        current_units: i64,
    },
    /// The timeout passed first; the arm was brought to a controlled stop.
    TimedOut,
    /// A signal raised the stop flag; the arm was brought to a controlled stop.
    Interrupted,
}

impl GripOutcome {
    /// The word the command line prints.
    pub fn name(self) -> &'static str {
        match self {
            GripOutcome::Open => "open",
            GripOutcome::Closed => "closed",
            GripOutcome::Arrived => "arrived",
            GripOutcome::Holding { .. } => "holding",
            GripOutcome::TimedOut => "timed out",
            GripOutcome::Interrupted => "interrupted",
        }
    }
}
