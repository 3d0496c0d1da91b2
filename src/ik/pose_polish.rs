//! The damped least-squares polish of a pose goal: every movable DOF of the
//! chain, position and orientation together (an extension beyond the
//! paper, which finishes what the CCD passes leave).

use super::chain::Chain;
use super::pose_goal::{orientation_error, orientation_weight_m, PoseGoal};
use super::state::ChainState;
use glam::DVec3;

/// Iterations of the 6-D polish per attempt.
const POLISH_ITERATIONS: u32 = 60;
/// Every this many iterations the polish checks its progress.
const STALL_WINDOW: u32 = 8;
/// A window that keeps more than this fraction of the cost has stalled.
const STALL_KEEP: f64 = 0.8;
/// The damping after a step that lowered the cost, and after one that did
/// not (times the damping before).
const DAMPING_DOWN: f64 = 0.5;
const DAMPING_UP: f64 = 2.0;
/// Largest single-DOF change of one polish step, radians.
const MAX_STEP_RAD: f64 = 0.35;

/// Buffers the 6-D polish keeps between calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct PosePolishScratch {
    backup: ChainState,
    columns: Vec<[f64; 6]>,
}

/// Damped least squares over every movable DOF of the chain, on the
/// position and the orientation together. Returns the iterations used.
///
/// With `wrap`, a DOF whose range holds a whole turn (a wrist roll of
/// ±180°) that steps past one end comes in at the other, the same rotation:
/// a search needs that, or it sticks at ±180°. Without it (tracking from
/// the present pose) such a DOF stops at the end, as every other does: the
/// servo would otherwise turn almost a whole turn between two close goals.
pub(crate) fn polish_pose(
    chain: &Chain,
    st: &mut ChainState,
    goal: &PoseGoal,
    tol_m: f64,
    tol_rad: f64,
    wrap: bool,
    scratch: &mut PosePolishScratch,
) -> u32 {
    let scale_m = orientation_weight_m(chain);
    let mut damping = 1e-2;
    // The position and orientation errors of a fresh state, and their cost:
    // the squared position error plus the squared orientation error (an
    // arc, radians) times the orientation weight squared.
    let errors = |st: &ChainState| {
        (
            goal.position - st.effector,
            orientation_error(chain, st, goal),
        )
    };
    let cost_of =
        |(e_p, e_r): (DVec3, DVec3)| e_p.length_squared() + (e_r * scale_m).length_squared();
    let (mut e_p, mut e_r) = errors(st);
    let mut current = cost_of((e_p, e_r));
    let mut checkpoint = current;
    let mut iterations = 0;
    while iterations < POLISH_ITERATIONS {
        // Far from the goal and hardly moving: a local minimum (most often
        // a joint held on a limit); a restart does better than more steps.
        if iterations > 0 && iterations % STALL_WINDOW == 0 {
            if current > STALL_KEEP * checkpoint {
                break;
            }
            checkpoint = current;
        }
        if e_p.length() <= tol_m && e_r.length() <= tol_rad {
            break;
        }
        iterations += 1;
        // The weighted 6-vector of the error, and J·Jᵀ + λ²I (6 × 6).
        let e = [
            e_p.x,
            e_p.y,
            e_p.z,
            e_r.x * scale_m,
            e_r.y * scale_m,
            e_r.z * scale_m,
        ];
        let mut a = weighted_normal(chain, st, &e, scale_m, wrap, &mut scratch.columns);
        let lambda2 = damping * damping * scale_m * scale_m;
        for (i, row) in a.iter_mut().enumerate() {
            row[i] += lambda2;
        }
        let Some(y) = solve6(a, e) else { break };
        scratch.backup.copy_from(st);
        step_by(chain, st, &scratch.columns, &y);
        st.forward(chain);
        let trial_errors = errors(st);
        let trial = cost_of(trial_errors);
        if trial < current {
            current = trial;
            (e_p, e_r) = trial_errors;
            damping = (damping * DAMPING_DOWN).max(1e-6);
        } else {
            st.copy_from(&scratch.backup);
            damping *= DAMPING_UP;
            if damping > 10.0 {
                break;
            }
        }
    }
    iterations
}

/// `J·Jᵀ` (6 × 6) of the weighted Jacobian, its columns (one a DOF) kept
/// in `columns`: zero for a DOF that cannot move, or that rests on a limit
/// and the error `e` pushes past it.
fn weighted_normal(
    chain: &Chain,
    st: &ChainState,
    e: &[f64; 6],
    scale_m: f64,
    wrap: bool,
    columns: &mut Vec<[f64; 6]>,
) -> [[f64; 6]; 6] {
    let n = chain.joints[chain.top].dofs.end;
    let mut a = [[0.0f64; 6]; 6];
    columns.clear();
    for k in 0..n {
        let dof = &chain.dofs[k];
        let mut c = [0.0; 6];
        if dof.movable {
            let axis = st.axis[k];
            let lin = axis.cross(st.effector - st.pos[dof.joint]);
            let ang = axis * scale_m;
            c = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
            let g: f64 = c.iter().zip(e).map(|(x, y)| x * y).sum();
            let angle = st.angles[k];
            let pinned = !(wrap && dof.limits.is_full_turn())
                && ((angle <= dof.limits.min_rad && g < 0.0)
                    || (angle >= dof.limits.max_rad && g > 0.0));
            if pinned {
                c = [0.0; 6];
            }
        }
        for (i, row) in a.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell += c[i] * c[j];
            }
        }
        columns.push(c);
    }
    a
}

/// Turns each DOF by its step `columns[k] · y`, all shrunk alike so that
/// none exceeds [`MAX_STEP_RAD`], wrapped or clamped to its limits.
fn step_by(chain: &Chain, st: &mut ChainState, columns: &[[f64; 6]], y: &[f64; 6]) {
    let step_of = |c: &[f64; 6]| -> f64 { c.iter().zip(y).map(|(x, y)| x * y).sum() };
    let largest = columns.iter().fold(0.0f64, |m, c| m.max(step_of(c).abs()));
    let shrink = if largest > MAX_STEP_RAD {
        MAX_STEP_RAD / largest
    } else {
        1.0
    };
    for (k, c) in columns.iter().enumerate() {
        let step = step_of(c);
        if step != 0.0 {
            st.angles[k] = chain.dofs[k]
                .limits
                .wrap_or_clamp(st.angles[k] + step * shrink);
        }
    }
}

/// Solves `a · x = b` for a symmetric positive definite 6 × 6 `a`
/// (Cholesky); `None` when it is not. Written with indices, as the algebra
/// is.
#[allow(clippy::needless_range_loop)]
fn solve6(a: [[f64; 6]; 6], b: [f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(sum.is_finite() && sum > 0.0) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; 6];
    for i in (0..6).rev() {
        let mut sum = y[i];
        for k in i + 1..6 {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve6_inverts_a_positive_definite_matrix() {
        let mut a = [[0.0; 6]; 6];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = if i == j {
                    4.0 + i as f64
                } else {
                    0.5 / (1.0 + (i + j) as f64)
                };
            }
        }
        let x = [1.0, -2.0, 0.5, 3.0, -1.0, 0.25];
        let b: Vec<f64> = (0..6)
            .map(|i| (0..6).map(|j| a[i][j] * x[j]).sum())
            .collect();
        let got = solve6(a, [b[0], b[1], b[2], b[3], b[4], b[5]]).unwrap_or([f64::NAN; 6]);
        for (g, w) in got.iter().zip(&x) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        assert!(solve6([[0.0; 6]; 6], [1.0; 6]).is_none());
    }
}
