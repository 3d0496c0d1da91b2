//! Recordings of an arm's motion: joint positions, velocities and efforts
//! (the servos' currents) by name over time, as `armctl record` takes them
//! and `armctl replay` plays them; checked before anything moves, and
//! written or read as plain CSV ([`csv`]); resampled into a dataset to learn
//! from ([`dataset`]), written as LeRobot reads it (`lerobot`, with the
//! `lerobot` feature). A file by its extension, CSV or an MCAP file with
//! the ROS 2 profile, is `file`'s (with the `mcap` feature: the bag is
//! `armctl-ros2`'s, the one ROS thing this library uses).

pub mod csv;
pub mod dataset;
#[cfg(feature = "mcap")]
pub mod file;
#[cfg(feature = "lerobot")]
pub mod lerobot;

/// One instant of a recording: every named joint's state, in the
/// recording's name order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Seconds from the start of the recording.
    pub time_s: f64,
    /// Positions, radians.
    pub position_rad: Vec<f64>,
    /// Velocities, radians per second (empty where not recorded).
    pub velocity_rad_s: Vec<f64>,
    /// Efforts: the servos' currents, amperes (empty where not recorded;
    /// NaN for a servo that reports load, not current).
    pub effort_a: Vec<f64>,
}

/// A recording: the joints' names, and the frames in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// The joints recorded (an arm's DOFs, and its gripper's servo).
    pub names: Vec<String>,
    /// The frames.
    pub frames: Vec<Frame>,
}

