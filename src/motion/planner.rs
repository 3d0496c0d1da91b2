//! [`Planner`]: a goal checked against the workspace and solved keeping out
//! of its zones, with no arm attached: what `armctl solve` does, and the
//! first half of every move a [`super::Mover`] makes.

use super::error::MoveError;
use super::refusal::{check_answer, check_answer_with, check_distance, check_target};
use crate::config::ArmConfig;
use crate::ik::{
    Chain, ChainError, Goal, IkError, Options, PoseGoal, Solution, Solver, SolverKind,
};
use crate::skeleton::{Frames, JointAngles};
use std::cell::RefCell;
use std::sync::Arc;

/// The safe path's solve: a goal refused when it is too far to be meant or
/// lies in a keep-out zone (the zone named), solved from a start by the
/// one solver for every goal kind (a point, an aim, a pose), taking only
/// answers that keep out of the zones, the answer checked again.
///
/// ```
/// use armctl::config::ArmConfig;
/// use armctl::ik::Goal;
/// use armctl::motion::{MoveError, Planner, Refusal};
/// use glam::DVec3;
///
/// let config = ArmConfig::load("config/arm.toml".as_ref())?;
/// let mut planner = Planner::new(&config)?;
/// let home = config.skeleton.home_angles();
/// let found = planner.plan(Goal::Reach(DVec3::new(0.25, 0.1, 0.2)), &home)?;
/// assert!(found.reached);
/// // Below the floor of `[workspace]`: refused before anything is solved.
/// let below = planner.plan(Goal::Reach(DVec3::new(0.25, 0.1, -0.3)), &home);
/// assert!(matches!(below, Err(MoveError::Refused(Refusal::InZone { .. }))));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Planner<'c> {
    config: ConfigRef<'c>,
    chain: Chain,
    kind: SolverKind,
    solver: Box<dyn Solver>,
    options: Options,
    /// The arm's frames for the keep-out checks of a solve, kept for
    /// their buffers: a check allocates nothing.
    frames: RefCell<Frames>,
}

impl<'c> Planner<'c> {
    /// A planner on the config's chain (its IK effector): the improved CCD,
    /// the config's tolerance and pass budget, the default orientation
    /// tolerance ([`crate::ik::DEFAULT_TOLERANCE_RAD`]), the extensions on.
    pub fn new(config: &'c ArmConfig) -> Result<Planner<'c>, ChainError> {
        Ok(Planner::on_chain(config, config.chain()?))
    }

    /// A planner that holds its config (shared, not borrowed), to keep in
    /// a long-lived value or move to another thread; set up as
    /// [`Planner::new`].
    pub fn owning(config: Arc<ArmConfig>) -> Result<Planner<'static>, ChainError> {
        let chain = config.chain()?;
        Ok(Planner::with_config(ConfigRef::Shared(config), chain))
    }

    /// A planner on `chain` (one of the config's, e.g. to another
    /// effector: `ArmConfig::chain_to`), set up as [`Planner::new`].
    pub fn on_chain(config: &'c ArmConfig, chain: Chain) -> Planner<'c> {
        Planner::with_config(ConfigRef::Borrowed(config), chain)
    }

    fn with_config(config: ConfigRef<'c>, chain: Chain) -> Planner<'c> {
        let kind = SolverKind::default();
        Planner {
            chain,
            kind,
            solver: kind.build(),
            options: Options {
                tolerance_m: config.ik.tolerance_m,
                max_passes: config.ik.max_passes,
                ..Options::default()
            },
            config,
            frames: RefCell::new(Frames::default()),
        }
    }

    /// With this solver.
    pub fn with_solver(mut self, kind: SolverKind) -> Planner<'c> {
        self.kind = kind;
        self.solver = kind.build();
        self
    }

    /// With these tolerances and budget.
    pub fn with_options(mut self, options: Options) -> Planner<'c> {
        self.options = options;
        self
    }

    /// The tolerances and budget, to change.
    pub fn options_mut(&mut self) -> &mut Options {
        &mut self.options
    }

