//! The ROS 2 messages armctl publishes and subscribes to, with their CDR
//! form. Field order and types are those of the `.msg` definitions
//! (`sensor_msgs`, `geometry_msgs`, `std_msgs`, `builtin_interfaces`).

use super::cdr::{CdrError, CdrReader, CdrWriter};

/// A ROS 2 message type.
pub trait Message: Sized {
    /// The ROS type name, `package/msg/Name`.
    const TYPE: &'static str;

    /// Writes the fields, in order.
    fn write(&self, w: &mut CdrWriter);

    /// Reads the fields, in order.
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;

    /// The message as a CDR payload.
    fn to_cdr(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.write(&mut w);
        w.into_bytes()
    }

    /// The message from a CDR payload.
    fn from_cdr(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(bytes)?;
        Self::read(&mut r)
    }
}

/// The type name as DDS (and so rmw_zenoh) spells it:
/// `sensor_msgs/msg/JointState` is `sensor_msgs::msg::dds_::JointState_`.
pub fn dds_type_name(ros_type: &str) -> String {
    match ros_type.rsplit_once('/') {
        Some((path, name)) => format!("{}::dds_::{name}_", path.replace('/', "::")),
        None => format!("{ros_type}_"),
    }
}

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, below 10⁹.
    pub nanosec: u32,
}

impl Time {
    /// The time as nanoseconds since the epoch.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// A time from nanoseconds since the epoch (saturating past 2038's
    /// 32-bit seconds).
    pub fn from_nanos(ns: i64) -> Time {
        let sec = ns.div_euclid(1_000_000_000);
        Time {
            sec: i32::try_from(sec).unwrap_or(if sec < 0 { i32::MIN } else { i32::MAX }),
            nanosec: u32::try_from(ns.rem_euclid(1_000_000_000)).unwrap_or(0),
        }
    }
}

impl Message for Time {
    const TYPE: &'static str = "builtin_interfaces/msg/Time";
    fn write(&self, w: &mut CdrWriter) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Time {
            sec: r.i32("stamp.sec")?,
            nanosec: r.u32("stamp.nanosec")?,
        })
    }
}

/// `std_msgs/msg/Header`: when, and in which frame.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

impl Message for Header {
    const TYPE: &'static str = "std_msgs/msg/Header";
    fn write(&self, w: &mut CdrWriter) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Header {
            stamp: Time::read(r)?,
            frame_id: r.string("header.frame_id")?,
        })
    }
}

/// `sensor_msgs/msg/JointState`: joints by name, with position (rad),
/// velocity (rad/s) and effort, each list empty or as long as `name`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// The joints' names.
    pub name: Vec<String>,
    /// Positions, radians.
    pub position: Vec<f64>,
    /// Velocities, radians per second.
    pub velocity: Vec<f64>,
    /// Efforts (armctl: the servo's current, amperes).
    pub effort: Vec<f64>,
}

impl Message for JointState {
    const TYPE: &'static str = "sensor_msgs/msg/JointState";
    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.strings(&self.name);
        w.f64s(&self.position);
        w.f64s(&self.velocity);
        w.f64s(&self.effort);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(JointState {
            header: Header::read(r)?,
            name: r.strings("name")?,
            position: r.f64s("position")?,
            velocity: r.f64s("velocity")?,
            effort: r.f64s("effort")?,
        })
    }
}

/// `geometry_msgs/msg/Point`, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres.
    pub z: f64,
}

impl Message for Point {
    const TYPE: &'static str = "geometry_msgs/msg/Point";
    fn write(&self, w: &mut CdrWriter) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Point {
            x: r.f64("point.x")?,
            y: r.f64("point.y")?,
            z: r.f64("point.z")?,
        })
    }
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity, as the `.msg` default (`w = 1`).
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

impl Message for Quaternion {
    const TYPE: &'static str = "geometry_msgs/msg/Quaternion";
    fn write(&self, w: &mut CdrWriter) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
        w.f64(self.w);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Quaternion {
            x: r.f64("orientation.x")?,
            y: r.f64("orientation.y")?,
            z: r.f64("orientation.z")?,
            w: r.f64("orientation.w")?,
        })
    }
}

/// `geometry_msgs/msg/Pose`: a position and an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Where, metres.
    pub position: Point,
    /// Which way turned.
    pub orientation: Quaternion,
}

impl Message for Pose {
    const TYPE: &'static str = "geometry_msgs/msg/Pose";
    fn write(&self, w: &mut CdrWriter) {
        self.position.write(w);
        self.orientation.write(w);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Pose {
            position: Point::read(r)?,
            orientation: Quaternion::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/PointStamped`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The point.
    pub point: Point,
}

impl Message for PointStamped {
    const TYPE: &'static str = "geometry_msgs/msg/PointStamped";
    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.point.write(w);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(PointStamped {
            header: Header::read(r)?,
            point: Point::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl Message for PoseStamped {
    const TYPE: &'static str = "geometry_msgs/msg/PoseStamped";
    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.pose.write(w);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(PoseStamped {
            header: Header::read(r)?,
            pose: Pose::read(r)?,
        })
    }
}

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl Message for StringMsg {
    const TYPE: &'static str = "std_msgs/msg/String";
    fn write(&self, w: &mut CdrWriter) {
        w.string(&self.data);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(StringMsg {
            data: r.string("data")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names() {
        assert_eq!(
            dds_type_name(JointState::TYPE),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            dds_type_name(StringMsg::TYPE),
            "std_msgs::msg::dds_::String_"
        );
    }

    #[test]
    fn a_joint_state_round_trips_and_a_cut_one_is_refused() {
        let js = JointState {
            header: Header {
                stamp: Time {
                    sec: 7,
                    nanosec: 500,
                },
                frame_id: "base_link".into(),
            },
            name: vec!["waist".into(), "shoulder".into()],
            position: vec![0.5, -1.25],
            velocity: vec![0.0, 0.1],
            effort: vec![],
        };
        let bytes = js.to_cdr();
        assert_eq!(JointState::from_cdr(&bytes), Ok(js));
        for cut in 0..bytes.len() {
            assert!(JointState::from_cdr(&bytes[..cut]).is_err(), "cut at {cut}");
        }
    }

    #[test]
    fn time_from_nanos() {
        let t = Time::from_nanos(-1);
        assert_eq!((t.sec, t.nanosec), (-1, 999_999_999));
        assert_eq!(t.as_nanos(), -1);
    }
}
