//! The improved CCD extended to pose goals.
//!
//! Each DOF's step turns, about its own axis, the tool point E toward the
//! goal position and the tool's axes toward the goal's, at once: the angle
//! that lowers the weighed sum of the squared distances between them,
//!
//! ```text
//! w_p·|R(θ)(E − P) − (D − P)|² + Σᵢ w_o·|R(θ)hᵢ − gᵢ|²,
//! ```
//!
//! which has a closed form (the cost is `c − A·cos θ − B·sin θ`). With the
//! orientation weight the same as the polish's, this is the polish's cost
//! with the orientation error measured as a chord rather than an arc (the
//! same for small errors), and each step is an exact coordinate descent on
//! it: a pass never makes it worse.
//! For a full pose the vectors are the tool frame's three axes; for an axis
//! goal, the pointing axis alone. The twist DOFs take the same step, which
//! makes the paper's twist toward O a twist toward the goal orientation.
//!
//! The rest is the paper's loop, as for points: `JTmpRoot` is predicted
//! (a pose needs six movable DOFs below it, an axis goal five, and the
//! target within the sub-chain's Len), joints from J0 up to it are visited
//! each pass, a joint whose DOF the limits cut short raises its at-limit
//! flag, and `JTmpRoot` moves up when every joint below it is at a limit
//! or a pass stalls.

use super::chain::Chain;
use super::pose_goal::{Orientation, PoseGoal};
use super::state::ChainState;
use super::sweep::rotate;
use glam::DVec3;
use std::f64::consts::TAU;

/// A pass that lowers the cost by less than this fraction has stalled.
const STALL_RATIO: f64 = 0.01;
/// Below this, a step's cost has no direction (everything lies on the axis).
const DEGENERATE: f64 = 1e-24;

/// What a run of pose CCD passes did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseCcdOutcome {
    /// Passes made.
    pub(crate) passes: u32,
    /// The last `JTmpRoot`, as a chain index.
    pub(crate) tmp_root: usize,
}

/// The tool vectors a step turns: what the tool has now and what the goal
/// wants, world, each scaled so that its squared distance weighs as the
/// polish weighs the orientation error.
#[derive(Debug, Clone, Copy)]
struct ToolVectors {
    have: [DVec3; 3],
    want: [DVec3; 3],
    count: usize,
}

impl ToolVectors {
    /// The cost the steps lower, m²: the squared position error plus the
    /// squared distances between the tool's vectors and the goal's.
    fn cost(&self, st: &ChainState, goal: &PoseGoal) -> f64 {
        let orientation: f64 = (0..self.count)
            .map(|m| (self.have[m] - self.want[m]).length_squared())
            .sum();
        (goal.position - st.effector).length_squared() + orientation
    }

    fn of(chain: &Chain, st: &ChainState, goal: &PoseGoal, weight_m: f64) -> ToolVectors {
        match goal.orientation {
            // |h − g|² = 2(1 − cos θ) ≈ θ²: one vector at the full weight.
            Orientation::Axis(axis) => ToolVectors {
                have: [st.pointer * weight_m, DVec3::ZERO, DVec3::ZERO],
                want: [axis * weight_m, DVec3::ZERO, DVec3::ZERO],
                count: 1,
            },
            // Over three axes Σ|hᵢ − gᵢ|² = 4(1 − cos θ) ≈ 2θ²: each at 1/√2.
            Orientation::Full(q) => {
                let tool = st.rot[0] * chain.tool_rotation;
                let w = weight_m * std::f64::consts::FRAC_1_SQRT_2;
                ToolVectors {
                    have: [
                        tool * DVec3::X * w,
                        tool * DVec3::Y * w,
                        tool * DVec3::Z * w,
                    ],
                    want: [q * DVec3::X * w, q * DVec3::Y * w, q * DVec3::Z * w],
                    count: 3,
                }
            }
        }
    }
}

