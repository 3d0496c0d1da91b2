//! The prioritised finish of a pose goal the arm cannot fully take: the
//! point met first, then the orientation turned as close to the goal as the
//! freedom left at that point allows (an extension beyond the paper).
//!
//! The weighed polish ([`polish_pose`]) trades position against orientation:
//! where no pose meets both, it settles between them, the hand off the
//! point. Here the two are not traded. The position is met by the point
//! polish; then each step turns the tool within the null space of the
//! position's Jacobian, the task-priority scheme of Nakamura and of
//! Siciliano and Slotine:
//!
//! ```text
//! Δθ = J_p⁺·e_p + (J_o·N)⁺·(e_o − J_o·J_p⁺·e_p),   N = I − J_p⁺·J_p,
//! ```
//!
//! both pseudo-inverses damped. The null-space step moves the point only to
//! second order; a few point-polish iterations bring it back within the
//! tolerance after each step, and a step is kept only if the point is still
//! met and the orientation closer. An answer that starts with the point met
//! therefore never leaves it, and never ends farther from the goal's
//! orientation than it began.
//!
//! [`polish_pose`]: super::pose_polish::polish_pose

use super::chain::Chain;
use super::goal::Goal;
use super::polish::{polish, PolishScratch};
use super::pose_goal::{orientation_error, Orientation, PoseGoal};
use super::state::ChainState;
use glam::{DMat3, DVec3};

/// Point-polish iterations that first bring the point within tolerance.
const MEET_ITERATIONS: u32 = 30;
/// Point-polish iterations that bring the point back after each step.
const RETURN_ITERATIONS: u32 = 4;
/// The point is brought back to this fraction of the tolerance, so that
/// the next step has room.
const RETURN_FRACTION: f64 = 0.5;
/// Null-space steps at most.
const MAX_STEPS: u32 = 40;
/// Every this many steps, progress is checked.
const STALL_WINDOW: u32 = 8;
/// A window that closes less than this fraction of the orientation error
/// has stalled: the orientation is as close as this basin allows.
const STALL_GAIN: f64 = 0.01;
/// Largest single-DOF change of one step, radians.
const MAX_STEP_RAD: f64 = 0.3;
/// The orientation step's damping, radians, at the start, its bounds, and
/// its factors after a kept and a refused step.
const DAMPING_START_RAD: f64 = 0.05;
const DAMPING_MIN_RAD: f64 = 1e-5;
const DAMPING_MAX_RAD: f64 = 5.0;
const DAMPING_DOWN: f64 = 0.5;
const DAMPING_UP: f64 = 4.0;
/// The position pseudo-inverse's damping, as a fraction of the reach:
/// small, for a null space close to the true one.
const POSITION_DAMPING_FRACTION: f64 = 1e-4;

/// Buffers kept between calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct PositionFirstScratch {
    point: PolishScratch,
    backup: ChainState,
    /// Each DOF's position column (∂E/∂θ) and orientation column (∂ω/∂θ),
    /// zero for a DOF that cannot move or is held on a limit.
    linear: Vec<DVec3>,
    angular: Vec<DVec3>,
    step: Vec<f64>,
    held: Vec<bool>,
}

/// What the finish did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PositionFirstOutcome {
    /// Whether the point is within `tol_m` at the end.
    pub(crate) position_met: bool,
    /// Point-polish and null-space iterations used.
    pub(crate) iterations: u32,
}

