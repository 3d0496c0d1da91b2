//! The arm on a bus: connect (ping, check models, write position limits and
//! motion profiles), command goals in one Sync Write, read positions in one
//! Sync Read, and watch for faults.

use super::bus::{BusError, BusFailure, ErrorKind, ServoBus, SyncReplies};
use super::limits::{clamp_goal, ClampedGoal};
use super::registers::Register;
use super::table::{ControlTable, X_SERIES};
use super::ServoSpec;
use crate::skeleton::{DofId, JointAngles, Limits};
use std::time::Duration;

mod connect;
mod eeprom;
mod grip;
mod motion;
mod shadows;
mod stop;
mod watch;

pub use motion::{Motion, ServoMotion};
pub use stop::Halt;
pub use watch::HEALTH_CHECK_PERIOD;

/// One servo of the arm, with what the controller needs of its DOF.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct ArmServo {
    /// The DOF it drives.
    pub dof: DofId,
    /// The DOF's name.
    pub dof_name: String,
    /// The joint's name.
    pub joint: String,
    /// The servo.
    pub spec: ServoSpec,
    /// The DOF's joint limits.
    pub joint_limits: Limits,
    /// Min/Max Position Limit, ticks: the joint range in whole ticks.
    pub limits_ticks: (i64, i64),
}

/// How the arm is driven.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArmOptions {
    /// Extra attempts after a timeout or a corrupted reply.
    pub retries: u32,
    /// Profile Velocity written to every servo, 0.229 rev/min units.
    pub profile_velocity: u32,
    /// Profile Acceleration written to every servo, 214.577 rev/min² units.
    pub profile_acceleration: u32,
    /// The deceleration of a controlled stop ([`Arm::stop`]), Profile
    /// Acceleration units.
    pub stop_deceleration: u32,
}

impl ArmOptions {
    /// The stop deceleration, Profile Acceleration units (X series), that
    /// brings a servo from `profile_velocity` (its units) to rest within
    /// `within_s` seconds: rounded up, at least 1.
    pub fn stop_deceleration_for(profile_velocity: u32, within_s: f64) -> u32 {
        let t = &X_SERIES;
        let dps = f64::from(profile_velocity) * t.dps_per_velocity_unit();
        let units = dps / within_s.max(1e-3) / t.dps2_per_acceleration_unit();
        (units.ceil() as u32).clamp(1, t.profile_acceleration_max_units)
    }
}

impl Default for ArmOptions {
    /// What a config that says nothing gets: 2 retries, Profile Velocity
    /// 66 (≈ 90 °/s), Profile Acceleration 17 (≈ 360 °/s²) and a stop from
    /// that velocity to rest within 100 ms (43, ≈ 923 °/s²).
    fn default() -> ArmOptions {
        ArmOptions {
            retries: 2,
            profile_velocity: 66,
            profile_acceleration: 17,
            stop_deceleration: ArmOptions::stop_deceleration_for(66, 0.1),
        }
    }
}

/// A servo with a hardware error.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HardwareFault {
    /// Its id.
    pub id: u8,
    /// Its DOF.
    pub dof: String,
    /// Hardware Error Status.
    pub flags: u8,
    /// The names of the bits set, as its family's table names them.
    pub names: Vec<&'static str>,
}

impl std::fmt::Display for HardwareFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "servo {} ({}): {} (0x{:02X})",
            self.id,
            self.dof,
            self.names.join(", "),
            self.flags
        )
    }
}

/// What would fix an [`ArmError`], for a program or a command line to say
/// in its own words (the error's text names no command).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Hint {
    /// Reboot the servos that report a hardware error (after looking at
    /// why): [`Arm::reboot`].
    Reboot,
    /// Switch torque off so EEPROM can be written: [`Arm::set_torque`].
    TorqueOff,
    /// Set up this DOF's servos again (its shadow to follow its primary).
    SetUp {
        /// The DOF.
        dof: String,
    },
}

