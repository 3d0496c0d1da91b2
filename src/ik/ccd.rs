//! The baseline: plain CCD with clamping (Lander; Welman), the paper's §2.3.

use super::chain::Chain;
use super::goal::Goal;
use super::pose::PoseSlot;
use super::state::ChainState;
use super::sweep::{sweep_joint, Twist};
use super::{check_inputs, finish, tame_target, IkError, Job, Options, Solution, Solver};
use crate::skeleton::JointAngles;

/// Plain CCD: each pass visits every joint from J0 up to the chain's root,
/// swinging only (no twist), each DOF clamped to its limits; passes repeat
/// until the goal is met or the budget is spent.
///
/// The baseline has no orientation step of its own: a pose goal
/// ([`Goal::Pose`]) is solved by the improved CCD extended to orientation,
/// as [`super::ImprovedCcd`] solves it.
#[derive(Debug, Clone, Default)]
pub struct Ccd {
    point: PlainCcd,
    pose: PoseSlot,
}

/// The plain CCD on point goals, with its buffers.
#[derive(Debug, Clone, Default)]
struct PlainCcd {
    state: ChainState,
}

impl Ccd {
    /// A new solver.
    pub fn new() -> Self {
        Self::default()
    }
}

super::point_and_pose_solver!(Ccd, "ccd");

impl PlainCcd {
    /// A point (reach or aim) goal.
    fn solve_point(&mut self, job: &Job<'_>) -> Result<Solution, IkError> {
        let (chain, goal, start, options) = (job.chain, job.goal, job.start, job.options);
        check_inputs(chain, &goal, start, options)?;
        let st = &mut self.state;
        st.load(chain, start.angles_rad());
        let inner = tame_target(chain, st, &goal);
        let tol = options.tolerance_m;
        let mut passes = 0;
        let mut error_m = inner.error_m(st.effector, st.pointer);
        while error_m > tol && passes < options.max_passes {
            passes += 1;
            for i in 0..=chain.top {
                if chain.joints[i].movable {
                    sweep_joint(chain, st, i, &inner, Twist::Off);
                }
            }
            st.forward(chain);
            let next = inner.error_m(st.effector, st.pointer);
            // A pass that changed nothing will change nothing again.
            let settled = (error_m - next).abs() <= 1e-12 * error_m.max(1e-12);
            error_m = next;
            if settled {
                break;
            }
        }
        Ok(finish(
            chain, st, start, &goal, tol, passes, 0, 0, chain.top,
        ))
    }
}
