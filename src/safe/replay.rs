//! Playing a recording back through the safe path: checked whole before
//! anything moves (every value finite, time never going backwards, the
//! DOFs' names this arm's, no frame inside a keep-out zone), eased in from
//! where the arm stands to the first frame at a bounded speed, then every
//! frame sent at its recorded time (scaled), clamped, one Sync Write each,
//! the servos' health watched; a stop or a fault brings the arm to a
//! controlled stop.

use super::error::MoveError;
use super::mover::Mover;
use crate::config::ArmConfig;
use crate::record::{Recording, RecordingError};
use crate::servo::{ServoBus, ServoSpec, HEALTH_CHECK_PERIOD};
use crate::skeleton::JointAngles;
use crate::workspace::Intrusion;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The fastest any DOF moves while easing in to the first frame, rad/s.
pub const EASE_SPEED_RAD_S: f64 = 0.5;
/// Goals a second while easing in.
pub const EASE_RATE_HZ: f64 = 50.0;

/// A recording made ready for this arm: a pose a frame, and the gripper's
/// angle where it was recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    /// Each frame's time from the first played, seconds.
    pub times_s: Vec<f64>,
    /// Each frame's pose (DOFs by this config's order).
    pub poses: Vec<JointAngles>,
    /// The gripper servo's angle a frame, radians, where the recording
    /// has the config's gripper.
    pub gripper_rad: Option<Vec<f64>>,
    /// The index in the recording of the first frame played.
    pub first_frame: usize,
}

/// Why a recording cannot be played on this arm; nothing was sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// A frame is bad (not finite, time backwards, wrong length), or there
    /// are none.
    #[error("{0}; nothing was sent")]
    Recording(#[from] RecordingError),
    /// The names do not match the arm's DOFs.
    #[error("the recording's joints ({}) are not this arm's DOFs ({}){}{}; nothing was sent", .recorded.join(", "), .dofs.join(", "), if .missing.is_empty() { String::new() } else { format!(": missing {}", .missing.join(", ")) }, if .unknown.is_empty() { String::new() } else { format!(", unknown {}", .unknown.join(", ")) })]
    Names {
        /// The recording's names.
        recorded: Vec<String>,
        /// The arm's DOFs (and gripper).
        dofs: Vec<String>,
        /// DOFs of the arm the recording lacks.
        missing: Vec<String>,
        /// Names of the recording the arm lacks.
        unknown: Vec<String>,
    },
    /// `from`/`to` leave no frame.
    #[error("no frame lies between {from_s} s and {to_s} s (the recording lasts {duration_s:.3} s); nothing was sent")]
    EmptyWindow {
        /// From, seconds.
        from_s: f64,
        /// To, seconds.
        to_s: f64,
        /// The recording's length, seconds.
        duration_s: f64,
    },
    /// A frame's pose enters a keep-out zone.
    #[error("frame {frame} enters a keep-out zone ({intrusion}); nothing was sent")]
    EntersZone {
        /// The frame's index in the recording.
        frame: usize,
        /// What enters which zone.
        intrusion: Intrusion,
    },
}

/// Makes `recording` ready to play on `config`'s arm, between `from_s`
/// and `to_s` seconds of it; see [`ReplayError`] for what is refused.
pub fn prepare(
    config: &ArmConfig,
    recording: &Recording,
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> Result<Playback, ReplayError> {
    recording.check()?;
    let sk = &config.skeleton;
    let gripper_name = config.gripper.as_ref().map(|g| g.servo.name.clone());
    let columns: Vec<Option<usize>> = sk
        .dofs()
        .iter()
        .map(|d| recording.column(&d.name))
        .collect();
    let missing: Vec<String> = sk
        .dofs()
        .iter()
        .zip(&columns)
        .filter(|(d, c)| c.is_none() && d.movable)
        .map(|(d, _)| d.name.clone())
        .collect();
    let unknown: Vec<String> = recording
        .names
        .iter()
        .filter(|n| sk.find_dof(n).is_none() && gripper_name.as_ref() != Some(*n))
        .cloned()
        .collect();
    if !missing.is_empty() || !unknown.is_empty() {
        let mut dofs: Vec<String> = sk.dofs().iter().map(|d| d.name.clone()).collect();
        dofs.extend(gripper_name);
        return Err(ReplayError::Names {
            recorded: recording.names.clone(),
            dofs,
            missing,
            unknown,
        });
    }
    let gripper_column = gripper_name.as_deref().and_then(|g| recording.column(g));
    let start = recording.frames[0].time_s;
    let from = from_s.unwrap_or(0.0);
    let to = to_s.unwrap_or(f64::INFINITY);
    let home = sk.home_pose();
    let mut playback = Playback {
        times_s: Vec::new(),
        poses: Vec::new(),
        gripper_rad: gripper_column.map(|_| Vec::new()),
        first_frame: 0,
    };
    for (i, frame) in recording.frames.iter().enumerate() {
        let t = frame.time_s - start;
        if t < from || t > to {
            continue;
        }
        if playback.poses.is_empty() {
            playback.first_frame = i;
        }
        let mut pose = home.clone();
        for (d, c) in columns.iter().enumerate() {
            if let Some(c) = c {
                pose.set(crate::skeleton::DofId(d), frame.position_rad[*c]);
            }
        }
        if let Some(intrusion) = config.intrusion(&pose) {
            return Err(ReplayError::EntersZone {
                frame: i,
                intrusion,
            });
        }
        playback.times_s.push(t);
        playback.poses.push(pose);
        if let (Some(list), Some(c)) = (playback.gripper_rad.as_mut(), gripper_column) {
            list.push(frame.position_rad[c]);
        }
    }
    let Some(&first) = playback.times_s.first() else {
        return Err(ReplayError::EmptyWindow {
            from_s: from,
            to_s: to,
            duration_s: recording.duration_s(),
        });
    };
    for t in &mut playback.times_s {
        *t -= first;
    }
    Ok(playback)
}

/// The joint-space line from `from` to `to` at most `EASE_SPEED_RAD_S` on
/// any DOF, a pose every `1 / EASE_RATE_HZ` s, the last `to`.
pub fn ease(from: &JointAngles, to: &JointAngles) -> Vec<JointAngles> {
    ease_over(from, to, 0.0)
}

/// As [`ease`], taking `at_least_s` seconds at least.
pub fn ease_over(from: &JointAngles, to: &JointAngles, at_least_s: f64) -> Vec<JointAngles> {
    let largest = from.max_difference_rad(to);
    let seconds = (largest / EASE_SPEED_RAD_S).max(at_least_s.max(0.0));
    let steps = ((seconds * EASE_RATE_HZ).ceil() as usize).max(1);
    (1..=steps)
        .map(|i| {
            let s = i as f64 / steps as f64;
            JointAngles::from_angles(
                from.angles_rad()
                    .iter()
                    .zip(to.angles_rad())
                    .map(|(a, b)| a + (b - a) * s)
                    .collect(),
            )
        })
        .collect()
}

/// How a playback ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Played {
    /// Every frame was sent.
    Done {
        /// Frames sent.
        frames: usize,
    },
    /// The stop flag was raised: the arm came to a controlled stop.
    Interrupted {
        /// Frames sent before it.
        frames: usize,
    },
}

