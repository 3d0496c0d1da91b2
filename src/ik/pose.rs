//! Pose goals: the tool point at a position and the tool turned a given way,
//! fully (a quaternion: 6 constraints) or only its pointing axis (5: what a
//! 5-DOF arm can do, "come down from above").
//!
//! Solved in two steps. The position, first, by the improved CCD (the
//! paper's algorithm and its extensions); then a damped least-squares
//! polish over every movable DOF of the chain on position and orientation
//! together, the orientation error weighed by the chain's reach (a radian
//! counts as far as the tool moves when the whole chain turns by one), so
//! the two are comparable. If that does not meet both tolerances, restarts
//! from seeded random in-limit poses try again; the best answer is the one
//! with the position met (or closest) and the orientation closest there.

use super::chain::Chain;
use super::improved::ImprovedCcd;
use super::seed::SplitMix64;
use super::state::ChainState;
use super::{Goal, IkError, Options, Solution, Solver};
use crate::skeleton::Pose;
use glam::{DQuat, DVec3};

/// The orientation part of a pose goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// The tool's pointing axis (the config's `pointer`) along this unit
    /// vector, base frame; the roll about it free.
    Axis(DVec3),
    /// The tool frame turned as this unit quaternion, base frame.
    Full(DQuat),
}

/// A position and an orientation for the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGoal {
    /// Where the tool point E should be, metres, base frame.
    pub position: DVec3,
    /// How the tool should be turned.
    pub orientation: Orientation,
}

/// What a pose solve found.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSolution {
    /// The pose, the position error and the counters; `reached` means both
    /// the position and the orientation are within their tolerances.
    pub solution: Solution,
    /// The angle between the tool's orientation and the goal's, radians
    /// (for an axis goal: between the pointing axis and the goal axis).
    pub orientation_error_rad: f64,
}

/// Restarts after the first attempt misses.
const MAX_RESTARTS: u32 = 40;
/// Iterations of the 6-D polish per attempt.
const POLISH_ITERATIONS: u32 = 60;
/// Largest single-DOF change of one polish step, radians.
const MAX_STEP_RAD: f64 = 0.35;
/// Seed of the restart generator (fixed: solves are deterministic).
const RESTART_SEED: u64 = 0x5E5E_2026_1214_0006;

/// Solves pose goals; keeps its buffers between solves.
#[derive(Debug, Clone, Default)]
pub struct PoseSolver {
    position: ImprovedCcd,
    state: ChainState,
    best: Vec<f64>,
    scratch: Polish6Scratch,
}

/// Buffers the 6-D polish keeps between calls.
#[derive(Debug, Clone, Default)]
struct Polish6Scratch {
    backup: Vec<f64>,
    columns: Vec<[f64; 6]>,
}

impl PoseSolver {
    /// A new solver.
    pub fn new() -> PoseSolver {
        PoseSolver::default()
    }