/// Meets the point of `goal` from the angles in `st` (fresh on entry and on
/// return), then turns the tool toward the goal's orientation while keeping
/// the point within `tol_m`, until within `tol_rad` or stalled. With
/// `wrap`, a DOF with a whole turn of range may pass its end (a search);
/// without, it stops there (tracking).
pub(crate) fn position_first(
    chain: &Chain,
    st: &mut ChainState,
    goal: &PoseGoal,
    tol_m: f64,
    tol_rad: f64,
    wrap: bool,
    scratch: &mut PositionFirstScratch,
) -> PositionFirstOutcome {
    let point = Goal::Reach(goal.position);
    let mut iterations = 0;
    if (goal.position - st.effector).length() > tol_m {
        let met = polish(
            chain,
            st,
            &point,
            chain.top,
            tol_m * RETURN_FRACTION,
            MEET_ITERATIONS,
            &mut scratch.point,
        );
        iterations += met.iterations;
        if !met.reached && (goal.position - st.effector).length() > tol_m {
            return PositionFirstOutcome {
                position_met: false,
                iterations,
            };
        }
    }
    let position_damping_m = POSITION_DAMPING_FRACTION * chain.reach_m().max(1e-3);
    let mut angle_rad = orientation_error(chain, st, goal).length();
    let mut checkpoint = angle_rad;
    let mut damping_rad = DAMPING_START_RAD;
    let mut steps = 0;
    while steps < MAX_STEPS && angle_rad > tol_rad {
        if steps > 0 && steps % STALL_WINDOW == 0 {
            if angle_rad > checkpoint * (1.0 - STALL_GAIN) {
                break;
            }
            checkpoint = angle_rad;
        }
        steps += 1;
        let damping = (position_damping_m, damping_rad);
        if !null_space_step(chain, st, goal, damping, wrap, scratch) {
            break;
        }
        scratch.backup.copy_from(st);
        apply_step(chain, st, wrap, &scratch.step);
        let back = polish(
            chain,
            st,
            &point,
            chain.top,
            tol_m * RETURN_FRACTION,
            RETURN_ITERATIONS,
            &mut scratch.point,
        );
        iterations += back.iterations;
        let trial_rad = orientation_error(chain, st, goal).length();
        let kept = (goal.position - st.effector).length() <= tol_m && trial_rad < angle_rad;
        if kept {
            angle_rad = trial_rad;
            damping_rad = (damping_rad * DAMPING_DOWN).max(DAMPING_MIN_RAD);
        } else {
            st.copy_from(&scratch.backup);
            damping_rad *= DAMPING_UP;
            if damping_rad > DAMPING_MAX_RAD {
                break;
            }
        }
    }
    PositionFirstOutcome {
        position_met: true,
        iterations: iterations + steps,
    }
}

/// Puts the prioritised step into `scratch.step`; `false` when there is
/// none (no DOF free, or a singular system). A DOF resting on a limit that
/// the step would push past is held and the step worked out again without
/// it. `damping` is the position's (metres) and the orientation's
/// (radians).
fn null_space_step(
    chain: &Chain,
    st: &ChainState,
    goal: &PoseGoal,
    (position_damping_m, damping_rad): (f64, f64),
    wrap: bool,
    scratch: &mut PositionFirstScratch,
) -> bool {
    let n = chain.joints[chain.top].dofs.end;
    let e_p = goal.position - st.effector;
    let e_o = orientation_error(chain, st, goal);
    // An axis goal leaves the roll about the pointer free: only turns
    // across the pointer count.
    let across = match goal.orientation {
        Orientation::Axis(_) => Some(st.pointer),
        Orientation::Full(_) => None,
    };
    scratch.held.clear();
    scratch
        .held
        .extend(chain.dofs[..n].iter().map(|d| !d.movable));
    scratch.step.resize(n, 0.0);
    // Each pass holds at least one more DOF, so n + 1 passes suffice.
    for _ in 0..=n {
        fill_columns(chain, st, across, scratch);
        // A = J_p·J_pᵀ + λ²I, and M = J_o·J_pᵀ.
        let mut a = DMat3::from_diagonal(DVec3::splat(position_damping_m.powi(2)));
        let mut m = DMat3::ZERO;
        for (p, o) in scratch.linear.iter().zip(&scratch.angular) {
            a += outer(*p, *p);
            m += outer(*o, *p);
        }
        let det = a.determinant();
        if !(det.is_finite() && det > 0.0) {
            return false;
        }
        let a_inv = a.inverse();
        // The position step, and what it does to the orientation.
        let y1 = a_inv * e_p;
        let mut turned = DVec3::ZERO;
        for (k, p) in scratch.linear.iter().enumerate() {
            scratch.step[k] = p.dot(y1);
            turned += scratch.angular[k] * scratch.step[k];
        }
        // The orientation columns projected into the position's null space:
        // õ_k = o_k − M·A⁻¹·p_k; B = Σ õ_k·õ_kᵀ + μ²I.
        let project = m * a_inv;
        let mut b = DMat3::from_diagonal(DVec3::splat(damping_rad.powi(2)));
        for (p, o) in scratch.linear.iter().zip(&scratch.angular) {
            let o_null = *o - project * *p;
            b += outer(o_null, o_null);
        }
        let det = b.determinant();
        if !(det.is_finite() && det > 0.0) {
            return false;
        }
        let y2 = b.inverse() * (e_o - turned);
        for k in 0..n {
            scratch.step[k] = if scratch.held[k] {
                0.0
            } else {
                let o_null = scratch.angular[k] - project * scratch.linear[k];
                scratch.step[k] + o_null.dot(y2)
            };
        }
        if !hold_pushed_out(chain, st, wrap, scratch) {
            break;
        }
    }
    shrink_to_max(&mut scratch.step)
}

