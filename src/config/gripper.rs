//! `[gripper]`: the gripper's servo, its open and closed positions
//! (degrees of the servo, or metres of opening through a linear map such as
//! the OpenMANIPULATOR-X's), and the current it grips with.

use super::raw::RawGripper;
use super::span::KeyPath;
use super::span::{at, Broken};
use crate::servo::gripper::GripperServo;
use crate::servo::{Direction, OperatingMode, ServoSpec};

/// Opening, metres, as a linear function of the servo's ticks as its
/// maker counts them: the centre tick plus the angle in ticks, the servo's
/// direction applied (metres = `m_per_tick` × ticks + `m_at_tick_0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpeningMap {
    /// Metres of opening per tick.
    pub m_per_tick: f64,
    /// The opening at tick 0, metres.
    pub m_at_tick_0: f64,
    /// The servo family's ticks a turn and centre tick (its table's).
    pub ticks_per_turn: f64,
    /// See `ticks_per_turn`.
    pub ticks_centre: f64,
}

impl OpeningMap {
    /// The servo angle for an opening, radians.
    pub fn angle_rad(&self, opening_m: f64) -> f64 {
        let ticks = (opening_m - self.m_at_tick_0) / self.m_per_tick;
        (ticks - self.ticks_centre) / self.ticks_per_turn * std::f64::consts::TAU
    }

    /// The opening at a servo angle, metres.
    pub fn opening_m(&self, angle_rad: f64) -> f64 {
        let ticks = angle_rad / std::f64::consts::TAU * self.ticks_per_turn + self.ticks_centre;
        self.m_per_tick * ticks + self.m_at_tick_0
    }
}

/// A checked `[gripper]`.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperConfig {
    /// The servo as the arm drives it.
    pub servo: GripperServo,
    /// The open and closed positions as the config gives them: degrees of
    /// the servo, or metres of opening with `opening`.
    pub open: f64,
    /// See `open`.
    pub closed: f64,
    /// With a map, positions are metres of opening.
    pub opening: Option<OpeningMap>,
}

impl GripperConfig {
    /// The servo angle for a position in the config's units (degrees, or
    /// metres of opening), radians.
    pub fn angle_rad(&self, position: f64) -> f64 {
        match self.opening {
            Some(map) => map.angle_rad(position),
            None => position.to_radians(),
        }
    }

    /// The position at a servo angle, in the config's units.
    pub fn position(&self, angle_rad: f64) -> f64 {
        match self.opening {
            Some(map) => map.opening_m(angle_rad),
            None => angle_rad.to_degrees(),
        }
    }

    /// The unit positions are in: `m` or `deg`.
    pub fn unit(&self) -> &'static str {
        if self.opening.is_some() {
            "m"
        } else {
            "deg"
        }
    }

    /// Whether `position` lies between closed and open (inclusive).
    pub fn contains(&self, position: f64) -> bool {
        position.is_finite()
            && (self.open.min(self.closed)..=self.open.max(self.closed)).contains(&position)
    }

    /// The position a grip goal names: `open`, `close` (or `closed`), or a
    /// number in the config's units between closed and open.
    pub fn position_for(&self, goal: &str) -> Result<f64, GripGoalError> {
        match goal {
            "open" => Ok(self.open),
            "close" | "closed" => Ok(self.closed),
            text => text
                .parse::<f64>()
                .ok()
                .filter(|p| self.contains(*p))
                .ok_or_else(|| GripGoalError::Position {
                    goal: crate::text::quoted(text),
                    from: self.closed.min(self.open),
                    to: self.closed.max(self.open),
                    unit: self.unit(),
                }),
        }
    }

    /// The current to grip with, `ma` milliamperes, in the servo's units:
    /// for a gripper in current-based position control, above 0 and at
    /// most what its model allows.
    pub fn current_units_for(&self, ma: f64) -> Result<i64, GripGoalError> {
        let model = self.servo.spec.model;
        let per_unit = model
            .current_ma_per_unit()
            .filter(|_| self.servo.current_limit_units.is_some())
            .ok_or(GripGoalError::NotCurrentBased {
                model: model.name(),
            })?;
        let max_ma = f64::from(model.max_current_units()) * per_unit;
        if !(ma.is_finite() && ma > 0.0 && ma <= max_ma) {
            return Err(GripGoalError::Current {
                ma,
                max_ma,
                model: model.name(),
            });
        }
        Ok(((ma / per_unit).round() as i64).max(1))
    }
}

