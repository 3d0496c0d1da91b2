//! Damped least-squares polish: an extension beyond the paper.
//!
//! CCD closes most of the distance in a few passes but creeps over the last
//! millimetres, and can stall where limits bite. Near the target a few
//! Levenberg–Marquardt steps on the sub-chain's DOFs converge quadratically.
//! DOFs resting on a limit and pushed outward are left out of the step, and
//! every trial is clamped, so the polish never leaves the limits.

use super::chain::Chain;
use super::goal::Goal;
use super::state::ChainState;
use glam::{DMat3, DVec3};

/// Largest single-DOF change of one polish step, radians: keeps the
/// linearisation honest far from the target.
const MAX_STEP_RAD: f64 = 0.35;

/// The outcome of a polish.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PolishOutcome {
    pub(crate) reached: bool,
    pub(crate) iterations: u32,
}

/// Reusable buffers for [`polish`], and one saved set of angles for callers
/// that try a polish and may take it back.
#[derive(Debug, Clone, Default)]
pub(crate) struct PolishScratch {
    columns: Vec<DVec3>,
    backup: Vec<f64>,
    saved: Vec<f64>,
    candidate: Vec<f64>,
}

/// A handle to angles kept by [`PolishScratch::save`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Saved(());

impl PolishScratch {
    /// Keeps a copy of `angles`.
    pub(crate) fn save(&mut self, angles: &[f64]) -> Saved {
        self.saved.clear();
        self.saved.extend_from_slice(angles);
        Saved(())
    }

    /// Puts the kept angles back.
    pub(crate) fn restore(&self, angles: &mut [f64], _saved: Saved) {
        angles.copy_from_slice(&self.saved);
    }

    /// Keeps `angles` as the best candidate so far.
    pub(crate) fn keep_candidate(&mut self, angles: &[f64]) {
        self.candidate.clear();
        self.candidate.extend_from_slice(angles);
    }

    /// Puts the kept candidate into `angles`.
    pub(crate) fn take_candidate(&self, angles: &mut [f64]) {
        angles.copy_from_slice(&self.candidate);
    }

    /// The largest change of any angle since the kept copy, radians.
    pub(crate) fn largest_change_rad(&self, angles: &[f64], _saved: Saved) -> f64 {
        angles
            .iter()
            .zip(&self.saved)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }
}

/// Polishes the DOFs of chain joints `0..=last` toward `goal`. `st` must be
/// fresh (forward kinematics of its angles) on entry and is fresh on return.
pub(crate) fn polish(
    chain: &Chain,
    st: &mut ChainState,
    goal: &Goal,
    last: usize,
    tolerance_m: f64,
    max_iterations: u32,
    scratch: &mut PolishScratch,
) -> PolishOutcome {
    let dof_end = chain.joints[last].dofs.end;
    let scale_m = chain.len_to_effector_m[last];
    let min_damping_m = 1e-6 * scale_m;
    let max_damping_m = 10.0 * scale_m;
    let mut damping_m = 1e-2 * scale_m;
    let d = goal.target();
    let mut error_m = goal.error_m(st.effector, st.pointer);
    scratch.columns.resize(dof_end, DVec3::ZERO);
    let mut iterations = 0;
    while iterations < max_iterations {
        if error_m <= tolerance_m {
            return PolishOutcome {
                reached: true,
                iterations,
            };
        }
        iterations += 1;
        let point = goal.driven_point(st.effector, st.pointer);
        let e = d - point;
        let jjt = position_normal(chain, st, point, e, &mut scratch.columns[..dof_end]);
        let lambda2 = damping_m * damping_m;
        let a = jjt + DMat3::from_diagonal(DVec3::splat(lambda2));
        let det = a.determinant();
        if !(det.is_finite() && det > 0.0) {
            break;
        }
        let y = a.inverse() * e;
        scratch.backup.clear();
        scratch.backup.extend_from_slice(&st.angles[..dof_end]);
        step_along(chain, st, &scratch.columns[..dof_end], y);
        // Only the DOFs of joints `0..=last` turned.
        st.forward_from(chain, last);
        let trial_m = goal.error_m(st.effector, st.pointer);
        if trial_m < error_m {
            error_m = trial_m;
            damping_m = (damping_m * 0.3).max(min_damping_m);
        } else {
            st.angles[..dof_end].copy_from_slice(&scratch.backup);
            st.forward_from(chain, last);
            damping_m *= 10.0;
            if damping_m > max_damping_m {
                break;
            }
        }
    }
    PolishOutcome {
        reached: error_m <= tolerance_m,
        iterations,
    }
}

/// `J·Jᵀ` of the position Jacobian of `point` over the DOFs of `columns`,
/// each DOF's column kept there: zero for a DOF that cannot move, or that
/// rests on a limit and the error `e` pushes past it.
fn position_normal(
    chain: &Chain,
    st: &ChainState,
    point: DVec3,
    e: DVec3,
    columns: &mut [DVec3],
) -> DMat3 {
    let mut jjt = DMat3::ZERO;
    for (k, column) in columns.iter_mut().enumerate() {
        let dof = &chain.dofs[k];
        let mut c = DVec3::ZERO;
        if dof.movable {
            c = st.axis[k].cross(point - st.pos[dof.joint]);
            let g = c.dot(e);
            let a = st.angles[k];
            let pinned =
                (a <= dof.limits.min_rad && g < 0.0) || (a >= dof.limits.max_rad && g > 0.0);
            if pinned {
                c = DVec3::ZERO;
            }
        }
        *column = c;
        jjt += DMat3::from_cols(c * c.x, c * c.y, c * c.z);
    }
    jjt
}

/// Turns each DOF by `columns[k] · y`, all shrunk alike so that none
/// exceeds [`MAX_STEP_RAD`], clamped to its limits.
fn step_along(chain: &Chain, st: &mut ChainState, columns: &[DVec3], y: DVec3) {
    let largest = columns.iter().fold(0.0f64, |m, c| m.max(c.dot(y).abs()));
    let shrink = if largest > MAX_STEP_RAD {
        MAX_STEP_RAD / largest
    } else {
        1.0
    };
    for (k, c) in columns.iter().enumerate() {
        let step = c.dot(y) * shrink;
        if step != 0.0 {
            st.angles[k] = chain.dofs[k].limits.clamp(st.angles[k] + step);
        }
    }
}