/// Each free DOF's position column (`axis × (E − its joint)`) and
/// orientation column (its axis; across the pointer only, `across`, for an
/// axis goal) into the scratch; zero for a held DOF.
fn fill_columns(
    chain: &Chain,
    st: &ChainState,
    across: Option<DVec3>,
    scratch: &mut PositionFirstScratch,
) {
    scratch.linear.clear();
    scratch.angular.clear();
    for (k, held) in scratch.held.iter().enumerate() {
        if *held {
            scratch.linear.push(DVec3::ZERO);
            scratch.angular.push(DVec3::ZERO);
            continue;
        }
        let axis = st.axis[k];
        scratch
            .linear
            .push(axis.cross(st.effector - st.pos[chain.dofs[k].joint]));
        scratch.angular.push(match across {
            Some(h) => axis - h * axis.dot(h),
            None => axis,
        });
    }
}

/// Holds each DOF resting on a limit that its step pushes past (unless,
/// with `wrap`, its range is a whole turn); whether any was.
fn hold_pushed_out(
    chain: &Chain,
    st: &ChainState,
    wrap: bool,
    scratch: &mut PositionFirstScratch,
) -> bool {
    let mut pushed_out = false;
    for (k, step) in scratch.step.iter().enumerate() {
        let dof = &chain.dofs[k];
        let angle = st.angles[k];
        let passes_end = wrap && dof.limits.is_full_turn();
        if !scratch.held[k]
            && !passes_end
            && ((angle <= dof.limits.min_rad && *step < 0.0)
                || (angle >= dof.limits.max_rad && *step > 0.0))
        {
            scratch.held[k] = true;
            pushed_out = true;
        }
    }
    pushed_out
}

/// Shrinks `step` alike so that no DOF turns more than [`MAX_STEP_RAD`];
/// `false` when there is no step (all zero, or not finite).
fn shrink_to_max(step: &mut [f64]) -> bool {
    let largest = step.iter().fold(0.0f64, |m, s| m.max(s.abs()));
    if !(largest.is_finite() && largest > 0.0) {
        return false;
    }
    if largest > MAX_STEP_RAD {
        let shrink = MAX_STEP_RAD / largest;
        for s in step.iter_mut() {
            *s *= shrink;
        }
    }
    true
}

/// Adds `step` to the angles, each kept within its limits (a whole-turn
/// DOF wrapped with `wrap`), and recomputes the frames.
fn apply_step(chain: &Chain, st: &mut ChainState, wrap: bool, step: &[f64]) {
    for (k, s) in step.iter().enumerate() {
        if *s == 0.0 {
            continue;
        }
        let limits = chain.dofs[k].limits;
        let turned = st.angles[k] + s;
        st.angles[k] = if wrap {
            limits.wrap_or_clamp(turned)
        } else {
            limits.clamp(turned)
        };
    }
    st.forward(chain);
}

/// u·vᵀ.
fn outer(u: DVec3, v: DVec3) -> DMat3 {
    DMat3::from_cols(u * v.x, u * v.y, u * v.z)
}