    /// Checks `goal` and solves it from `start`; see [`Planner`]. Nothing
    /// is sent anywhere: the errors are [`MoveError::Refused`] and
    /// [`MoveError::Ik`].
    pub fn plan(&mut self, goal: Goal, start: &JointAngles) -> Result<Solution, MoveError> {
        let t = goal.target();
        let config: &ArmConfig = &self.config;
        check_distance(config, t, goal.is_aim())?;
        check_target(config, t)?;
        let frames = &self.frames;
        let keeps_out = |p: &JointAngles| keeps_out(config, frames, p);
        let found = self
            .solver
            .solve(&self.chain, goal, start, &self.options, &keeps_out)?;
        let found = match self.frames.try_borrow_mut() {
            Ok(mut f) => check_answer_with(config, found, &mut f),
            Err(_) => check_answer(config, found),
        };
        match goal {
            Goal::Pose(pose) => self.no_worse_than_the_point(pose, start, found),
            Goal::Reach(_) | Goal::Aim(_) => Ok(found?),
        }
    }

    /// The floor of what a pose goal returns: the point's own answer
    /// (solved alone, keeping out, from the same start). Where the pose's
    /// orientation cannot be had and the pose answer enters a zone, misses
    /// the point, or leaves the tool farther from the goal's orientation
    /// than the point's answer does, the point's answer is returned, its
    /// orientation error measured against the goal's.
    fn no_worse_than_the_point(
        &mut self,
        pose: PoseGoal,
        start: &JointAngles,
        found: Result<Solution, super::Refusal>,
    ) -> Result<Solution, MoveError> {
        if found.as_ref().is_ok_and(|s| s.reached) {
            return Ok(found?);
        }
        let config: &ArmConfig = &self.config;
        let frames = &self.frames;
        let point = self
            .solver
            .solve(
                &self.chain,
                Goal::Reach(pose.position),
                start,
                &self.options,
                &|p| keeps_out(config, frames, p),
            )
            .ok()
            .and_then(|s| check_answer(config, s).ok())
            .filter(|s| s.reached);
        let Some(mut point) = point else {
            return Ok(found?);
        };
        let frames = config.skeleton.forward(&point.angles);
        let point_off_rad = pose.orientation.angle_from(
            config.ik.effector_frame(&frames).rotation,
            frames.joint(config.ik.effector).rotation * config.ik.pointer_local,
        );
        match found {
            Ok(s)
                if s.position_met
                    && s.orientation_error_rad.is_some_and(|o| o <= point_off_rad) =>
            {
                Ok(s)
            }
            _ => {
                point.orientation_error_rad = Some(point_off_rad);
                point.position_met = true;
                point.reached = point_off_rad <= self.options.tolerance_rad;
                Ok(point)
            }
        }
    }

    /// The solver alone on this planner's chain and options, with the
    /// caller's `admits`: for a path that checks each of its steps itself
    /// (nothing here refuses a goal or checks the answer).
    pub fn solve(
        &mut self,
        goal: Goal,
        start: &JointAngles,
        admits: &dyn Fn(&JointAngles) -> bool,
    ) -> Result<Solution, IkError> {
        self.solver
            .solve(&self.chain, goal, start, &self.options, admits)
    }

    /// The solver's kind.
    pub fn solver(&self) -> SolverKind {
        self.kind
    }

    /// The chain it solves on.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The config it keeps to.
    pub fn config(&self) -> &ArmConfig {
        &self.config
    }

    /// The config, held apart from the planner: to read it while the
    /// planner solves (a path checking each of its frames).
    pub(super) fn config_ref(&self) -> ConfigRef<'c> {
        self.config.clone()
    }

    /// The tolerances and budget.
    pub fn options(&self) -> &Options {
        &self.options
    }
}

/// Whether `angles` keeps every point of the arm out of the zones, its
/// frames worked out in `frames`' buffers.
fn keeps_out(config: &ArmConfig, frames: &RefCell<Frames>, angles: &JointAngles) -> bool {
    match frames.try_borrow_mut() {
        Ok(mut f) => config.intrusion_with(angles, &mut f).is_none(),
        // Not reached (a solve does not check within a check); a fresh
        // buffer all the same.
        Err(_) => config.keeps_out(angles),
    }
}

/// The config a planner keeps to: borrowed for a command that holds it,
/// or shared for a value that lives on its own (a binding's arm, a thread).
#[derive(Clone)]
pub(super) enum ConfigRef<'c> {
    Borrowed(&'c ArmConfig),
    Shared(Arc<ArmConfig>),
}

impl std::ops::Deref for ConfigRef<'_> {
    type Target = ArmConfig;

    fn deref(&self) -> &ArmConfig {
        match self {
            ConfigRef::Borrowed(c) => c,
            ConfigRef::Shared(c) => c,
        }
    }
}