/// A recording that cannot be played, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// It has no frames.
    #[error("the recording has no frames")]
    Empty,
    /// A frame's lists do not match the names.
    #[error("frame {frame}: {got} positions for {expected} joints")]
    WrongLength {
        /// The frame's index.
        frame: usize,
        /// Joints named.
        expected: usize,
        /// Positions in the frame.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("frame {frame}: the {what} of `{name}` is {value}, not a finite number")]
    NotFinite {
        /// The frame's index.
        frame: usize,
        /// The joint (or `time` for the frame's time).
        name: String,
        /// Which value: `position`, `time`.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A frame's time is before the one before it.
    #[error("frame {frame}: its time {time_s} s is before the frame before ({before_s} s)")]
    TimeBackwards {
        /// The frame's index.
        frame: usize,
        /// Its time, seconds.
        time_s: f64,
        /// The time of the frame before, seconds.
        before_s: f64,
    },
}

impl Recording {
    /// Checks every frame before anything is played: one position per
    /// name, every time and position finite, time never going backwards.
    /// (Velocities and efforts are for reading, not playing, and may be
    /// NaN.)
    pub fn check(&self) -> Result<(), RecordingError> {
        if self.frames.is_empty() {
            return Err(RecordingError::Empty);
        }
        let mut before: Option<f64> = None;
        for (i, f) in self.frames.iter().enumerate() {
            if !f.time_s.is_finite() {
                return Err(RecordingError::NotFinite {
                    frame: i,
                    name: "time".to_string(),
                    what: "time",
                    value: f.time_s,
                });
            }
            if f.position_rad.len() != self.names.len() {
                return Err(RecordingError::WrongLength {
                    frame: i,
                    expected: self.names.len(),
                    got: f.position_rad.len(),
                });
            }
            if let Some((name, value)) = self
                .names
                .iter()
                .zip(&f.position_rad)
                .find(|(_, v)| !v.is_finite())
            {
                return Err(RecordingError::NotFinite {
                    frame: i,
                    name: name.clone(),
                    what: "position",
                    value: *value,
                });
            }
            if let Some(b) = before.filter(|b| f.time_s < *b) {
                return Err(RecordingError::TimeBackwards {
                    frame: i,
                    time_s: f.time_s,
                    before_s: b,
                });
            }
            before = Some(f.time_s);
        }
        Ok(())
    }

    /// How long it lasts, seconds (0 for one frame or none).
    pub fn duration_s(&self) -> f64 {
        match (self.frames.first(), self.frames.last()) {
            (Some(a), Some(b)) => b.time_s - a.time_s,
            _ => 0.0,
        }
    }

    /// Several arms' recordings on one clock as one: each joint named
    /// `PREFIX/name`, at the first recording's frame times (the others'
    /// positions interpolated linearly, held at their ends), over the time
    /// they all cover. Velocities and efforts are left out (they do not
    /// interpolate into anything measured).
    pub fn merged(parts: &[(&str, &Recording)]) -> Recording {
        let mut names = Vec::new();
        for (prefix, r) in parts {
            names.extend(r.names.iter().map(|n| format!("{prefix}/{n}")));
        }
        let span = |r: &Recording| {
            (
                r.frames.first().map_or(f64::INFINITY, |f| f.time_s),
                r.frames.last().map_or(f64::NEG_INFINITY, |f| f.time_s),
            )
        };
        let (from, to) = parts
            .iter()
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), (_, r)| {
                let (s, e) = span(r);
                (a.max(s), b.min(e))
            });
        let Some((_, first)) = parts.first() else {
            return Recording::default();
        };
        let mut cursors = vec![0usize; parts.len()];
        let frames = first
            .frames
            .iter()
            .filter(|f| f.time_s >= from && f.time_s <= to)
            .map(|f| {
                let mut position_rad = Vec::with_capacity(names.len());
                for ((_, r), i) in parts.iter().zip(cursors.iter_mut()) {
                    position_rad.extend(r.position_at(f.time_s, i));
                }
                Frame {
                    time_s: f.time_s,
                    position_rad,
                    ..Frame::default()
                }
            })
            .collect();
        Recording { names, frames }
    }

    /// The positions at `time_s`, linear between the frames either side
    /// (held before the first and after the last); `cursor` is where the
    /// last call found it, for calls in time order.
    fn position_at(&self, time_s: f64, cursor: &mut usize) -> Vec<f64> {
        let frames = &self.frames;
        while *cursor + 1 < frames.len() && frames[*cursor + 1].time_s <= time_s {
            *cursor += 1;
        }
        let Some(a) = frames.get(*cursor) else {
            return vec![f64::NAN; self.names.len()];
        };
        let b = frames.get(*cursor + 1).unwrap_or(a);
        let dt = b.time_s - a.time_s;
        let w = if dt > 0.0 {
            ((time_s - a.time_s) / dt).clamp(0.0, 1.0)
        } else {
            0.0
        };
        a.position_rad
            .iter()
            .zip(&b.position_rad)
            .map(|(pa, pb)| pa + (pb - pa) * w)
            .collect()
    }

    /// The column of `name`, if recorded.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(t: f64, p: &[f64]) -> Frame {
        Frame {
            time_s: t,
            position_rad: p.to_vec(),
            velocity_rad_s: Vec::new(),
            effort_a: Vec::new(),
        }
    }

    #[test]
    fn arms_merge_onto_the_first_ones_frames() {
        let a = Recording {
            names: vec!["j".to_string()],
            frames: vec![frame(0.0, &[0.0]), frame(0.1, &[1.0]), frame(0.2, &[2.0])],
        };
        let b = Recording {
            names: vec!["j".to_string(), "k".to_string()],
            frames: vec![frame(0.05, &[10.0, 0.0]), frame(0.25, &[30.0, 0.0])],
        };
        let m = Recording::merged(&[("left", &a), ("right", &b)]);
        assert_eq!(m.names, ["left/j", "right/j", "right/k"]);
        // Only the frames both cover: 0.1 and 0.2 s.
        let times: Vec<f64> = m.frames.iter().map(|f| f.time_s).collect();
        assert_eq!(times, [0.1, 0.2]);
        assert!((m.frames[0].position_rad[1] - 15.0).abs() < 1e-9);
        assert!((m.frames[1].position_rad[1] - 25.0).abs() < 1e-9);
        assert_eq!(m.check(), Ok(()));
    }

    #[test]
    fn a_recording_is_checked_frame_by_frame() {
        let names = vec!["a".to_string(), "b".to_string()];
        let good = Recording {
            names: names.clone(),
            frames: vec![frame(0.0, &[0.0, 0.1]), frame(0.01, &[0.0, 0.2])],
        };
        assert_eq!(good.check(), Ok(()));
        assert!((good.duration_s() - 0.01).abs() < 1e-12);
        let mut bad = good.clone();
        bad.frames[1].position_rad[1] = f64::NAN;
        assert!(matches!(
            bad.check(),
            Err(RecordingError::NotFinite { frame: 1, .. })
        ));
        let mut bad = good.clone();
        bad.frames[1].time_s = -1.0;
        assert!(matches!(
            bad.check(),
            Err(RecordingError::TimeBackwards { frame: 1, .. })
        ));
        let mut bad = good.clone();
        bad.frames[0].position_rad.pop();
        assert!(matches!(
            bad.check(),
            Err(RecordingError::WrongLength { frame: 0, .. })
        ));
        assert_eq!(Recording::default().check(), Err(RecordingError::Empty));
    }
}
