//! Recording files by their extension, as every front end reads and writes
//! them: `.mcap` (a ROS 2 bag: `sensor_msgs/msg/JointState` on
//! [`TOPIC`], through `armctl-ros2`) or `.csv` (time and degrees, through
//! [`super::csv`]). A file is never written over: a recording is not lost
//! to a typo.

use super::{Frame, Recording};
use armctl_ros2::bag::{read_joint_states, BagWriter};
use armctl_ros2::msg::{Header, JointState, Time};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The topic an arm's own joint states go on.
pub const TOPIC: &str = "/joint_states";
/// The topic a leader arm's joint states go on while teleoperating.
pub const LEADER_TOPIC: &str = "/leader/joint_states";

/// Now, nanoseconds since the epoch (a recording's log time).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// A recording file that cannot be written or read, and which.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The name ends in neither `.mcap` nor `.csv`.
    #[error("{}: a recording is FILE.mcap (ROS 2 bag) or FILE.csv", path.display())]
    Format {
        /// The file named.
        path: PathBuf,
    },
    /// A file of that name is there (nothing is written over it).
    #[error("{} exists; remove it or record to another name", path.display())]
    Exists {
        /// The file named.
        path: PathBuf,
    },
    /// The file could not be opened, written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file named.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file holds no recording that can be read: why, and where.
    #[error("{}: {why}", path.display())]
    Bad {
        /// The file named.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
}

/// A recording's format, from its file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// An MCAP file with the ROS 2 profile.
    Mcap,
    /// Comma-separated time and degrees.
    Csv,
}

