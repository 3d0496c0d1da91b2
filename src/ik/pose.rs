//! Pose goals: the tool point at a position and the tool turned a given way,
//! fully (a quaternion: 6 constraints) or only its pointing axis (5: what a
//! 5-DOF arm can do, "come down from above").
//!
//! The paper's improved CCD, extended to orientation ([`pose_ccd`]), is the
//! search; a damped least-squares polish of every movable DOF on position
//! and orientation together finishes it. Both lower one cost, the
//! orientation error weighed by the chain's reach (a radian counts as far
//! as the tool moves when the whole chain turns by one).
//!
//! An attempt goes one of three ways: the polish alone from the start (a
//! start already close, as when tracking, moves least); the pose CCD, then
//! the polish; or, on an arm with a spherical wrist and a full pose, the
//! split at the wrist: the improved CCD brings the wrist centre where the
//! goal puts it (a point goal, three DOFs' worth for the arm), the pose CCD
//! turns the wrist, and the polish finishes. The first attempt polishes
//! from the start, the second searches from it; then up to forty restarts
//! from seeded random in-limit poses alternate the two searches.
//!
//! The weighed polish trades position against orientation, so when no
//! attempt meets the goal the answer is finished position first
//! ([`position_first`]): the point met, then the orientation turned in the
//! freedom the point leaves, from the point's own answer (the improved CCD
//! on the point alone) and from the unmet attempts closest in orientation.
//! The best answer is the one with the position met (or closest) and the
//! orientation closest there; the point's own answer being among the
//! candidates, a reachable point is met and the orientation is never
//! farther from the goal than that answer leaves it. With the extensions
//! off (`--pure`), only the pose CCD runs, from the start.
//!
//! [`position_first`]: super::position_first
//! [`pose_ccd`]: super::pose_ccd

use super::chain::Chain;
use super::improved::{self, PointCcd};
use super::polish::PolishScratch;
use super::pose_ccd::pose_ccd;
use super::pose_goal::{
    normalised, orientation_error, orientation_weight_m, Orientation, PoseGoal,
};
use super::pose_polish::{polish_pose, PosePolishScratch};
use super::position_first::{position_first, PositionFirstScratch};
use super::seed::SplitMix64;
use super::state::ChainState;
use super::{
    admit_any, check_inputs, finish, pose_of, safe_length, tame_target, Goal, IkError, Job,
    Options, Solution,
};
use crate::skeleton::JointAngles;

/// Restarts after the first attempt misses.
const MAX_RESTARTS: u32 = 40;
/// The pose CCD hands over to the polish once the weighed error is below
/// this fraction of the orientation weight (the chain's reach).
const CCD_HANDOFF_FRACTION: f64 = 0.02;
/// Passes of the pose CCD before the polish takes over: the CCD finds the
/// basin, the polish converges in it far faster than more passes would.
const CCD_PASSES_BEFORE_POLISH: u32 = 5;
/// Unmet attempts finished position first, the closest in orientation
/// first (with the point's own answer): enough to find the best the
/// restarts saw, at a fraction of finishing them all.
const FINISHED: usize = 8;
/// Seed of the restart generator (fixed: solves are deterministic).
const RESTART_SEED: u64 = 0x5E5E_2026_1214_0006;

/// Solves pose goals ([`super::Goal::Pose`], through [`ImprovedCcd`] and
/// the [`super::Solver`] interface); keeps its buffers between solves.
#[derive(Debug, Clone, Default)]
pub(crate) struct PoseSolver {
    state: ChainState,
    best: Vec<f64>,
    scratch: PosePolishScratch,
    point_scratch: PolishScratch,
    /// The point alone, for the answer that meets it first.
    point: PointCcd,
    position_first: PositionFirstScratch,
    /// The attempts that did not meet the goal, to finish position first.
    unmet: Unmet,
}

/// A pose solver made at the first pose goal, for the solvers that take
/// pose goals through it ([`super::Ccd`], [`super::ImprovedCcd`]): its
/// buffers cost nothing until then.
#[derive(Debug, Clone, Default)]
pub(crate) struct PoseSlot(Option<Box<PoseSolver>>);

impl PoseSlot {
    /// The pose solver, made now if this is the first pose goal.
    pub(crate) fn get(&mut self) -> &mut PoseSolver {
        self.0.get_or_insert_with(Default::default)
    }
}

/// How one attempt starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Approach {
    /// The polish alone: a start already close (tracking) moves least.
    Polish,
    /// The pose CCD, then the polish.
    CcdThenPolish,
    /// A spherical wrist's split: the arm brings the wrist centre where the
    /// goal puts it (the improved CCD on a point), the wrist turns the tool
    /// (the pose CCD on the wrist alone), then the polish.
    WristCentre,
}