/// A grip goal the gripper cannot take; nothing is sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GripGoalError {
    /// Not `open`, `close` or a position between the two.
    #[error("`{goal}` is not open, close or a position from {from} to {to} {unit}")]
    Position {
        /// The goal given (quoted for a message).
        goal: String,
        /// The lowest position.
        from: f64,
        /// The highest.
        to: f64,
        /// Their unit, `m` or `deg`.
        unit: &'static str,
    },
    /// A current asked of a gripper that is not in current-based position
    /// control.
    #[error("the gripper's {model} is not in current-based position control")]
    NotCurrentBased {
        /// The servo's model.
        model: &'static str,
    },
    /// A current not above 0, or above the model's most.
    #[error("the current must be above 0 and at most the {model}'s {max_ma:.0} mA, got {ma}")]
    Current {
        /// The current asked, mA.
        ma: f64,
        /// The model's most, mA.
        max_ma: f64,
        /// The servo's model.
        model: &'static str,
    },
}

/// The key path of `[gripper]`.
fn g() -> KeyPath {
    KeyPath::default().key("gripper")
}

/// Checks `[gripper]` and builds it. `taken` are the arm's servo ids.
pub(crate) fn gripper(
    raw: &RawGripper,
    taken: &[u8],
    family: crate::servo::Protocol,
) -> Result<GripperConfig, Broken> {
    let spec = servo_spec(raw, taken, family)?;
    let opening = opening_map(raw, &spec)?;
    let (open_key, closed_key) = if opening.is_some() {
        ("open_m", "closed_m")
    } else {
        ("open_deg", "closed_deg")
    };
    let pick = |key: &str, deg: Option<f64>, m: Option<f64>| -> Result<f64, Broken> {
        let (given, other) = if opening.is_some() {
            (m, deg)
        } else {
            (deg, m)
        };
        if other.is_some() {
            return Err(at(
                g().key(key),
                "degrees go without `opening`, metres with it: give open_deg/closed_deg, or opening with open_m/closed_m",
            ));
        }
        given
            .filter(|v| v.is_finite())
            .ok_or_else(|| at(g().key(key), "must be given, a finite number"))
    };
    let open = pick(open_key, raw.open_deg, raw.open_m)?;
    let closed = pick(closed_key, raw.closed_deg, raw.closed_m)?;
    let current_limit_units = current_limit(raw, spec.mode)?;
    let mut config = GripperConfig {
        servo: GripperServo {
            name: raw.name.clone().unwrap_or_else(|| "gripper".to_string()),
            spec,
            open_ticks: 0,
            closed_ticks: 0,
            current_limit_units,
        },
        open,
        closed,
        opening,
    };
    let ticks = |p: f64| config.servo.spec.ticks_for(config.angle_rad(p));
    let (open_ticks, closed_ticks) = (ticks(open), ticks(closed));
    let (lo, hi) = config.servo.spec.position_range_ticks();
    for (key, t) in [(open_key, open_ticks), (closed_key, closed_ticks)] {
        if !(lo..=hi).contains(&t) {
            return Err(at(
                g().key(key),
                format!("maps to {t} ticks, outside the position range {lo}..={hi}"),
            ));
        }
    }
    if open_ticks == closed_ticks {
        return Err(at(
            g().key(closed_key),
            "must differ from the open position by a tick at least",
        ));
    }
    config.servo.open_ticks = open_ticks;
    config.servo.closed_ticks = closed_ticks;
    Ok(config)
}

