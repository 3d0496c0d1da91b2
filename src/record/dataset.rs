//! Recordings as a dataset to learn from: each recording one episode,
//! resampled to a fixed frame rate, the arm's joints as the state and the
//! leader's (when it was teleoperated) as the action, in degrees; with the
//! statistics a learner normalizes by. The layout on disk is another
//! module's ([`super::lerobot`] writes LeRobot's).

use super::Recording;

/// The fastest frame rate a dataset takes, frames per second.
pub const MAX_FPS: u32 = 1000;

/// The quantiles kept with the statistics, as fractions (LeRobot's).
pub const QUANTILES: [f64; 5] = [0.01, 0.10, 0.50, 0.90, 0.99];

/// One recording to turn into an episode.
#[derive(Debug, Clone, Copy)]
pub struct Take<'a> {
    /// What it is called in messages (its file).
    pub source: &'a str,
    /// The arm's own joints (the follower's while teleoperating).
    pub state: &'a Recording,
    /// The leader's joints, on the same clock as `state` (time 0 of both is
    /// the same instant), if it was teleoperated.
    pub leader: Option<&'a Recording>,
    /// What was being done.
    pub task: &'a str,
}

/// Where an episode's actions come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionSource {
    /// The leader's joints: what the operator commanded.
    Leader,
    /// The arm's own joints one frame later: the position goal that
    /// brought it there (a recording with no leader holds no commands).
    NextState,
}

/// One episode: frames at the dataset's rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The recording it came from.
    pub source: String,
    /// Its task, an index into [`Dataset::tasks`].
    pub task_index: usize,
    /// Each frame's time from the episode's start, seconds.
    pub timestamp_s: Vec<f32>,
    /// Each frame's state, degrees, in [`Dataset::state_names`]' order.
    pub state_deg: Vec<Vec<f32>>,
    /// Each frame's action, degrees, in [`Dataset::action_names`]' order.
    pub action_deg: Vec<Vec<f32>>,
}

impl Episode {
    /// Its frames.
    pub fn len(&self) -> usize {
        self.timestamp_s.len()
    }

    /// Whether it has none (a dataset never holds such an episode).
    pub fn is_empty(&self) -> bool {
        self.timestamp_s.is_empty()
    }
}

/// Recordings resampled into episodes of one shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Frames per second.
    pub fps: u32,
    /// The state's joints.
    pub state_names: Vec<String>,
    /// The action's joints (the leader's, or the state's).
    pub action_names: Vec<String>,
    /// Where the actions come from (the same for every episode).
    pub action_source: ActionSource,
    /// The tasks, each once, in the order first met.
    pub tasks: Vec<String>,
    /// The episodes, one a recording, in the order given.
    pub episodes: Vec<Episode>,
}

/// Why recordings do not make a dataset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// No recordings.
    #[error("no recordings were given")]
    NoRecordings,
    /// The frame rate is 0 or above [`MAX_FPS`].
    #[error("the frame rate must be 1 to {MAX_FPS} frames per second, got {0}")]
    BadFps(u32),
    /// A recording cannot be read as one (see [`Recording::check`]).
    #[error("{recording}: {error}")]
    Recording {
        /// The recording.
        recording: String,
        /// What is wrong with it.
        error: super::RecordingError,
    },
    /// A recording's joints are not the first one's.
    #[error("{recording} records the joints {} where {first} records {}; a dataset's episodes share their joints", .names.join(", "), .first_names.join(", "))]
    DifferentJoints {
        /// The recording.
        recording: String,
        /// Its joints.
        names: Vec<String>,
        /// The first recording.
        first: String,
        /// The first recording's joints.
        first_names: Vec<String>,
    },
    /// Some recordings hold a leader and some do not.
    #[error("{recording} {} a leader arm and {first} {}; a dataset's actions come from one place", if *.has_leader { "holds" } else { "holds no" }, if *.has_leader { "none" } else { "does" })]
    MixedActions {
        /// The recording.
        recording: String,
        /// Whether it holds a leader.
        has_leader: bool,
        /// The first recording.
        first: String,
    },
    /// The arm's and the leader's frames share no time.
    #[error("{recording}: the arm's frames ({arm_s:.3} s) and the leader's ({leader_s:.3} s) do not overlap in time")]
    NoOverlap {
        /// The recording.
        recording: String,
        /// When the arm's frames start, seconds.
        arm_s: f64,
        /// When the leader's start, seconds.
        leader_s: f64,
    },
}

