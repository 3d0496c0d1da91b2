//! Teleoperation: a leader arm moved by hand drives a follower, joint by
//! joint (the leader's DOFs mapped onto the follower's by name) or by the
//! tool's pose (for a leader of another shape), the gripper's opening
//! mapped through both configs.
//!
//! The loop is here, on the one control cycle ([`crate::motion::Cycle`]):
//! the leader read on its own bus and thread ([`leader`]), the follower's
//! goals through the safe path each cycle ([`pair`]), the start and a
//! leader that jumped eased into, the jump guard, the speed cap said when
//! it binds, the lag and the worst joint error ([`stats`]). A front end
//! (the command line, Python) opens the arms, hands them over, and shows
//! what the loop tells its [`Observer`].

mod follow;
pub mod leader;
pub mod map;
pub mod pair;
pub mod run;
pub mod stats;

pub use leader::{prepare_leader, LEADER_LOST};
pub use map::{
    gripper_angle_rad, step_from, CartesianMap, HandHold, JointMap, Mapping, MappingError,
    OrientationKept, UnmappedDofs, HOLD_DEADBAND_RAD,
};
pub use pair::{run_pair, run_pairs, Pair};
pub use run::{Observer, SinkError, TeleopError, TeleopOptions, WORST_ERROR_PERIOD};
pub use stats::{Second, SpeedCapped, Totals};