impl PoseSolver {
    /// Solves `goal` from `start`: the position within
    /// `options.tolerance_m` and the orientation within
    /// `options.tolerance_rad`, or as close as the arm allows (the position
    /// first). Only an answer `admits` accepts (keep-out zones:
    /// `ArmConfig::keeps_out`) is taken as met: the restarts go on looking
    /// for one. If none is found, the best answer is returned all the same,
    /// and the caller must check it again.
    ///
    /// With `options.extensions` off, only the pose CCD runs (the paper's
    /// algorithm extended to orientation), from `start`, without the polish
    /// or restarts.
    pub(crate) fn solve(&mut self, job: &Job<'_>, goal: &PoseGoal) -> Result<Solution, IkError> {
        let (chain, start, options, admits) = (job.chain, job.start, job.options, job.admits);
        let tolerance_rad = options.tolerance_rad;
        if !(tolerance_rad.is_finite() && tolerance_rad > 0.0) {
            return Err(IkError::BadAngleTolerance(tolerance_rad));
        }
        check_inputs(chain, &Goal::Reach(goal.position), start, options)?;
        let goal = normalised(goal)?;
        let tol = Tolerance {
            m: options.tolerance_m,
            rad: tolerance_rad,
        };
        self.state.load(chain, start.angles_rad());
        // A target a million reaches away is worked on through a stand-in
        // in the same direction, as for points.
        let work = PoseGoal {
            position: tame_target(chain, &self.state, &Goal::Reach(goal.position)).target(),
            ..goal
        };
        if !options.extensions {
            return Ok(self.solve_pure(job, &goal, &work, tol));
        }
        let mut tally = Tally::default();
        let mut rng = SplitMix64::new(RESTART_SEED);
        let mut best: Option<(Score, usize)> = None;
        let mut restarts = 0;
        let mut approach = Approach::Polish;
        self.unmet.clear();
        let found = loop {
            let tmp_root =
                self.attempt(chain, &work, approach, options.max_passes, tol, &mut tally);
            let score = Score::of(chain, &self.state, &goal, tol);
            let found = score.met && admits(&pose_of(chain, &self.state, start));
            if found || best.is_none_or(|(b, _)| score.better_than(&b)) {
                self.best.clone_from(&self.state.angles);
                best = Some((score, tmp_root));
            }
            if !score.met {
                self.unmet
                    .keep(&self.state.angles, score.angle_rad, tmp_root, approach);
            }
            if found || restarts >= MAX_RESTARTS {
                break found;
            }
            if approach == Approach::Polish && restarts == 0 {
                // The same start again, the pose CCD first.
                approach = first_search(chain, &goal);
                self.state.load(chain, start.angles_rad());
                continue;
            }
            restarts += 1;
            // Odd restarts split at the wrist (when there is one), even ones
            // search the whole chain: the two find different answers.
            approach = if restarts % 2 == 1 {
                first_search(chain, &goal)
            } else {
                Approach::CcdThenPolish
            };
            self.state.load(chain, start.angles_rad());
            self.random_seed(chain, &mut rng);
        };
        if !found {
            self.finish_position_first(
                chain, &work, &goal, start, options, tol, &mut best, &mut tally,
            )?;
        }
        let (score, tmp_root) = best.ok_or(IkError::BadTolerance(options.tolerance_m))?;
        self.state.angles.clone_from(&self.best);
        self.state.forward(chain);
        tally.restarts = restarts;
        Ok(self.answer(chain, start, &goal, score, &tally, tmp_root))
    }

    /// The paper's algorithm extended to orientation alone: the pose CCD
    /// from `job.start` toward `work` (`goal`'s stand-in), no polish, no
    /// restarts.
    fn solve_pure(
        &mut self,
        job: &Job<'_>,
        goal: &PoseGoal,
        work: &PoseGoal,
        tol: Tolerance,
    ) -> Solution {
        let chain = job.chain;
        let weight_m = orientation_weight_m(chain);
        let done = tol.m.min(tol.rad * weight_m).powi(2);
        let out = pose_ccd(
            chain,
            &mut self.state,
            work,
            weight_m,
            done,
            job.options.max_passes,
            true,
        );
        let tally = Tally {
            passes: out.passes,
            ..Tally::default()
        };
        let score = Score::of(chain, &self.state, goal, tol);
        self.answer(chain, job.start, goal, score, &tally, out.tmp_root)
    }

