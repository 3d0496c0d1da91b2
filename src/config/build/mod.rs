//! Raw TOML structs → checked domain types.

mod servos;
mod settings;

use super::raw::{RawConfig, RawJoint};
use super::span::{at, Broken, KeyPath};
use super::{ArmConfig, MovableRule};
use crate::actuators::{Actuator, Actuators};
use crate::calibration::{Calibration, CalibrationError};
use crate::ik::Chain;
use crate::skeleton::{DofSpec, JointSpec, Skeleton, SpecError};
use glam::DVec3;
use servos::{apply_calibration, check_family, check_servos, servo, PlacedServo};
use settings::{bus, hold_current, ik_settings, motion, movable_rule, role, teleop};

pub(super) fn joint_path(j: usize) -> KeyPath {
    KeyPath::default().key("joint").index(j)
}

pub(super) fn dof_path(j: usize, d: usize) -> KeyPath {
    joint_path(j).key("dof").index(d)
}

fn joint_spec(
    raw: &RawJoint,
    j: usize,
    rule: MovableRule,
    default_delay_us: u16,
    hold: bool,
    servos: &mut Vec<PlacedServo>,
) -> Result<JointSpec, Broken> {
    let kind = raw.kind;
    let mut dofs = Vec::with_capacity(raw.dof.len());
    for (d, rd) in raw.dof.iter().enumerate() {
        let axis = rd.axis;
        let servo = servo(rd, j, d, default_delay_us, hold)?;
        let movable = match rule {
            MovableRule::All => true,
            MovableRule::ServoDriven => servo.is_some(),
        };
        if let Some(spec) = servo {
            servos.push(PlacedServo {
                j,
                d,
                dof: rd.name.clone(),
                spec,
            });
        }
        dofs.push(DofSpec {
            name: rd.name.clone(),
            axis,
            min_deg: rd.min_deg,
            max_deg: rd.max_deg,
            home_deg: rd.home_deg.unwrap_or(0.0),
            movable,
        });
    }
    Ok(JointSpec {
        name: raw.name.clone(),
        parent_bone: raw.parent.clone(),
        offset_m: raw.offset_m,
        direction: raw.direction.unwrap_or([0.0, 1.0, 0.0]),
        z_axis: raw.z_axis,
        kind,
        orientation: raw.orientation.unwrap_or([0.0, 0.0, 1.0]),
        bone_name: raw.bone.name.clone(),
        bone_length_m: raw.bone.length_m,
        dofs,
    })
}

fn spec_error_path(e: &SpecError) -> KeyPath {
    let base = match e.at.dof {
        Some(d) => dof_path(e.at.joint, d),
        None => joint_path(e.at.joint),
    };
    if e.at.field == "joint" {
        return KeyPath::default().key("joint");
    }
    base.key(e.at.field)
}

/// Where a config's calibration file is.
fn calibration_path(raw: &RawConfig, path: &std::path::Path) -> std::path::PathBuf {
    match &raw.calibration.file {
        Some(f) => path.parent().unwrap_or(std::path::Path::new(".")).join(f),
        None => crate::calibration::default_path(path),
    }
}

/// Why building failed: a rule of the config file, or of its calibration.
pub(crate) enum BuildError {
    Config(Broken),
    Calibration(CalibrationError),
}

impl From<Broken> for BuildError {
    fn from(b: Broken) -> Self {
        BuildError::Config(b)
    }
}

/// Checks a parsed file and builds the arm.
pub(crate) fn build(
    raw: RawConfig,
    path: std::path::PathBuf,
    given: Option<&Calibration>,
) -> Result<ArmConfig, BuildError> {
    let movable = movable_rule(&raw.ik)?;
    let bus = bus(&raw.bus)?;
    let role = role(raw.role.as_deref())?;
    let hold = hold_current(&raw.teleop, role)?.is_some();
    let mut servos = Vec::new();
    let mut specs = raw
        .joint
        .iter()
        .enumerate()
        .map(|(j, rj)| joint_spec(rj, j, movable, bus.return_delay_us, hold, &mut servos))
        .collect::<Result<Vec<_>, _>>()?;
    let configured_zero_ticks = servos
        .iter()
        .map(|p| (p.dof.clone(), p.spec.zero_offset_ticks))
        .collect();
    let calibration_path = calibration_path(&raw, &path);
    let calibration = match given {
        Some(c) => Some(c.clone()),
        None => Calibration::load(&calibration_path).map_err(BuildError::Calibration)?,
    };
    if let Some(cal) = &calibration {
        apply_calibration(&mut specs, &mut servos, cal).map_err(BuildError::Calibration)?;
    }
    let skeleton = Skeleton::from_specs(&specs)
        .map_err(|e| BuildError::Config((spec_error_path(&e), e.rule)))?;
    check_servos(&specs, &servos)?;
    check_family(&servos, bus.family)?;
    let actuators = actuators_of(servos, &skeleton);
    let ik = ik_settings(&raw.ik, &skeleton, movable)?;
    // The servos' family gives the units the motion is written in.
    let table = actuators
        .iter()
        .next()
        .map_or(bus.family.table(), |a| a.servo.table());
    let motion = motion(&raw.motion, table)?;
    let taken: Vec<u8> = actuators
        .iter()
        .flat_map(|a| std::iter::once(a.servo.id).chain(a.servo.shadow.map(|s| s.id)))
        .collect();
    let workspace = workspace(&raw.workspace, &skeleton)?;
    let target_bound = target_bound(&raw.workspace, &skeleton, &ik)?;
    let ros_base_frame = ros_base_frame(raw.ros.base_frame.as_deref())?;
    let gripper = raw
        .gripper
        .as_ref()
        .map(|g| super::gripper::gripper(g, &taken, bus.family))
        .transpose()?;
    let teleop = teleop(&raw.teleop, &skeleton, role)?;
    Ok(ArmConfig {
        name: raw.name.unwrap_or_else(|| "arm".to_string()),
        role,
        path,
        skeleton,
        actuators,
        ik,
        bus,
        motion,
        calibration_path,
        calibration,
        configured_zero_ticks,
        gripper,
        workspace,
        target_bound,
        ros_base_frame,
        teleop,
    })
}