/// Plays `playback` on the mover's arm at `speed` times the recorded pace:
/// eased in from where it was sent last, then each frame at its time, the
/// gripper following where recorded. A frame's goal is clamped (a
/// recording of another arm may reach past this one's limits); a fault or
/// `stop` brings the arm to a controlled stop.
pub fn play<B: ServoBus>(
    mover: &mut Mover<'_, B>,
    playback: &Playback,
    speed: f64,
    stop: &AtomicBool,
) -> Result<Played, MoveError> {
    let Some(first) = playback.poses.first() else {
        return Ok(Played::Done { frames: 0 });
    };
    let period = Duration::from_secs_f64(1.0 / EASE_RATE_HZ);
    let eased = ease(mover.current(), first);
    let mut gripper = Gripper::new(mover.config());
    let started = Instant::now();
    for (i, pose) in eased.iter().enumerate() {
        if stop.load(Ordering::Relaxed) {
            mover.stop()?;
            return Ok(Played::Interrupted { frames: 0 });
        }
        sleep_until(started + period * i as u32);
        send(mover, pose)?;
    }
    if let Some(g) = playback.gripper_rad.as_ref().and_then(|g| g.first()) {
        gripper.follow(mover, *g)?;
    }
    let started = Instant::now();
    let mut checked = started;
    for (i, (t, pose)) in playback.times_s.iter().zip(&playback.poses).enumerate() {
        if stop.load(Ordering::Relaxed) {
            mover.stop()?;
            return Ok(Played::Interrupted { frames: i });
        }
        sleep_until(started + Duration::from_secs_f64(t / speed));
        send(mover, pose)?;
        if let Some(g) = playback.gripper_rad.as_ref().and_then(|g| g.get(i)) {
            gripper.follow(mover, *g)?;
        }
        if checked.elapsed() >= HEALTH_CHECK_PERIOD {
            checked = Instant::now();
            let arm = mover.arm_mut();
            if let Err(e) = arm.check_health() {
                return Err(MoveError::Arm(arm.halt_for(e)));
            }
        }
    }
    Ok(Played::Done {
        frames: playback.poses.len(),
    })
}

/// Sends a frame checked already by [`prepare`] (the mover checks the
/// zones again all the same).
fn send<B: ServoBus>(mover: &mut Mover<'_, B>, pose: &JointAngles) -> Result<(), MoveError> {
    mover.move_pose(pose).map(|_| ())
}

fn sleep_until(due: Instant) {
    std::thread::sleep(due.saturating_duration_since(Instant::now()));
}

/// The gripper's goal while playing: sent when it moves by a tick or more.
struct Gripper {
    servo: Option<ServoSpec>,
    last_ticks: Option<i64>,
}

impl Gripper {
    fn new(config: &ArmConfig) -> Gripper {
        Gripper {
            servo: config.gripper.as_ref().map(|g| g.servo.spec.clone()),
            last_ticks: None,
        }
    }

    fn follow<B: ServoBus>(
        &mut self,
        mover: &mut Mover<'_, B>,
        angle_rad: f64,
    ) -> Result<(), MoveError> {
        let Some(spec) = &self.servo else {
            return Ok(());
        };
        let ticks = spec.ticks_for(angle_rad);
        if self.last_ticks == Some(ticks) {
            return Ok(());
        }
        let arm = mover.arm_mut();
        if self.last_ticks.is_none() {
            arm.set_torque(true, Some(&[spec.id]))?;
        }
        if let Err(e) = arm.grip(ticks, None) {
            return Err(MoveError::Arm(arm.halt_for(e)));
        }
        self.last_ticks = Some(ticks);
        Ok(())
    }
}