impl Format {
    /// The format `path` names by its extension.
    pub fn of(path: &Path) -> Result<Format, FileError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("mcap") => Ok(Format::Mcap),
            Some("csv") => Ok(Format::Csv),
            _ => Err(FileError::Format {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// The way a recording is written.
enum Sink {
    Mcap(Box<BagWriter<BufWriter<std::fs::File>>>),
    Csv(super::csv::CsvWriter<BufWriter<std::fs::File>>),
}

/// A recording being written.
pub struct Writer {
    sink: Sink,
    path: PathBuf,
}

impl Writer {
    /// Creates `path` (never over a file that is there) for joints named
    /// `names`.
    pub fn create(path: &Path, names: &[String]) -> Result<Writer, FileError> {
        let format = Format::of(path)?;
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => FileError::Exists {
                    path: path.to_path_buf(),
                },
                _ => io_error(path, e),
            })?;
        let out = BufWriter::new(file);
        let sink = match format {
            Format::Mcap => Sink::Mcap(Box::new(
                BagWriter::create(out).map_err(|e| bad(path, e.to_string()))?,
            )),
            Format::Csv => {
                Sink::Csv(super::csv::CsvWriter::create(out, names).map_err(|e| io_error(path, e))?)
            }
        };
        Ok(Writer {
            sink,
            path: path.to_path_buf(),
        })
    }

    /// The format being written.
    pub fn format(&self) -> Format {
        match self.sink {
            Sink::Mcap(_) => Format::Mcap,
            Sink::Csv(_) => Format::Csv,
        }
    }

    /// Writes one frame of the arm's own ([`TOPIC`]), logged at `unix_ns`.
    pub fn write(
        &mut self,
        names: &[String],
        frame: &Frame,
        unix_ns: u64,
    ) -> Result<(), FileError> {
        self.write_on(TOPIC, names, frame, unix_ns)
    }

    /// As [`Writer::write`], on `topic` (an MCAP file holds several; a CSV
    /// file only the arm's own, [`TOPIC`]: a frame on another is left out).
    pub fn write_on(
        &mut self,
        topic: &str,
        names: &[String],
        frame: &Frame,
        unix_ns: u64,
    ) -> Result<(), FileError> {
        match &mut self.sink {
            Sink::Csv(_) if topic != TOPIC => Ok(()),
            Sink::Mcap(bag) => {
                let state = JointState {
                    header: Header {
                        stamp: Time::from_nanos(i64::try_from(unix_ns).unwrap_or(i64::MAX)),
                        frame_id: String::new(),
                    },
                    name: names.to_vec(),
                    position: frame.position_rad.clone(),
                    velocity: frame.velocity_rad_s.clone(),
                    effort: frame.effort_a.clone(),
                };
                bag.write_joint_state(topic, &state, unix_ns)
                    .map_err(|e| bad(&self.path, e.to_string()))
            }
            Sink::Csv(csv) => csv
                .write(frame.time_s, &frame.position_rad)
                .map_err(|e| io_error(&self.path, e)),
        }
    }

    /// Writes out what was recorded so far (a chunk of the MCAP file).
    pub fn flush(&mut self) -> Result<(), FileError> {
        match &mut self.sink {
            Sink::Mcap(bag) => bag.flush().map_err(|e| bad(&self.path, e.to_string())),
            Sink::Csv(csv) => csv.flush().map_err(|e| io_error(&self.path, e)),
        }
    }

    /// Finishes the file (the MCAP summary and footer).
    pub fn finish(self) -> Result<(), FileError> {
        use std::io::Write;
        let Writer { sink, path } = self;
        match sink {
            Sink::Mcap(bag) => {
                let mut out = bag.finish().map_err(|e| bad(&path, e.to_string()))?;
                out.flush().map_err(|e| io_error(&path, e))
            }
            Sink::Csv(csv) => csv.finish().map(|_| ()).map_err(|e| io_error(&path, e)),
        }
    }
}

/// A recording read back, and where it was cut short if it was.
#[derive(Debug, Clone)]
pub struct Read {
    /// The arm's own joint states (merged over the arms of a recording of
    /// several pairs, `left/shoulder_pan`…).
    pub recording: Recording,
    /// The leader's joint states ([`LEADER_TOPIC`]), on the recording's
    /// clock, when it was teleoperated.
    pub leader: Option<Recording>,
    /// Where the file ends early (a recording cut by a crash), if it does:
    /// what came before is read.
    pub cut_short: Option<String>,
}

/// Reads a recording: the arm's own joint states ([`TOPIC`] of an MCAP
/// file) and the leader's if it holds them, or a CSV file's frames.
pub fn read(path: &Path) -> Result<Read, FileError> {
    let format = Format::of(path)?;
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    match format {
        Format::Csv => {
            let text =
                String::from_utf8(bytes).map_err(|_| bad(path, "not UTF-8 text".to_string()))?;
            let read = super::csv::read_csv(&text).map_err(|e| bad(path, e.to_string()))?;
            Ok(Read {
                recording: read.recording,
                leader: None,
                cut_short: read.cut_short.map(|l| format!("line {l} is cut short")),
            })
        }
        Format::Mcap => {
            let read = read_joint_states(&bytes).map_err(|e| bad(path, e.to_string()))?;
            if read.on(TOPIC).is_empty() {
                return arms(&read).map_err(|why| bad(path, why));
            }
            one_arm(&read).map_err(|why| bad(path, why))
        }
    }
}

/// A bag of one arm: its joint states on [`TOPIC`], its leader's on
/// [`LEADER_TOPIC`].
fn one_arm(read: &armctl_ros2::bag::Read) -> Result<Read, String> {
    let origin_ns = read.on(TOPIC).first().map(|l| l.log_time_ns);
    let recording = origin_ns
        .map(|o| on_topic(read, TOPIC, o))
        .transpose()?
        .ok_or_else(|| format!("no sensor_msgs/msg/JointState on {TOPIC}"))?;
    let leader = origin_ns
        .filter(|_| !read.on(LEADER_TOPIC).is_empty())
        .map(|o| on_topic(read, LEADER_TOPIC, o))
        .transpose()?;
    Ok(Read {
        recording,
        leader,
        cut_short: read.cut_short.clone(),
    })
}

/// A recording of several pairs (`armctl teleop --pair`): each arm under
/// its name (`/left/joint_states`, `/left/leader/joint_states`), merged
/// into one recording of `left/shoulder_pan`… (and one of the leaders).
fn arms(read: &armctl_ros2::bag::Read) -> Result<Read, String> {
    let mut prefixes: Vec<&str> = read
        .states
        .iter()
        .filter_map(|l| l.topic.strip_suffix(TOPIC)?.strip_prefix('/'))
        .filter(|p| !p.is_empty() && !p.ends_with("/leader") && *p != "leader")
        .collect();
    prefixes.sort_unstable();
    prefixes.dedup();
    let origin_ns = prefixes
        .iter()
        .filter_map(|p| {
            read.on(&format!("/{p}{TOPIC}"))
                .first()
                .map(|l| l.log_time_ns)
        })
        .min()
        .ok_or_else(|| format!("no sensor_msgs/msg/JointState on {TOPIC}"))?;
    let mut arms = Vec::new();
    let mut leaders = Vec::new();
    for p in &prefixes {
        arms.push((*p, on_topic(read, &format!("/{p}{TOPIC}"), origin_ns)?));
        let leader = format!("/{p}{LEADER_TOPIC}");
        if !read.on(&leader).is_empty() {
            leaders.push((*p, on_topic(read, &leader, origin_ns)?));
        }
    }
    Ok(Read {
        recording: Recording::merged(&view(&arms)),
        leader: (leaders.len() == arms.len()).then(|| Recording::merged(&view(&leaders))),
        cut_short: read.cut_short.clone(),
    })
}

/// Borrows each part of a merge.
fn view<'a>(parts: &'a [(&'a str, Recording)]) -> Vec<(&'a str, &'a Recording)> {
    parts.iter().map(|(p, r)| (*p, r)).collect()
}

/// The joint states on `topic`, time 0 at `origin_ns` (a frame logged
/// before it has a negative time).
fn on_topic(
    read: &armctl_ros2::bag::Read,
    topic: &str,
    origin_ns: u64,
) -> Result<Recording, String> {
    let mut recording = Recording::default();
    for (i, logged) in read.on(topic).into_iter().enumerate() {
        let s = &logged.state;
        if recording.names.is_empty() {
            recording.names = s.name.clone();
        } else if s.name != recording.names {
            return Err(format!(
                "frame {i} on {topic} names its joints {} where the first named them {}",
                s.name.join(", "),
                recording.names.join(", ")
            ));
        }
        recording.frames.push(Frame {
            // Signed: a frame logged before the first is time going backwards.
            time_s: (logged.log_time_ns as f64 - origin_ns as f64) * 1e-9,
            position_rad: s.position.clone(),
            velocity_rad_s: s.velocity.clone(),
            effort_a: s.effort.clone(),
        });
    }
    Ok(recording)
}

fn io_error(path: &Path, source: std::io::Error) -> FileError {
    FileError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn bad(path: &Path, why: String) -> FileError {
    FileError::Bad {
        path: path.to_path_buf(),
        why,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(t: f64, a: f64) -> Frame {
        Frame {
            time_s: t,
            position_rad: vec![a, -a],
            velocity_rad_s: vec![0.0, 0.0],
            effort_a: vec![0.1, 0.2],
        }
    }

    #[test]
    fn both_formats_read_back_what_was_written() -> Result<(), FileError> {
        let dir = std::env::temp_dir().join(format!("armctl-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| io_error(&dir, e))?;
        let names = vec!["a".to_string(), "b".to_string()];
        for ext in ["mcap", "csv"] {
            let path = dir.join(format!("take.{ext}"));
            let _ = std::fs::remove_file(&path);
            let mut w = Writer::create(&path, &names)?;
            w.write(&names, &frame(0.0, 0.5), 1_000_000_000)?;
            w.write(&names, &frame(0.1, 0.25), 1_100_000_000)?;
            w.finish()?;
            let again = Writer::create(&path, &names);
            assert!(matches!(again, Err(FileError::Exists { .. })), "{ext}");
            let read = read(&path)?;
            assert_eq!(read.recording.names, names);
            assert_eq!(read.recording.frames.len(), 2, "{ext}");
            let last = &read.recording.frames[1];
            assert!((last.time_s - 0.1).abs() < 1e-3, "{ext}: {}", last.time_s);
            assert!((last.position_rad[1] + 0.25).abs() < 1e-3, "{ext}");
            assert!(read.cut_short.is_none());
            std::fs::remove_file(&path).map_err(|e| io_error(&path, e))?;
        }
        let txt = dir.join("take.txt");
        assert!(matches!(Format::of(&txt), Err(FileError::Format { .. })));
        Ok(())
    }
}
