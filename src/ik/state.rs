//! The mutable state of a solve: chain angles and the world frames computed
//! from them.

use super::chain::Chain;
use glam::{DQuat, DVec3};

/// Angles of the chain's DOFs (chain order) and the world quantities that
/// the CCD steps update incrementally between full forward passes.
#[derive(Debug, Clone, Default)]
pub(crate) struct ChainState {
    /// Angle of each chain DOF, radians.
    pub(crate) angles: Vec<f64>,
    /// World position of each chain joint.
    pub(crate) pos: Vec<DVec3>,
    /// World rotation of each chain joint, after its own DOFs.
    pub(crate) rot: Vec<DQuat>,
    /// World axis of each chain DOF, where its rotation factor applies.
    pub(crate) axis: Vec<DVec3>,
    /// The end effector E.
    pub(crate) effector: DVec3,
    /// The pointing axis, world.
    pub(crate) pointer: DVec3,
    /// Which way the twist steps turn the orientation vectors: +1 turns O
    /// toward the target (the paper), −1 turns −O toward it, so the arm
    /// faces away and reaches back over itself (a restart tries it: some
    /// targets are reachable only that way).
    pub(crate) facing: f64,
    /// Each DOF's angle and the sine and cosine of its half: a forward
    /// pass works them out only for the angles that changed (the search
    /// mostly turns a few DOFs at a time). An angle of NaN matches none
    /// (nothing cached).
    half_angles: Vec<(f64, (f64, f64))>,
}

impl ChainState {
    /// Sizes the buffers for `chain` and loads the angles of `pose_rad`
    /// (a whole-skeleton pose), clamped into their limits.
    pub(crate) fn load(&mut self, chain: &Chain, pose_rad: &[f64]) {
        self.angles.clear();
        self.angles
            .extend(chain.dofs.iter().map(|d| d.limits.clamp(pose_rad[d.id.0])));
        self.start(chain);
    }

    /// Sizes the buffers for `chain` and sets every angle to zero (for
    /// looking at the chain's geometry, not for solving: zero may lie
    /// outside a limit).
    pub(crate) fn load_zero(&mut self, chain: &Chain) {
        self.angles.clear();
        self.angles.resize(chain.dofs.len(), 0.0);
        self.start(chain);
    }

    /// Sizes the frames' buffers for `chain`, forgets the cached half
    /// angles (the chain may be another) and works the frames out from the
    /// angles loaded.
    fn start(&mut self, chain: &Chain) {
        self.pos.resize(chain.joints.len(), DVec3::ZERO);
        self.rot.resize(chain.joints.len(), DQuat::IDENTITY);
        self.axis.resize(chain.dofs.len(), DVec3::ZERO);
        self.facing = 1.0;
        for r in &mut self.half_angles {
            r.0 = f64::NAN;
        }
        self.forward(chain);
    }

    /// Makes this a copy of `other` (same chain), reusing the buffers.
    pub(crate) fn copy_from(&mut self, other: &ChainState) {
        self.angles.clone_from(&other.angles);
        self.pos.clone_from(&other.pos);
        self.rot.clone_from(&other.rot);
        self.axis.clone_from(&other.axis);
        self.effector = other.effector;
        self.pointer = other.pointer;
        self.facing = other.facing;
    }

    /// Full forward kinematics of the chain from its angles: recomputes every
    /// frame and axis, which also discards the rounding of incremental steps.
    pub(crate) fn forward(&mut self, chain: &Chain) {
        self.forward_from(chain, chain.joints.len().saturating_sub(1));
    }

    /// Forward kinematics from chain joint `top` down to the effector, the
    /// joints above it as they are: after a change of the DOFs of joints
    /// `0..=top` only (a sub-chain's polish), the same frames as
    /// [`ChainState::forward`], for less work.
    pub(crate) fn forward_from(&mut self, chain: &Chain, top: usize) {
        if self.half_angles.len() != chain.dofs.len() {
            self.half_angles.clear();
            self.half_angles
                .resize(chain.dofs.len(), (f64::NAN, (0.0, 1.0)));
        }
        let top = top.min(chain.joints.len().saturating_sub(1));
        // The frame above `top` as it stands; the chain's root has none.
        let (mut parent_pos, mut parent_rot) = if top + 1 < chain.joints.len() {
            (self.pos[top + 1], self.rot[top + 1])
        } else {
            (DVec3::ZERO, DQuat::IDENTITY)
        };
        for i in (0..=top).rev() {
            let joint = &chain.joints[i];
            let pos = parent_pos + parent_rot * joint.offset_m;
            let mut rot = parent_rot * joint.rest;
            for k in joint.dofs.clone() {
                let axis = chain.dofs[k].axis;
                self.axis[k] = rot * axis.unit();
                let angle = self.angles[k];
                let cached = &mut self.half_angles[k];
                // `!=`, so that a NaN (nothing cached) is worked out.
                if cached.0 != angle {
                    *cached = (angle, (0.5 * angle).sin_cos());
                }
                rot = axis.compose(rot, cached.1);
            }
            self.pos[i] = pos;
            self.rot[i] = rot;
            parent_pos = pos;
            parent_rot = rot;
        }
        self.effector = self.pos[0] + self.rot[0] * chain.tool_local;
        self.pointer = self.rot[0] * chain.pointer_local;
    }

    /// Writes the chain angles into a whole-skeleton pose.
    pub(crate) fn store(&self, chain: &Chain, pose_rad: &mut [f64]) {
        for (d, &a) in chain.dofs.iter().zip(&self.angles) {
            pose_rad[d.id.0] = a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::ik::workload::PoseSampler;
    use std::path::Path;

    fn humanoid() -> ArmConfig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/humanoid.toml");
        match ArmConfig::load(&path) {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn a_sub_chain_s_forward_is_the_whole_one_s() {
        let cfg = humanoid();
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        let mut sampler = PoseSampler::new(5);
        let (mut part, mut whole) = (ChainState::default(), ChainState::default());
        for top in 0..chain.joints.len() {
            let pose = sampler.pose(&cfg.skeleton, &chain);
            part.load(&chain, pose.angles_rad());
            whole.load(&chain, pose.angles_rad());
            // Turn the DOFs of joints 0..=top only.
            for k in 0..chain.joints[top].dofs.end {
                part.angles[k] += 0.1;
                whole.angles[k] += 0.1;
            }
            part.forward_from(&chain, top);
            whole.forward(&chain);
            assert_eq!(part.pos, whole.pos, "top {top}");
            assert_eq!(part.rot, whole.rot, "top {top}");
            assert_eq!(part.axis, whole.axis, "top {top}");
            assert_eq!(part.effector, whole.effector, "top {top}");
        }
    }

    #[test]
    fn chain_forward_matches_skeleton_forward() {
        let cfg = humanoid();
        let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
        let mut sampler = PoseSampler::new(3);
        let mut st = ChainState::default();
        for _ in 0..50 {
            let pose = sampler.pose(&cfg.skeleton, &chain);
            st.load(&chain, pose.angles_rad());
            let frames = cfg.skeleton.forward(&pose);
            let e = chain.effector_m(&frames);
            assert!(
                (st.effector - e).length() < 1e-12,
                "{} vs {}",
                st.effector,
                e
            );
            for (i, j) in chain.joint_ids().iter().enumerate() {
                assert!((st.pos[i] - frames.joint(*j).position_m).length() < 1e-12);
            }
        }
    }
}