impl Dataset {
    /// Resamples every take to `fps` (positions interpolated linearly
    /// between the recorded frames; a teleoperated take over the time both
    /// arms were recorded), checking first that the takes share their
    /// joints and their actions' source.
    pub fn build(takes: &[Take<'_>], fps: u32) -> Result<Dataset, DatasetError> {
        if fps == 0 || fps > MAX_FPS {
            return Err(DatasetError::BadFps(fps));
        }
        let first = takes.first().ok_or(DatasetError::NoRecordings)?;
        for take in takes {
            for rec in std::iter::once(take.state).chain(take.leader) {
                rec.check().map_err(|error| DatasetError::Recording {
                    recording: take.source.to_string(),
                    error,
                })?;
            }
            let same = |a: Option<&Recording>, b: Option<&Recording>| match (a, b) {
                (Some(a), Some(b)) => a.names == b.names,
                _ => true,
            };
            for (mine, theirs) in [
                (Some(take.state), Some(first.state)),
                (take.leader, first.leader),
            ] {
                if !same(mine, theirs) {
                    return Err(DatasetError::DifferentJoints {
                        recording: take.source.to_string(),
                        names: mine.map(|r| r.names.clone()).unwrap_or_default(),
                        first: first.source.to_string(),
                        first_names: theirs.map(|r| r.names.clone()).unwrap_or_default(),
                    });
                }
            }
            if take.leader.is_some() != first.leader.is_some() {
                return Err(DatasetError::MixedActions {
                    recording: take.source.to_string(),
                    has_leader: take.leader.is_some(),
                    first: first.source.to_string(),
                });
            }
        }
        let mut tasks: Vec<String> = Vec::new();
        let mut episodes = Vec::with_capacity(takes.len());
        for take in takes {
            let task_index = match tasks.iter().position(|t| t == take.task) {
                Some(i) => i,
                None => {
                    tasks.push(take.task.to_string());
                    tasks.len() - 1
                }
            };
            episodes.push(episode(take, fps, task_index)?);
        }
        Ok(Dataset {
            fps,
            state_names: first.state.names.clone(),
            action_names: first.leader.unwrap_or(first.state).names.clone(),
            action_source: if first.leader.is_some() {
                ActionSource::Leader
            } else {
                ActionSource::NextState
            },
            tasks,
            episodes,
        })
    }

    /// Frames in all episodes.
    pub fn frames(&self) -> usize {
        self.episodes.iter().map(Episode::len).sum()
    }
}

/// One take resampled.
fn episode(take: &Take<'_>, fps: u32, task_index: usize) -> Result<Episode, DatasetError> {
    let span = |r: &Recording| {
        let first = r.frames.first().map_or(0.0, |f| f.time_s);
        let last = r.frames.last().map_or(first, |f| f.time_s);
        (first, last)
    };
    let (mut start_s, mut end_s) = span(take.state);
    if let Some(leader) = take.leader {
        let (a, b) = span(leader);
        if a > end_s || b < start_s {
            return Err(DatasetError::NoOverlap {
                recording: take.source.to_string(),
                arm_s: start_s,
                leader_s: a,
            });
        }
        start_s = start_s.max(a);
        end_s = end_s.min(b);
    }
    let step_s = 1.0 / f64::from(fps);
    // A frame at every step from the start up to the end (a hair of
    // rounding is not a frame lost).
    let count = ((end_s - start_s) / step_s + 1e-9).floor() as usize + 1;
    let times: Vec<f64> = (0..count).map(|k| start_s + k as f64 * step_s).collect();
    let state_deg = sample(take.state, &times);
    let action_deg = match take.leader {
        Some(leader) => sample(leader, &times),
        None => {
            // The goal that brought the arm to the next frame; the last
            // frame's is where it stayed.
            let mut next: Vec<Vec<f32>> = state_deg.iter().skip(1).cloned().collect();
            next.extend(state_deg.last().cloned());
            next
        }
    };
    Ok(Episode {
        source: take.source.to_string(),
        task_index,
        timestamp_s: (0..count).map(|k| (k as f64 * step_s) as f32).collect(),
        state_deg,
        action_deg,
    })
}

/// The recording's positions at each of `times` (ascending, within its
/// span), degrees: linear between the frames either side.
fn sample(rec: &Recording, times: &[f64]) -> Vec<Vec<f32>> {
    let frames = &rec.frames;
    let mut i = 0;
    times
        .iter()
        .map(|&t| {
            while i + 1 < frames.len() && frames[i + 1].time_s <= t {
                i += 1;
            }
            let a = &frames[i];
            let b = frames.get(i + 1).unwrap_or(a);
            let dt = b.time_s - a.time_s;
            let w = if dt > 0.0 {
                ((t - a.time_s) / dt).clamp(0.0, 1.0)
            } else {
                0.0
            };
            a.position_rad
                .iter()
                .zip(&b.position_rad)
                .map(|(pa, pb)| (pa + (pb - pa) * w).to_degrees() as f32)
                .collect()
        })
        .collect()
}

/// A feature's statistics over frames, element by element: what a learner
/// normalizes by.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// Smallest.
    pub min: Vec<f64>,
    /// Largest.
    pub max: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Standard deviation (of the population).
    pub std: Vec<f64>,
    /// Frames counted.
    pub count: usize,
    /// The [`QUANTILES`], each element's, interpolated linearly between
    /// the sorted values.
    pub quantiles: Vec<Vec<f64>>,
}

