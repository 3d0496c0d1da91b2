//! A config's servos, checked: each `[[servo]]` placed on its DOF with its
//! model, limits, direction, shadow and Return Delay Time in the family's
//! unit; every DOF driven at most once, on one family; the calibration's
//! offsets and limits applied.

use super::dof_path;
use crate::calibration::{Calibration, CalibrationError};
use crate::config::raw::RawDof;
use crate::config::span::{at, Broken, KeyPath};
use crate::servo::{ControlTable, Direction, OperatingMode, ServoSpec, Shadow};
use crate::skeleton::{DofSpec, JointSpec};
use std::collections::HashMap;

/// DOF's name, and the servo.
pub(super) struct PlacedServo {
    pub(super) j: usize,
    pub(super) d: usize,
    pub(super) dof: String,
    pub(super) spec: ServoSpec,
}

/// A Return Delay Time in µs, as `t`'s family counts it: a whole number of
/// its units (2 µs on both families armctl knows) that its item holds.
pub(super) fn return_delay(us: i64, t: &ControlTable, path: KeyPath) -> Result<u16, Broken> {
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

pub(super) fn servo(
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
    let mode = mode_of(raw, s.mode, model, hold, j, d)?;
    let shadow = shadow_of(raw, j, d, id, max_id)?;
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

/// The operating mode of DOF `d` of joint `j` (`asked`, else the default):
/// a leader held at a current (`hold`) runs in current-based position
/// control, which its servos (and shadow) must have; the mode must be one
/// the model has.
fn mode_of(
    raw: &RawDof,
    asked: Option<OperatingMode>,
    model: crate::servo::ServoModel,
    hold: bool,
    j: usize,
    d: usize,
) -> Result<OperatingMode, Broken> {
    let p = || dof_path(j, d).key("servo");
    // A leader held at a current runs in current-based position control.
    let mode = match asked {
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
    Ok(mode)
}

/// DOF `d` of joint `j`'s shadow, if it has one: its id one of the
/// family's (`max_id`) and not its primary's (`id`).
fn shadow_of(
    raw: &RawDof,
    j: usize,
    d: usize,
    id: u8,
    max_id: u8,
) -> Result<Option<Shadow>, Broken> {
    Ok(match &raw.shadow {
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
    })
}

/// A servo as the config places it: joint and DOF index in the file, the
/// One family a bus: every servo (and shadow) speaks `[bus] family`'s
/// protocol, or the config is refused at the servo's `model`.
pub(super) fn check_family(
    servos: &[PlacedServo],
    family: crate::servo::Protocol,
) -> Result<(), Broken> {
    for p in servos {
        let models = std::iter::once(("servo", p.spec.model))
            .chain(p.spec.shadow.map(|sh| ("shadow", sh.model)));
        for (key, model) in models {
            let speaks = model.table().protocol;
            if speaks != family {
                return Err(at(
                    dof_path(p.j, p.d).key(key).key("model"),
                    crate::config::family_rule(model, family),
                ));
            }
        }
    }
    Ok(())
}

/// The DOF spec a placed servo drives.
pub(super) fn dof_of<'a>(specs: &'a mut [JointSpec], p: &PlacedServo) -> Option<&'a mut DofSpec> {
    specs.get_mut(p.j).and_then(|j| j.dofs.get_mut(p.d))
}

/// Applies a calibration: each calibrated servo's zero offset and
/// direction, and its measured range intersected with its DOF's limits (the
/// home angle is brought inside the narrowed range).
pub(super) fn apply_calibration(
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
pub(super) fn check_servos(specs: &[JointSpec], servos: &[PlacedServo]) -> Result<(), Broken> {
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
