//! Raw TOML structs → checked domain types.

use super::raw::{RawBus, RawConfig, RawDof, RawIk, RawJoint, RawMotion};
use super::span::{at, Broken, KeyPath};
use super::{ArmConfig, BusConfig, IkSettings, MotionConfig, MovableRule, Port, MAX_TOLERANCE_MM};
use crate::actuators::{Actuator, Actuators};
use crate::calibration::{Calibration, CalibrationError};
use crate::ik::Chain;
use crate::servo::{ControlTable, Direction, OperatingMode, ServoSpec, Shadow};
use crate::skeleton::{DofSpec, JointId, JointSpec, Skeleton, SpecError, Tool};
use crate::units::mm_to_m;
use glam::DVec3;
use std::collections::HashMap;

fn joint_path(j: usize) -> KeyPath {
    KeyPath::default().key("joint").index(j)
}

fn dof_path(j: usize, d: usize) -> KeyPath {
    joint_path(j).key("dof").index(d)
}

/// A Return Delay Time in µs, as `t`'s family counts it: a whole number of
/// its units (2 µs on both families armctl knows) that its item holds.
fn return_delay(us: i64, t: &ControlTable, path: KeyPath) -> Result<u16, Broken> {
    let unit = i64::from(t.return_delay_us_per_unit.max(1));
    let max_us = i64::from(t.return_delay_max_units) * unit;
    u16::try_from(us)
        .ok()
        .filter(|u| i64::from(*u) <= max_us && i64::from(*u) % unit == 0)
        .ok_or_else(|| {
            at(
                path,
                format!(
                    "must be a multiple of {unit} µs in 0..={max_us} (the {} counts {unit} µs units), got {us}",
                    t.family
                ),
            )
        })
}

fn servo(
    raw: &RawDof,
    j: usize,
    d: usize,
    default_delay_us: u16,
    hold: bool,
) -> Result<Option<ServoSpec>, Broken> {
    let Some(s) = &raw.servo else {
        if raw.shadow.is_some() {
            return Err(at(
                dof_path(j, d).key("shadow"),
                "a shadow follows a servo: give the DOF its `servo` first".to_string(),
            ));
        }
        return Ok(None);
    };
    let p = || dof_path(j, d).key("servo");
    let model = s.model;
    let max_id = model.table().protocol.max_id();
    let id = u8::try_from(s.id)
        .ok()
        .filter(|&id| id <= max_id)
        .ok_or_else(|| {
            at(
                p().key("id"),
                format!(
                    "servo id must be in 0..={max_id} (the {}'s ids), got {}",
                    model.table().family,
                    s.id
                ),
            )
        })?;
    let direction = s.direction.unwrap_or(Direction::Normal);
    let zero = s.zero_offset_ticks.unwrap_or(0);
    // Up to a turn either way, in the family's ticks.
    let turn = model.table().ticks_max();
    let zero_offset_ticks = i32::try_from(zero)
        .ok()
        .filter(|z| (-turn..=turn).contains(&i64::from(*z)))
        .ok_or_else(|| {
            at(
                p().key("zero_offset_ticks"),
                format!("must be in -{turn}..={turn}, got {zero}"),
            )
        })?;
    let return_delay_us = match s.return_delay_us {
        Some(us) => return_delay(us, model.table(), p().key("return_delay_us"))?,
        None => default_delay_us,
    };
    // A leader held at a current runs in current-based position control.
    let mode = match s.mode {
        None if hold => OperatingMode::CurrentPosition,
        Some(m) if hold && m != OperatingMode::CurrentPosition => {
            let rule = "a leader held at [teleop] hold_current_ma runs in current-position mode";
            return Err(at(p().key("mode"), format!("{rule}, not {}", m.name())));
        }
        m => m.unwrap_or_default(),
    };
    let shadow_model = raw.shadow.as_ref().map(|sh| sh.model);
    if let Some(m) = std::iter::once(model)
        .chain(shadow_model)
        .find(|m| hold && !(m.has_mode(mode) && m.table().mode_value(mode).is_some()))
    {
        return Err(at(
            KeyPath::default().key("teleop").key("hold_current_ma"),
            format!(
                "the {m} of `{}` senses no current, so it cannot hold at one: a leader of them is held limp (drop hold_current_ma)",
                raw.name
            ),
        ));
    }
    if !model.has_mode(mode) || model.table().mode_value(mode).is_none() {
        return Err(at(
            p().key("mode"),
            format!(
                "the {} has no {} mode{}",
                model,
                mode.name(),
                if model.current_ma_per_unit().is_none() {
                    " (it senses no current)"
                } else {
                    ""
                }
            ),
        ));
    }
    let shadow = match &raw.shadow {
        None => None,
        Some(sh) => {
            let p = || dof_path(j, d).key("shadow");
            let shadow_id = u8::try_from(sh.id)
                .ok()
                .filter(|&i| i <= max_id && i != id)
                .ok_or_else(|| {
                    at(
                        p().key("id"),
                        format!(
                            "a shadow's id must be in 0..={max_id} and not its primary's ({id}), got {}",
                            sh.id
                        ),
                    )
                })?;
            Some(Shadow {
                id: shadow_id,
                model: sh.model,
                reversed: sh.direction == Some(Direction::Reversed),
            })
        }
    };
    Ok(Some(ServoSpec {
        id,
        model,
        direction,
        zero_offset_ticks,
        return_delay_us,
        mode,
        homing_offset_ticks: 0,
        shadow,
    }))
}

