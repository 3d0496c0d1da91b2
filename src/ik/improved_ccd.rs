//! [`ImprovedCcd`]: the paper's improved CCD behind the [`Solver`]
//! interface, for every goal kind: points by the algorithm itself
//! (`improved`), poses by its extension to orientation (`pose`).

use super::chain::Chain;
use super::goal::Goal;
use super::improved::PointCcd;
use super::pose::PoseSlot;
use super::{IkError, Options, Solution, Solver};
use crate::skeleton::JointAngles;

/// The paper's improved CCD (§2.4), with optional extensions.
///
/// 1. **Predict `JTmpRoot`.** Walking up from J0, the first joint J whose
///    Len (summed lengths from J to E) exceeds |D − J| becomes the temporary
///    root, so a near target moves only the distal joints. A point in space
///    has three coordinates, so a joint whose sub-chain has fewer than three
///    movable DOFs is passed over (two for an aim goal, a direction).
/// 2. **Per joint, J0 up to `JTmpRoot`:** the twist DOF turns the joint's
///    orientation O toward the target within the twist range, then the swing
///    DOFs turn V1 = E − J toward V2 = D − J within their ranges; a DOF cut
///    short by a limit raises the joint's at-limit flag.
/// 3. **Escalate.** When every joint from `JTmpRoot` down to J0 is at a
///    limit, `JTmpRoot` moves up to its parent. A sub-chain that stops making
///    progress (a pass gains under 1 %) is treated the same way: the paper's
///    loop would otherwise repeat forever on a target the sub-chain cannot
///    reach without touching a limit.
/// 4. An unreachable target ends with the chain leaning toward it: every
///    step turns E toward D, so the chain straightens along the line to D.
///
/// Extensions (on by default, [`Options::extensions`](super::Options::extensions)): when a sub-chain is
/// close, stalled or at its limits, a damped least-squares polish over the
/// same sub-chain's DOFs finishes the last millimetres (a warm start that is
/// already close goes to the polish first, so tracking moves the joints
/// least); and if the whole
/// chain still fails on a target within its reach, up to forty restarts
/// from seeds perturbed toward random in-limit poses (fully random from the
/// sixth on; a fixed-seed generator, so results stay deterministic). Every
/// other restart turns the twists toward −O: an arm on a yawing base can
/// reach some targets only facing away, leaning back over itself, which
/// the twist toward O never tries. The best attempt is returned.
///
/// A pose goal ([`Goal::Pose`]) is solved by the same CCD extended to
/// orientation, its polish and restarts (the module `pose`).
#[derive(Debug, Clone, Default)]
pub struct ImprovedCcd {
    point: PointCcd,
    pose: PoseSlot,
}

impl ImprovedCcd {
    /// A new solver.
    pub fn new() -> Self {
        Self::default()
    }
}

super::point_and_pose_solver!(ImprovedCcd, "improved");
