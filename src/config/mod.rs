//! Loading an arm (or a whole body) from TOML.
//!
//! Loading happens in two steps: serde reads the file into structs that
//! mirror it (rejecting unknown keys and wrong types), then
//! [`Skeleton::from_specs`] and the checks here turn those into domain types.
//! Every error names the file, the line and column, the key and the rule.
//!
//! Frames: a config's world frame is the arm's base frame, following ROS
//! REP 103 (x forward, y left, z up, metres). Inside, each joint keeps the
//! paper's local convention (its bone along local +Y).

mod build;
pub mod edit;
mod error;
mod gripper;
mod lerobot_import;
mod raw;
mod servo_ids;
mod setup_targets;
mod span;

pub use error::{ConfigError, Invalid};

use crate::ik::{Chain, ChainError};
use crate::skeleton::{Frame, Frames, JointId, Skeleton, Tool};
use glam::DVec3;
pub use gripper::{GripGoalError, GripperConfig, OpeningMap};
pub use lerobot_import::{LeRobotCalibration, LeRobotImportError};
pub use servo_ids::{NamedServo, NoServoFor};
use span::{line_column, offset_of, KeyPath, Seg};
use std::path::{Path, PathBuf};

/// The largest tolerance a config or `--tolerance-mm` may ask for,
/// millimetres: past a few centimetres "reached" stops meaning anything.
pub const MAX_TOLERANCE_MM: f64 = 100.0;

/// Which DOFs the IK may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
pub enum MovableRule {
    /// Every DOF (a simulated body: the whole body may join a far reach).
    All,
    /// Only DOFs with a servo (a physical arm).
    ServoDriven,
}

impl TryFrom<String> for MovableRule {
    type Error = String;

    fn try_from(name: String) -> Result<MovableRule, String> {
        [MovableRule::All, MovableRule::ServoDriven]
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| format!("must be \"all\" or \"servo-driven\", got \"{name}\""))
    }
}

impl MovableRule {
    /// The name used in config files.
    pub fn name(self) -> &'static str {
        match self {
            MovableRule::All => "all",
            MovableRule::ServoDriven => "servo-driven",
        }
    }
}

/// `[ik]`: what the solvers work on by default.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSettings {
    /// The joint that carries the end effector E.
    pub effector: JointId,
    /// The effector frame in that joint's frame (`tool_m`, `tool_rpy_deg`):
    /// its origin is E; by default the tip of the joint's bone.
    pub tool: Tool,
    /// The aim goal's pointing axis in the effector joint's frame (unit).
    pub pointer_local: DVec3,
    /// Default tolerance, metres.
    pub tolerance_m: f64,
    /// Default pass budget.
    pub max_passes: u32,
    /// Which DOFs may move.
    pub movable: MovableRule,
}

impl IkSettings {
    /// The effector frame among `frames` (of a pose of the config's
    /// skeleton): E and the tool's orientation, world coordinates.
    pub fn effector_frame(&self, frames: &Frames) -> Frame {
        self.tool.frame_in(frames, self.effector)
    }

    /// The end effector E among `frames`.
    pub fn effector_m(&self, frames: &Frames) -> DVec3 {
        self.effector_frame(frames).position_m
    }
}

/// Where the servos are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Port {
    /// The simulated bus: no hardware needed.
    Simulated,
    /// A serial device, e.g. `/dev/ttyUSB0`.
    Device(String),
}

/// The fastest any DOF of a leader may move between two readings and
/// still be followed, rad/s, unless `[teleop] max_leader_speed_dps` says
/// otherwise: 1432 °/s (a hand moves a leader well under 0.25 rad in
/// 10 ms).
pub const DEFAULT_MAX_LEADER_SPEED_RAD_S: f64 = 25.0;

/// The largest `[teleop] max_leader_speed_dps`: 90° in 10 ms.
pub const MAX_LEADER_SPEED_DPS: f64 = 9000.0;