/// A servo as the config places it: joint and DOF index in the file, the
/// One family a bus: every servo (and shadow) speaks `[bus] family`'s
/// protocol, or the config is refused at the servo's `model`.
fn check_family(servos: &[PlacedServo], family: crate::servo::Protocol) -> Result<(), Broken> {
    for p in servos {
        let models = std::iter::once(("servo", p.spec.model))
            .chain(p.spec.shadow.map(|sh| ("shadow", sh.model)));
        for (key, model) in models {
            let speaks = model.table().protocol;
            if speaks != family {
                return Err(at(
                    dof_path(p.j, p.d).key(key).key("model"),
                    super::family_rule(model, family),
                ));
            }
        }
    }
    Ok(())
}

/// DOF's name, and the servo.
struct PlacedServo {
    j: usize,
    d: usize,
    dof: String,
    spec: ServoSpec,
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

fn movable_rule(raw: &RawIk) -> Result<MovableRule, Broken> {
    Ok(raw.movable.unwrap_or(MovableRule::All))
}

fn ik_settings(
    raw: &RawIk,
    skeleton: &Skeleton,
    movable: MovableRule,
) -> Result<IkSettings, Broken> {
    let ik = || KeyPath::default().key("ik");
    let effector = skeleton.find_joint(&raw.effector).ok_or_else(|| {
        let names: Vec<&str> = skeleton
            .leaves()
            .iter()
            .map(|&j| skeleton.joint(j).name.as_str())
            .collect();
        at(
            ik().key("effector"),
            format!(
                "no joint is named \"{}\" (the chain ends are: {})",
                raw.effector,
                names.join(", ")
            ),
        )
    })?;
    let tool = tool(raw, skeleton, effector)?;
    let pointer = raw.pointer.unwrap_or([0.0, 1.0, 0.0]);
    let pointer_raw = DVec3::from_array(pointer);
    // Scaled first, so huge (finite) numbers still make a direction.
    let pointer_local = pointer_raw
        .is_finite()
        .then(|| (pointer_raw / pointer_raw.abs().max_element()).try_normalize())
        .flatten()
        .ok_or_else(|| {
            at(
                ik().key("pointer"),
                format!("must be three finite numbers, not all zero, got {pointer:?}"),
            )
        })?;
    let tolerance_mm = raw.tolerance_mm.unwrap_or(0.1);
    if !(tolerance_mm.is_finite() && tolerance_mm > 0.0 && tolerance_mm <= MAX_TOLERANCE_MM) {
        return Err(at(
            ik().key("tolerance_mm"),
            format!("must be above 0 and at most {MAX_TOLERANCE_MM} mm, got {tolerance_mm}"),
        ));
    }
    let passes = raw
        .max_passes
        .unwrap_or(i64::from(crate::ik::DEFAULT_MAX_PASSES));
    let max_passes = u32::try_from(passes)
        .ok()
        .filter(|p| (1..=100_000).contains(p))
        .ok_or_else(|| {
            at(
                ik().key("max_passes"),
                format!("must be in 1..=100000, got {passes}"),
            )
        })?;
    let settings = IkSettings {
        effector,
        tool,
        pointer_local,
        tolerance_m: mm_to_m(tolerance_mm),
        max_passes,
        movable,
    };
    Chain::new(skeleton, effector, &settings.tool, settings.pointer_local)
        .map_err(|e| at(ik().key("movable"), e.to_string()))?;
    Ok(settings)
}

/// `tool_m` and `tool_rpy_deg`: the effector frame in the effector joint's
/// frame; by default the tip of its bone, turned as the joint.
fn tool(raw: &RawIk, skeleton: &Skeleton, effector: JointId) -> Result<Tool, Broken> {
    let ik = || KeyPath::default().key("ik");
    let mut tool = Tool::tip_of(skeleton, effector);
    if let Some(p) = raw.tool_m {
        tool.point_m = Some(DVec3::from_array(p))
            .filter(|v| v.is_finite() && v.abs().max_element() <= crate::skeleton::MAX_LENGTH_M)
            .ok_or_else(|| {
                at(
                    ik().key("tool_m"),
                    format!(
                        "must be three distances within ±{} m, got {p:?}",
                        crate::skeleton::MAX_LENGTH_M
                    ),
                )
            })?;
    }
    if let Some(rpy) = raw.tool_rpy_deg {
        if !rpy.iter().all(|a| a.is_finite()) {
            return Err(at(
                ik().key("tool_rpy_deg"),
                format!("must be three finite angles (roll, pitch, yaw, degrees), got {rpy:?}"),
            ));
        }
        let [roll, pitch, yaw] = rpy.map(crate::units::deg_to_rad);
        tool.rotation = crate::units::rpy_rotation(roll, pitch, yaw);
    }
    Ok(tool)
}

fn bus(raw: &RawBus) -> Result<BusConfig, Broken> {
    let port = match raw.port.as_deref() {
        None | Some("sim") => Port::Simulated,
        Some("") => {
            return Err(at(
                KeyPath::default().key("bus").key("port"),
                "must be \"sim\" or a serial device path, got \"\"",
            ))
        }
        Some(path) => Port::Device(path.to_string()),
    };
    let family = match raw.family.as_deref() {
        None => crate::servo::Protocol::Dynamixel,
        Some(name) => crate::servo::Protocol::from_name(name).ok_or_else(|| {
            at(
                KeyPath::default().key("bus").key("family"),
                format!("must be \"dynamixel\" or \"feetech\", got {name:?}"),
            )
        })?,
    };
    let baud = raw.baud.unwrap_or(1_000_000);
    let rates = family.bauds();
    let baud = u32::try_from(baud)
        .ok()
        .filter(|b| rates.contains(b))
        .ok_or_else(|| {
            let mut list: Vec<u32> = rates.to_vec();
            list.sort_unstable();
            let list: Vec<String> = list.iter().map(u32::to_string).collect();
            at(
                KeyPath::default().key("bus").key("baud"),
                format!(
                    "must be one of the {family} servos' rates ({}), got {baud}",
                    list.join(", ")
                ),
            )
        })?;
    let retries = raw.retries.unwrap_or(2);
    let retries = u32::try_from(retries)
        .ok()
        .filter(|r| *r <= 10)
        .ok_or_else(|| {
            at(
                KeyPath::default().key("bus").key("retries"),
                format!("must be in 0..=10, got {retries}"),
            )
        })?;
    let return_delay_us = return_delay(
        raw.return_delay_us.unwrap_or(0),
        family.table(),
        KeyPath::default().key("bus").key("return_delay_us"),
    )?;
    Ok(BusConfig {
        port,
        family,
        baud,
        retries,
        return_delay_us,
        low_latency: raw.low_latency.unwrap_or(false),
    })
}

fn motion(raw: &RawMotion, t: &crate::servo::ControlTable) -> Result<MotionConfig, Broken> {
    let check = |key: &str, v: f64, max: f64| -> Result<f64, Broken> {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(at(
                KeyPath::default().key("motion").key(key),
                format!("must be finite, > 0 and at most {max}, got {v}"),
            ))
        }
    };
    let max_velocity_dps = check(
        "max_velocity_dps",
        raw.max_velocity_dps.unwrap_or(90.0),
        2000.0,
    )?;
    let max_acceleration_dps2 = check(
        "max_acceleration_dps2",
        raw.max_acceleration_dps2.unwrap_or(360.0),
        100_000.0,
    )?;
    // The stop's deceleration must be one the servos can give: from one
    // Profile Acceleration unit to the largest they take.
    let unit = t.dps2_per_acceleration_unit();
    let hardest = f64::from(t.profile_acceleration_max_units) * unit;
    let stop_deceleration_dps2 = match raw.stop_deceleration_dps2 {
        // From the velocity the servos are given (whole units) to rest in
        // the default time.
        None => {
            let velocity = MotionConfig {
                max_velocity_dps,
                max_acceleration_dps2,
                stop_deceleration_dps2: hardest,
            };
            f64::from(velocity.profile_velocity_units(t)) * t.dps_per_velocity_unit()
                / MotionConfig::DEFAULT_STOP_S
        }
        Some(v) if v.is_finite() && v >= unit && v <= hardest => v,
        Some(v) => {
            return Err(at(
                KeyPath::default()
                    .key("motion")
                    .key("stop_deceleration_dps2"),
                format!(
                    "must be a deceleration the servos can give: finite, from {unit} \
                     (one Profile Acceleration unit) to {hardest:.0} °/s², got {v}"
                ),
            ))
        }
    };
    Ok(MotionConfig {
        max_velocity_dps,
        max_acceleration_dps2,
        stop_deceleration_dps2,
    })
}

