//! Where the arm may go and what it may be asked: the keep-out zones (a
//! floor and boxes no point of the arm may enter, `keep_out.rs`) and how far
//! a target may be before it is taken for a typo (`target_bound.rs`), both
//! from the config's `[workspace]`.

mod keep_out;
mod target_bound;

pub use keep_out::{Intrusion, KeepOutBox, Workspace};
pub use target_bound::{TargetBound, TargetRefused, DEFAULT_MAX_AIM_M, DEFAULT_TARGET_REACHES};