/// `[teleop]`: how this arm follows a leader (`armctl teleop`).
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopConfig {
    /// The ease to the leader's pose at the start takes at least this long,
    /// seconds (`ease_s`; without it, as fast as 0.5 rad/s allows).
    pub ease_s: Option<f64>,
    /// A leader DOF moving faster than this between two readings is a
    /// jump, not followed until its readings agree again, rad/s
    /// (`max_leader_speed_dps`; [`DEFAULT_MAX_LEADER_SPEED_RAD_S`] without).
    pub max_leader_speed_rad_s: f64,
    /// This arm's DOFs and the leader's DOF each follows, where the names
    /// differ (`map = { this_dof = "leader_dof" }`).
    pub map: Vec<(String, String)>,
    /// A leader arm's (`role = "leader"`): while it leads, its servos hold
    /// where the hand leaves them at this current, milliamperes
    /// (`hold_current_ma`: current-based position control, the goal
    /// following the hand), so it carries its own weight; `None`: limp.
    pub hold_current_ma: Option<f64>,
}

/// The most a leader's hold current may be, milliamperes: enough to carry
/// a small arm's weight, little enough that a hand overpowers it.
pub const MAX_HOLD_CURRENT_MA: f64 = 1000.0;

/// What the arm is for (`role`).
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Role {
    /// Driven by armctl (the default).
    #[default]
    Follower,
    /// Moved by hand, as teleoperation's leader arm: its servos stay limp
    /// (armctl's commands that drive an arm refuse it; `torque on` is the
    /// explicit way to make it hold).
    Leader,
}

impl Role {
    /// Its name in a config.
    pub fn name(self) -> &'static str {
        match self {
            Role::Follower => "follower",
            Role::Leader => "leader",
        }
    }
}

/// `[bus]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusConfig {
    /// The port.
    pub port: Port,
    /// The protocol its servos speak (`[bus] family`, default Dynamixel):
    /// one family a bus.
    pub family: crate::servo::Protocol,
    /// Baud rate, one of the family's ([`crate::servo::Protocol::bauds`]).
    pub baud: u32,
    /// Extra attempts after a timeout or a corrupted reply.
    pub retries: u32,
    /// The Return Delay Time `armctl setup` gives servos with none of their own, µs.
    pub return_delay_us: u16,
    /// Hold CPUs awake while the bus is open, as `--low-latency` does.
    pub low_latency: bool,
}

/// `[motion]`: how fast the servos may move, for smooth moves.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionConfig {
    /// Profile Velocity, degrees per second of the servo shaft.
    pub max_velocity_dps: f64,
    /// Profile Acceleration, degrees per second².
    pub max_acceleration_dps2: f64,
    /// The deceleration of a controlled stop, degrees per second² (by
    /// default, from `max_velocity_dps` to rest in
    /// [`MotionConfig::DEFAULT_STOP_S`]).
    pub stop_deceleration_dps2: f64,
}

impl MotionConfig {
    /// How long a stop from the profile velocity takes when the config
    /// names no deceleration, seconds.
    pub const DEFAULT_STOP_S: f64 = 0.1;

    /// The stop deceleration in the family's Profile Acceleration units,
    /// rounded up (a stop never softer than asked).
    pub fn stop_deceleration_units(&self, t: &crate::servo::ControlTable) -> u32 {
        (self.stop_deceleration_dps2 / t.dps2_per_acceleration_unit())
            .ceil()
            .clamp(1.0, f64::from(t.profile_acceleration_max_units)) as u32
    }

    /// Profile Velocity in the family's units (X series: 0.229 rev/min =
    /// 1.374 °/s), rounded, at least 1.
    pub fn profile_velocity_units(&self, t: &crate::servo::ControlTable) -> u32 {
        (self.max_velocity_dps / t.dps_per_velocity_unit())
            .round()
            .clamp(1.0, f64::from(t.profile_velocity_max_units)) as u32
    }

