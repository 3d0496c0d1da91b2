//! Recording as a loop runs: a reading of the arm as a recording's frame.
//! What the frames are written to (MCAP, CSV) is the front end's.

use crate::record::Frame;
use crate::servo::MotionReading;

/// `frame` from the servos' `motion` at `time_s` from the recording's
/// start: positions, velocities and currents (NaN where the model reports
/// load), the gripper's last; its buffers reused.
pub fn fill_frame(frame: &mut Frame, motion: &MotionReading, time_s: f64) {
    frame.time_s = time_s;
    frame.position_rad.clear();
    frame.velocity_rad_s.clear();
    frame.effort_a.clear();
    frame.position_rad.extend(&motion.position_rad);
    frame.velocity_rad_s.extend(&motion.velocity_rad_s);
    frame
        .effort_a
        .extend(motion.current_a.iter().map(|c| c.unwrap_or(f64::NAN)));
    if let Some(g) = &motion.gripper {
        frame.position_rad.push(g.position_rad);
        frame.velocity_rad_s.push(g.velocity_rad_s);
        frame.effort_a.push(g.current_a.unwrap_or(f64::NAN));
    }
}

/// How often a recording checks the servos' health.
pub const RECORD_HEALTH_PERIOD: std::time::Duration = std::time::Duration::from_millis(500);

/// How a recording ended, when nothing failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recorded {
    /// Frames taken.
    pub frames: usize,
    /// The last frame's time, seconds from the first.
    pub duration_s: f64,
    /// How the frames kept time: each frame's read and write, how late
    /// each began, the frames that began more than half a period late.
    pub timing: super::cycle_stats::CycleSummary,
}

/// Why a recording ended early: the arm (a servo silent or faulty; every
/// servo still answering was stopped) or the frames' sink (a disk).
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The servos failed.
    #[error(transparent)]
    Arm(#[from] crate::servo::ArmError),
    /// The sink failed.
    #[error("{0}")]
    Sink(Box<dyn std::error::Error + Send + Sync>),
}

/// What a recording reads each frame, and the health check on its period;
/// a failure of either stops the arm and is the error. An [`Arm`] is read
/// alone (limp, or idle and holding); a [`Mover`] through its own reads, so
/// a front end that keeps one never reaches past it.
///
/// [`Arm`]: crate::servo::Arm
/// [`Mover`]: super::Mover
pub trait Recordable {
    /// Every servo's position, velocity and current (the gripper's too)
    /// into `out`.
    fn read_motion(&mut self, out: &mut MotionReading) -> Result<(), crate::servo::ArmError>;
    /// The servos' health ([`crate::servo::Arm::check_health`]).
    fn health(&mut self) -> Result<(), crate::servo::ArmError>;
}

impl<B: crate::servo::ServoBus> Recordable for crate::servo::Arm<B> {
    fn read_motion(&mut self, out: &mut MotionReading) -> Result<(), crate::servo::ArmError> {
        self.read_motion_into(out).map_err(|e| self.halt_for(e))
    }
    fn health(&mut self) -> Result<(), crate::servo::ArmError> {
        self.check_health().map_err(|e| self.halt_for(e))
    }
}

impl<B: crate::servo::ServoBus> Recordable for super::Mover<'_, B> {
    fn read_motion(&mut self, out: &mut MotionReading) -> Result<(), crate::servo::ArmError> {
        self.read_motion_into(out)
    }
    fn health(&mut self) -> Result<(), crate::servo::ArmError> {
        self.check_health()
    }
}

/// Records `arm` (limp or holding: it is only read) at `rate_hz` until
/// `stop` is raised or `duration` passes: each frame (positions,
/// velocities, currents, the gripper's last; its time from the first) to
/// `sink`, the servos' health checked every [`RECORD_HEALTH_PERIOD`]. The
/// frames keep the control cycle's pace (a rate that is not above 0 and
/// finite: as fast as the arm reads), and its figures.
pub fn record(
    arm: &mut dyn Recordable,
    rate_hz: f64,
    duration: Option<std::time::Duration>,
    stop: &std::sync::atomic::AtomicBool,
    mut sink: impl FnMut(&Frame) -> Result<(), Box<dyn std::error::Error + Send + Sync>>,
) -> Result<Recorded, RecordError> {
    use std::time::{Duration, Instant};
    let period =
        (rate_hz.is_finite() && rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / rate_hz));
    let mut pace = super::pace::Pace::new(period);
    let mut stats = super::cycle_stats::CycleStats::default();
    let mut motion = MotionReading::default();
    let mut frame = Frame::default();
    let start = Instant::now();
    let mut checked = start;
    let mut frames = 0usize;
    loop {
        if stop.load(std::sync::atomic::Ordering::Relaxed)
            || duration.is_some_and(|d| start.elapsed() >= d)
        {
            return Ok(Recorded {
                frames,
                duration_s: frame.time_s,
                timing: stats.summary(),
            });
        }
        pace.wait(None, &mut stats);
        let began = Instant::now();
        arm.read_motion(&mut motion)?;
        fill_frame(&mut frame, &motion, start.elapsed().as_secs_f64());
        sink(&frame).map_err(RecordError::Sink)?;
        frames += 1;
        if checked.elapsed() >= RECORD_HEALTH_PERIOD {
            checked = Instant::now();
            arm.health()?;
        }
        stats.cycle.add(began.elapsed());
        pace.advance();
    }
}
