//! The paper's improved CCD (§2.4); see [`ImprovedCcd`].

use super::chain::Chain;
use super::goal::Goal;
use super::polish::{polish, PolishScratch};
use super::seed::SplitMix64;
use super::state::ChainState;
use super::sweep::{sweep_joint, Twist};
use super::{check_inputs, finish, pose_of, tame_target, IkError, Job, Options, Solution};

/// A pass that shrinks the error by less than this fraction has stalled.
const STALL_RATIO: f64 = 0.01;
/// With extensions, polish once the error is below this fraction of the
/// sub-chain's Len.
const POLISH_START_FRACTION: f64 = 0.05;
/// A warm-start polish may move a DOF by at most this many times
/// error / Len(sub-chain) radians: about twice what a well-conditioned
/// sub-chain needs.
const SMOOTH_FACTOR: f64 = 2.0;
/// Iterations of one polish.
const POLISH_ITERATIONS: u32 = 30;
/// Restarts after a failed attempt on a target within reach. The shipped
/// arms' hardest targets (folded near their base, or reached only facing
/// away) need up to about thirty; a target most arms reach first time costs
/// nothing more.
const MAX_RESTARTS: u32 = 40;
/// Restarts after the lean on a target beyond the reach: enough to find the
/// closest point the limits allow when they stop the lean short.
const OUT_OF_REACH_RESTARTS: u32 = 16;
/// Iterations of the whole-chain polish toward a target beyond the reach.
const WHOLE_CHAIN_POLISH_ITERATIONS: u32 = 40;
/// An answer replaces the best so far only if it is closer by this much,
/// metres.
const CLOSER_M: f64 = 1e-9;
/// From this restart on, seeds are uniformly random in-limit poses.
const FULLY_RANDOM_FROM: f64 = 6.0;
/// Seed of the restart generator.
const RESTART_SEED: u64 = 0x1A2B_3C4D_2003_0627;

/// The paper's improved CCD on point goals (reach, aim): the algorithm
/// [`super::ImprovedCcd`] describes, with its buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct PointCcd {
    state: ChainState,
    best: Vec<f64>,
    scratch: PolishScratch,
}

/// Counters over all attempts of one solve.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Tally {
    pub(crate) passes: u32,
    pub(crate) polish_iterations: u32,
}

/// Step 1: the predicted temporary root, as a chain index.
fn predict_tmp_root(chain: &Chain, st: &ChainState, goal: &Goal) -> usize {
    let d = goal.target();
    let needed = if goal.is_aim() { 2 } else { 3 };
    (0..=chain.top)
        .find(|&i| {
            chain.joints[i].movable
                && chain.movable_upto[i] >= needed
                && (goal.is_aim() || chain.len_to_effector_m[i] > (d - st.pos[i]).length())
        })
        .unwrap_or(chain.top)
}

/// The error no pose of the sub-chain below chain joint `tmp` can beat: how
/// far the target lies beyond the sub-chain's reach (0 for an aim).
fn unavoidable_error_m(chain: &Chain, st: &ChainState, goal: &Goal, tmp: usize) -> f64 {
    match goal {
        Goal::Aim(_) => 0.0,
        Goal::Reach(_) | Goal::Pose(_) => {
            ((goal.target() - st.pos[tmp]).length() - chain.len_to_effector_m[tmp]).max(0.0)
        }
    }
}