/// Why the arm could not do what was asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ArmError {
    /// A configured servo does not answer.
    #[error("servo {id} ({dof}, joint {joint}) does not answer")]
    Missing {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Its joint.
        joint: String,
        /// The bus's error, when one said so.
        #[source]
        source: Option<BusFailure>,
    },
    /// A servo is not the model the config says.
    #[error(
        "servo {id} ({dof}) is {} where the config says {expected} (model {expected_number})",
        crate::servo::ServoModel::describe_number(*.found)
    )]
    ModelMismatch {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The model configured.
        expected: String,
        /// Its model number.
        expected_number: u16,
        /// The model number reported.
        found: u16,
    },
    /// An operation failed for good (after the retries).
    #[error("{op} {}failed after {attempts} attempt(s): {kind}", .id.map(|i| format!("of servo {i} {}", .dof.as_deref().map(|d| format!("({d}) ")).unwrap_or_default())).unwrap_or_default())]
    Bus {
        /// The operation.
        op: String,
        /// The servo, if one.
        id: Option<u8>,
        /// Its DOF.
        dof: Option<String>,
        /// The kind of failure.
        kind: ErrorKind,
        /// Attempts made.
        attempts: u32,
        /// The bus's error of the last attempt (`None` when armctl found
        /// the failure itself).
        #[source]
        source: Option<BusFailure>,
    },
    /// Servos report hardware errors; nothing moves until they are rebooted.
    #[error("hardware error on {}; nothing moves until a reboot clears it", .0.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("; "))]
    Hardware(Vec<HardwareFault>),
    /// Position limits differ from the config and torque is on, so they
    /// cannot be written (EEPROM).
    #[error("servo {id} ({dof}): its position limits ({found:?}) differ from the config ({wanted:?}) and torque is on; switch torque off so they can be written")]
    LimitsNeedTorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Limits in the servo.
        found: (i64, i64),
        /// Limits the config asks for.
        wanted: (i64, i64),
    },
    /// An EEPROM setting (Drive Mode, Operating Mode, Homing Offset)
    /// differs from the config's and torque is on, so it cannot be written.
    #[error("servo {id} ({dof}): its {setting} is {found}, the config wants {wanted}, and torque is on; switch torque off so it can be written")]
    SettingNeedsTorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The control-table item.
        setting: &'static str,
        /// The value in the servo.
        found: i64,
        /// The value the config (or calibration) asks for.
        wanted: i64,
    },
    /// A servo did not take a setting written to it.
    #[error("servo {id} ({dof}): its {setting} reads {found} after {wanted} was written")]
    SettingNotTaken {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The control-table item.
        setting: &'static str,
        /// What it reads.
        found: i64,
        /// What was written.
        wanted: i64,
    },
    /// A servo asked for a feature whose item its family does not have
    /// (a doubled joint in a family without Secondary ID, a current goal
    /// without Goal Current).
    #[error("servo {id} ({dof}): the {family} has no {item}, which {what} needs")]
    ItemNotInFamily {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The family's name.
        family: &'static str,
        /// The item it lacks.
        item: &'static str,
        /// What needs it.
        what: &'static str,
    },
    /// A servo asked for an operating mode its family does not have.
    #[error("servo {id} ({dof}): the {family} has no {mode} mode")]
    ModeNotInFamily {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// The family's name.
        family: &'static str,
        /// The mode asked for.
        mode: crate::servo::OperatingMode,
    },
    /// A goal that is not a finite angle; never sent.
    #[error("DOF {dof}: goal {angle_rad} rad is not a finite angle; nothing was sent")]
    BadGoal {
        /// The DOF.
        dof: String,
        /// The angle.
        angle_rad: f64,
    },
    /// A servo's torque is off though armctl switched it on: it refused
    /// (Torque Enable reads 0 right after the write) or it went off since
    /// (another program, a power dip that restarted its firmware).
    #[error("servo {id} ({dof}): torque is off, though it was switched on{}", if *.refused { " (it refused)" } else { "" })]
    TorqueOff {
        /// Its id.
        id: u8,
        /// Its DOF.
        dof: String,
        /// Whether it refused the write (rather than going off later).
        refused: bool,
    },
    /// A fault stopped the arm: every servo that still answered was
    /// brought to a controlled stop ([`Arm::stop`]).
    #[error("{}; {}", chain_text(.cause), .halt)]
    Halted {
        /// What went wrong.
        cause: Box<ArmError>,
        /// What the stop did.
        halt: Box<Halt>,
    },
    /// A doubled joint's shadow is not set up to follow its primary.
    #[error("servo {shadow} ({dof}'s shadow): its {setting} is {found}, but to follow servo {primary} it must be {wanted}; set the shadow up to follow (torque off), or fix the config's `shadow`")]
    ShadowNotSetUp {
        /// The DOF.
        dof: String,
        /// The primary's id.
        primary: u8,
        /// The shadow's id.
        shadow: u8,
        /// The control-table item.
        setting: &'static str,
        /// Its value in the shadow.
        found: i64,
        /// The value it must have.
        wanted: i64,
    },
    /// A grip was asked of an arm with no gripper.
    #[error("the config has no [gripper]")]
    NoGripper,
    /// A reply of the wrong size.
    #[error("servo {id}: {what}: expected {expected} bytes, got {got}")]
    ShortReply {
        /// Its id.
        id: u8,
        /// Which read.
        what: &'static str,
        /// Bytes expected.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
}

