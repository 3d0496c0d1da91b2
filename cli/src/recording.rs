//! Recording files as the command line reads and writes them, by their
//! extension: `.mcap` (a ROS 2 bag: JointState on `/joint_states`, through
//! `armctl-ros2`) or `.csv` (time and degrees, through the library).

use crate::exit::BadInput;
use armctl::record::{Frame, Recording};
use armctl_ros2::bag::{read_joint_states, BagWriter};
use armctl_ros2::msg::{Header, JointState, Time};
use std::io::BufWriter;
use std::path::Path;

/// The topic the arm's own joint states go on.
pub(crate) const TOPIC: &str = "/joint_states";
/// The topic a leader arm's joint states go on while teleoperating.
pub(crate) const LEADER_TOPIC: &str = "/leader/joint_states";

/// Checks a loop's `--rate` (above 0, at most `max_hz`) and `--duration`
/// (above 0), saying what was not done (`nothing was recorded`).
pub(crate) fn check_timing(
    rate_hz: f64,
    max_hz: f64,
    duration_s: Option<f64>,
    not_done: &str,
) -> Result<(), BadInput> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= max_hz) {
        return Err(BadInput(format!(
            "--rate must be above 0 and at most {max_hz} Hz, got {rate_hz}; {not_done}"
        )));
    }
    if let Some(d) = duration_s.filter(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(BadInput(format!(
            "--duration must be above 0 s, got {d}; {not_done}"
        )));
    }
    Ok(())
}

/// Now, nanoseconds since the epoch (a recording's log time).
pub(crate) fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// A recording's format, from its file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Format {
    Mcap,
    Csv,
}

impl Format {
    pub(crate) fn of(path: &Path) -> Result<Format, BadInput> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("mcap") => Ok(Format::Mcap),
            Some("csv") => Ok(Format::Csv),
            _ => Err(BadInput(format!(
                "{}: a recording is FILE.mcap (ROS 2 bag) or FILE.csv; nothing was done",
                path.display()
            ))),
        }
    }
}

/// A recording being written.
pub(crate) enum Writer {
    Mcap(Box<BagWriter<BufWriter<std::fs::File>>>),
    Csv(armctl::record::csv::CsvWriter<BufWriter<std::fs::File>>),
}

impl Writer {
    /// Creates `path` (never over a file that is there: a recording is
    /// not lost to a typo) for joints named `names`.
    pub(crate) fn create(path: &Path, names: &[String]) -> crate::exit::CliResult<Writer> {
        let format = Format::of(path)?;
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => {
                    crate::exit::CliError::from(BadInput(format!(
                        "{} exists; remove it or record to another name (nothing was recorded)",
                        path.display()
                    )))
                }
                _ => anyhow::anyhow!("{}: {e}", path.display()).into(),
            })?;
        let out = BufWriter::new(file);
        Ok(match format {
            Format::Mcap => Writer::Mcap(Box::new(
                BagWriter::create(out).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
            )),
            Format::Csv => Writer::Csv(armctl::record::csv::CsvWriter::create(out, names)?),
        })
    }

    /// Writes one frame at `time_s` of the recording, logged at
    /// `unix_ns`.
    pub(crate) fn write(
        &mut self,
        names: &[String],
        frame: &Frame,
        unix_ns: u64,
    ) -> crate::exit::CliResult<()> {
        self.write_on(TOPIC, names, frame, unix_ns)
    }

    /// As [`Writer::write`], on `topic` (an MCAP file holds several; a CSV
    /// file only the arm's own, [`TOPIC`]).
    pub(crate) fn write_on(
        &mut self,
        topic: &str,
        names: &[String],
        frame: &Frame,
        unix_ns: u64,
    ) -> crate::exit::CliResult<()> {
        match self {
            Writer::Csv(_) if topic != TOPIC => {}
            Writer::Mcap(bag) => {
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
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            Writer::Csv(csv) => csv.write(frame.time_s, &frame.position_rad)?,
        }
        Ok(())
    }

    /// Writes out what was recorded so far (a chunk of the MCAP file).
    pub(crate) fn flush(&mut self) -> crate::exit::CliResult<()> {
        match self {
            Writer::Mcap(bag) => bag.flush().map_err(|e| anyhow::anyhow!("{e}"))?,
            Writer::Csv(csv) => csv.flush()?,
        }
        Ok(())
    }

    /// Finishes the file (the MCAP summary and footer).
    pub(crate) fn finish(self) -> crate::exit::CliResult<()> {
        use std::io::Write;
        match self {
            Writer::Mcap(bag) => {
                let mut out = bag.finish().map_err(|e| anyhow::anyhow!("{e}"))?;
                out.flush()?;
            }
            Writer::Csv(csv) => {
                csv.finish()?;
            }
        }
        Ok(())
    }
}