    /// Profile Acceleration in the family's units (X series: 214.577
    /// rev/min² = 21.4577 °/s²), rounded, at least 1.
    pub fn profile_acceleration_units(&self, t: &crate::servo::ControlTable) -> u32 {
        (self.max_acceleration_dps2 / t.dps2_per_acceleration_unit())
            .round()
            .clamp(1.0, f64::from(t.profile_acceleration_max_units)) as u32
    }
}

/// A loaded, checked config.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmConfig {
    /// The arm's name.
    pub name: String,
    /// What it is for: driven, or moved by hand (`role = "leader"`).
    pub role: Role,
    /// The file it came from.
    pub path: PathBuf,
    /// The skeleton.
    pub skeleton: Skeleton,
    /// Which servo drives which DOF (calibration applied).
    pub actuators: crate::actuators::Actuators,
    /// IK defaults.
    pub ik: IkSettings,
    /// The bus.
    pub bus: BusConfig,
    /// Motion limits.
    pub motion: MotionConfig,
    /// Where the calibration file is (or would be).
    pub calibration_path: PathBuf,
    /// The calibration applied, if the file exists.
    pub calibration: Option<crate::calibration::Calibration>,
    /// Each servo DOF's zero offset as the config file gives it, before
    /// any calibration: where the DOF's zero lies from the servo's centre.
    pub configured_zero_ticks: std::collections::BTreeMap<String, i32>,
    /// The gripper, if the arm has one.
    pub gripper: Option<GripperConfig>,
    /// Keep-out zones (`[workspace]`).
    pub workspace: crate::workspace::Workspace,
    /// How far targets may be (`[workspace] max_target_m`, `max_aim_m`):
    /// farther ones are refused as typos before anything moves.
    pub target_bound: crate::workspace::TargetBound,
    /// How it follows a leader arm (`[teleop]`).
    pub teleop: TeleopConfig,
    /// The frame ROS 2 targets must be given in (`[ros] base_frame`,
    /// `base_link` unless the config names another).
    pub ros_base_frame: String,
}