/// One attempt from the angles in `st`: steps 1–3, and with extensions the
/// polish. Returns whether the goal was met and the last `JTmpRoot`.
pub(crate) fn attempt(
    chain: &Chain,
    st: &mut ChainState,
    goal: &Goal,
    options: &Options,
    scratch: &mut PolishScratch,
    tally: &mut Tally,
) -> (bool, usize) {
    let tol = options.tolerance_m;
    let mut tmp = predict_tmp_root(chain, st, goal);
    let mut error_m = goal.error_m(st.effector, st.pointer);
    if error_m <= tol {
        return (true, tmp);
    }
    // Warm starts (tracking): a target already close is finished by the
    // polish alone (`polish_close`), moving the joints least.
    if options.extensions && error_m < POLISH_START_FRACTION * chain.len_to_effector_m[tmp] {
        let (reached, iterations) = polish_close(chain, st, goal, tmp, error_m, tol, scratch);
        tally.polish_iterations += iterations;
        if let Some(t) = reached {
            return (true, t);
        }
    }
    let mut passes = 0;
    while passes < options.max_passes {
        passes += 1;
        tally.passes += 1;
        let before_m = error_m;
        let mut all_at_limit = true;
        for i in 0..=tmp {
            if !chain.joints[i].movable {
                continue;
            }
            let twist = if passes == 1 {
                Twist::EitherWay
            } else {
                Twist::Shorter
            };
            let step = sweep_joint(chain, st, i, goal, twist);
            all_at_limit &= step.at_limit;
            if goal.error_m(st.effector, st.pointer) <= tol {
                break;
            }
        }
        // The sweeps turned joints `0..=tmp` only: their frames afresh
        // (the incremental steps' rounding discarded).
        st.forward_from(chain, tmp);
        error_m = goal.error_m(st.effector, st.pointer);
        if error_m <= tol {
            return (true, tmp);
        }
        // Progress is measured on what the sub-chain can still remove: for a
        // target beyond its reach, the error above the straight-chain error.
        let floor_m = unavoidable_error_m(chain, st, goal, tmp);
        let stalled = error_m - floor_m > (before_m - floor_m) * (1.0 - STALL_RATIO);
        let close = error_m < POLISH_START_FRACTION * chain.len_to_effector_m[tmp];
        if options.extensions && (stalled || all_at_limit || close) {
            let out = polish(chain, st, goal, tmp, tol, POLISH_ITERATIONS, scratch);
            tally.polish_iterations += out.iterations;
            if out.reached {
                return (true, tmp);
            }
            error_m = goal.error_m(st.effector, st.pointer);
            match chain.next_movable_above(tmp) {
                Some(up) => tmp = up,
                None => break,
            }
        } else if stalled || all_at_limit {
            match chain.next_movable_above(tmp) {
                Some(up) => tmp = up,
                // At the top nothing is left to free: a stalled chain is done;
                // one merely at its limits may still creep (the paper's loop).
                None if stalled => break,
                None => {}
            }
        }
    }
    (false, tmp)
}

/// A target already close (a warm start: tracking) finished by the polish
/// alone, whose minimum-norm steps move the joints least (CCD's
/// distal-first steps would swing the wrist by the whole correction). The
/// distal sub-chain from `tmp` is tried first, as in step 1; when it could
/// only follow with a jump (near a limit or a singular pose), the next
/// joint up joins, as in step 3. The `JTmpRoot` that met the goal, if one
/// did (`st` left at its answer, else as it was), and the polish's
/// iterations.
fn polish_close(
    chain: &Chain,
    st: &mut ChainState,
    goal: &Goal,
    tmp: usize,
    error_m: f64,
    tol: f64,
    scratch: &mut PolishScratch,
) -> (Option<usize>, u32) {
    let first = scratch.save(&st.angles);
    let mut iterations = 0;
    let mut t = tmp;
    let mut smoothest: Option<(f64, usize)> = None;
    loop {
        let out = polish(chain, st, goal, t, tol, POLISH_ITERATIONS, scratch);
        iterations += out.iterations;
        if out.reached {
            let change_rad = scratch.largest_change_rad(&st.angles, first);
            if change_rad <= SMOOTH_FACTOR * error_m / chain.len_to_effector_m[t] {
                return (Some(t), iterations);
            }
            if smoothest.is_none_or(|(c, _)| change_rad < c) {
                smoothest = Some((change_rad, t));
                scratch.keep_candidate(&st.angles);
            }
        }
        scratch.restore(&mut st.angles, first);
        match chain.next_movable_above(t) {
            Some(up) => {
                t = up;
                st.forward(chain);
            }
            None => break,
        }
    }
    if let Some((_, t)) = smoothest {
        scratch.take_candidate(&mut st.angles);
        st.forward(chain);
        return (Some(t), iterations);
    }
    st.forward(chain);
    (None, iterations)
}