/// A recording read back, and where it was cut short if it was.
pub(crate) struct Read {
    pub(crate) recording: Recording,
    /// The leader's joint states (`/leader/joint_states`), on the
    /// recording's clock, when it was teleoperated.
    pub(crate) leader: Option<Recording>,
    pub(crate) cut_short: Option<String>,
}

/// Reads a recording: the arm's own joint states (`/joint_states` of an
/// MCAP file) and the leader's if it holds them, or a CSV file's frames. A
/// file that does not hold one is bad input, said with where and what was
/// not done (`nothing was sent`).
pub(crate) fn read(path: &Path, not_done: &str) -> crate::exit::CliResult<Read> {
    let format = Format::of(path)?;
    let bytes = std::fs::read(path).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    let bad = |why: String| BadInput(format!("{}: {why}; {not_done}", path.display()));
    match format {
        Format::Csv => {
            let text = String::from_utf8(bytes).map_err(|_| bad("not UTF-8 text".to_string()))?;
            let read = armctl::record::csv::read_csv(&text).map_err(|e| bad(e.to_string()))?;
            Ok(Read {
                recording: read.recording,
                leader: None,
                cut_short: read.cut_short.map(|l| format!("line {l} is cut short")),
            })
        }
        Format::Mcap => {
            let read = read_joint_states(&bytes).map_err(|e| bad(e.to_string()))?;
            if read.on(TOPIC).is_empty() {
                return arms(&read, &bad);
            }
            let origin_ns = read.on(TOPIC).first().map(|l| l.log_time_ns);
            let recording = origin_ns
                .map(|o| on_topic(&read, TOPIC, o))
                .transpose()
                .map_err(bad)?
                .ok_or_else(|| bad(format!("no sensor_msgs/msg/JointState on {TOPIC}")))?;
            let leader = origin_ns
                .filter(|_| !read.on(LEADER_TOPIC).is_empty())
                .map(|o| on_topic(&read, LEADER_TOPIC, o))
                .transpose()
                .map_err(bad)?;
            Ok(Read {
                recording,
                leader,
                cut_short: read.cut_short,
            })
        }
    }
}

/// A recording of several pairs (`armctl teleop --pair`): each arm under
/// its name (`/left/joint_states`, `/left/leader/joint_states`), merged
/// into one recording of `left/shoulder_pan`… (and one of the leaders).
fn arms(
    read: &armctl_ros2::bag::Read,
    bad: &dyn Fn(String) -> BadInput,
) -> crate::exit::CliResult<Read> {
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
        .ok_or_else(|| bad(format!("no sensor_msgs/msg/JointState on {TOPIC}")))?;
    let mut arms = Vec::new();
    let mut leaders = Vec::new();
    for p in &prefixes {
        arms.push((
            *p,
            on_topic(read, &format!("/{p}{TOPIC}"), origin_ns).map_err(bad)?,
        ));
        let leader = format!("/{p}{LEADER_TOPIC}");
        if !read.on(&leader).is_empty() {
            leaders.push((*p, on_topic(read, &leader, origin_ns).map_err(bad)?));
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
