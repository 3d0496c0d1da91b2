//! RIHS01 type hashes (REP 2016), as `rosidl_generator_type_description`
//! computes them: the SHA-256 of the type's description (its fields, and
//! every type it refers to, sorted by name) written as JSON with `", "` and
//! `": "` between items, no default values. rmw_zenoh puts the hash in
//! every key expression, so a peer whose type differs never matches.

use sha2::{Digest, Sha256};

/// The `type_description_interfaces/FieldType` ids this module needs.
mod type_id {
    pub(super) const NESTED: u8 = 1;
    pub(super) const INT32: u8 = 6;
    pub(super) const UINT32: u8 = 7;
    pub(super) const DOUBLE: u8 = 11;
    pub(super) const STRING: u8 = 17;
    pub(super) const DOUBLE_UNBOUNDED_SEQUENCE: u8 = 155;
    pub(super) const STRING_UNBOUNDED_SEQUENCE: u8 = 161;
}

/// One field of a type description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// The field's name.
    pub name: &'static str,
    /// Its `FieldType` id.
    pub type_id: u8,
    /// The nested type's name, for a nested field (else empty).
    pub nested: &'static str,
}

/// A message type's own fields (the `IndividualTypeDescription`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeDescription {
    /// `package/msg/Name`.
    pub name: &'static str,
    /// Its fields, in order.
    pub fields: &'static [Field],
}

const fn field(name: &'static str, type_id: u8) -> Field {
    Field {
        name,
        type_id,
        nested: "",
    }
}

const fn nested(name: &'static str, nested: &'static str) -> Field {
    Field {
        name,
        type_id: type_id::NESTED,
        nested,
    }
}

/// Every type the messages of [`super::msg`] need, from their `.msg` files.
pub const TYPES: &[TypeDescription] = &[
    TypeDescription {
        name: "builtin_interfaces/msg/Time",
        fields: &[
            field("sec", type_id::INT32),
            field("nanosec", type_id::UINT32),
        ],
    },
    TypeDescription {
        name: "std_msgs/msg/Header",
        fields: &[
            nested("stamp", "builtin_interfaces/msg/Time"),
            field("frame_id", type_id::STRING),
        ],
    },
    TypeDescription {
        name: "std_msgs/msg/String",
        fields: &[field("data", type_id::STRING)],
    },
    TypeDescription {
        name: "sensor_msgs/msg/JointState",
        fields: &[
            nested("header", "std_msgs/msg/Header"),
            field("name", type_id::STRING_UNBOUNDED_SEQUENCE),
            field("position", type_id::DOUBLE_UNBOUNDED_SEQUENCE),
            field("velocity", type_id::DOUBLE_UNBOUNDED_SEQUENCE),
            field("effort", type_id::DOUBLE_UNBOUNDED_SEQUENCE),
        ],
    },
    TypeDescription {
        name: "geometry_msgs/msg/Point",
        fields: &[
            field("x", type_id::DOUBLE),
            field("y", type_id::DOUBLE),
            field("z", type_id::DOUBLE),
        ],
    },
    TypeDescription {
        name: "geometry_msgs/msg/Quaternion",
        fields: &[
            field("x", type_id::DOUBLE),
            field("y", type_id::DOUBLE),
            field("z", type_id::DOUBLE),
            field("w", type_id::DOUBLE),
        ],
    },
    TypeDescription {
        name: "geometry_msgs/msg/Pose",
        fields: &[
            nested("position", "geometry_msgs/msg/Point"),
            nested("orientation", "geometry_msgs/msg/Quaternion"),
        ],
    },
    TypeDescription {
        name: "geometry_msgs/msg/PointStamped",
        fields: &[
            nested("header", "std_msgs/msg/Header"),
            nested("point", "geometry_msgs/msg/Point"),
        ],
    },
    TypeDescription {
        name: "geometry_msgs/msg/PoseStamped",
        fields: &[
            nested("header", "std_msgs/msg/Header"),
            nested("pose", "geometry_msgs/msg/Pose"),
        ],
    },
];

/// A type this module has no description of.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no type description of `{0}`")]
pub struct UnknownType(pub String);

fn description(name: &str) -> Result<&'static TypeDescription, UnknownType> {
    TYPES
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| UnknownType(name.to_string()))
}

/// `s` as a JSON string (the names here are ASCII identifiers; quotes and
/// backslashes are escaped all the same).
fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c => out.push(c),
        }
    }
    out.push('"');
}

fn json_individual(out: &mut String, t: &TypeDescription) {
    out.push_str("{\"type_name\": ");
    json_string(out, t.name);
    out.push_str(", \"fields\": [");
    for (i, f) in t.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_string(out, f.name);
        out.push_str(&format!(
            ", \"type\": {{\"type_id\": {}, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": ",
            f.type_id
        ));
        json_string(out, f.nested);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// The hashed JSON of `type_name`: its description and every type it
/// refers to, directly or not, sorted by name.
pub fn hashable_json(type_name: &str) -> Result<String, UnknownType> {
    let top = description(type_name)?;
    let mut referenced: Vec<&'static TypeDescription> = Vec::new();
    let mut queue: Vec<&str> = top.fields.iter().map(|f| f.nested).collect();
    while let Some(name) = queue.pop() {
        if name.is_empty() || referenced.iter().any(|t| t.name == name) {
            continue;
        }
        let t = description(name)?;
        referenced.push(t);
        queue.extend(t.fields.iter().map(|f| f.nested));
    }
    referenced.sort_by_key(|t| t.name);
    let mut out = String::from("{\"type_description\": ");
    json_individual(&mut out, top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, t) in referenced.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        json_individual(&mut out, t);
    }
    out.push_str("]}");
    Ok(out)
}

/// The RIHS01 hash of `type_name`: `RIHS01_` and 64 hex digits.
pub fn rihs01(type_name: &str) -> Result<String, UnknownType> {
    let digest = Sha256::digest(hashable_json(type_name)?.as_bytes());
    let mut out = String::from("RIHS01_");
    for b in digest {
        out.push_str(&format!("{b:02x}"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_known_hashes() {
        // Published values: the two, the others as rmw_zenoh's
        // design document and generated rosidl sources give them.
        for (ty, want) in [
            (
                "sensor_msgs/msg/JointState",
                "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
            ),
            (
                "geometry_msgs/msg/PointStamped",
                "RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897",
            ),
            (
                "std_msgs/msg/String",
                "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
            ),
            (
                "builtin_interfaces/msg/Time",
                "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
            ),
            (
                "geometry_msgs/msg/Point",
                "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
            ),
            (
                "geometry_msgs/msg/Quaternion",
                "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
            ),
        ] {
            assert_eq!(rihs01(ty).as_deref(), Ok(want), "{ty}");
        }
        assert!(rihs01("nope/msg/Nope").is_err());
    }
}
