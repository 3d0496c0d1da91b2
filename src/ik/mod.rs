//! Inverse kinematics: find DOF angles that bring the end effector E to a
//! target D (reach), turn its pointing axis through D (aim), or bring E to
//! a position with the tool turned a given way (a pose: a full
//! orientation, or only its pointing axis). One goal type, [`Goal`], says
//! which; one interface, [`Solver`], solves them all, taking an admit
//! check (keep-out zones) and returning one [`Solution`] (with the
//! orientation error of a pose goal).
//!
//! Two solvers share the interface and are chosen by name
//! ([`SolverKind`]):
//!
//! - [`Ccd`] (`ccd`): the baseline of the paper's §2.3, the cyclic coordinate
//!   descent of Lander and Welman: every pass from J0 up to the chain's root,
//!   swing DOFs only, each clamped to its limits.
//! - [`ImprovedCcd`] (`improved`, the default): the paper's §2.4 — a
//!   predicted temporary root `JTmpRoot`, a twist toward the orientation O
//!   before each swing, at-limit flags, escalation of `JTmpRoot`, leaning
//!   toward unreachable targets — with optional extensions (a damped
//!   least-squares polish of the sub-chain and restarts from perturbed seeds)
//!   that can be switched off to run the paper's algorithm alone.
//!
//! Solvers are deterministic: the same chain, goal, start and options give
//! the same result, bit for bit.

mod ccd;
mod chain;
mod goal;
mod improved;
mod improved_ccd;
mod polish;
mod pose;
mod pose_ccd;
mod pose_goal;
mod pose_polish;
mod position_first;
mod seed;
mod state;
mod sweep;
#[cfg(any(test, feature = "test-util"))]
pub mod workload;

pub use ccd::Ccd;
pub use chain::{Chain, ChainError};
pub use goal::Goal;
pub use improved_ccd::ImprovedCcd;
pub use pose_goal::{unit_quaternion, Orientation, OrientationError, PoseGoal};

use crate::skeleton::{DofId, JointAngles, JointAnglesError, JointId};
use glam::DVec3;
use std::fmt;
use std::str::FromStr;

/// Default tolerance: 0.1 mm.
pub const DEFAULT_TOLERANCE_M: f64 = 1e-4;
/// Default orientation tolerance of pose goals: 0.1°.
pub const DEFAULT_TOLERANCE_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;
/// Default pass budget.
pub const DEFAULT_MAX_PASSES: u32 = 100;

/// Knobs shared by the solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The goal counts as met when the error is at most this, metres (for an
    /// aim goal: the distance by which the pointing ray misses the target).
    pub tolerance_m: f64,
    /// For a pose goal: the orientation counts as met when the tool is
    /// turned from the goal's by at most this, radians.
    pub tolerance_rad: f64,
    /// The most CCD passes (sweeps from J0 to the current root) per attempt.
    pub max_passes: u32,
    /// For `improved`: use the extensions beyond the paper (damped
    /// least-squares polish, restarts). `false` runs the paper's algorithm
    /// alone. Ignored by `ccd`.
    pub extensions: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tolerance_m: DEFAULT_TOLERANCE_M,
            tolerance_rad: DEFAULT_TOLERANCE_RAD,
            max_passes: DEFAULT_MAX_PASSES,
            extensions: true,
        }
    }
}

/// What a solver returns: the pose it found, met or not, and how it got there.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Every DOF's angle, radians, each within its limits.
    pub angles: JointAngles,
    /// Whether the goal is met: the error within the tolerance, and for a
    /// pose goal the orientation error within its own.
    pub reached: bool,
    /// Residual, metres: |E − D| for reach and a pose's position; for aim,
    /// how far the pointing ray passes from D (|E − D| when D is behind the
    /// effector).
    pub error_m: f64,
    /// Whether the error is within the tolerance (for a pose goal the
    /// position is met first: where the orientation cannot be taken there,
    /// it is as close as the arm allows with the point met). For a reach
    /// or an aim, the same as `reached`.
    pub position_met: bool,
    /// For aim goals: the angle between the pointing axis and E → D, radians.
    pub aim_error_rad: Option<f64>,
    /// For pose goals: the angle between the tool's orientation and the
    /// goal's, radians (for an axis goal: between the pointing axis and the
    /// goal axis).
    pub orientation_error_rad: Option<f64>,
    /// Where the end effector ended, metres, world coordinates.
    pub effector_m: DVec3,
    /// CCD passes used, over every attempt.
    pub passes: u32,
    /// Damped least-squares iterations used (0 without extensions).
    pub polish_iterations: u32,
    /// Restarts from perturbed seeds (0 without extensions).
    pub restarts: u32,
    /// The `JTmpRoot` finally used (for `ccd`: the chain's root).
    pub tmp_root: JointId,
    /// DOFs whose final angle sits on a limit.
    pub at_limit: Vec<DofId>,
}