/// An error and its sources, joined as `anyhow` prints them (`{:#}`): the
/// cause of a halt is told whole in its one message.
fn chain_text(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

impl ArmError {
    /// The bus error kind behind this error, if one.
    pub fn kind(&self) -> Option<ErrorKind> {
        match self {
            ArmError::Bus { kind, .. } => Some(*kind),
            ArmError::Missing { .. } => Some(ErrorKind::Timeout),
            ArmError::Halted { cause, .. } => cause.kind(),
            _ => None,
        }
    }

    /// The error that started it all (for [`ArmError::Halted`], its cause).
    pub fn root(&self) -> &ArmError {
        match self {
            ArmError::Halted { cause, .. } => cause.root(),
            other => other,
        }
    }

    /// What would fix it, where there is one thing to do.
    pub fn hint(&self) -> Option<Hint> {
        match self.root() {
            ArmError::Hardware(_) => Some(Hint::Reboot),
            ArmError::LimitsNeedTorqueOff { .. } | ArmError::SettingNeedsTorqueOff { .. } => {
                Some(Hint::TorqueOff)
            }
            ArmError::ShadowNotSetUp { dof, .. } => Some(Hint::SetUp { dof: dof.clone() }),
            _ => None,
        }
    }

    /// Whether a servo is to blame: one missing, silent or garbled after
    /// the retries, the wrong model, a hardware error, torque off, limits
    /// not writable. The rest (a port that failed, a bad goal) is not.
    pub fn is_servo_fault(&self) -> bool {
        match self.root() {
            ArmError::Missing { .. }
            | ArmError::ModelMismatch { .. }
            | ArmError::Hardware(_)
            | ArmError::LimitsNeedTorqueOff { .. }
            | ArmError::SettingNeedsTorqueOff { .. }
            | ArmError::SettingNotTaken { .. }
            | ArmError::TorqueOff { .. }
            | ArmError::ShadowNotSetUp { .. }
            | ArmError::ModeNotInFamily { .. }
            | ArmError::ItemNotInFamily { .. }
            | ArmError::ShortReply { .. } => true,
            ArmError::Bus { id, kind, .. } => id.is_some() && *kind != ErrorKind::Io,
            ArmError::BadGoal { .. } | ArmError::Halted { .. } | ArmError::NoGripper => false,
        }
    }
}

/// What one command sent: per servo, in arm order, the servo and its goal.
/// Borrowed from the arm, so commanding allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandReport<'a> {
    servos: &'a [ArmServo],
    goals: &'a [ClampedGoal],
}

impl<'a> CommandReport<'a> {
    /// The goals, in arm order.
    pub fn goals(&self) -> &'a [ClampedGoal] {
        self.goals
    }

    /// Each servo with its goal, in arm order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&'a ArmServo, &'a ClampedGoal)> + 'a {
        self.servos.iter().zip(self.goals)
    }
}

/// A servo's state, as `status` shows it.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct ServoStatus {
    /// What it drives: its DOF's name (a shadow's too), or the gripper's.
    pub dof_name: String,
    /// Its DOF; `None` for the gripper.
    pub dof: Option<DofId>,
    /// Its model.
    pub model: super::ServoModel,
    /// Its bus id.
    pub id: u8,
    /// For a doubled joint's shadow, the id of the primary it follows.
    pub shadow_of: Option<u8>,
    /// Whether it is the gripper.
    pub gripper: bool,
    /// Present position, ticks.
    pub position_ticks: i64,
    /// Present position as the DOF's angle, radians.
    pub position_rad: f64,
    /// Present velocity, 0.229 rev/min units.
    pub velocity: i64,
    /// Present Current (XM/XC, model units) or Present Load (XL, 0.1 %).
    pub load: i64,
    /// Input voltage, volts.
    pub voltage_v: f64,
    /// Temperature, °C.
    pub temperature_c: i64,
    /// Hardware Error Status.
    pub hardware_error: u8,
    /// Torque Enable.
    pub torque_on: bool,
    /// Moving.
    pub moving: bool,
}

/// One servo's reading in [`Arm::status_each`]: its state, or why it could
/// not be read.
#[derive(Debug)]
pub struct ServoReading {
    /// Its bus id.
    pub id: u8,
    /// What it drives (a DOF's name, or the gripper's).
    pub dof_name: String,
    /// The model the config gives it.
    pub model: super::ServoModel,
    /// Its state, or the error reading it.
    pub status: Result<ServoStatus, ArmError>,
}

/// A servo and the Min/Max Position Limit read back after writing, ticks.
pub type WrittenLimits = (ArmServo, (i64, i64));

/// How a wait for arrival ended.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitOutcome {
    /// Every servo stopped moving.
    Arrived,
    /// The timeout passed first; the arm was brought to a controlled stop ([`Arm::stop`]).
    TimedOut,
    /// The stop flag was raised (a signal); the arm was brought to a controlled stop.
    Interrupted,
}

