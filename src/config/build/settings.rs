//! A config's settings beside the skeleton and the servos, checked: the
//! IK's, the tool's, the bus's, the motion's and teleoperation's.

use super::servos::return_delay;
use crate::config::raw::{RawBus, RawIk, RawMotion};
use crate::config::span::{at, Broken, KeyPath};
use crate::config::{BusConfig, IkSettings, MotionConfig, MovableRule, Port, MAX_TOLERANCE_MM};
use crate::ik::Chain;
use crate::skeleton::{JointId, Skeleton, Tool};
use crate::units::mm_to_m;
use glam::DVec3;

pub(super) fn movable_rule(raw: &RawIk) -> Result<MovableRule, Broken> {
    Ok(raw.movable.unwrap_or(MovableRule::All))
}

pub(super) fn ik_settings(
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
pub(super) fn tool(raw: &RawIk, skeleton: &Skeleton, effector: JointId) -> Result<Tool, Broken> {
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

pub(super) fn bus(raw: &RawBus) -> Result<BusConfig, Broken> {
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

pub(super) fn motion(
    raw: &RawMotion,
    t: &crate::servo::ControlTable,
) -> Result<MotionConfig, Broken> {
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

/// `[teleop]`: an ease of at most a minute, a step bound of 0–90°, a map
/// from this arm's DOFs (each named once) to a leader's.
pub(super) fn teleop(
    raw: &crate::config::raw::RawTeleop,
    skeleton: &Skeleton,
    role: crate::config::Role,
) -> Result<crate::config::TeleopConfig, Broken> {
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
        None => crate::config::DEFAULT_MAX_LEADER_SPEED_RAD_S,
        Some(d) if d.is_finite() && d > 0.0 && d <= crate::config::MAX_LEADER_SPEED_DPS => {
            d.to_radians()
        }
        Some(d) => {
            return Err(at(
                t().key("max_leader_speed_dps"),
                format!(
                    "must be above 0 and at most {} °/s, got {d}",
                    crate::config::MAX_LEADER_SPEED_DPS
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
    Ok(crate::config::TeleopConfig {
        ease_s,
        max_leader_speed_rad_s,
        map,
        hold_current_ma: hold_current(raw, role)?,
    })
}

/// `role`: `follower` (the default) or `leader`.
pub(super) fn role(raw: Option<&str>) -> Result<crate::config::Role, Broken> {
    match raw {
        None | Some("follower") => Ok(crate::config::Role::Follower),
        Some("leader") => Ok(crate::config::Role::Leader),
        Some(other) => Err(at(
            KeyPath::default().key("role"),
            format!("must be \"follower\" or \"leader\", got {other:?}"),
        )),
    }
}

/// `[teleop] hold_current_ma`: above 0 and at most
/// [`crate::config::MAX_HOLD_CURRENT_MA`], for a leader arm only.
pub(super) fn hold_current(
    raw: &crate::config::raw::RawTeleop,
    role: crate::config::Role,
) -> Result<Option<f64>, Broken> {
    let key = || KeyPath::default().key("teleop").key("hold_current_ma");
    match raw.hold_current_ma {
        None => Ok(None),
        Some(_) if role != crate::config::Role::Leader => Err(at(
            key(),
            "only a leader arm holds itself while it leads (role = \"leader\")",
        )),
        Some(ma) if ma.is_finite() && ma > 0.0 && ma <= crate::config::MAX_HOLD_CURRENT_MA => {
            Ok(Some(ma))
        }
        Some(ma) => Err(at(
            key(),
            format!(
                "must be above 0 and at most {} mA, got {ma}",
                crate::config::MAX_HOLD_CURRENT_MA
            ),
        )),
    }
}