/// Why a solve could not start. A target that cannot be reached is not an
/// error: the solution says `reached: false` and the chain leans toward it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The target has a NaN or infinite coordinate.
    #[error("target {0:?} is not three finite numbers")]
    TargetNotFinite([f64; 3]),
    /// The start pose does not fit the skeleton.
    #[error("start pose: {0}")]
    Start(#[from] JointAnglesError),
    /// The goal's orientation is not a direction or a rotation (a zero or
    /// non-finite axis or quaternion).
    #[error("the goal's orientation must be a non-zero, finite axis or quaternion")]
    BadOrientation,
    /// The tolerance is not a positive finite number.
    #[error("tolerance must be finite and > 0, got {0} m")]
    BadTolerance(f64),
    /// The orientation tolerance is not a positive finite number.
    #[error("orientation tolerance must be finite and > 0, got {0} rad")]
    BadAngleTolerance(f64),
}

/// Admits every answer: the `admits` of a solve with nothing to keep out of.
pub fn admit_any(_: &JointAngles) -> bool {
    true
}

/// An IK solver: one goal type for what is constrained ([`Goal`]), one
/// `solve`, one result ([`Solution`], with the orientation error of a pose
/// goal).
pub trait Solver: Send {
    /// The solver's name, as [`SolverKind`] parses it.
    fn name(&self) -> &'static str;

    /// Solves `goal` for `chain`, starting from `start` (home, or the current
    /// pose for a warm start). Start angles outside their limits are clamped
    /// first; every angle returned lies within its limits.
    ///
    /// Only an answer that `admits` accepts is taken as met (keep-out
    /// zones: `ArmConfig::keeps_out`; [`admit_any`] where there are none);
    /// a solver with restarts goes on looking for one. If none is found,
    /// the best answer is returned all the same, and the caller must check
    /// it again: `reached` says only that the goal is within tolerance. The
    /// plain CCD has nothing to look again with and returns its one answer.
    ///
    /// ```
    /// use armctl::ik::{admit_any, Goal, Options, Orientation, PoseGoal, SolverKind};
    /// use glam::DVec3;
    ///
    /// let config = armctl::config::ArmConfig::load("config/arm.toml".as_ref())?;
    /// let chain = config.chain()?;
    /// let mut solver = SolverKind::Improved.build();
    /// let target = DVec3::new(0.25, 0.1, 0.2);
    /// let home = config.skeleton.home_angles();
    /// let found = solver.solve(&chain, Goal::Reach(target), &home, &Options::default(), &admit_any)?;
    /// assert!(found.reached && found.error_m <= 1e-4);
    /// // Forward kinematics of the answer puts the hand on the target.
    /// let hand = config.skeleton.forward(&found.angles).tip(config.ik.effector);
    /// assert!((hand - target).length() <= 1e-4);
    /// // The same point, the tool pointing straight down: a pose goal.
    /// let down = Goal::Pose(PoseGoal { position: target, orientation: Orientation::Axis(-DVec3::Z) });
    /// let found = solver.solve(&chain, down, &home, &Options::default(), &admit_any)?;
    /// assert!(found.position_met && found.orientation_error_rad.is_some());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn solve(
        &mut self,
        chain: &Chain,
        goal: Goal,
        start: &JointAngles,
        options: &Options,
        admits: &dyn Fn(&JointAngles) -> bool,
    ) -> Result<Solution, IkError>;
}

/// One solve's inputs, as the solvers pass them among their parts.
#[derive(Clone, Copy)]
pub(crate) struct Job<'a> {
    pub(crate) chain: &'a Chain,
    pub(crate) goal: Goal,
    pub(crate) start: &'a JointAngles,
    pub(crate) options: &'a Options,
    pub(crate) admits: &'a dyn Fn(&JointAngles) -> bool,
}

/// The [`Solver`] of a type that solves point goals itself (its `point`,
/// with a `solve_point(&Job)`) and pose goals by the pose solver (its
/// `pose`, a [`pose::PoseSlot`]): the one shape of `Ccd` and `ImprovedCcd`.
macro_rules! point_and_pose_solver {
    ($solver:ty, $name:literal) => {
        impl Solver for $solver {
            fn name(&self) -> &'static str {
                $name
            }

            fn solve(
                &mut self,
                chain: &Chain,
                goal: Goal,
                start: &JointAngles,
                options: &Options,
                admits: &dyn Fn(&JointAngles) -> bool,
            ) -> Result<Solution, IkError> {
                let job = super::Job {
                    chain,
                    goal,
                    start,
                    options,
                    admits,
                };
                match goal {
                    Goal::Pose(pose) => self.pose.get().solve(&job, &pose),
                    Goal::Reach(_) | Goal::Aim(_) => self.point.solve_point(&job),
                }
            }
        }
    };
}
pub(crate) use point_and_pose_solver;

/// The solvers, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// The plain CCD baseline.
    Ccd,
    /// The paper's improved CCD.
    #[default]
    Improved,
}