    /// No attempt met the goal: finishes position first. The point's own
    /// answer (the improved CCD on the point alone, from `start`) and the
    /// [`FINISHED`] unmet attempts closest in orientation each have the
    /// point met, then the orientation turned with the point held
    /// ([`position_first`]); the best of these replaces `best` when better.
    /// The point's own answer being among them, a reachable point is met,
    /// the orientation no farther from the goal than that answer leaves it.
    #[allow(clippy::too_many_arguments)]
    fn finish_position_first(
        &mut self,
        chain: &Chain,
        work: &PoseGoal,
        goal: &PoseGoal,
        start: &JointAngles,
        options: &Options,
        tol: Tolerance,
        best: &mut Option<(Score, usize)>,
        tally: &mut Tally,
    ) -> Result<(), IkError> {
        // As a program asking for the point alone gets it: what is finished
        // from it is admitted or not as a whole.
        let point = self.point.solve_point(&Job {
            chain,
            goal: Goal::Reach(goal.position),
            start,
            options,
            admits: &admit_any,
        })?;
        tally.passes += point.passes;
        tally.polish_iterations += point.polish_iterations;
        let point_root = chain
            .joints
            .iter()
            .position(|j| j.id == point.tmp_root)
            .unwrap_or(chain.top);
        self.state.load(chain, point.angles.angles_rad());
        // Near the point's own answer: no DOF turned through a whole turn.
        self.finish_one(chain, work, goal, tol, false, point_root, best, tally);
        self.unmet.sort();
        for rank in 0..self.unmet.len().min(FINISHED) {
            let (angle_rad, tmp_root, approach) = self.unmet.meta(rank);
            // With the point held the orientation only gets farther than
            // the weighed polish left it: one already farther than the best
            // with the point met cannot win.
            if best.is_some_and(|(b, _)| b.position_met && angle_rad >= b.angle_rad) {
                break;
            }
            self.state.angles.copy_from_slice(self.unmet.angles(rank));
            self.state.forward(chain);
            let wrap = approach != Approach::Polish;
            self.finish_one(chain, work, goal, tol, wrap, tmp_root, best, tally);
        }
        Ok(())
    }

    /// Finishes the pose in `self.state` position first; keeps it in
    /// `self.best` if it is better than `best`.
    #[allow(clippy::too_many_arguments)]
    fn finish_one(
        &mut self,
        chain: &Chain,
        work: &PoseGoal,
        goal: &PoseGoal,
        tol: Tolerance,
        wrap: bool,
        tmp_root: usize,
        best: &mut Option<(Score, usize)>,
        tally: &mut Tally,
    ) {
        let out = position_first(
            chain,
            &mut self.state,
            work,
            tol.m,
            tol.rad,
            wrap,
            &mut self.position_first,
        );
        tally.polish_iterations += out.iterations;
        let score = Score::of(chain, &self.state, goal, tol);
        if best.is_none_or(|(b, _)| score.better_than(&b)) {
            self.best.clone_from(&self.state.angles);
            *best = Some((score, tmp_root));
        }
    }

    /// Puts a random in-limit pose into `self.state`.
    fn random_seed(&mut self, chain: &Chain, rng: &mut SplitMix64) {
        for (k, d) in chain.dofs.iter().enumerate() {
            if d.movable {
                let u = rng.next_f64();
                self.state.angles[k] = d.limits.min_rad + u * d.limits.span_rad();
            }
        }
        self.state.forward(chain);
    }

    /// One attempt from the angles in `self.state` (fresh); returns the
    /// last `JTmpRoot`.
    fn attempt(
        &mut self,
        chain: &Chain,
        goal: &PoseGoal,
        approach: Approach,
        max_passes: u32,
        tol: Tolerance,
        tally: &mut Tally,
    ) -> usize {
        let weight_m = orientation_weight_m(chain);
        let mut tmp_root = chain.top;
        if let (Approach::WristCentre, Some(wrist), Orientation::Full(q)) =
            (approach, chain.wrist(), goal.orientation)
        {
            let centre = goal.position + q * wrist.centre_tool;
            let st = &mut self.state;
            st.forward(&wrist.arm);
            let options = Options {
                tolerance_m: tol.m,
                tolerance_rad: tol.rad,
                max_passes,
                extensions: true,
            };
            let mut point = improved::Tally::default();
            let (_, t) = improved::attempt(
                &wrist.arm,
                st,
                &Goal::Reach(centre),
                &options,
                &mut self.point_scratch,
                &mut point,
            );
            tally.passes += point.passes;
            tally.polish_iterations += point.polish_iterations;
            tmp_root = t;
            st.forward(&wrist.hand);
            let handoff = (CCD_HANDOFF_FRACTION * weight_m).powi(2);
            let out = pose_ccd(
                &wrist.hand,
                st,
                goal,
                weight_m,
                handoff,
                CCD_PASSES_BEFORE_POLISH,
                false,
            );
            tally.passes += out.passes;
            st.forward(chain);
        } else if approach != Approach::Polish {
            let handoff = (CCD_HANDOFF_FRACTION * weight_m).powi(2);
            let passes = max_passes.min(CCD_PASSES_BEFORE_POLISH);
            let out = pose_ccd(
                chain,
                &mut self.state,
                goal,
                weight_m,
                handoff,
                passes,
                false,
            );
            tally.passes += out.passes;
            tmp_root = out.tmp_root;
        }
        tally.polish_iterations += polish_pose(
            chain,
            &mut self.state,
            goal,
            tol.m,
            tol.rad,
            approach != Approach::Polish,
            &mut self.scratch,
        );
        tmp_root
    }

