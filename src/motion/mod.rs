//! Moving an arm safely, as every command of armctl does: a goal checked
//! against the workspace (a target too far to be meant or inside a
//! keep-out zone refused, the zone named), solved by the one choice of
//! solver admitting only answers that keep out of the zones, clamped and
//! sent in one Sync Write; waiting watches the servos' health. [`Mover`] is
//! the type a program uses; [`Planner`] is its solve without an arm, and
//! the checks are here for those that plan their own moves.

mod arrival;
pub mod cycle;
pub mod cycle_stats;
mod error;
pub mod jump_guard;
pub mod linear;
mod mover;
mod pace;
mod planner;
pub mod record;
mod refusal;
pub mod replay;
pub mod targets;
pub mod teleop;
mod timeout;
pub mod wake;

pub use arrival::{resolution_m, Arrival};
pub use cycle::{Cycle, CycleError, Ended, Flow, Io, NotSent};
pub use cycle_stats::{CycleStats, CycleSummary};
pub use error::MoveError;
pub use mover::{Moved, Mover};
pub use planner::Planner;
pub use refusal::{
    check_answer, check_answer_with, check_distance, check_joints, check_target, Refusal,
};
pub use timeout::{wait_timeout, BadTimeout, MAX_WAIT_S};
pub use wake::Wake;
