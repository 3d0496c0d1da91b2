//! The calibration steps as data in, entries out: the zero (each servo's
//! Present Position and Homing Offset at the home pose), the range (each
//! servo's travel moved by hand, a range across the seam moved with the
//! Homing Offset), and the checks that go with them. Reading the servos
//! and asking the person are the front end's (`armctl calibrate`, the
//! panel, Python); what the readings make is here, once.

use super::offsets::{seam_shift, zero_for, zero_offset_for};
use super::range::RangeTracker;
use super::{Calibration, Entry};
use crate::servo::limits::servo_limits;
use crate::servo::{Arm, ArmError, ArmServo, ServoBus};
use crate::skeleton::Skeleton;
use crate::text::degrees as fmt_deg;
use crate::units::rad_to_deg;

/// How far from what the config expects a zero offset may be before a
/// front end asks whether the arm really is in its home pose, degrees.
pub const ZERO_SURPRISE_DEG: f64 = 45.0;

/// A measuring step's result before it is written: the calibration, and
/// what it says, a row a servo.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The calibration, the step's entries set.
    pub calibration: Calibration,
    /// The table's columns.
    pub columns: Vec<&'static str>,
    /// A row a servo.
    pub rows: Vec<Vec<String>>,
    /// What else it does (a seam moved).
    pub notes: Vec<String>,
}

/// The calibration's entry for `s`, or one from the config's servo as it
/// stands.
pub fn entry_for(cal: &Calibration, s: &ArmServo) -> Entry {
    cal.entry(&s.dof_name).cloned().unwrap_or(Entry {
        dof: s.dof_name.clone(),
        id: s.spec.id,
        model: s.spec.model.name().to_string(),
        zero_offset_ticks: s.spec.zero_offset_ticks,
        homing_offset_ticks: s.spec.homing_offset_ticks,
        direction: s.spec.direction,
        range_ticks: None,
    })
}

/// Every servo gets an entry, so the file describes the whole set of servos.
pub fn complete(cal: &mut Calibration, servos: &[ArmServo]) {
    for s in servos {
        if cal.entry(&s.dof_name).is_none() {
            let e = entry_for(cal, s);
            cal.set(e);
        }
    }
}

/// `calibrate zero`'s entries from each servo's Present Position `ticks`
/// and Homing Offset, the arm in its home pose: the zero is in Present
/// Position's ticks, which count the Homing Offset the servo runs with,
/// recorded with it or (where the family calibrates its own zero) made
/// the Homing Offset, written at the next connect.
pub fn zero_entries(
    skeleton: &Skeleton,
    base: Calibration,
    servos: &[ArmServo],
    ticks: &[i64],
    homing: &[i64],
) -> Measured {
    let mut cal = base;
    let mut rows = Vec::new();
    for ((s, &now), &h) in servos.iter().zip(ticks).zip(homing) {
        let mut e = entry_for(&cal, s);
        let home = skeleton.dof(s.dof).home_rad;
        let (homing, zero) = zero_for(
            s.spec.table(),
            now,
            h,
            home,
            e.direction,
            s.spec.zero_offset_ticks,
        );
        e.homing_offset_ticks = i32::try_from(homing).unwrap_or(0);
        e.zero_offset_ticks = zero;
        rows.push(vec![
            s.dof_name.clone(),
            s.spec.id.to_string(),
            now.to_string(),
            e.zero_offset_ticks.to_string(),
            e.homing_offset_ticks.to_string(),
        ]);
        cal.set(e);
    }
    Measured {
        calibration: cal,
        columns: vec!["DOF", "servo", "ticks", "zero offset", "Homing Offset"],
        rows,
        notes: Vec::new(),
    }
}

/// The DOFs whose zero offset from `ticks` (read at the home pose) lies more
/// than `threshold_deg` from the one the config has, with how far.
pub fn far_from_home(
    skeleton: &Skeleton,
    servos: &[ArmServo],
    ticks: &[i64],
    threshold_deg: f64,
) -> Vec<(String, f64)> {
    servos
        .iter()
        .zip(ticks)
        .filter_map(|(s, &now)| {
            let home = skeleton.dof(s.dof).home_rad;
            let table = s.spec.table();
            let found = zero_offset_for(table, now, home, s.spec.direction);
            let off_deg =
                f64::from(found - s.spec.zero_offset_ticks).abs() * 360.0 / table.ticks_per_turn;
            (off_deg > threshold_deg).then(|| (s.dof_name.clone(), off_deg))
        })
        .collect()
}