impl ArmConfig {
    /// Reads and checks a config file (and the calibration file beside it,
    /// if there is one).
    ///
    /// ```
    /// let config = armctl::config::ArmConfig::load("config/arm.toml".as_ref())?;
    /// assert_eq!(config.skeleton.dofs().len(), 7);
    /// // A broken rule names the file, line, column and key.
    /// let text = std::fs::read_to_string("config/arm.toml").unwrap_or_default();
    /// let bad = armctl::config::ArmConfig::from_toml(
    ///     &text.replacen("length_m = ", "length_m = -", 1),
    ///     "bad.toml".as_ref(),
    /// );
    /// let message = bad.err().map(|e| e.to_string()).unwrap_or_default();
    /// assert!(message.starts_with("bad.toml:"), "{message}");
    /// assert!(message.contains("bone.length_m`: must be a length"), "{message}");
    /// # Ok::<(), armctl::config::ConfigError>(())
    /// ```
    pub fn load(path: &Path) -> Result<ArmConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        ArmConfig::from_toml(&text, path)
    }

    /// Checks config text; `path` is only used in messages.
    pub fn from_toml(text: &str, path: &Path) -> Result<ArmConfig, ConfigError> {
        ArmConfig::from_toml_with(text, path, None)
    }

    /// The config as it would be with `calibration` in place of its
    /// calibration file: whether a calibration about to be written fits
    /// (every limit a position of its servo), before it is written.
    pub fn with_calibration(
        &self,
        calibration: &crate::calibration::Calibration,
    ) -> Result<ArmConfig, ConfigError> {
        let text = std::fs::read_to_string(&self.path).map_err(|source| ConfigError::Read {
            file: self.path.clone(),
            source,
        })?;
        ArmConfig::from_toml_with(&text, &self.path, Some(calibration))
    }

    /// [`ArmConfig::from_toml`], the calibration given or (`None`) read
    /// from its file.
    fn from_toml_with(
        text: &str,
        path: &Path,
        calibration: Option<&crate::calibration::Calibration>,
    ) -> Result<ArmConfig, ConfigError> {
        let invalid = |offset: usize, key: Option<&KeyPath>, rule: String| {
            let (line, column) = line_column(text, offset);
            let (key, key_path) = match key {
                Some(k) if !k.0.is_empty() => (span::named(text, k), k.to_string()),
                Some(_) => ("(top level)".to_string(), "(top level)".to_string()),
                None => ("(syntax)".to_string(), "(syntax)".to_string()),
            };
            ConfigError::Invalid(Box::new(Invalid {
                file: path.to_path_buf(),
                line,
                column,
                key,
                path: key_path,
                rule: span::plain_types(&rule),
            }))
        };
        let de = toml::de::Deserializer::parse(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            invalid(offset, None, e.message().trim().to_string())
        })?;
        let raw: raw::RawConfig = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = key_path_of(e.path());
            let inner = e.into_inner();
            let offset = inner
                .span()
                .map_or_else(|| offset_of(text, &key), |s| s.start);
            invalid(offset, Some(&key), inner.message().trim().to_string())
        })?;
        build::build(raw, path.to_path_buf(), calibration).map_err(|e| match e {
            build::BuildError::Config((key, rule)) => {
                invalid(offset_of(text, &key), Some(&key), rule)
            }
            build::BuildError::Calibration(c) => calibration_invalid(c),
        })
    }

    /// The chain from the configured effector to the root.
    pub fn chain(&self) -> Result<Chain, ChainError> {
        Chain::new(
            &self.skeleton,
            self.ik.effector,
            &self.ik.tool,
            self.ik.pointer_local,
        )
    }

    /// The arm's servos as the servo layer drives them: each with its DOF,
    /// the DOF's limits and the Min/Max Position Limit they make, in DOF
    /// order.
    pub fn arm_servos(&self) -> Vec<crate::servo::ArmServo> {
        let sk = &self.skeleton;
        self.actuators
            .iter()
            .map(|a| {
                let d = sk.dof(a.dof);
                crate::servo::ArmServo {
                    dof: a.dof,
                    dof_name: d.name.clone(),
                    joint: sk.joint(d.joint).name.clone(),
                    spec: a.servo.clone(),
                    joint_limits: d.limits,
                    limits_ticks: crate::servo::limits::servo_limits(&a.servo, d.limits),
                }
            })
            .collect()
    }

    /// How the servo layer drives this arm.
    pub fn arm_options(&self) -> crate::servo::ArmOptions {
        let t = self.servo_table();
        crate::servo::ArmOptions {
            retries: self.bus.retries,
            profile_velocity: self.motion.profile_velocity_units(t),
            profile_acceleration: self.motion.profile_acceleration_units(t),
            stop_deceleration: self.motion.stop_deceleration_units(t),
        }
    }

    /// The control table of the arm's servos' family (one family a bus;
    /// the `[bus] family`'s for a config that drives no servo).
    pub fn servo_table(&self) -> &'static crate::servo::ControlTable {
        self.actuators
            .iter()
            .next()
            .map_or(self.bus.family.table(), |a| a.servo.table())
    }

    /// Where the arm posed as `pose` enters a keep-out zone, if it does.
    pub fn intrusion(
        &self,
        pose: &crate::skeleton::JointAngles,
    ) -> Option<crate::workspace::Intrusion> {
        self.intrusion_with(pose, &mut crate::skeleton::Frames::default())
    }

    /// [`ArmConfig::intrusion`], the arm's frames worked out in `frames`
    /// (its buffers reused: a control cycle's check allocates nothing while
    /// the pose keeps out).
    pub fn intrusion_with(
        &self,
        pose: &crate::skeleton::JointAngles,
        frames: &mut crate::skeleton::Frames,
    ) -> Option<crate::workspace::Intrusion> {
        if self.workspace.is_empty() {
            return None;
        }
        self.skeleton.forward_into(pose, frames);
        self.workspace
            .intrusion(&self.skeleton, frames, self.ik.effector, &self.ik.tool)
    }

    /// Whether `pose` keeps every point of the arm out of the keep-out
    /// zones: the `admits` check to hand a solver's `solve`.
    pub fn keeps_out(&self, pose: &crate::skeleton::JointAngles) -> bool {
        self.intrusion(pose).is_none()
    }

    /// Which way the tool point goes for a small turn of `dof` by
    /// `step_rad` from `pose`, in words ("the hand up and forward"): what
    /// `calibrate check` asks the person to see.
    pub fn hand_moves(
        &self,
        pose: &crate::skeleton::JointAngles,
        dof: crate::skeleton::DofId,
        step_rad: f64,
    ) -> String {
        let sk = &self.skeleton;
        let mut moved = pose.clone();
        moved.set(dof, pose.get(dof) + step_rad);
        let e = |p: &crate::skeleton::JointAngles| self.ik.effector_m(&sk.forward(p));
        let d = e(&moved) - e(pose);
        let len = d.length().max(1e-12);
        let mut words = Vec::new();
        for (v, pos, neg) in [
            (d.x, "forward", "back"),
            (d.y, "left", "right"),
            (d.z, "up", "down"),
        ] {
            if v.abs() > 0.3 * len {
                words.push(if v > 0.0 { pos } else { neg });
            }
        }
        if words.is_empty() {
            "(it turns the hand about itself)".to_string()
        } else {
            format!("the hand {}", words.join(" and "))
        }
    }

    /// The calibration to edit: the one loaded with the config, or a new
    /// one at its path.
    pub fn calibration_to_edit(&self) -> crate::calibration::Calibration {
        self.calibration
            .clone()
            .unwrap_or_else(|| crate::calibration::Calibration::new(self.calibration_path.clone()))
    }

    /// The chain from another effector joint to the root.
    pub fn chain_to(&self, effector: JointId) -> Result<Chain, ChainError> {
        let tool = if effector == self.ik.effector {
            self.ik.tool
        } else {
            Tool::tip_of(&self.skeleton, effector)
        };
        Chain::new(&self.skeleton, effector, &tool, self.ik.pointer_local)
    }
}

