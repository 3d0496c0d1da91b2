//! Playing a recording back through the safe path: checked whole before
//! anything moves (every value finite, time never going backwards, the
//! DOFs' names this arm's, no frame inside a keep-out zone), eased in from
//! where the arm stands to the first frame at a bounded speed, then every
//! frame sent at its recorded time (scaled), clamped, one Sync Write each,
//! the servos' health watched; a stop or a fault brings the arm to a
//! controlled stop.

use super::cycle::{Cycle, Ended, Flow, NotSent};
use super::error::MoveError;
use super::mover::Mover;
use crate::config::ArmConfig;
use crate::record::{Recording, RecordingError};
use crate::servo::{ServoBus, ServoSpec, HEALTH_CHECK_PERIOD};
use crate::skeleton::JointAngles;
use crate::workspace::Intrusion;
use std::borrow::Borrow;
use std::sync::atomic::AtomicBool;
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

/// The recording's column of each DOF of `config`'s skeleton (`None`
/// where it has none): refused where a movable DOF has no column or a
/// column is neither a DOF nor the gripper (`gripper_name`).
fn columns_of(
    config: &ArmConfig,
    recording: &Recording,
    gripper_name: Option<&str>,
) -> Result<Vec<Option<usize>>, ReplayError> {
    let sk = &config.skeleton;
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
        .filter(|n| sk.find_dof(n).is_none() && gripper_name != Some(n.as_str()))
        .cloned()
        .collect();
    if !missing.is_empty() || !unknown.is_empty() {
        let mut dofs: Vec<String> = sk.dofs().iter().map(|d| d.name.clone()).collect();
        dofs.extend(gripper_name.map(str::to_string));
        return Err(ReplayError::Names {
            recorded: recording.names.clone(),
            dofs,
            missing,
            unknown,
        });
    }
    Ok(columns)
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
    let columns = columns_of(config, recording, gripper_name.as_deref())?;
    let gripper_column = gripper_name.as_deref().and_then(|g| recording.column(g));
    let start = recording.frames[0].time_s;
    let from = from_s.unwrap_or(0.0);
    let to = to_s.unwrap_or(f64::INFINITY);
    let home = sk.home_angles();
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

/// A playback step by step, for a loop that does other things between
/// (reads the arm, serves a page): eased in from where the arm was sent
/// last, then each frame at its recorded time scaled by `speed`.
#[derive(Debug, Clone)]
pub struct Player<P: Borrow<Playback>> {
    playback: P,
    eased: Vec<JointAngles>,
    speed: f64,
    /// When the ease began, and when the frames did (once eased in).
    eased_from: Instant,
    frames_from: Option<Instant>,
    /// The next ease step, then the next frame.
    next_ease: usize,
    next_frame: usize,
}

/// What a [`Player`] says to do now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step<'p> {
    /// Send this pose (and the gripper's angle, where recorded): frame
    /// `frame` of the playback, or an ease step (`None`).
    Send {
        /// The pose.
        pose: &'p JointAngles,
        /// The gripper servo's angle, radians.
        gripper_rad: Option<f64>,
        /// The frame, or `None` easing in.
        frame: Option<usize>,
    },
    /// Nothing is due before this instant.
    WaitUntil(Instant),
    /// Every frame has been sent.
    Done {
        /// Frames sent.
        frames: usize,
    },
}

impl<P: Borrow<Playback>> Player<P> {
    /// Starts now from `from` (where the arm was sent last); `playback`
    /// borrowed or owned.
    pub fn new(from: &JointAngles, playback: P, speed: f64) -> Player<P> {
        let eased = playback
            .borrow()
            .poses
            .first()
            .map_or_else(Vec::new, |first| ease(from, first));
        Player {
            playback,
            eased,
            speed,
            eased_from: Instant::now(),
            frames_from: None,
            next_ease: 0,
            next_frame: 0,
        }
    }

    /// Frames sent so far.
    pub fn frames_sent(&self) -> usize {
        self.next_frame
    }

    /// What is due at `now`: the latest pose due (a late loop skips those it
    /// missed, as the recorded timing demands), or when the next one is.
    pub fn step(&mut self, now: Instant) -> Step<'_> {
        let ease_period = Duration::from_secs_f64(1.0 / EASE_RATE_HZ);
        if self.next_ease < self.eased.len() {
            let due = self.eased_from + ease_period * self.next_ease as u32;
            if now < due {
                return Step::WaitUntil(due);
            }
            let i = self.next_ease;
            self.next_ease += 1;
            if self.next_ease == self.eased.len() {
                self.frames_from = Some(now);
            }
            return Step::Send {
                pose: &self.eased[i],
                gripper_rad: None,
                frame: None,
            };
        }
        let frames_from = *self.frames_from.get_or_insert(now);
        let p = self.playback.borrow();
        let at = |i: usize| frames_from + Duration::from_secs_f64(p.times_s[i] / self.speed);
        if self.next_frame >= p.poses.len() {
            return Step::Done {
                frames: p.poses.len(),
            };
        }
        if now < at(self.next_frame) {
            return Step::WaitUntil(at(self.next_frame));
        }
        // The last frame due by now.
        let mut i = self.next_frame;
        while i + 1 < p.poses.len() && at(i + 1) <= now {
            i += 1;
        }
        self.next_frame = i + 1;
        Step::Send {
            pose: &p.poses[i],
            gripper_rad: p.gripper_rad.as_ref().and_then(|g| g.get(i).copied()),
            frame: Some(i),
        }
    }
}