impl SolverKind {
    /// Every solver, for listing.
    pub const ALL: [SolverKind; 2] = [SolverKind::Improved, SolverKind::Ccd];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Ccd => "ccd",
            SolverKind::Improved => "improved",
        }
    }

    /// A fresh solver of this kind.
    pub fn build(self) -> Box<dyn Solver> {
        match self {
            SolverKind::Ccd => Box::new(Ccd::new()),
            SolverKind::Improved => Box::new(ImprovedCcd::new()),
        }
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SolverKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = SolverKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown solver `{s}` (known: {})", known.join(", "))
            })
    }
}

/// Checks what every solver checks before it starts.
fn check_inputs(
    chain: &Chain,
    goal: &Goal,
    start: &JointAngles,
    options: &Options,
) -> Result<(), IkError> {
    let t = goal.target();
    if !t.is_finite() {
        return Err(IkError::TargetNotFinite(t.to_array()));
    }
    if !(options.tolerance_m.is_finite() && options.tolerance_m > 0.0) {
        return Err(IkError::BadTolerance(options.tolerance_m));
    }
    if start.angles_rad().len() != chain.skeleton_dof_count() {
        return Err(IkError::Start(JointAnglesError::WrongLength {
            expected: chain.skeleton_dof_count(),
            got: start.angles_rad().len(),
        }));
    }
    if let Some(i) = start.angles_rad().iter().position(|a| !a.is_finite()) {
        return Err(IkError::Start(JointAnglesError::NotFinite {
            dof: chain.dof_name(DofId(i)).to_string(),
            angle_deg: start.angles_rad()[i].to_degrees(),
        }));
    }
    Ok(())
}

/// How far beyond the reach a target may lie before the solvers work on a
/// stand-in point in the same direction (a target a million reaches away
/// leans the chain exactly as a farther one does, and keeps the arithmetic
/// far from overflow).
const FAR_FACTOR: f64 = 1e6;

/// The goal the solver iterates on: the target itself, or for a very far
/// target a point in the same direction from the chain's top joint.
fn tame_target(chain: &Chain, st: &state::ChainState, goal: &Goal) -> Goal {
    let d = goal.target();
    let top = st.pos[chain.top];
    let far_m = FAR_FACTOR * chain.reach_m().max(1e-3);
    let offset = d - top;
    let scale = offset.abs().max_element();
    if scale <= far_m {
        return *goal;
    }
    // Normalise through the largest component so that squaring cannot overflow.
    let dir = (offset / scale).normalize();
    goal.with_target(top + dir * far_m)
}

/// The length of `v` without overflow for huge components.
fn safe_length(v: DVec3) -> f64 {
    let scale = v.abs().max_element();
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    (v / scale).length() * scale
}

/// The residual against the caller's own (untamed) target.
fn reported_error_m(goal: &Goal, effector: DVec3, pointer: DVec3) -> f64 {
    let w = goal.target() - effector;
    match goal {
        Goal::Reach(_) | Goal::Pose(_) => safe_length(w),
        Goal::Aim(_) => {
            let scale = w.abs().max_element().max(f64::MIN_POSITIVE);
            let unit = w / scale;
            let along = pointer.dot(unit);
            if along > 0.0 {
                safe_length(unit - pointer * along) * scale
            } else {
                safe_length(w)
            }
        }
    }
}

/// The whole-skeleton pose of a chain state: the chain's angles, and the
/// start's (clamped) for every DOF off the chain.
fn pose_of(chain: &Chain, st: &state::ChainState, start: &JointAngles) -> JointAngles {
    let mut angles: Vec<f64> = start
        .angles_rad()
        .iter()
        .zip(&chain.all_limits)
        .map(|(&a, l)| l.clamp(a))
        .collect();
    st.store(chain, &mut angles);
    JointAngles::from_angles(angles)
}

/// Builds the [`Solution`] from the final chain state.
#[allow(clippy::too_many_arguments)]
fn finish(
    chain: &Chain,
    st: &state::ChainState,
    start: &JointAngles,
    goal: &Goal,
    tolerance_m: f64,
    passes: u32,
    polish_iterations: u32,
    restarts: u32,
    tmp_root: usize,
) -> Solution {
    let angles = pose_of(chain, st, start);
    let error_m = reported_error_m(goal, st.effector, st.pointer);
    let at_limit = chain
        .dofs
        .iter()
        .zip(&st.angles)
        .filter(|(d, &a)| d.movable && d.limits.at_end(a, 1e-9))
        .map(|(d, _)| d.id)
        .collect();
    Solution {
        angles,
        reached: error_m <= tolerance_m,
        error_m,
        position_met: error_m <= tolerance_m,
        aim_error_rad: goal.aim_angle_rad(st.effector, st.pointer),
        orientation_error_rad: None,
        effector_m: st.effector,
        passes,
        polish_iterations,
        restarts,
        tmp_root: chain.joints[tmp_root].id,
        at_limit,
    }
}