/// The damped least-squares polish over the whole chain toward a target
/// beyond its reach: it settles where the residual is least, the closest
/// point the limits allow near the present pose.
fn polish_whole_chain(
    chain: &Chain,
    st: &mut ChainState,
    goal: &Goal,
    options: &Options,
    scratch: &mut PolishScratch,
    tally: &mut Tally,
) {
    let out = polish(
        chain,
        st,
        goal,
        chain.top,
        options.tolerance_m,
        WHOLE_CHAIN_POLISH_ITERATIONS,
        scratch,
    );
    tally.polish_iterations += out.iterations;
}

/// A restart's angles: each movable DOF of the chain `mix` of the way
/// from the failed pose `failed` to a random angle within its limits (0:
/// the failed pose, 1: fully random); the rest as they failed.
fn restart_angles(
    chain: &Chain,
    angles: &mut [f64],
    failed: &[f64],
    mix: f64,
    rng: &mut SplitMix64,
) {
    for (k, dof) in chain.dofs.iter().enumerate() {
        let u = rng.next_f64();
        if dof.movable && k < chain.joints[chain.top].dofs.end {
            let random = dof.limits.min_rad + u * dof.limits.span_rad();
            angles[k] = dof.limits.clamp(failed[k] + mix * (random - failed[k]));
        } else {
            angles[k] = failed[k];
        }
    }
}

impl PointCcd {
    /// A point (reach or aim) goal: the paper's algorithm, with the
    /// extensions when `options` says so.
    pub(crate) fn solve_point(&mut self, job: &Job<'_>) -> Result<Solution, IkError> {
        let (chain, goal, start, options) = (job.chain, job.goal, job.start, job.options);
        let admits = job.admits;
        check_inputs(chain, &goal, start, options)?;
        let st = &mut self.state;
        st.load(chain, start.angles_rad());
        let inner = tame_target(chain, st, &goal);
        let mut tally = Tally::default();
        // A met answer counts only if it is admitted (keep-out zones).
        let admitted = |st: &ChainState| admits(&pose_of(chain, st, start));
        let (reached, mut tmp) = attempt(chain, st, &inner, options, &mut self.scratch, &mut tally);
        let reached = reached && admitted(st);
        let mut restarts = 0;
        if !reached && options.extensions {
            let top_pos = st.pos[chain.top];
            let within_reach =
                inner.is_aim() || (inner.target() - top_pos).length() <= chain.reach_m();
            // Beyond the reach, the answer is the closest point the limits
            // allow: the lean first, then the whole chain polished toward
            // the target, and restarts that may find a closer one.
            let budget = if within_reach {
                MAX_RESTARTS
            } else {
                polish_whole_chain(chain, st, &inner, options, &mut self.scratch, &mut tally);
                OUT_OF_REACH_RESTARTS
            };
            let failed = st.angles.clone();
            let mut best_m = inner.error_m(st.effector, st.pointer);
            self.best.clone_from(&st.angles);
            let mut best_tmp = tmp;
            let mut rng = SplitMix64::new(RESTART_SEED);
            while restarts < budget {
                restarts += 1;
                // Near the failed pose first, fully random from the sixth on.
                let mix = (f64::from(restarts) / FULLY_RANDOM_FROM).min(1.0);
                restart_angles(chain, &mut st.angles, &failed, mix, &mut rng);
                // Every other restart turns the twists the other way
                // round: the arm facing away, reaching back over itself.
                st.facing = if restarts % 2 == 0 { -1.0 } else { 1.0 };
                st.forward(chain);
                let (ok, t) = attempt(chain, st, &inner, options, &mut self.scratch, &mut tally);
                let ok = ok && admitted(st);
                if !within_reach {
                    polish_whole_chain(chain, st, &inner, options, &mut self.scratch, &mut tally);
                }
                let err_m = inner.error_m(st.effector, st.pointer);
                // A closer answer must be closer by more than rounding:
                // the lean stays when it is the best there is.
                if ok || err_m < best_m - CLOSER_M {
                    best_m = err_m;
                    self.best.clone_from(&st.angles);
                    best_tmp = t;
                }
                if ok {
                    break;
                }
            }
            st.angles.clone_from(&self.best);
            st.facing = 1.0;
            st.forward(chain);
            tmp = best_tmp;
        }
        Ok(finish(
            chain,
            st,
            start,
            &goal,
            options.tolerance_m,
            tally.passes,
            tally.polish_iterations,
            restarts,
            tmp,
        ))
    }
}