impl Stats {
    /// The statistics of `rows` (each `width` long; none gives zeros).
    pub fn of<'a, I>(rows: I, width: usize) -> Stats
    where
        I: IntoIterator<Item = &'a [f64]>,
    {
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); width];
        for row in rows {
            for (c, v) in columns.iter_mut().zip(row) {
                c.push(*v);
            }
        }
        let count = columns.first().map_or(0, Vec::len);
        let mut stats = Stats {
            min: Vec::with_capacity(width),
            max: Vec::with_capacity(width),
            mean: Vec::with_capacity(width),
            std: Vec::with_capacity(width),
            count,
            quantiles: vec![Vec::with_capacity(width); QUANTILES.len()],
        };
        for mut c in columns {
            c.sort_by(f64::total_cmp);
            let n = c.len().max(1) as f64;
            let mean = c.iter().sum::<f64>() / n;
            let var = c.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
            stats.min.push(c.first().copied().unwrap_or(0.0));
            stats.max.push(c.last().copied().unwrap_or(0.0));
            stats.mean.push(mean);
            stats.std.push(var.sqrt());
            for (q, out) in QUANTILES.iter().zip(&mut stats.quantiles) {
                out.push(quantile(&c, *q));
            }
        }
        stats
    }

    /// The name LeRobot gives quantile `i` (`q01`, `q10`, …).
    pub fn quantile_key(i: usize) -> String {
        format!(
            "q{:02}",
            (QUANTILES.get(i).copied().unwrap_or(0.0) * 100.0).round() as u32
        )
    }
}