/// `[ros] base_frame`: a frame name without spaces (`base_link` if not
/// given).
fn ros_base_frame(given: Option<&str>) -> Result<String, Broken> {
    match given {
        None => Ok("base_link".to_string()),
        Some(f) if !f.is_empty() && !f.chars().any(char::is_whitespace) => Ok(f.to_string()),
        Some(f) => Err(at(
            KeyPath::default().key("ros").key("base_frame"),
            format!("must be a frame name without spaces, got {f:?}"),
        )),
    }
}

/// The servos placed, each on its DOF of `skeleton`.
fn actuators_of(servos: Vec<PlacedServo>, skeleton: &Skeleton) -> Actuators {
    Actuators::new(
        servos
            .into_iter()
            .filter_map(|p| {
                skeleton
                    .find_dof(&p.dof)
                    .map(|dof| Actuator { dof, servo: p.spec })
            })
            .collect(),
    )
}

/// `[workspace] max_target_m` and `max_aim_m`, each at least the arm's
/// reach (every point the arm can reach is a target) and finite. The reach
/// is the IK chain's from its highest movable joint; a config whose chain
/// cannot be built (refused when it is used) gets no bound here.
fn target_bound(
    raw: &super::raw::RawWorkspace,
    skeleton: &Skeleton,
    ik: &super::IkSettings,
) -> Result<crate::workspace::TargetBound, Broken> {
    use crate::workspace::{TargetBound, DEFAULT_MAX_AIM_M, DEFAULT_TARGET_REACHES};
    let w = || KeyPath::default().key("workspace");
    let (base_m, reach_m) = match Chain::new(skeleton, ik.effector, &ik.tool, ik.pointer_local) {
        Ok(chain) => {
            let frames = skeleton.forward(&skeleton.home_angles());
            (
                frames.joint(chain.top_joint()).point(DVec3::ZERO),
                chain.reach_m(),
            )
        }
        Err(_) => (DVec3::ZERO, f64::INFINITY),
    };
    let checked = |key: &'static str, value: Option<f64>, default: f64, least: f64| match value {
        None => Ok(default.max(least)),
        Some(v) if v.is_finite() && v >= least => Ok(v),
        Some(v) => Err(at(
            w().key(key),
            format!("must be a finite distance of at least {least:.3} m, got {v}"),
        )),
    };
    let least = if reach_m.is_finite() { reach_m } else { 0.0 };
    let max_target_m = checked(
        "max_target_m",
        raw.max_target_m,
        DEFAULT_TARGET_REACHES * reach_m,
        least,
    )?;
    let max_aim_m = checked("max_aim_m", raw.max_aim_m, DEFAULT_MAX_AIM_M, max_target_m)?;
    Ok(TargetBound {
        base_m,
        reach_m,
        max_target_m,
        max_aim_m,
    })
}

/// `[workspace]`: a floor at or below the base's first joint, boxes with
/// `min_m` below `max_m` on every axis, every number finite.
fn workspace(
    raw: &super::raw::RawWorkspace,
    skeleton: &Skeleton,
) -> Result<crate::workspace::Workspace, Broken> {
    let w = || KeyPath::default().key("workspace");
    let root_z = skeleton.joint(skeleton.root()).offset_m.z;
    let floor_z_m = match raw.floor_z_m {
        None => None,
        Some(z) if !z.is_finite() => {
            return Err(at(
                w().key("floor_z_m"),
                format!("must be a finite height, got {z}"),
            ))
        }
        Some(z) if z > root_z => {
            return Err(at(
                w().key("floor_z_m"),
                format!(
                "the floor at {z} m is above the arm's base (its first joint stands at {root_z} m)"
            ),
            ))
        }
        Some(z) => Some(z),
    };
    let mut boxes = Vec::with_capacity(raw.boxes.len());
    for (i, b) in raw.boxes.iter().enumerate() {
        let p = || w().key("box").index(i);
        let (min, max) = (DVec3::from_array(b.min_m), DVec3::from_array(b.max_m));
        if !(min.is_finite() && max.is_finite()) {
            return Err(at(
                p().key("min_m"),
                "every corner coordinate must be finite",
            ));
        }
        if !min.cmplt(max).all() {
            return Err(at(
                p().key("max_m"),
                format!(
                    "must be above min_m {:?} on every axis, got {:?}",
                    b.min_m, b.max_m
                ),
            ));
        }
        boxes.push(crate::workspace::KeepOutBox {
            name: b.name.clone().unwrap_or_else(|| format!("box[{i}]")),
            min_m: min,
            max_m: max,
        });
    }
    Ok(crate::workspace::Workspace { floor_z_m, boxes })
}