/// Step 1 for a pose: the first joint up from J0 with enough movable DOFs
/// below it for the goal and the target within its sub-chain's Len.
fn predict_tmp_root(chain: &Chain, st: &ChainState, goal: &PoseGoal) -> usize {
    let needed = match goal.orientation {
        Orientation::Axis(_) => 5,
        Orientation::Full(_) => 6,
    };
    (0..=chain.top)
        .find(|&i| {
            chain.joints[i].movable
                && chain.movable_upto[i] >= needed
                && chain.len_to_effector_m[i] > (goal.position - st.pos[i]).length()
        })
        .unwrap_or(chain.top)
}

/// The in-limit turn from `angle_rad` that best raises `A·cos θ + B·sin θ`,
/// and whether a limit cut it short.
fn best_turn(limits: crate::skeleton::Limits, angle_rad: f64, a: f64, b: f64) -> (f64, bool) {
    let free = b.atan2(a);
    let lo = limits.min_rad - angle_rad;
    let hi = limits.max_rad - angle_rad;
    for turn in [free, free - TAU, free + TAU] {
        if (lo..=hi).contains(&turn) {
            return (turn, false);
        }
    }
    let value = |t: f64| a * t.cos() + b * t.sin();
    let end = if value(lo) >= value(hi) { lo } else { hi };
    (end, true)
}

/// One visit of chain joint `i`: each movable DOF, the twists first, then
/// the swings from the last factor, takes its best turn. Returns whether a
/// limit cut any DOF short.
fn visit_joint(
    chain: &Chain,
    st: &mut ChainState,
    i: usize,
    goal: &PoseGoal,
    tool: &mut ToolVectors,
) -> bool {
    let joint = &chain.joints[i];
    let p = st.pos[i];
    let to_goal = goal.position - p;
    let mut at_limit = false;
    let twists = joint
        .dofs
        .clone()
        .filter(|&k| chain.dofs[k].axis.is_twist());
    let swings = joint
        .dofs
        .clone()
        .rev()
        .filter(|&k| !chain.dofs[k].axis.is_twist());
    for k in twists.chain(swings) {
        let dof = &chain.dofs[k];
        if !dof.movable {
            continue;
        }
        let axis = st.axis[k];
        // Σ w·t·R(θ)v = const + A·cos θ + B·sin θ.
        let (mut a, mut b) = (0.0, 0.0);
        let mut add = |v: DVec3, t: DVec3| {
            a += t.dot(v) - axis.dot(t) * axis.dot(v);
            b += axis.dot(v.cross(t));
        };
        add(st.effector - p, to_goal);
        for m in 0..tool.count {
            add(tool.have[m], tool.want[m]);
        }
        if a * a + b * b < DEGENERATE {
            continue;
        }
        let (turn, clamped) = best_turn(dof.limits, st.angles[k], a, b);
        at_limit |= clamped;
        if turn == 0.0 {
            continue;
        }
        st.angles[k] = dof.limits.clamp(st.angles[k] + turn);
        let (s, c) = turn.sin_cos();
        st.effector = p + rotate(st.effector - p, axis, c, s);
        st.pointer = rotate(st.pointer, axis, c, s);
        for h in &mut tool.have[..tool.count] {
            *h = rotate(*h, axis, c, s);
        }
        for m in k + 1..joint.dofs.end {
            st.axis[m] = rotate(st.axis[m], axis, c, s);
        }
    }
    at_limit
}