/// The value of `item` in one reply, or the reply's wrong size as an error.
fn decoded(item: Register, id: u8, data: &[u8]) -> Result<i64, ArmError> {
    item.decode(data).ok_or(ArmError::ShortReply {
        id,
        what: item.name,
        expected: usize::from(item.size),
        got: data.len(),
    })
}

/// The value of `item` inside a block read from `start`.
fn decoded_in(item: Register, id: u8, start: u16, block: &[u8]) -> Result<i64, ArmError> {
    ControlTable::value_in(item, start, block).ok_or(ArmError::ShortReply {
        id,
        what: item.name,
        expected: usize::from(item.address + item.size - start),
        got: block.len(),
    })
}

/// The configured arm on a bus: connect checks and sets up every servo in
/// a few sync transfers; a command is one Sync Write of clamped goals (no
/// keep-out zone checked: the `safe` module's `Mover` does that, a layer
/// above), a reading one Sync Read.
///
/// ```
/// use armctl::config::ArmConfig;
/// use armctl::connection::{open, Where};
/// use armctl::servo::Arm;
///
/// let config = ArmConfig::load("config/so101.toml".as_ref())?;
/// let connection = open(&config, &Where::Simulated, None)?;
/// let mut arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
/// // Every servo answers, in its family's protocol (Feetech's here).
/// let status = arm.status()?;
/// assert_eq!(status.len(), 5);
/// assert!(status.iter().all(|s| s.model.name() == "STS3215"));
/// // Torque on, each servo holding where it stands.
/// let here = arm.torque_on_here(&config.skeleton.home_pose())?;
/// let sent = arm.command(&here)?;
/// assert_eq!(sent.goals().len(), 5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct Arm<B: ServoBus> {
    bus: B,
    servos: Vec<ArmServo>,
    options: ArmOptions,
    /// The servos' control table (their family's).
    table: &'static ControlTable,
    faults: Vec<HardwareFault>,
    /// Per servo: whether armctl switched its torque on (and so expects it
    /// on at every health check).
    holding: Vec<bool>,
    /// Firmware Version per watched servo, from the pings at connect (0:
    /// not known).
    firmware: Vec<u8>,
    /// Every servo read for health and faults: the primaries in arm order,
    /// then the shadows.
    watched: Vec<u8>,
    /// Whether multi-servo reads go as one Fast Sync Read.
    fast: bool,
    /// The servos' ids, in arm order.
    ids: Vec<u8>,
    /// Scratch kept between calls so a control cycle allocates nothing:
    /// the last goals sent, the bytes of a Sync Write, the replies of a
    /// Sync Read.
    goals: Vec<ClampedGoal>,
    wire: Vec<u8>,
    replies: SyncReplies,
    /// The last health check's findings, per servo read.
    health: Vec<watch::Health>,
    /// The gripper, once attached (its holding flag is `holding`'s last).
    gripper: Option<crate::servo::gripper::GripperServo>,
    /// The gripper's last goal, ticks.
    gripper_goal: Option<i64>,
    /// What the last controlled stop did.
    last_stop: Option<Halt>,
    /// Whether a stop left a servo with its stop deceleration as Profile
    /// Acceleration (it was not seen at rest): the profile is written again
    /// before the next goal.
    profile_pending: bool,
    /// The Goal Current it presses with, its units (current-based position
    /// control).
    gripper_current: Option<i64>,
}

impl<B: ServoBus> Arm<B> {
    /// A bus with these servos (`ArmConfig::arm_servos`), not yet checked
    /// (for uses that must not touch the servos first, such as a reboot).
    pub fn unchecked(bus: B, servos: Vec<ArmServo>, options: ArmOptions) -> Arm<B> {
        // Every model known is of the X series; a family of its own would
        // bring its table.
        let table = servos.first().map_or(&X_SERIES, |s| s.spec.model.table());
        Arm::new(bus, servos, table).with_options(options)
    }

    /// The arm of these servos (`ArmConfig::arm_servos`) on a bus, speaking
    /// their family's control table, with [`ArmOptions::default`]; nothing
    /// is sent. [`Arm::connect`] does this and then checks and sets up the
    /// servos.
    pub fn new(bus: B, servos: Vec<ArmServo>, table: &'static ControlTable) -> Arm<B> {
        let n = servos.len();
        let mut watched: Vec<u8> = servos.iter().map(|s| s.spec.id).collect();
        watched.extend(servos.iter().filter_map(|s| s.spec.shadow.map(|sh| sh.id)));
        Arm {
            bus,
            table,
            // One flag per servo, and the last for a gripper.
            holding: vec![false; n + 1],
            firmware: vec![0; watched.len()],
            watched,
            fast: false,
            ids: servos.iter().map(|s| s.spec.id).collect(),
            goals: Vec::with_capacity(n),
            wire: Vec::with_capacity(n * 8),
            replies: SyncReplies::with_capacity(n, 8),
            health: Vec::with_capacity(n),
            gripper: None,
            gripper_goal: None,
            gripper_current: None,
            last_stop: None,
            profile_pending: false,
            servos,
            options: ArmOptions::default(),
            faults: Vec::new(),
        }
    }

