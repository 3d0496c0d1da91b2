//! Names on the wire, after rmw_zenoh's design document (the version ROS 2
//! Jazzy and Kilted ship): the key expression of a topic's data, the
//! liveliness tokens that make a node and its topics visible to ROS 2's
//! graph tools, and the attachment every sample carries.

use super::msg::dds_type_name;

/// Why a name was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NameError {
    /// Not a ROS 2 name: tokens of letters, digits and `_`, not starting
    /// with a digit, separated by single `/`.
    #[error("`{0}` is not a ROS 2 name (tokens of letters, digits and _, not starting with a digit, joined by /)")]
    Invalid(String),
}

/// Checks `name` token by token.
fn check_tokens(name: &str, whole: &str) -> Result<(), NameError> {
    let ok = !name.is_empty()
        && name.split('/').all(|t| {
            !t.is_empty()
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if ok {
        Ok(())
    } else {
        Err(NameError::Invalid(whole.to_string()))
    }
}

/// A namespace as ROS 2 writes it: `/` for none, else `/a/b` (a leading
/// `/` is added when missing; a trailing one dropped).
pub fn namespace(ns: &str) -> Result<String, NameError> {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        return Ok("/".into());
    }
    check_tokens(trimmed, ns)?;
    Ok(format!("/{trimmed}"))
}

/// The fully qualified name of `topic` (relative, e.g. `joint_states` or
/// `armctl/target_point`) under namespace `ns` (from [`namespace`]).
pub fn fully_qualified(ns: &str, topic: &str) -> Result<String, NameError> {
    let t = topic.trim_start_matches('/');
    check_tokens(t, topic)?;
    Ok(if ns == "/" {
        format!("/{t}")
    } else {
        format!("{ns}/{t}")
    })
}

/// The key expression of a topic's data:
/// `<domain>/<name without its leading />/<DDS type name>/<type hash>`.
pub fn topic_key(domain: u32, fully_qualified: &str, ros_type: &str, type_hash: &str) -> String {
    format!(
        "{domain}/{}/{}/{type_hash}",
        fully_qualified.trim_start_matches('/'),
        dds_type_name(ros_type)
    )
}

/// A name with each `/` replaced by `%`, as a liveliness token's chunks
/// carry it (`%` alone for the empty namespace or enclave).
pub fn mangle(name: &str) -> String {
    if name.is_empty() || name == "/" {
        "%".into()
    } else {
        name.replace('/', "%")
    }
}

/// The prefix of every liveliness token (a hermetic namespace: `*` and `**`
/// never match it).
pub const LIVELINESS_PREFIX: &str = "@ros2_lv";

/// The QoS chunk of a token for the defaults armctl uses: reliable,
/// volatile, keep last 10 (only what differs from rmw_zenoh's defaults is
/// written, and the depth).
pub const QOS_KEEP_LAST_10: &str = "::,10:,:,:,,";

/// What kind of entity a token announces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// A node (`NN`).
    Node,
    /// A message publisher (`MP`).
    Publisher,
    /// A message subscription (`MS`).
    Subscription,
}

impl EntityKind {
    /// The token's two letters.
    pub fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }
}

/// The node a token belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeName<'a> {
    /// The ROS domain.
    pub domain: u32,
    /// The zenoh session id, as zenoh writes it.
    pub session_id: &'a str,
    /// The node's id within the session.
    pub node_id: u32,
    /// The node's namespace (from [`namespace`]).
    pub namespace: &'a str,
    /// The node's name.
    pub name: &'a str,
}

impl NodeName<'_> {
    /// The node's own token:
    /// `@ros2_lv/<domain>/<session>/<node>/<node>/NN/<enclave>/<ns>/<name>`.
    pub fn token(&self) -> String {
        format!(
            "{LIVELINESS_PREFIX}/{}/{}/{}/{}/{}/%/{}/{}",
            self.domain,
            self.session_id,
            self.node_id,
            self.node_id,
            EntityKind::Node.code(),
            mangle(self.namespace),
            self.name
        )
    }

    /// A publisher's or subscription's token: the node's chunks with the
    /// entity's id and kind, then the mangled topic name, the DDS type
    /// name, the type hash and the QoS.
    pub fn entity_token(
        &self,
        entity_id: u32,
        kind: EntityKind,
        fully_qualified: &str,
        ros_type: &str,
        type_hash: &str,
        qos: &str,
    ) -> String {
        format!(
            "{LIVELINESS_PREFIX}/{}/{}/{}/{entity_id}/{}/%/{}/{}/{}/{}/{type_hash}/{qos}",
            self.domain,
            self.session_id,
            self.node_id,
            kind.code(),
            mangle(self.namespace),
            self.name,
            mangle(fully_qualified),
            dds_type_name(ros_type),
        )
    }
}