/// How often a playback's cycle runs: each asks the [`Player`] what is
/// due, so a frame is sent within this period of its time.
pub const PLAY_RATE_HZ: f64 = 200.0;

/// Plays `playback` on the mover's arm at `speed` times the recorded pace,
/// on the control cycle: eased in from where it was sent last, then each
/// frame at its time, the gripper following where recorded. A frame's
/// goal is clamped (a recording of another arm may reach past this one's
/// limits); a fault or `stop` brings the arm to a controlled stop.
pub fn play<B: ServoBus>(
    mover: &mut Mover<'_, B>,
    playback: &Playback,
    speed: f64,
    stop: &AtomicBool,
) -> Result<Played, MoveError> {
    let mut player = Player::new(mover.current(), playback, speed);
    let gripper = mover
        .config()
        .gripper
        .as_ref()
        .map(|g| g.servo.spec.clone());
    let mut refused = None;
    // The arm is read only for the health check's sake: a playback needs
    // no reading of its own.
    let mut cycle = Cycle::paced(PLAY_RATE_HZ).reading_every(HEALTH_CHECK_PERIOD);
    let ended = cycle.run_until(mover, stop, |io| match player.step(Instant::now()) {
        Step::WaitUntil(_) => Flow::Continue,
        Step::Done { .. } => Flow::Finish,
        Step::Send {
            pose, gripper_rad, ..
        } => {
            match io.send(pose) {
                Ok(_) => {}
                Err(NotSent::Goal(e)) => {
                    refused = Some(e);
                    return Flow::Stop;
                }
                Err(_) => return Flow::Continue,
            }
            if let (Some(spec), Some(g)) = (&gripper, gripper_rad) {
                let _ = io.grip(spec.ticks_for(g));
            }
            Flow::Continue
        }
    });
    let ended = ended.map_err(|e| e.error)?;
    if let Some(e) = refused {
        return Err(e);
    }
    let frames = player.frames_sent();
    Ok(match ended {
        Ended::Finished => Played::Done { frames },
        Ended::Stopped => Played::Interrupted { frames },
    })
}

/// The gripper while playing: a recorded angle as its servo's goal (the
/// mover writes it only when it moves by a tick, torque on the first time).
#[derive(Debug, Clone)]
pub struct Gripper {
    servo: Option<ServoSpec>,
}

impl Gripper {
    /// The config's gripper.
    pub fn new(config: &ArmConfig) -> Gripper {
        Gripper {
            servo: config.gripper.as_ref().map(|g| g.servo.spec.clone()),
        }
    }

    /// Sends the gripper to `angle_rad` ([`Mover::grip`]).
    pub fn follow<B: ServoBus>(
        &mut self,
        mover: &mut Mover<'_, B>,
        angle_rad: f64,
    ) -> Result<(), MoveError> {
        match &self.servo {
            Some(spec) => mover.grip(spec.ticks_for(angle_rad)),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_player_eases_in_then_sends_each_frame_at_its_time() {
        let at = |a: f64| JointAngles::from_angles(vec![a]);
        let playback = Playback {
            times_s: vec![0.0, 0.1, 0.2, 0.3],
            poses: vec![at(0.01), at(0.02), at(0.03), at(0.04)],
            gripper_rad: None,
            first_frame: 0,
        };
        let mut player = Player::new(&at(0.0), &playback, 2.0);
        let t0 = Instant::now();
        // 0.01 rad at 0.5 rad/s: one ease step, due at once.
        assert!(matches!(player.step(t0), Step::Send { frame: None, .. }));
        // Then the frames at half their recorded times.
        let begun = t0 + Duration::from_millis(1);
        assert!(matches!(
            player.step(begun),
            Step::Send { frame: Some(0), .. }
        ));
        assert!(matches!(player.step(begun), Step::WaitUntil(_)));
        // Late: the frames missed are skipped, the latest due is sent.
        let late = begun + Duration::from_millis(120);
        match player.step(late) {
            Step::Send { frame, pose, .. } => {
                assert_eq!(frame, Some(2));
                assert_eq!(pose.angles_rad(), &[0.03]);
            }
            other => panic!("{other:?}"),
        }
        let end = begun + Duration::from_millis(400);
        assert!(matches!(
            player.step(end),
            Step::Send { frame: Some(3), .. }
        ));
        assert_eq!(player.step(end), Step::Done { frames: 4 });
    }
}