    /// The same arm, driven with `options`.
    pub fn with_options(mut self, options: ArmOptions) -> Arm<B> {
        self.options = options;
        self
    }

    /// The servos' control table.
    pub fn table(&self) -> &'static ControlTable {
        self.table
    }

    /// Checks every configured servo answers and is the configured model,
    /// and reads hardware errors — writing nothing (for calibration, which
    /// must see the servos as they are).
    pub fn probe(bus: B, servos: Vec<ArmServo>, options: ArmOptions) -> Result<Arm<B>, ArmError> {
        let mut arm = Arm::unchecked(bus, servos, options);
        arm.check_presence()?;
        arm.refresh_faults()?;
        Ok(arm)
    }

    /// Writes one servo's Min and Max Position Limit from its joint limits
    /// (one write where they lie together, as in the X series).
    fn write_limits_of(&mut self, s: &ArmServo) -> Result<(), ArmError> {
        let id = s.spec.id;
        for (address, data) in self.table.limits_writes(s.limits_ticks) {
            self.write_eeprom_one("write of the position limits", id, address, &data)?;
        }
        Ok(())
    }

    /// One servo's (Min, Max) Position Limit, ticks, in one read.
    fn read_limits_of(&mut self, s: &ArmServo) -> Result<(i64, i64), ArmError> {
        let t = self.table;
        let (address, length) = t.limits_block();
        let id = s.spec.id;
        let r = self.retry("read of the position limits", Some(id), |b| {
            b.read(id, address, length)
        })?;
        Ok((
            decoded_in(t.min_position_limit, id, address, &r.data)?,
            decoded_in(t.max_position_limit, id, address, &r.data)?,
        ))
    }

    /// One Sync Read of `item` from every servo, decoded, in arm order.
    fn sync_read_item(&mut self, op: &str, item: Register) -> Result<Vec<i64>, ArmError> {
        self.read_all(op, item.address, item.size)?;
        self.replies
            .iter()
            .map(|r| decoded(item, r.id, r.data))
            .collect()
    }

    /// One multi-servo read of every servo (see [`Arm::sync_read_of`]).
    fn read_all(&mut self, op: &str, address: u16, length: u16) -> Result<(), ArmError> {
        let ids = std::mem::take(&mut self.ids);
        let read = self.sync_read_of(op, &ids, address, length);
        self.ids = ids;
        read
    }

    /// Each servo's Homing Offset, ticks (one read per servo).
    pub fn homing_offsets(&mut self) -> Result<Vec<i64>, ArmError> {
        let item = self.table.homing_offset;
        let ids: Vec<u8> = self.servos.iter().map(|s| s.spec.id).collect();
        ids.into_iter()
            .map(|id| self.read_item(id, "read of Homing Offset", item))
            .collect()
    }

    /// The Homing Offset range position control honours, ticks.
    pub fn homing_offset_max_ticks(&self) -> i64 {
        self.table.homing_offset_max_ticks
    }

    /// Present Position of every servo, raw ticks (one Sync Read).
    pub fn present_ticks(&mut self) -> Result<Vec<i64>, ArmError> {
        self.sync_read_item("sync read of Present Position", self.table.present_position)
    }

    /// Writes Min/Max Position Limit of every servo from the (calibrated)
    /// joint limits, with torque off, and reads them back.
    pub fn write_position_limits(&mut self) -> Result<Vec<WrittenLimits>, ArmError> {
        self.set_torque(false, None)?;
        let mut out = Vec::new();
        for s in self.servos.clone() {
            if !s.spec.mode.honours_position_limits() {
                continue;
            }
            self.write_limits_of(&s)?;
            let read_back = self.read_limits_of(&s)?;
            out.push((s, read_back));
        }
        Ok(out)
    }

    /// The servos, in DOF order.
    pub fn servos(&self) -> &[ArmServo] {
        &self.servos
    }

    /// The bus.
    pub fn bus(&self) -> &B {
        &self.bus
    }

    /// The bus, mutable.
    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    /// The bus, given back: the arm is done with it (nothing is sent).
    pub fn into_bus(self) -> B {
        self.bus
    }

    /// Hardware faults seen at the last check.
    pub fn faults(&self) -> &[HardwareFault] {
        &self.faults
    }

    /// The DOF name of servo `id`.
    fn dof_of(&self, id: u8) -> Option<String> {
        self.servos
            .iter()
            .find(|s| s.spec.id == id)
            .map(|s| s.dof_name.clone())
    }

    /// The ids goals go to: the arm's servos and the gripper.
    pub(super) fn driven_ids(&self) -> Vec<u8> {
        let mut ids = self.ids.clone();
        ids.extend(self.gripper.as_ref().map(|g| g.spec.id));
        ids
    }

    /// Runs `op`, trying again on timeouts and corrupted replies; a failure
    /// names `servo` (the id the operation addressed, if one) or the one
    /// the bus's error names.
    fn retry<T>(
        &mut self,
        op: &str,
        servo: Option<u8>,
        mut f: impl FnMut(&mut B) -> Result<T, B::Error>,
    ) -> Result<T, ArmError> {
        let mut attempts = 0;
        let e = loop {
            attempts += 1;
            let e = match f(&mut self.bus) {
                Ok(v) => return Ok(v),
                Err(e) => e,
            };
            if !e.kind().is_transient() || attempts > self.options.retries {
                break e;
            }
            // Late replies to this attempt must not pass for the next one's.
            if let Err(settle) = self.bus.settle() {
                break settle;
            }
        };
        let id = servo.or_else(|| e.servo());
        let dof = id
            .and_then(|id| self.servos.iter().find(|s| s.spec.id == id))
            .map(|s| s.dof_name.clone());
        Err(ArmError::Bus {
            op: op.to_string(),
            id,
            dof,
            kind: e.kind(),
            attempts,
            source: Some(BusFailure::new(e)),
        })
    }

    /// Whether every servo answers Fast Sync Read: its family has it and
    /// each pinged servo's firmware is new enough.
    pub fn supports_fast_sync_read(&self) -> bool {
        match self.table.fast_sync_read_firmware {
            Some(first) => !self.firmware.is_empty() && self.firmware.iter().all(|&f| f >= first),
            None => false,
        }
    }

    /// Reads go as one Fast Sync Read when `on` and every servo supports
    /// it ([`Arm::connect`] turns it on where they do); returns whether
    /// they now do.
    pub fn use_fast_sync_read(&mut self, on: bool) -> bool {
        self.fast = on && self.supports_fast_sync_read();
        self.fast
    }

    /// Whether reads go as one Fast Sync Read.
    pub fn uses_fast_sync_read(&self) -> bool {
        self.fast
    }

    /// One multi-servo read of `length` bytes at `address`: a Fast Sync
    /// Read where every servo supports it, a Sync Read otherwise.
    /// The replies go to the arm's buffer (`self.replies`), so this
    /// allocates nothing once the buffer has grown.
    pub(super) fn sync_read_of(
        &mut self,
        op: &str,
        ids: &[u8],
        address: u16,
        length: u16,
    ) -> Result<(), ArmError> {
        let mut out = std::mem::take(&mut self.replies);
        let read = if self.fast {
            self.retry(op, None, |b| {
                b.fast_sync_read(ids, address, length, &mut out)
            })
        } else {
            self.retry(op, None, |b| b.sync_read(ids, address, length, &mut out))
        };
        self.replies = out;
        read
    }

    /// One Sync Write of `item` to every servo, the value of each from
    /// `value(servo index)`, encoded in the arm's buffer.
    fn sync_write_all(
        &mut self,
        op: &str,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Result<(), ArmError> {
        let wire = std::mem::take(&mut self.wire);
        let sent = self.retry(op, None, |b| b.sync_write(address, length, ids, &wire));
        self.wire = wire;
        sent
    }

    /// One servo's single-item read, decoded.
    fn read_item(&mut self, id: u8, op: &str, item: Register) -> Result<i64, ArmError> {
        let r = self.retry(op, Some(id), |b| b.read(id, item.address, item.size))?;
        decoded(item, id, &r.data)
    }

    /// Writes the motion profile again where a stop left its deceleration
    /// in a servo still moving (see [`Arm::stop`]); nothing otherwise.
    pub(super) fn restore_profiles(&mut self) -> Result<(), ArmError> {
        if !self.profile_pending {
            return Ok(());
        }
        let ids = self.driven_ids();
        self.sync_write_profiles(&ids)?;
        self.profile_pending = false;
        Ok(())
    }

    /// The motion profile of the options written to every one of `ids`:
    /// one Sync Write per write of [`ControlTable::profile_writes`] (one in
    /// the X series).
    pub(super) fn sync_write_profiles(&mut self, ids: &[u8]) -> Result<(), ArmError> {
        for (address, data) in self.profile_writes() {
            self.wire.clear();
            for _ in ids {
                self.wire.extend_from_slice(&data);
            }
            let length = u16::try_from(data.len()).unwrap_or(u16::MAX);
            self.sync_write_all("sync write of the motion profile", address, length, ids)?;
        }
        Ok(())
    }

    /// One servo's motion profile as written, from the options: the
    /// writes of Profile Acceleration and Profile Velocity.
    pub(super) fn profile_writes(&self) -> Vec<(u16, Vec<u8>)> {
        self.table.profile_writes(
            i64::from(self.options.profile_acceleration),
            i64::from(self.options.profile_velocity),
        )
    }

    /// Present positions as a pose (one Sync Read); DOFs without a servo
    /// keep their value in `base`.
    pub fn read_pose(&mut self, base: &JointAngles) -> Result<JointAngles, ArmError> {
        let mut pose = base.clone();
        self.read_pose_into(&mut pose)?;
        Ok(pose)
    }

    /// [`Arm::read_pose`] into `pose`: the servos' DOFs are overwritten,
    /// the others kept. Allocates nothing (a control cycle's read).
    pub fn read_pose_into(&mut self, pose: &mut JointAngles) -> Result<(), ArmError> {
        let item = self.table.present_position;
        self.read_all("sync read of Present Position", item.address, item.size)?;
        for (s, r) in self.servos.iter().zip(self.replies.iter()) {
            let ticks = decoded(item, r.id, r.data)?;
            pose.set(s.dof, s.spec.angle_of(ticks));
        }
        Ok(())
    }

    /// Turns torque on or off on the servos with these ids (all if `None`).
    /// Switching on starts safe: each servo's Goal Position is first set to
    /// where it stands (within its limits), so a servo turned by hand while
    /// limp holds there instead of snapping back to an old goal. It is
    /// checked too: a servo whose Torque Enable still reads 0 afterwards (a
    /// hardware error's shutdown refuses it) is reported, never taken as
    /// holding.
    pub fn set_torque(&mut self, on: bool, ids: Option<&[u8]>) -> Result<(), ArmError> {
        self.switch_torque(on, ids, None)
    }

    /// Turns torque on on every driven servo as [`Arm::set_torque`] does,
    /// and returns the pose the arm stands in: the present positions read
    /// for the safe start (DOFs without a servo keep their value in
    /// `base`). What [`Arm::read_pose`] then `set_torque(true, None)` give,
    /// in one read fewer.
    pub fn torque_on_here(&mut self, base: &JointAngles) -> Result<JointAngles, ArmError> {
        let mut pose = base.clone();
        self.switch_torque(true, None, Some(&mut pose))?;
        Ok(pose)
    }

    /// [`Arm::set_torque`], the present pose read into `pose` when given.
    fn switch_torque(
        &mut self,
        on: bool,
        ids: Option<&[u8]>,
        pose: Option<&mut JointAngles>,
    ) -> Result<(), ArmError> {
        let chosen: Vec<u8> = self
            .driven_ids()
            .into_iter()
            .filter(|id| ids.is_none_or(|w| w.contains(id)))
            .collect();
        if on && !chosen.is_empty() {
            let missed = self.hold(&chosen, pose)?;
            if let Some(&id) = missed.first() {
                // It cannot be read: torque on could move it anywhere.
                return Err(self.as_missing(ArmError::Bus {
                    op: "sync read of Present Position before torque on".into(),
                    id: Some(id),
                    dof: self.dof_of(id),
                    kind: ErrorKind::Timeout,
                    attempts: self.options.retries + 1,
                    source: None,
                }));
            }
        }
        let item = self.table.torque_enable;
        self.wire.clear();
        for _ in &chosen {
            item.encode_into(i64::from(on), &mut self.wire);
        }
        self.sync_write_all(
            "sync write of Torque Enable",
            item.address,
            item.size,
            &chosen,
        )?;
        for (i, holding) in self.holding.iter_mut().enumerate() {
            let id = match self.servos.get(i) {
                Some(s) => Some(s.spec.id),
                None => self.gripper.as_ref().map(|g| g.spec.id),
            };
            if id.is_some_and(|id| chosen.contains(&id)) {
                *holding = on;
            }
        }
        if on {
            self.verify_torque_on(&chosen)?;
        }
        Ok(())
    }

    /// Clamps every goal of `pose`, encodes it, and sends all in one Sync
    /// Write. Refuses while a servo reports a hardware error.
    /// Allocates nothing: the report borrows the arm's buffers.
    pub fn command(&mut self, pose: &JointAngles) -> Result<CommandReport<'_>, ArmError> {
        if !self.faults.is_empty() {
            return Err(ArmError::Hardware(self.faults.clone()));
        }
        self.restore_profiles()?;
        let item = self.table.goal_position;
        self.goals.clear();
        self.wire.clear();
        for s in &self.servos {
            let angle = pose.get(s.dof);
            let Some(g) = clamp_goal(angle, s.joint_limits, &s.spec, s.limits_ticks) else {
                self.goals.clear();
                return Err(ArmError::BadGoal {
                    dof: s.dof_name.clone(),
                    angle_rad: angle,
                });
            };
            item.encode_into(g.ticks, &mut self.wire);
            self.goals.push(g);
        }
        let ids = std::mem::take(&mut self.ids);
        let sent =
            self.sync_write_all("sync write of Goal Position", item.address, item.size, &ids);
        self.ids = ids;
        sent?;
        Ok(self.last_command())
    }

    /// The goals of the last [`Arm::command`] that was sent (empty before
    /// the first).
    pub fn last_command(&self) -> CommandReport<'_> {
        CommandReport {
            servos: &self.servos,
            goals: &self.goals,
        }
    }

    /// Reboots the servos with these ids (all if `None`) and clears the
    /// faults seen.
    pub fn reboot(&mut self, ids: Option<&[u8]>) -> Result<(), ArmError> {
        let chosen: Vec<u8> = self
            .servos
            .iter()
            .map(|s| s.spec.id)
            .filter(|id| ids.is_none_or(|w| w.contains(id)))
            .collect();
        for id in chosen {
            self.retry("reboot", Some(id), |b| b.reboot(id))?;
        }
        // The firmware takes a moment to come back.
        std::thread::sleep(Duration::from_millis(50));
        self.refresh_faults()?;
        Ok(())
    }

    /// Every servo's state, each DOF's shadow after its primary, the
    /// gripper last: per servo, one read of the status block and one of the
    /// health block (torque, hardware error).
    pub fn status(&mut self) -> Result<Vec<ServoStatus>, ArmError> {
        self.status_each().into_iter().map(|r| r.status).collect()
    }

    /// Every configured servo's state, each read on its own: a servo that
    /// does not answer (or answers wrongly) has its error in its place and
    /// the others are read all the same, as `armctl status` shows them with
    /// one servo unplugged. In the order of [`Arm::status`].
    pub fn status_each(&mut self) -> Vec<ServoReading> {
        // (id, what it drives, its DOF, model, shadow of, gripper, spec for angles)
        let mut rows = Vec::with_capacity(self.watched.len());
        for s in &self.servos {
            rows.push((
                s.spec.id,
                s.dof_name.clone(),
                Some(s.dof),
                s.spec.model,
                None,
                false,
                s.spec.clone(),
            ));
            if let Some(sh) = s.spec.shadow {
                rows.push((
                    sh.id,
                    s.dof_name.clone(),
                    Some(s.dof),
                    sh.model,
                    Some(s.spec.id),
                    false,
                    s.spec.clone(),
                ));
            }
        }
        if let Some(g) = &self.gripper {
            rows.push((
                g.spec.id,
                g.name.clone(),
                None,
                g.spec.model,
                None,
                true,
                g.spec.clone(),
            ));
        }
        let mut out = Vec::with_capacity(rows.len());
        for (id, dof_name, dof, model, shadow_of, gripper, spec) in rows {
            let name = dof_name.clone();
            let status = self.status_of(id, spec, |mut st| {
                st.dof_name = dof_name;
                st.dof = dof;
                st.model = model;
                st.shadow_of = shadow_of;
                st.gripper = gripper;
                st
            });
            // A servo that does not answer is named as missing.
            let status = status.map_err(|e| self.as_missing(e));
            out.push(ServoReading {
                id,
                dof_name: name,
                model,
                status,
            });
        }
        out
    }

    /// One servo's state, its angle read as `spec` reads ticks; `name`
    /// fills in what it drives.
    fn status_of(
        &mut self,
        id: u8,
        spec: ServoSpec,
        name: impl FnOnce(ServoStatus) -> ServoStatus,
    ) -> Result<ServoStatus, ArmError> {
        let t = self.table;
        let (addr, len) = t.status_block();
        let (health_addr, health_len) = t.health_block();
        let block = self.retry("read of the status block", None, |b| b.read(id, addr, len))?;
        let health = self.retry(
            "read of Torque Enable and Hardware Error Status",
            None,
            |b| b.read(id, health_addr, health_len),
        )?;
        let at = |item: Register| decoded_in(item, id, addr, &block.data);
        let ticks = at(t.present_position)?;
        Ok(name(ServoStatus {
            dof_name: String::new(),
            dof: None,
            model: spec.model,
            id,
            shadow_of: None,
            gripper: false,
            position_rad: spec.angle_of(ticks),
            position_ticks: ticks,
            velocity: at(t.present_velocity)?,
            load: at(t.present_load)?,
            voltage_v: at(t.present_input_voltage)? as f64 * t.voltage_v_per_unit,
            temperature_c: at(t.present_temperature)?,
            hardware_error: decoded_in(t.hardware_error_status, id, health_addr, &health.data)?
                as u8,
            torque_on: decoded_in(t.torque_enable, id, health_addr, &health.data)? == 1,
            moving: at(t.moving)? != 0,
        }))
    }
}