/// The `q` quantile of sorted values, linear between neighbours (0 for
/// none).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let Some(last) = sorted.len().checked_sub(1) else {
        return 0.0;
    };
    let at = q.clamp(0.0, 1.0) * last as f64;
    let lo = at.floor() as usize;
    let hi = (lo + 1).min(last);
    let w = at - lo as f64;
    sorted[lo] + (sorted[hi] - sorted[lo]) * w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Frame;

    fn rec(names: &[&str], frames: &[(f64, &[f64])]) -> Recording {
        Recording {
            names: names.iter().map(|n| n.to_string()).collect(),
            frames: frames
                .iter()
                .map(|(t, p)| Frame {
                    time_s: *t,
                    position_rad: p.iter().map(|d: &f64| d.to_radians()).collect(),
                    ..Frame::default()
                })
                .collect(),
        }
    }

    fn take<'a>(source: &'a str, state: &'a Recording, leader: Option<&'a Recording>) -> Take<'a> {
        Take {
            source,
            state,
            leader,
            task: "wave",
        }
    }

    #[test]
    fn a_recording_is_resampled_linearly_to_the_rate() {
        // 0° at 0 s to 90° at 1 s, recorded unevenly.
        let r = rec(
            &["a"],
            &[
                (0.0, &[0.0]),
                (0.3, &[27.0]),
                (0.35, &[31.5]),
                (1.0, &[90.0]),
            ],
        );
        let d = Dataset::build(&[take("r", &r, None)], 10).unwrap_or_else(|e| panic!("{e}"));
        let e = &d.episodes[0];
        assert_eq!(e.len(), 11);
        for (k, s) in e.state_deg.iter().enumerate() {
            assert!((s[0] - 9.0 * k as f32).abs() < 1e-3, "frame {k}: {s:?}");
            assert!((e.timestamp_s[k] - 0.1 * k as f32).abs() < 1e-6);
        }
        // With no leader the action is the next frame's state.
        assert_eq!(e.action_deg[3], e.state_deg[4]);
        assert_eq!(e.action_deg[10], e.state_deg[10]);
        assert_eq!(d.action_source, ActionSource::NextState);
        assert_eq!(d.frames(), 11);
    }

    #[test]
    fn a_leader_gives_the_actions_over_the_time_both_were_recorded() {
        let arm = rec(&["a"], &[(0.0, &[0.0]), (2.0, &[20.0])]);
        let leader = rec(&["l"], &[(0.5, &[5.0]), (1.5, &[15.0])]);
        let d =
            Dataset::build(&[take("r", &arm, Some(&leader))], 2).unwrap_or_else(|e| panic!("{e}"));
        let e = &d.episodes[0];
        // 0.5 s, 1.0 s, 1.5 s.
        assert_eq!(e.len(), 3);
        assert!((e.state_deg[0][0] - 5.0).abs() < 1e-4);
        assert!((e.action_deg[2][0] - 15.0).abs() < 1e-4);
        assert_eq!(d.action_names, vec!["l".to_string()]);
        assert_eq!(d.action_source, ActionSource::Leader);
        let late = rec(&["l"], &[(3.0, &[5.0]), (4.0, &[15.0])]);
        assert!(matches!(
            Dataset::build(&[take("r", &arm, Some(&late))], 2),
            Err(DatasetError::NoOverlap { .. })
        ));
    }

    #[test]
    fn takes_must_agree_on_joints_and_actions() {
        let a = rec(&["a", "b"], &[(0.0, &[0.0, 0.0]), (1.0, &[1.0, 1.0])]);
        let b = rec(&["a", "c"], &[(0.0, &[0.0, 0.0]), (1.0, &[1.0, 1.0])]);
        let err = Dataset::build(&[take("one", &a, None), take("two", &b, None)], 30)
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            err.as_deref(),
            Some("two records the joints a, c where one records a, b; a dataset's episodes share their joints")
        );
        assert!(matches!(
            Dataset::build(&[take("one", &a, None), take("two", &a, Some(&a))], 30),
            Err(DatasetError::MixedActions { .. })
        ));
        assert!(matches!(
            Dataset::build(&[], 30),
            Err(DatasetError::NoRecordings)
        ));
        assert!(matches!(
            Dataset::build(&[take("one", &a, None)], 0),
            Err(DatasetError::BadFps(0))
        ));
        let mut nan = a.clone();
        nan.frames[1].position_rad[0] = f64::NAN;
        assert!(matches!(
            Dataset::build(&[take("one", &nan, None)], 30),
            Err(DatasetError::Recording { .. })
        ));
    }

    #[test]
    fn tasks_are_kept_once_each() {
        let a = rec(&["a"], &[(0.0, &[0.0]), (1.0, &[1.0])]);
        let mut t = [
            take("1", &a, None),
            take("2", &a, None),
            take("3", &a, None),
        ];
        t[1].task = "other";
        let d = Dataset::build(&t, 5).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(d.tasks, vec!["wave".to_string(), "other".to_string()]);
        let idx: Vec<usize> = d.episodes.iter().map(|e| e.task_index).collect();
        assert_eq!(idx, vec![0, 1, 0]);
    }

    #[test]
    fn statistics_are_per_element() {
        let rows: Vec<Vec<f64>> = (0..=100).map(|i| vec![i as f64, -2.0 * i as f64]).collect();
        let s = Stats::of(rows.iter().map(Vec::as_slice), 2);
        assert_eq!(s.count, 101);
        assert_eq!((s.min[0], s.max[0], s.mean[0]), (0.0, 100.0, 50.0));
        assert_eq!((s.min[1], s.max[1], s.mean[1]), (-200.0, 0.0, -100.0));
        // Population standard deviation of 0..=100.
        assert!((s.std[0] - (850.0f64).sqrt()).abs() < 1e-9);
        assert_eq!(s.quantiles[0][0], 1.0);
        assert_eq!(s.quantiles[2][0], 50.0);
        assert_eq!(s.quantiles[4][1], -2.0);
        let keys: Vec<String> = (0..QUANTILES.len()).map(Stats::quantile_key).collect();
        assert_eq!(keys, ["q01", "q10", "q50", "q90", "q99"]);
    }
}