/// The DOF spec a placed servo drives.
fn dof_of<'a>(specs: &'a mut [JointSpec], p: &PlacedServo) -> Option<&'a mut DofSpec> {
    specs.get_mut(p.j).and_then(|j| j.dofs.get_mut(p.d))
}

/// Applies a calibration: each calibrated servo's zero offset and
/// direction, and its measured range intersected with its DOF's limits (the
/// home angle is brought inside the narrowed range).
fn apply_calibration(
    specs: &mut [JointSpec],
    servos: &mut [PlacedServo],
    cal: &Calibration,
) -> Result<(), CalibrationError> {
    let listed: Vec<(String, u8, String)> = servos
        .iter()
        .map(|p| (p.dof.clone(), p.spec.id, p.spec.model.name().to_string()))
        .collect();
    cal.check_servos(&listed)?;
    for p in servos.iter_mut() {
        let Some(e) = cal.entry(&p.dof) else { continue };
        p.spec.zero_offset_ticks = e.zero_offset_ticks;
        p.spec.direction = e.direction;
        p.spec.homing_offset_ticks = e.homing_offset_ticks;

        let (Some((lo, hi)), Some(dof)) = (e.range_ticks, dof_of(specs, p)) else {
            continue;
        };
        let a = p.spec.angle_of(lo).to_degrees();
        let b = p.spec.angle_of(hi).to_degrees();
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        dof.min_deg = dof.min_deg.max(a);
        dof.max_deg = dof.max_deg.min(b);
        if dof.min_deg <= dof.max_deg {
            dof.home_deg = dof.home_deg.clamp(dof.min_deg, dof.max_deg);
        }
    }
    Ok(())
}

