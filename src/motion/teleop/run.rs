//! What a teleoperation is given and what it says: how it runs
//! ([`TeleopOptions`]), what it tells a front end as it runs
//! ([`Observer`]), and why it ended ([`TeleopError`]).

use super::leader::LEADER_LOST;
use super::stats::Second;
use crate::motion::{CycleError, MoveError};
use crate::record::Frame;
use crate::servo::ArmError;
use std::time::Duration;

/// How often the follower's positions are read for the worst joint error
/// when nothing records them every cycle: at the rate the buses allow, a
/// read every cycle would cost the loop a third of its rate; five a second
/// cost it under 1 %.
pub const WORST_ERROR_PERIOD: Duration = Duration::from_millis(200);

/// An error of something the loop hands its figures or frames to (a
/// recording's file).
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// What a front end is told while a pair runs.
pub trait Observer: Send {
    /// A change said once: why the follower holds, that it follows again,
    /// that it eases to a leader whose readings agree again.
    fn said(&mut self, text: &str);
    /// Each second's figures.
    fn second(&mut self, second: &Second) -> Result<(), SinkError>;
    /// Each cycle, while following and recording ([`TeleopOptions::record`]):
    /// the follower's frame as it read it and the leader's, in the order
    /// of each arm's [`crate::servo::Arm::joint_names`].
    fn record(&mut self, follower: &Frame, leader: &Frame) -> Result<(), SinkError>;
}

/// How a teleoperation runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopOptions {
    /// Cycles a second (the leader is read as often).
    pub rate_hz: f64,
    /// Stop after this long (`None`: until the stop flag).
    pub duration: Option<Duration>,
    /// Read the follower every cycle and hand each frame to
    /// [`Observer::record`] (else it is read every
    /// [`WORST_ERROR_PERIOD`], for the worst joint error alone).
    pub record: bool,
}

/// Why a teleoperation ended other than by its stop flag or duration. The
/// follower was brought to a controlled stop.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TeleopError {
    /// The follower failed (a servo's error names the servo; the cycle's,
    /// the pair).
    #[error("{0}")]
    Follower(#[from] CycleError),
    /// A goal was refused while easing to the leader (a keep-out zone).
    #[error("{}{error}", prefix(.label))]
    Refused {
        /// The pair.
        label: String,
        /// The refusal.
        error: MoveError,
    },
    /// A servo of the leader failed.
    #[error("{}the leader: {error}; the follower was stopped", prefix(.label))]
    Leader {
        /// The pair.
        label: String,
        /// The leader's error, naming its servo.
        error: ArmError,
    },
    /// The leader gave no reading at the start.
    #[error("{}the leader does not answer ({why}); nothing was sent", prefix(.label))]
    LeaderSilent {
        /// The pair.
        label: String,
        /// Its last read's failure.
        why: String,
    },
    /// The leader stopped answering for [`LEADER_LOST`].
    #[error("{}the leader has not answered for {} s ({why}); the follower was stopped", prefix(.label), LEADER_LOST.as_secs_f64())]
    LeaderLost {
        /// The pair.
        label: String,
        /// Its last read's failure.
        why: String,
    },
    /// The observer failed (a recording's disk).
    #[error("{}{error}; the follower was stopped", prefix(.label))]
    Observer {
        /// The pair.
        label: String,
        /// Its error.
        error: SinkError,
    },
}

fn prefix(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!("{label}: ")
    }
}

impl TeleopError {
    /// Whether the leader is what failed (its servos, its silence).
    pub fn is_the_leaders(&self) -> bool {
        matches!(
            self,
            TeleopError::Leader { .. }
                | TeleopError::LeaderSilent { .. }
                | TeleopError::LeaderLost { .. }
        )
    }

    /// The servo error behind it, where a servo (of either arm) failed.
    pub fn arm_error(&self) -> Option<&ArmError> {
        match self {
            TeleopError::Follower(CycleError {
                error: MoveError::Arm(e),
                ..
            })
            | TeleopError::Leader { error: e, .. } => Some(e),
            _ => None,
        }
    }
}