    /// Solves `goal` from `start`: the position within
    /// `options.tolerance_m` and the orientation within `tolerance_rad`,
    /// or as close as the arm allows (the position first).
    pub fn solve(
        &mut self,
        chain: &Chain,
        goal: &PoseGoal,
        start: &Pose,
        options: &Options,
        tolerance_rad: f64,
    ) -> Result<PoseSolution, IkError> {
        if !(tolerance_rad.is_finite() && tolerance_rad > 0.0) {
            return Err(IkError::BadTolerance(tolerance_rad));
        }
        let goal = normalised(goal)?;
        let reach = Goal::Reach(goal.position);
        let mut best: Option<(Score, Solution)> = None;
        let mut rng = SplitMix64::new(RESTART_SEED);
        let mut seed = start.clone();
        let mut passes = 0;
        let mut polish_iterations = 0;
        let mut restarts = 0;
        let mut tried_ccd_from_start = false;
        loop {
            // First the polish alone from the start (close goals, tracking);
            // then, and for every restart, the position by CCD first.
            // Every other restart, too, polishes its random seed directly.
            let direct = !tried_ccd_from_start || restarts % 2 == 1;
            let first = if direct {
                let mut s = self.position.solve(
                    chain,
                    reach,
                    &seed,
                    &Options {
                        max_passes: 0,
                        ..options.clone()
                    },
                )?;
                s.pose = seed.clone();
                s
            } else {
                self.position.solve(chain, reach, &seed, options)?
            };
            passes += first.passes;
            let st = &mut self.state;
            st.load(chain, first.pose.angles_rad());
            polish_iterations += polish6(
                chain,
                st,
                &goal,
                options.tolerance_m,
                tolerance_rad,
                &mut self.scratch,
            );
            let score = Score::of(chain, st, &goal, options.tolerance_m, tolerance_rad);
            if best.as_ref().is_none_or(|(b, _)| score.better_than(b)) {
                let mut sol = first;
                let mut angles = sol.pose.angles_rad().to_vec();
                st.store(chain, &mut angles);
                sol.pose = Pose::from_angles(angles);
                sol.effector_m = st.effector;
                sol.error_m = score.position_m;
                sol.at_limit = chain
                    .dofs
                    .iter()
                    .zip(&st.angles)
                    .filter(|(d, &a)| d.movable && d.limits.at_end(a, 1e-9))
                    .map(|(d, _)| d.id)
                    .collect();
                self.best.clone_from(&st.angles);
                best = Some((score, sol));
            }
            if best.as_ref().is_some_and(|(b, _)| b.met) || restarts >= MAX_RESTARTS {
                break;
            }
            if !tried_ccd_from_start {
                // The same start, the position by CCD first.
                tried_ccd_from_start = true;
                continue;
            }
            restarts += 1;
            seed = start.clone();
            for d in &chain.dofs {
                if d.movable {
                    let u = rng.next_f64();
                    seed.set(d.id, d.limits.min_rad + u * d.limits.span_rad());
                }
            }
        }
        let (score, mut solution) = best.ok_or(IkError::BadTolerance(options.tolerance_m))?;
        solution.reached = score.met;
        solution.passes = passes;
        solution.polish_iterations = polish_iterations;
        solution.restarts = restarts;
        solution.aim_error_rad = None;
        Ok(PoseSolution {
            solution,
            orientation_error_rad: score.angle_rad,
        })
    }
}

/// The goal with a unit axis or quaternion; a zero or non-finite one is refused.
fn normalised(goal: &PoseGoal) -> Result<PoseGoal, IkError> {
    if !goal.position.is_finite() {
        return Err(IkError::TargetNotFinite(goal.position.to_array()));
    }
    let orientation = match goal.orientation {
        Orientation::Axis(a) => Orientation::Axis(
            a.try_normalize()
                .filter(|a| a.is_finite())
                .ok_or(IkError::BadOrientation)?,
        ),
        Orientation::Full(q) => {
            let len = q.length();
            if !(len.is_finite() && len > 1e-12) {
                return Err(IkError::BadOrientation);
            }
            Orientation::Full(q / len)
        }
    };
    Ok(PoseGoal {
        position: goal.position,
        orientation,
    })
}

/// How good an answer is: the position error, the orientation error, and
/// whether both are within tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    position_m: f64,
    angle_rad: f64,
    met: bool,
    position_met: bool,
}