/// The gripper's servo: an id of the family's the arm does not use, a
/// model of the family, a mode it has (current-based where it senses
/// current), a zero offset within a turn.
fn servo_spec(
    raw: &RawGripper,
    taken: &[u8],
    family: crate::servo::Protocol,
) -> Result<ServoSpec, Broken> {
    let s = &raw.servo;
    let max_id = family.max_id();
    let id = u8::try_from(s.id)
        .ok()
        .filter(|&id| id <= max_id)
        .ok_or_else(|| {
            at(
                g().key("servo").key("id"),
                format!("servo id must be in 0..={max_id}, got {}", s.id),
            )
        })?;
    if taken.contains(&id) {
        return Err(at(
            g().key("servo").key("id"),
            format!("servo id {id} is already used by the arm"),
        ));
    }
    if s.model.table().protocol != family {
        return Err(at(
            g().key("servo").key("model"),
            super::family_rule(s.model, family),
        ));
    }
    // Pressing with a current limit needs current-based position control.
    let senses_current = s.model.has_mode(OperatingMode::CurrentPosition);
    let mode = match s.mode {
        Some(m) => m,
        None if senses_current => OperatingMode::CurrentPosition,
        None => OperatingMode::Position,
    };
    if mode == OperatingMode::CurrentPosition && !senses_current {
        return Err(at(
            g().key("servo").key("mode"),
            format!(
                "the {} {}, so it has no current-based position control; use mode = \"position\"",
                s.model,
                if s.model.current_ma_per_unit().is_none() {
                    "senses no current"
                } else {
                    "presses with no current goal"
                }
            ),
        ));
    }
    let turn = s.model.table().ticks_max();
    let zero = i32::try_from(s.zero_offset_ticks.unwrap_or(0))
        .ok()
        .filter(|z| (-turn..=turn).contains(&i64::from(*z)))
        .ok_or_else(|| {
            at(
                g().key("servo").key("zero_offset_ticks"),
                format!("must be in -{turn}..={turn}"),
            )
        })?;
    Ok(ServoSpec {
        id,
        model: s.model,
        direction: s.direction.unwrap_or(Direction::Normal),
        zero_offset_ticks: zero,
        return_delay_us: 0,
        mode,
        homing_offset_ticks: 0,
        shadow: None,
    })
}

/// `[gripper.opening]`, the finger opening's map, checked.
fn opening_map(raw: &RawGripper, spec: &ServoSpec) -> Result<Option<OpeningMap>, Broken> {
    match &raw.opening {
        Some(o) if o.m_per_tick.is_finite() && o.m_per_tick != 0.0 && o.m_at_tick_0.is_finite() => {
            Ok(Some(OpeningMap {
                m_per_tick: o.m_per_tick,
                m_at_tick_0: o.m_at_tick_0,
                ticks_per_turn: spec.table().ticks_per_turn,
                ticks_centre: spec.table().ticks_centre as f64,
            }))
        }
        Some(_) => Err(at(
            g().key("opening"),
            "m_per_tick must be finite and not 0, m_at_tick_0 finite",
        )),
        None => Ok(None),
    }
}

/// The current a current-based gripper presses with, in the model's
/// units: required in that mode, refused in any other.
fn current_limit(raw: &RawGripper, mode: OperatingMode) -> Result<Option<i64>, Broken> {
    let model = raw.servo.model;
    match (mode, raw.current_limit_ma) {
        (OperatingMode::CurrentPosition, Some(ma)) => {
            let per_unit = model.current_ma_per_unit().unwrap_or(1.0);
            let max_ma = f64::from(model.max_current_units()) * per_unit;
            if !(ma.is_finite() && ma > 0.0 && ma <= max_ma) {
                return Err(at(
                    g().key("current_limit_ma"),
                    format!("must be above 0 and at most the {model}'s {max_ma:.0} mA, got {ma}"),
                ));
            }
            Ok(Some(((ma / per_unit).round() as i64).max(1)))
        }
        (OperatingMode::CurrentPosition, None) => Err(at(
            g().key("current_limit_ma"),
            "current-based position control grips with a current: give it in mA",
        )),
        (_, Some(_)) => Err(at(
            g().key("current_limit_ma"),
            "only current-based position control (mode = \"current-position\") grips with a current",
        )),
        (_, None) => Ok(None),
    }
}
