//! Recordings of joint states as MCAP files with the ROS 2 profile, the
//! format `ros2 bag` (rosbag2_storage_mcap), Foxglove and the `mcap` tools
//! read: `sensor_msgs/msg/JointState` in CDR, its schema as `ros2msg` text
//! (the definition with those it uses), the channel's `offered_qos_profiles`
//! as rosbag2 writes them. Written chunk by chunk: a recording cut short
//! (the process killed, the power gone) reads up to its last flushed chunk.

use crate::cdr::CdrError;
use crate::msg::{JointState, Message};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The ROS 2 profile's message encoding.
pub const MESSAGE_ENCODING: &str = "cdr";
/// The ROS 2 profile's schema encoding.
pub const SCHEMA_ENCODING: &str = "ros2msg";

/// `sensor_msgs/msg/JointState`'s definition with the definitions it uses,
/// in the concatenated form of rosbag2 and the `.msg` files.
pub const JOINT_STATE_DEFINITION: &str = "\
std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort

================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id

================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

/// The QoS a joint-state publisher offers (reliable, volatile, keep last
/// 10, automatic liveliness, no deadline or lifespan), in rosbag2's YAML.
/// "Infinite" durations are rmw's `{2147483647, 4294967295}`.
pub const JOINT_STATE_QOS: &str = "\
- history: 1
  depth: 10
  reliability: 1
  durability: 2
  deadline:
    sec: 2147483647
    nsec: 4294967295
  lifespan:
    sec: 2147483647
    nsec: 4294967295
  liveliness: 1
  liveliness_lease_duration:
    sec: 2147483647
    nsec: 4294967295
  avoid_ros_namespace_conventions: false
";

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// The MCAP layer failed (I/O, a malformed file).
    #[error("{0}")]
    Mcap(#[from] mcap::McapError),
    /// The file does not begin with MCAP's magic bytes.
    #[error("not an MCAP file (it does not begin with MCAP's magic bytes)")]
    NotMcap,
    /// A message's CDR did not decode as a JointState.
    #[error("message {index} on {topic}: {source}")]
    Cdr {
        /// Its place among the file's messages.
        index: usize,
        /// Its topic.
        topic: String,
        /// Why.
        #[source]
        source: CdrError,
    },
}

/// An MCAP file being written, one JointState channel per topic.
pub struct BagWriter<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schema: u16,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

impl<W: Write + Seek> BagWriter<W> {
    /// Starts the file (the ROS 2 profile, chunked, uncompressed: the
    /// readers need no codec).
    pub fn create(out: W) -> Result<BagWriter<W>, BagError> {
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("armctl ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .create(out)?;
        let schema = writer.add_schema(
            JointState::TYPE,
            SCHEMA_ENCODING,
            JOINT_STATE_DEFINITION.as_bytes(),
        )?;
        Ok(BagWriter {
            writer,
            schema,
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    /// Writes `state` on `topic` (its channel made on first use), logged at
    /// `log_time_ns` (nanoseconds since the epoch).
    pub fn write_joint_state(
        &mut self,
        topic: &str,
        state: &JointState,
        log_time_ns: u64,
    ) -> Result<(), BagError> {
        let channel = match self.channels.get(topic) {
            Some(&id) => id,
            None => {
                let metadata = BTreeMap::from([(
                    "offered_qos_profiles".to_string(),
                    JOINT_STATE_QOS.to_string(),
                )]);
                let id =
                    self.writer
                        .add_channel(self.schema, topic, MESSAGE_ENCODING, &metadata)?;
                self.channels.insert(topic.to_string(), id);
                id
            }
        };
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &state.to_cdr())?;
        Ok(())
    }

    /// Ends the chunk under way and writes it out: what was written so far
    /// survives the process.
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.writer.flush()?;
        Ok(())
    }

    /// Writes the summary and the footer, and gives the output back.
    pub fn finish(mut self) -> Result<W, BagError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

/// One JointState read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    /// Its topic.
    pub topic: String,
    /// When it was logged, nanoseconds since the epoch.
    pub log_time_ns: u64,
    /// The message.
    pub state: JointState,
}

/// What a file holds: its JointStates in file order, and whether it ended
/// early (a recording cut short: what came before the cut is here).
#[derive(Debug, Clone, PartialEq)]
pub struct Read {
    /// The JointState messages, every topic.
    pub states: Vec<Logged>,
    /// Where the file was cut short, the reader's complaint.
    pub cut_short: Option<String>,
}

impl Read {
    /// The states on `topic`, in file order.
    pub fn on(&self, topic: &str) -> Vec<&Logged> {
        self.states.iter().filter(|s| s.topic == topic).collect()
    }
}

/// Reads every JointState of an MCAP file (messages of other types are
/// skipped). A file that does not start as MCAP is an error; one that ends
/// early is read up to the cut.
pub fn read_joint_states(bytes: &[u8]) -> Result<Read, BagError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(BagError::NotMcap);
    }
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())?;
    let mut states = Vec::new();
    let mut cut_short = None;
    for (index, message) in stream.enumerate() {
        let message = match message {
            Ok(m) => m,
            Err(e) => {
                cut_short = Some(e.to_string());
                break;
            }
        };
        let is_joint_state = message
            .channel
            .schema
            .as_ref()
            .is_some_and(|s| s.name == JointState::TYPE);
        if !is_joint_state || message.channel.message_encoding != MESSAGE_ENCODING {
            continue;
        }
        let state = JointState::from_cdr(&message.data).map_err(|source| BagError::Cdr {
            index,
            topic: message.channel.topic.clone(),
            source,
        })?;
        states.push(Logged {
            topic: message.channel.topic.clone(),
            log_time_ns: message.log_time,
            state,
        });
    }
    if cut_short.is_none() && !bytes.ends_with(mcap::MAGIC) {
        cut_short = Some("the file has no footer (the recording did not finish)".to_string());
    }
    Ok(Read { states, cut_short })
}