impl Score {
    fn of(chain: &Chain, st: &ChainState, goal: &PoseGoal, tol_m: f64, tol_rad: f64) -> Score {
        let position_m = (goal.position - st.effector).length();
        let angle_rad = orientation_error(chain, st, goal).length();
        Score {
            position_m,
            angle_rad,
            met: position_m <= tol_m && angle_rad <= tol_rad,
            position_met: position_m <= tol_m,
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

/// The rotation that would turn the tool onto the goal, as an axis times
/// its angle (radians), base frame.
fn orientation_error(chain: &Chain, st: &ChainState, goal: &PoseGoal) -> DVec3 {
    match goal.orientation {
        Orientation::Axis(want) => {
            let have = st.pointer;
            let axis = have.cross(want);
            let angle = have.angle_between(want);
            match axis.try_normalize() {
                Some(a) => a * angle,
                // Parallel (0) or opposite (π, about any axis square to it).
                None if angle < 1.0 => DVec3::ZERO,
                None => have.any_orthonormal_vector() * angle,
            }
        }
        Orientation::Full(want) => {
            let have = (st.rot[0] * chain.tool_rotation).normalize();
            let mut d = (want * have.inverse()).normalize();
            if d.w < 0.0 {
                d = -d;
            }
            let (axis, angle) = d.to_axis_angle();
            if angle.is_finite() {
                axis * angle
            } else {
                DVec3::ZERO
            }
        }
    }
}

/// Damped least squares over every movable DOF of the chain, on the
/// position and the orientation together. Returns the iterations used.
fn polish6(
    chain: &Chain,
    st: &mut ChainState,
    goal: &PoseGoal,
    tol_m: f64,
    tol_rad: f64,
    scratch: &mut Polish6Scratch,
) -> u32 {
    let scale_m = chain.reach_m().max(1e-3);
    let n = chain.joints[chain.top].dofs.end;
    let mut damping = 1e-2;
    let cost = |st: &ChainState| {
        let ep = goal.position - st.effector;
        let er = orientation_error(chain, st, goal) * scale_m;
        ep.length_squared() + er.length_squared()
    };
    let mut current = cost(st);
    let mut iterations = 0;
    while iterations < POLISH_ITERATIONS {
        let e_p = goal.position - st.effector;
        let e_r = orientation_error(chain, st, goal);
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
        let mut a = [[0.0f64; 6]; 6];
        // Each DOF's column of the weighted Jacobian, once: zero for a DOF
        // that cannot move or rests on a limit and is pushed past it.
        scratch.columns.clear();
        for k in 0..n {
            let dof = &chain.dofs[k];
            let mut c = [0.0; 6];
            if dof.movable {
                let axis = st.axis[k];
                let lin = axis.cross(st.effector - st.pos[dof.joint]);
                let ang = axis * scale_m;
                c = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
                let g: f64 = c.iter().zip(&e).map(|(x, y)| x * y).sum();
                let angle = st.angles[k];
                let pinned = (angle <= dof.limits.min_rad && g < 0.0)
                    || (angle >= dof.limits.max_rad && g > 0.0);
                if pinned {
                    c = [0.0; 6];
                }
            }
            for (i, row) in a.iter_mut().enumerate() {
                for (j, cell) in row.iter_mut().enumerate() {
                    *cell += c[i] * c[j];
                }
            }
            scratch.columns.push(c);
        }
        let lambda2 = damping * damping * scale_m * scale_m;
        for (i, row) in a.iter_mut().enumerate() {
            row[i] += lambda2;
        }
        let Some(y) = solve6(a, e) else { break };
        let step_of = |c: &[f64; 6]| -> f64 { c.iter().zip(&y).map(|(x, y)| x * y).sum() };
        let largest = scratch
            .columns
            .iter()
            .fold(0.0f64, |m, c| m.max(step_of(c).abs()));
        let shrink = if largest > MAX_STEP_RAD {
            MAX_STEP_RAD / largest
        } else {
            1.0
        };
        scratch.backup.clear();
        scratch.backup.extend_from_slice(&st.angles[..n]);
        for (k, c) in scratch.columns.iter().enumerate() {
            let step = step_of(c);
            if step != 0.0 {
                st.angles[k] = chain.dofs[k].limits.clamp(st.angles[k] + step * shrink);
            }
        }
        st.forward(chain);
        let trial = cost(st);
        if trial < current {
            current = trial;
            damping = (damping * 0.3).max(1e-6);
        } else {
            st.angles[..n].copy_from_slice(&scratch.backup);
            st.forward(chain);
            damping *= 10.0;
            if damping > 10.0 {
                break;
            }
        }
    }
    iterations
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