    /// The solution from `self.state`, scored against the caller's goal.
    fn answer(
        &self,
        chain: &Chain,
        start: &JointAngles,
        goal: &PoseGoal,
        score: Score,
        tally: &Tally,
        tmp_root: usize,
    ) -> Solution {
        let mut solution = finish(
            chain,
            &self.state,
            start,
            &Goal::Reach(goal.position),
            score.tol.m,
            tally.passes,
            tally.polish_iterations,
            tally.restarts,
            tmp_root,
        );
        solution.reached = score.met;
        solution.aim_error_rad = None;
        solution.orientation_error_rad = Some(score.angle_rad);
        solution.position_met = score.position_met;
        solution
    }
}

/// How a search from a seed goes: split at a spherical wrist when the goal
/// fixes the whole orientation, the pose CCD on the whole chain otherwise.
fn first_search(chain: &Chain, goal: &PoseGoal) -> Approach {
    match (chain.wrist(), goal.orientation) {
        (Some(_), Orientation::Full(_)) => Approach::WristCentre,
        _ => Approach::CcdThenPolish,
    }
}

/// The two tolerances of a pose goal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tolerance {
    m: f64,
    rad: f64,
}

/// Counters over all attempts of one solve.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    passes: u32,
    polish_iterations: u32,
    restarts: u32,
}

/// How good an answer is: the position error, the orientation error, and
/// whether both are within tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    position_m: f64,
    angle_rad: f64,
    met: bool,
    position_met: bool,
    tol: Tolerance,
}

impl Score {
    fn of(chain: &Chain, st: &ChainState, goal: &PoseGoal, tol: Tolerance) -> Score {
        let position_m = safe_length(goal.position - st.effector);
        let angle_rad = orientation_error(chain, st, goal).length();
        Score {
            position_m,
            angle_rad,
            met: position_m <= tol.m && angle_rad <= tol.rad,
            position_met: position_m <= tol.m,
            tol,
        }
    }

    /// The position met first; then the smaller orientation error (or,
    /// with neither position met, the smaller position error).
    fn better_than(&self, other: &Score) -> bool {
        match (self.position_met, other.position_met) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.angle_rad < other.angle_rad,
            (false, false) => self.position_m < other.position_m,
        }
    }
}

/// The attempts of one solve that did not meet the goal: their angles in
/// one buffer (kept between solves), each with its orientation error, its
/// `JTmpRoot` and how it was found.
#[derive(Debug, Clone, Default)]
struct Unmet {
    angles: Vec<f64>,
    meta: Vec<(f64, usize, Approach)>,
    /// Indices into `meta`, closest orientation first after [`Unmet::sort`].
    order: Vec<usize>,
    width: usize,
}

impl Unmet {
    fn clear(&mut self) {
        self.angles.clear();
        self.meta.clear();
        self.order.clear();
    }

    fn keep(&mut self, angles: &[f64], angle_rad: f64, tmp_root: usize, approach: Approach) {
        self.width = angles.len();
        self.angles.extend_from_slice(angles);
        self.meta.push((angle_rad, tmp_root, approach));
    }

    fn len(&self) -> usize {
        self.meta.len()
    }

    /// Orders the attempts by orientation error (ties in the order found).
    fn sort(&mut self) {
        self.order.clear();
        self.order.extend(0..self.meta.len());
        let meta = &self.meta;
        self.order
            .sort_by(|&a, &b| meta[a].0.total_cmp(&meta[b].0).then(a.cmp(&b)));
    }

    /// The `rank`-th closest attempt's error, `JTmpRoot` and approach.
    fn meta(&self, rank: usize) -> (f64, usize, Approach) {
        self.meta[self.order[rank]]
    }

    /// The `rank`-th closest attempt's angles.
    fn angles(&self, rank: usize) -> &[f64] {
        let i = self.order[rank];
        &self.angles[i * self.width..(i + 1) * self.width]
    }
}