/// The attachment of every sample: a sequence number, the source's
/// timestamp and the publisher's GID (8 + 8 bytes little-endian, the GID's
/// length in one byte, always 16, and the GID).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Counts the publisher's samples from 1.
    pub sequence: i64,
    /// When the sample was sent, nanoseconds since the Unix epoch.
    pub source_timestamp_ns: i64,
    /// The publisher's globally unique id.
    pub gid: [u8; 16],
}

/// Why an attachment could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("attachment of {len} bytes: {why}")]
pub struct AttachmentError {
    /// Its length, bytes.
    pub len: usize,
    /// What is wrong.
    pub why: &'static str,
}

impl Attachment {
    /// Its 33 bytes.
    pub fn to_bytes(&self) -> [u8; 33] {
        let mut out = [0u8; 33];
        out[..8].copy_from_slice(&self.sequence.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        out[16] = 16;
        out[17..].copy_from_slice(&self.gid);
        out
    }

    /// Reads one.
    pub fn from_bytes(b: &[u8]) -> Result<Attachment, AttachmentError> {
        let err = |why| AttachmentError { len: b.len(), why };
        if b.len() != 33 {
            return Err(err(
                "not the 33 bytes of sequence, timestamp and a 16-byte GID",
            ));
        }
        if b[16] != 16 {
            return Err(err("the GID's length is not 16"));
        }
        let mut seq = [0u8; 8];
        let mut ts = [0u8; 8];
        let mut gid = [0u8; 16];
        seq.copy_from_slice(&b[..8]);
        ts.copy_from_slice(&b[8..16]);
        gid.copy_from_slice(&b[17..]);
        Ok(Attachment {
            sequence: i64::from_le_bytes(seq),
            source_timestamp_ns: i64::from_le_bytes(ts),
            gid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STRING_HASH: &str =
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";

    #[test]
    fn the_design_documents_examples() {
        // rmw_zenoh's docs/design.md: the chatter topic, plain and namespaced.
        let ns = namespace("").unwrap_or_default();
        let fq = fully_qualified(&ns, "chatter").unwrap_or_default();
        assert_eq!(
            topic_key(0, &fq, "std_msgs/msg/String", STRING_HASH),
            format!("0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}")
        );
        let ns = namespace("/robot1").unwrap_or_default();
        let fq = fully_qualified(&ns, "chatter").unwrap_or_default();
        assert_eq!(
            topic_key(0, &fq, "std_msgs/msg/String", STRING_HASH),
            format!("0/robot1/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}")
        );
        // The listener node and its subscription.
        let node = NodeName {
            domain: 2,
            session_id: "aac3178e146ba6f1fc6e6a4085e77f21",
            node_id: 0,
            namespace: "/",
            name: "listener",
        };
        assert_eq!(
            node.token(),
            "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
        );
        assert_eq!(
            node.entity_token(
                10,
                EntityKind::Subscription,
                "/chatter",
                "std_msgs/msg/String",
                STRING_HASH,
                QOS_KEEP_LAST_10
            ),
            format!(
                "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/std_msgs::msg::dds_::String_/{STRING_HASH}/::,10:,:,:,,"
            )
        );
    }

    #[test]
    fn names_are_checked() {
        assert_eq!(namespace("arm1/").as_deref(), Ok("/arm1"));
        assert!(namespace("/9lives").is_err());
        assert!(namespace("/a//b").is_err());
        assert!(fully_qualified("/", "bad name").is_err());
        assert_eq!(
            fully_qualified("/arm1", "armctl/target_point").as_deref(),
            Ok("/arm1/armctl/target_point")
        );
    }

    #[test]
    fn attachments_round_trip() {
        let a = Attachment {
            sequence: 3,
            source_timestamp_ns: 1_700_000_000_123_456_789,
            gid: [7; 16],
        };
        let b = a.to_bytes();
        assert_eq!(b[16], 16);
        assert_eq!(Attachment::from_bytes(&b), Ok(a));
        assert!(Attachment::from_bytes(&b[..20]).is_err());
    }
}