/// A calibration error, located in the calibration file.
fn calibration_invalid(e: crate::calibration::CalibrationError) -> ConfigError {
    let text = std::fs::read_to_string(&e.path).unwrap_or_default();
    let mut key = KeyPath::default();
    for part in e.key.split('.') {
        match part.split_once('[') {
            Some((name, rest)) => {
                key = key.key(name);
                if let Ok(i) = rest.trim_end_matches(']').parse() {
                    key = key.index(i);
                }
            }
            None => key = key.key(part),
        }
    }
    let (line, column) = line_column(&text, offset_of(&text, &key));
    ConfigError::Calibration(Box::new(Invalid {
        file: e.path,
        line,
        column,
        path: e.key.clone(),
        key: e.key,
        rule: e.rule,
    }))
}

fn key_path_of(path: &serde_path_to_error::Path) -> KeyPath {
    KeyPath(
        path.iter()
            .filter_map(|seg| match seg {
                serde_path_to_error::Segment::Seq { index } => Some(Seg::Index(*index)),
                serde_path_to_error::Segment::Map { key } => Some(Seg::Key(key.clone())),
                _ => None,
            })
            .collect(),
    )
}

/// Why `model` cannot be on a bus of `family`.
pub(crate) fn family_rule(
    model: crate::servo::ServoModel,
    family: crate::servo::Protocol,
) -> String {
    let speaks = model.table().protocol;
    format!(
        "the {model} speaks the {speaks} protocol, but [bus] family is \"{family}\": one family a bus (set family = \"{speaks}\", or use a {family} servo)"
    )
}
