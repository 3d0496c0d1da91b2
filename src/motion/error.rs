//! [`MoveError`]: why a goal was not turned into motion.

use super::refusal::Refusal;
use crate::ik::{ChainError, IkError};
use crate::servo::ArmError;

/// Why a move was not made. Nothing was sent for the goal, but for
/// [`MoveError::Arm`], where the arm was brought to a controlled stop.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MoveError {
    /// The goal was refused before anything was solved or sent.
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// The solver could not work on it (a target that is not finite, a
    /// chain without the DOFs it needs).
    #[error(transparent)]
    Ik(#[from] IkError),
    /// The config's chain could not be formed.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The servos refused or failed; the arm was stopped.
    #[error(transparent)]
    Arm(#[from] ArmError),
}