/// `calibrate range`'s entries from each servo's range moved (`trackers`)
/// and Homing Offset: a range across the 0/4095 seam moves the seam with
/// the Homing Offset; each range intersected with the joint's limits. A
/// range that cannot be stored is the error, said with what to do.
pub fn range_entries(
    skeleton: &Skeleton,
    base: Calibration,
    servos: &[ArmServo],
    trackers: &[RangeTracker],
    homing: &[i64],
    homing_max: i64,
) -> Result<Measured, String> {
    let mut cal = base;
    let mut rows = Vec::new();
    let mut moved_seam = Vec::new();
    for ((s, t), &h) in servos.iter().zip(trackers).zip(homing) {
        let (mut lo, mut hi) = t.range();
        let mut e = entry_for(&cal, s);
        e.homing_offset_ticks = i32::try_from(h).unwrap_or(0);
        if t.crosses_boundary() {
            // Position control cannot cross the seam: move the seam instead,
            // with the Homing Offset, and every tick value with it.
            let table = s.spec.table();
            let last = table.ticks_max();
            let Some(shift) = seam_shift(table, lo, hi, e.homing_offset_ticks, homing_max) else {
                return Err(format!(
                    "{} (servo {}): its range {lo}..{hi} crosses the 0/{last} tick boundary, and no Homing Offset within ±{homing_max} moves it inside one turn; \
                     turn the horn so the joint's range lies nearer the middle of the turn, run `armctl calibrate zero` again, then this",
                    s.dof_name, s.spec.id
                ));
            };
            let shifted = |v: i64| i32::try_from(v + shift).unwrap_or(0);
            e.homing_offset_ticks =
                i32::try_from(table.homing_offset_shifted(i64::from(e.homing_offset_ticks), shift))
                    .unwrap_or(0);
            e.zero_offset_ticks =
                shifted(i64::from(e.zero_offset_ticks)).clamp(-(last as i32), last as i32);
            lo += shift;
            hi += shift;
            moved_seam.push(format!(
                "{}: Homing Offset {} moves the 0/{last} seam out of its travel (written at the next connect)",
                s.dof_name, e.homing_offset_ticks
            ));
        }
        if hi - lo < 10 {
            rows.push(vec![
                s.dof_name.clone(),
                format!("{lo}..{hi}"),
                "not moved: kept".into(),
                String::new(),
            ]);
            cal.set(e);
            continue;
        }
        // Intersected with the config's joint limits (in this servo's ticks).
        let mut spec = s.spec.clone();
        spec.zero_offset_ticks = e.zero_offset_ticks;
        spec.direction = e.direction;
        let joint = skeleton.dof(s.dof).limits;
        let (jl, jh) = servo_limits(&spec, joint);
        let (a, b) = (lo.max(jl), hi.min(jh));
        if a > b {
            return Err(format!("{}: the range moved ({lo}..{hi}) lies outside the joint limits ({jl}..{jh} ticks); run `armctl calibrate zero` first", s.dof_name));
        }
        e.range_ticks = Some((a, b));
        let (da, db) = (rad_to_deg(spec.angle_of(a)), rad_to_deg(spec.angle_of(b)));
        rows.push(vec![
            s.dof_name.clone(),
            format!("{lo}..{hi}"),
            format!("{a}..{b}"),
            format!("{}..{}", fmt_deg(da.min(db)), fmt_deg(da.max(db))),
        ]);
        cal.set(e);
    }
    Ok(Measured {
        calibration: cal,
        columns: vec!["DOF", "moved (ticks)", "stored (ticks)", "stored°"],
        rows,
        notes: moved_seam,
    })
}

/// Why a step that reads the arm did not measure it.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// The servos could not be read.
    #[error(transparent)]
    Arm(#[from] ArmError),
    /// What was read cannot be stored (said with what to do).
    #[error("{0}")]
    Unstorable(String),
}

/// What the calibration steps read of an arm, and nothing else: raw
/// positions and offsets, never a write. An [`Arm`] reads them itself; a
/// `motion::Mover` holding a limp arm reads them through its own path (a
/// servo that fails the read stops the arm), so a front end that keeps a
/// mover (the panel) never reaches past it.
pub trait StepReads {
    /// The servos, in arm order.
    fn servos(&self) -> &[ArmServo];
    /// Every servo's Present Position, raw ticks, in arm order.
    fn present_ticks(&mut self) -> Result<Vec<i64>, ArmError>;
    /// Every servo's Homing Offset, raw ticks, in arm order.
    fn homing_offsets(&mut self) -> Result<Vec<i64>, ArmError>;
    /// The largest Homing Offset the servos' family takes, ticks.
    fn homing_offset_max_ticks(&self) -> i64;
}

impl<B: ServoBus> StepReads for Arm<B> {
    fn servos(&self) -> &[ArmServo] {
        Arm::servos(self)
    }
    fn present_ticks(&mut self) -> Result<Vec<i64>, ArmError> {
        Arm::present_ticks(self)
    }
    fn homing_offsets(&mut self) -> Result<Vec<i64>, ArmError> {
        Arm::homing_offsets(self)
    }
    fn homing_offset_max_ticks(&self) -> i64 {
        Arm::homing_offset_max_ticks(self)
    }
}

/// The zero step on `arm` (limp, in its home pose): every servo's Present
/// Position and Homing Offset read, and [`zero_entries`] of them on `base`.
pub fn read_zero(
    skeleton: &Skeleton,
    base: Calibration,
    arm: &mut impl StepReads,
) -> Result<Measured, StepError> {
    let ticks = arm.present_ticks()?;
    let homing = arm.homing_offsets()?;
    Ok(zero_entries(skeleton, base, arm.servos(), &ticks, &homing))
}

/// The range step begun where `arm` stands: a tracker a servo.
pub fn start_sweep(arm: &mut impl StepReads) -> Result<Vec<RangeTracker>, StepError> {
    let ticks = arm.present_ticks()?;
    Ok(arm
        .servos()
        .iter()
        .zip(ticks)
        .map(|(s, raw)| RangeTracker::new(s.spec.table(), raw))
        .collect())
}

/// One look at the sweep: every servo's Present Position into its tracker.
pub fn track(trackers: &mut [RangeTracker], arm: &mut impl StepReads) -> Result<(), StepError> {
    for (t, raw) in trackers.iter_mut().zip(arm.present_ticks()?) {
        t.update(raw);
    }
    Ok(())
}

/// The sweep's end: a last look, the Homing Offsets read, and
/// [`range_entries`] of them on `base`.
pub fn finish_sweep(
    skeleton: &Skeleton,
    base: Calibration,
    trackers: &mut [RangeTracker],
    arm: &mut impl StepReads,
) -> Result<Measured, StepError> {
    track(trackers, arm)?;
    let homing = arm.homing_offsets()?;
    range_entries(
        skeleton,
        base,
        arm.servos(),
        trackers,
        &homing,
        arm.homing_offset_max_ticks(),
    )
    .map_err(StepError::Unstorable)
}
