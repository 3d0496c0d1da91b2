//! The checks every target passes before it is filed: finite numbers, a
//! unit orientation, movable DOFs by name within their limits, the
//! gripper by its joint name inside its range. Where a target came from
//! (its frame, its stamp, its encoding) is the front end's to check.

use super::gripper_joint::GripperJoint;
use super::{Rejection, Target};
use crate::config::ArmConfig;
use crate::skeleton::DofId;
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;

/// The checks, from the config.
#[derive(Debug, Clone)]
pub struct TargetChecks {
    /// Each movable DOF by name: its id and limits, radians.
    dofs: BTreeMap<String, (DofId, f64, f64)>,
    gripper: Option<GripperJoint>,
}

impl TargetChecks {
    /// The checks of `config`'s arm.
    pub fn new(config: &ArmConfig) -> TargetChecks {
        let dofs = config
            .skeleton
            .dofs()
            .iter()
            .enumerate()
            .filter(|(_, d)| d.movable)
            .map(|(i, d)| {
                (
                    d.name.clone(),
                    (DofId(i), d.limits.min_rad, d.limits.max_rad),
                )
            })
            .collect();
        TargetChecks {
            dofs,
            gripper: GripperJoint::of(config),
        }
    }

    /// The limits of the movable DOF `id`, radians, low first.
    pub fn limits_rad(&self, id: DofId) -> Option<(f64, f64)> {
        self.dofs
            .values()
            .find(|d| d.0 == id)
            .map(|&(_, lo, hi)| (lo, hi))
    }

    /// A point to reach, base frame, metres.
    pub fn point(&self, p: DVec3) -> Result<Target, Rejection> {
        finite(&p.to_array(), "point")?;
        Ok(Target::Point(p))
    }

    /// A pose to reach: a position and an orientation as a quaternion
    /// `[x, y, z, w]` of any length but zero (it is normalised).
    pub fn pose(&self, p: DVec3, xyzw: [f64; 4]) -> Result<Target, Rejection> {
        finite(&p.to_array(), "pose.position")?;
        finite(&xyzw, "pose.orientation")?;
        let q = DQuat::from_array(xyzw);
        let len = q.length();
        if !(len.is_finite() && len > 1e-9) {
            return Err(Rejection::new(
                "bad_orientation",
                "pose.orientation is a zero quaternion",
            ));
        }
        Ok(Target::Pose(p, q / len))
    }

    /// Joint angles by name (radians; the gripper by its joint name, in
    /// its joint's unit).
    pub fn joints(&self, names: &[String], positions: &[f64]) -> Result<Target, Rejection> {
        if names.len() != positions.len() {
            return Err(Rejection::new(
                "bad_joint_command",
                format!("{} names but {} positions", names.len(), positions.len()),
            ));
        }
        finite(positions, "position")?;
        let mut angles = Vec::with_capacity(names.len());
        let mut gripper_ticks = None;
        for (name, &angle) in names.iter().zip(positions) {
            if let Some(g) = self.gripper.as_ref().filter(|g| g.name() == name) {
                gripper_ticks = Some(gripper_goal(g, angle)?);
                continue;
            }
            let Some(&(id, lo, hi)) = self.dofs.get(name) else {
                return Err(Rejection::new(
                    "unknown_joint",
                    format!("no movable DOF named `{name}`"),
                ));
            };
            if !(lo..=hi).contains(&angle) {
                return Err(Rejection::new(
                    "outside_limits",
                    format!(
                        "{name}: {:.2}° is outside its limits [{:.2}, {:.2}]°",
                        angle.to_degrees(),
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
            angles.push((id, angle));
        }
        Ok(Target::Joints {
            angles,
            gripper_ticks,
        })
    }
}

/// The gripper's Goal Position for a commanded `position` in its joint's
/// unit, refused outside its range.
fn gripper_goal(g: &GripperJoint, position: f64) -> Result<i64, Rejection> {
    let (lo, hi) = g.range();
    if !(lo..=hi).contains(&position) {
        return Err(Rejection::new(
            "outside_limits",
            format!(
                "{}: {position} {unit} is outside its range [{lo}, {hi}] {unit}",
                g.name(),
                unit = g.unit()
            ),
        ));
    }
    Ok(g.goal_ticks(position))
}

fn finite(values: &[f64], what: &str) -> Result<(), Rejection> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Rejection::new(
            "not_finite",
            format!("{what} has a NaN or infinite value"),
        ))
    }
}