/// The servo rules, once calibration is applied: each id once, and every
/// limit of a DOF within the servo's position range.
fn check_servos(specs: &[JointSpec], servos: &[PlacedServo]) -> Result<(), Broken> {
    let mut ids: HashMap<u8, String> = HashMap::new();
    // The primaries first, so a shadow that takes a servo's id is the one
    // named.
    for p in servos {
        if let Some(other) = ids.insert(p.spec.id, format!("DOF `{}`", p.dof)) {
            return Err(at(
                dof_path(p.j, p.d).key("servo").key("id"),
                format!("servo id {} is already used by {other}", p.spec.id),
            ));
        }
    }
    for p in servos {
        if let Some(sh) = p.spec.shadow {
            if let Some(other) = ids.insert(sh.id, format!("{}'s shadow", p.dof)) {
                return Err(at(
                    dof_path(p.j, p.d).key("shadow").key("id"),
                    format!("servo id {} is already used by {other}", sh.id),
                ));
            }
        }
    }
    for p in servos {
        let Some(dof) = specs.get(p.j).and_then(|j| j.dofs.get(p.d)) else {
            continue;
        };
        let (min, max) = p.spec.position_range_ticks();
        for (end, deg) in [("min_deg", dof.min_deg), ("max_deg", dof.max_deg)] {
            let t = p.spec.ticks_for(deg.to_radians());
            if !(min..=max).contains(&t) {
                return Err(at(
                    dof_path(p.j, p.d).key(end),
                    format!(
                        "maps to {t} ticks on servo {}, outside the position range {min}..={max} \
                         of mode {} (check the limit, the servo's direction and zero_offset_ticks)",
                        p.spec.id,
                        p.spec.mode.name()
                    ),
                ));
            }
        }
    }
    Ok(())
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
    let actuators = Actuators::new(
        servos
            .into_iter()
            .filter_map(|p| {
                skeleton
                    .find_dof(&p.dof)
                    .map(|dof| Actuator { dof, servo: p.spec })
            })
            .collect(),
    );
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
    let ros_base_frame = match raw.ros.base_frame.as_deref() {
        None => "base_link".to_string(),
        Some(f) if !f.is_empty() && !f.chars().any(char::is_whitespace) => f.to_string(),
        Some(f) => {
            return Err(at(
                KeyPath::default().key("ros").key("base_frame"),
                format!("must be a frame name without spaces, got {f:?}"),
            )
            .into())
        }
    };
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

/// `[teleop]`: an ease of at most a minute, a step bound of 0–90°, a map
/// from this arm's DOFs (each named once) to a leader's.
fn teleop(
    raw: &super::raw::RawTeleop,
    skeleton: &Skeleton,
    role: super::Role,
) -> Result<super::TeleopConfig, Broken> {
    let t = || KeyPath::default().key("teleop");
    let ease_s = match raw.ease_s {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 && s <= 60.0 => Some(s),
        Some(s) => {
            return Err(at(
                t().key("ease_s"),
                format!("must be above 0 and at most 60 s, got {s}"),
            ))
        }
    };
    if let Some(d) = raw.max_step_deg {
        return Err(at(
            t().key("max_step_deg"),
            format!(
                "is now `max_leader_speed_dps`, a speed that means the same at every --rate: {d}° a step at 100 Hz is `max_leader_speed_dps = {}`",
                d * 100.0
            ),
        ));
    }
    let max_leader_speed_rad_s = match raw.max_leader_speed_dps {
        None => super::DEFAULT_MAX_LEADER_SPEED_RAD_S,
        Some(d) if d.is_finite() && d > 0.0 && d <= super::MAX_LEADER_SPEED_DPS => d.to_radians(),
        Some(d) => {
            return Err(at(
                t().key("max_leader_speed_dps"),
                format!(
                    "must be above 0 and at most {} °/s, got {d}",
                    super::MAX_LEADER_SPEED_DPS
                ),
            ))
        }
    };
    let mut map = Vec::new();
    for (follower, leader) in &raw.map {
        if skeleton.find_dof(follower).is_none() {
            let names: Vec<&str> = skeleton.dofs().iter().map(|d| d.name.as_str()).collect();
            return Err(at(
                t().key("map").key(follower),
                format!(
                    "this arm has no DOF named `{follower}` (its DOFs: {})",
                    names.join(", ")
                ),
            ));
        }
        if leader.trim().is_empty() {
            return Err(at(
                t().key("map").key(follower),
                "must name the leader's DOF",
            ));
        }
        map.push((follower.clone(), leader.clone()));
    }
    Ok(super::TeleopConfig {
        ease_s,
        max_leader_speed_rad_s,
        map,
        hold_current_ma: hold_current(raw, role)?,
    })
}

/// `role`: `follower` (the default) or `leader`.
fn role(raw: Option<&str>) -> Result<super::Role, Broken> {
    match raw {
        None | Some("follower") => Ok(super::Role::Follower),
        Some("leader") => Ok(super::Role::Leader),
        Some(other) => Err(at(
            KeyPath::default().key("role"),
            format!("must be \"follower\" or \"leader\", got {other:?}"),
        )),
    }
}

/// `[teleop] hold_current_ma`: above 0 and at most
/// [`super::MAX_HOLD_CURRENT_MA`], for a leader arm only.
fn hold_current(raw: &super::raw::RawTeleop, role: super::Role) -> Result<Option<f64>, Broken> {
    let key = || KeyPath::default().key("teleop").key("hold_current_ma");
    match raw.hold_current_ma {
        None => Ok(None),
        Some(_) if role != super::Role::Leader => Err(at(
            key(),
            "only a leader arm holds itself while it leads (role = \"leader\")",
        )),
        Some(ma) if ma.is_finite() && ma > 0.0 && ma <= super::MAX_HOLD_CURRENT_MA => Ok(Some(ma)),
        Some(ma) => Err(at(
            key(),
            format!(
                "must be above 0 and at most {} mA, got {ma}",
                super::MAX_HOLD_CURRENT_MA
            ),
        )),
    }
}

/// `[workspace] max_target_m` and `max_aim_m`, each at least the arm's
/// reach (every point the arm can reach is a target) and finite. The reach
/// is the IK chain's from its highest movable joint; a config whose chain
/// cannot be built (refused when it is used) gets no bound here.
fn target_bound(
    raw: &super::raw::RawWorkspace,
    skeleton: &Skeleton,
    ik: &super::IkSettings,
) -> Result<crate::target_bound::TargetBound, Broken> {
    use crate::target_bound::{TargetBound, DEFAULT_MAX_AIM_M, DEFAULT_TARGET_REACHES};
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
