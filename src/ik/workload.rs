//! Seeded workloads for measuring and testing solvers: random in-limit
//! poses, the reachable targets they put the effector at, and smooth target
//! paths for tracking. The same seed gives the same workload everywhere.

use super::chain::Chain;
use super::seed::SplitMix64;
use crate::skeleton::{JointAngles, Skeleton};
use glam::DVec3;

/// A seeded source of random in-limit poses.
#[derive(Debug, Clone)]
pub struct PoseSampler {
    rng: SplitMix64,
}

impl PoseSampler {
    /// A sampler with a fixed seed.
    pub fn new(seed: u64) -> Self {
        PoseSampler {
            rng: SplitMix64::new(seed),
        }
    }

    /// A number uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.rng.next_f64()
    }

    /// A rotation uniform over all rotations (Shoemake's method), as a unit
    /// quaternion: a random orientation goal.
    pub fn rotation(&mut self) -> glam::DQuat {
        let (u1, u2, u3) = (self.unit(), self.unit(), self.unit());
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        glam::DQuat::from_xyzw(
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
            b * (tau * u3).cos(),
        )
    }

    /// A pose with every DOF of `chain` that may move uniform within its
    /// limits, and every other DOF at home.
    pub fn pose(&mut self, skeleton: &Skeleton, chain: &Chain) -> JointAngles {
        let mut pose = skeleton.home_angles();
        for id in chain.movable_dofs() {
            let l = skeleton.dof(id).limits;
            pose.set(id, l.min_rad + self.rng.next_f64() * l.span_rad());
        }
        pose
    }

    /// `count` targets the effector reaches exactly: forward kinematics of
    /// uniformly random in-limit poses. Returns each pose with its target.
    pub fn reachable(
        &mut self,
        skeleton: &Skeleton,
        chain: &Chain,
        count: usize,
    ) -> Vec<(JointAngles, DVec3)> {
        (0..count)
            .map(|_| {
                let pose = self.pose(skeleton, chain);
                let target = chain.effector_m(&skeleton.forward(&pose));
                (pose, target)
            })
            .collect()
    }
}

/// A smooth closed path for tracking: a tilted ellipse of radii `radii_m`
/// about `centre_m`, sampled at `rate_hz` for `period_s` seconds (one lap),
/// with a slow vertical wave on top so that it is not planar.
pub fn tracking_path(
    centre_m: DVec3,
    radii_m: [f64; 2],
    period_s: f64,
    rate_hz: f64,
) -> Vec<DVec3> {
    let frames = (period_s * rate_hz).round().max(1.0) as usize;
    (0..=frames)
        .map(|i| {
            let phase = std::f64::consts::TAU * i as f64 / frames as f64;
            centre_m
                + DVec3::new(
                    0.3 * radii_m[0] * (2.0 * phase).sin(),
                    radii_m[0] * phase.cos(),
                    radii_m[1] * phase.sin(),
                )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_is_closed_and_smooth() {
        let p = tracking_path(DVec3::new(0.3, 0.0, 0.2), [0.1, 0.05], 4.0, 100.0);
        assert_eq!(p.len(), 401);
        assert!((p[0] - p[400]).length() < 1e-12);
        let largest_step = p
            .windows(2)
            .map(|w| (w[1] - w[0]).length())
            .fold(0.0, f64::max);
        // One lap of about 0.5 m in 400 steps.
        assert!(largest_step < 0.003, "{largest_step}");
        assert!(largest_step > 0.0005, "{largest_step}");
    }
}