/// Runs up to `max_passes` passes of the pose CCD from the angles in `st`
/// (fresh on entry, fresh on return), stopping once the cost is below
/// `done_cost` (m²) or the whole chain has stalled: a pass gains under 1 %
/// (a polish takes over from there far faster), or with `creep` (the CCD
/// alone, nothing to take over) a pass gains nothing at all.
pub(crate) fn pose_ccd(
    chain: &Chain,
    st: &mut ChainState,
    goal: &PoseGoal,
    weight_m: f64,
    done_cost: f64,
    max_passes: u32,
    creep: bool,
) -> PoseCcdOutcome {
    let mut tmp = predict_tmp_root(chain, st, goal);
    let mut cost = ToolVectors::of(chain, st, goal, weight_m).cost(st, goal);
    let mut passes = 0;
    while passes < max_passes && cost > done_cost {
        passes += 1;
        let before = cost;
        let mut tool = ToolVectors::of(chain, st, goal, weight_m);
        let mut all_at_limit = true;
        for i in 0..=tmp {
            if chain.joints[i].movable {
                all_at_limit &= visit_joint(chain, st, i, goal, &mut tool);
            }
        }
        st.forward(chain);
        cost = ToolVectors::of(chain, st, goal, weight_m).cost(st, goal);
        let stalled = cost > before * (1.0 - STALL_RATIO);
        let stuck = if creep { cost >= before } else { stalled };
        if stalled || all_at_limit {
            match chain.next_movable_above(tmp) {
                Some(up) => tmp = up,
                None if stuck => break,
                None => {}
            }
        }
    }
    PoseCcdOutcome {
        passes,
        tmp_root: tmp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::ik::pose_goal::orientation_weight_m;
    use crate::ik::workload::PoseSampler;
    use crate::skeleton::Limits;
    use std::path::Path;

    #[test]
    fn a_pass_never_raises_the_cost() {
        for name in ["wx250s.toml", "arm.toml", "open_manipulator_x.toml"] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("config")
                .join(name);
            let cfg = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
            let weight_m = orientation_weight_m(&chain);
            let mut sampler = PoseSampler::new(5);
            let mut st = ChainState::default();
            for i in 0..200 {
                let truth = sampler.pose(&cfg.skeleton, &chain);
                let tool = cfg.ik.effector_frame(&cfg.skeleton.forward(&truth));
                let pointer = cfg.skeleton.forward(&truth).joint(cfg.ik.effector).rotation
                    * cfg.ik.pointer_local;
                let goal = PoseGoal {
                    position: tool.position_m,
                    orientation: if i % 2 == 0 {
                        Orientation::Full(tool.rotation)
                    } else {
                        Orientation::Axis(pointer)
                    },
                };
                let start = sampler.pose(&cfg.skeleton, &chain);
                st.load(&chain, start.angles_rad());
                let mut before = ToolVectors::of(&chain, &st, &goal, weight_m).cost(&st, &goal);
                for _ in 0..10 {
                    pose_ccd(&chain, &mut st, &goal, weight_m, 0.0, 1, false);
                    let after = ToolVectors::of(&chain, &st, &goal, weight_m).cost(&st, &goal);
                    assert!(
                        after <= before * (1.0 + 1e-9) + 1e-15,
                        "{name}: {before} -> {after}"
                    );
                    before = after;
                }
                for (d, a) in chain.dofs.iter().zip(&st.angles) {
                    assert!(d.limits.contains(*a), "{name}: a limit broken");
                }
            }
        }
    }

    #[test]
    fn the_best_turn_is_the_sinusoids_peak_or_the_better_end() {
        let wide = Limits {
            min_rad: -3.0,
            max_rad: 3.0,
        };
        // A·cos θ + B·sin θ peaks at atan2(B, A).
        let (t, cut) = best_turn(wide, 0.0, 1.0, 1.0);
        assert!((t - std::f64::consts::FRAC_PI_4).abs() < 1e-12 && !cut);
        // From 2.5 the peak at +2 lies past the end; 2 − 2π is inside.
        let (t, cut) = best_turn(wide, 2.5, 2f64.cos(), 2f64.sin());
        assert!((t - (2.0 - TAU)).abs() < 1e-12 && !cut, "{t}");
        // A narrow range: the end nearer the peak.
        let narrow = Limits {
            min_rad: -0.5,
            max_rad: 0.5,
        };
        let (t, cut) = best_turn(narrow, 0.0, 0.0, 1.0);
        assert!((t - 0.5).abs() < 1e-12 && cut);
        let (t, cut) = best_turn(narrow, 0.0, -1.0, -0.1);
        assert!((t + 0.5).abs() < 1e-12 && cut, "{t}");
    }
}
