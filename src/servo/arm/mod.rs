//! The arm on a bus: [`Arm`] and what every part of it shares (the bus
//! with its retries, the multi-servo reads and writes). The parts, a file
//! each: connect (ping, check models, write limits and profiles), the
//! control cycle (`cycle`), settings, status, the health watch, controlled
//! stops, shadows of doubled joints, the gripper, EEPROM writes.

use super::bus::{BusError, BusFailure, ErrorKind, ServoBus, SyncReplies};
use super::limits::ClampedGoal;
use super::registers::Register;
use super::table::ControlTable;
use crate::servo::bus::{SyncRead, SyncWrite};
use crate::servo::Protocol;

mod connect;
mod cycle;
mod eeprom;
mod error;
mod grip;
mod hold;
mod motion;
mod settings;
mod shadows;
mod status;
mod stop;
mod watch;

pub use cycle::CommandReport;
pub use error::{ArmError, HardwareFault, Hint};
pub use motion::{MotionReading, ServoMotionReading, Vitals};
pub use settings::{ArmOptions, ArmServo, WrittenLimits};
pub use status::{ServoReading, ServoStatus};
pub use stop::Halt;
pub use watch::{WaitOutcome, HEALTH_CHECK_PERIOD};

/// The value of `item` in one reply, or the reply's wrong size as an error.
pub(super) fn decoded(item: Register, id: u8, data: &[u8]) -> Result<i64, ArmError> {
    item.decode(data).ok_or(ArmError::ShortReply {
        id,
        what: item.name,
        expected: usize::from(item.size),
        got: data.len(),
    })
}

/// The value of `item` inside a block read from `start`.
pub(super) fn decoded_in(
    item: Register,
    id: u8,
    start: u16,
    block: &[u8],
) -> Result<i64, ArmError> {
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
/// let here = arm.torque_on_here(&config.skeleton.home_angles())?;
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
    /// Whether an EEPROM setting that differs while torque is on is left
    /// for later ([`Arm::connect_deferring_settings`]) instead of refused.
    defer_settings: bool,
    /// The settings left so: each an error saying what differs.
    pending_settings: Vec<ArmError>,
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
    /// Whether the bus offers Fast Sync Read at all (its family's
    /// capability, asked once).
    bus_has_fast_sync_read: bool,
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
    /// Whether the servos may not hold this arm's motion profile: none was
    /// written yet (an arm probed or unchecked finds whatever the servos
    /// had, perhaps Profile Velocity 0: full speed), or a stop left a servo
    /// with its stop deceleration as Profile Acceleration (it was not seen
    /// at rest). The profile is written before the next goal.
    profile_pending: bool,
    /// The Goal Current it presses with, its units (current-based position
    /// control).
    gripper_current: Option<i64>,
}

impl<B: ServoBus> Arm<B> {
    /// A bus with these servos (`ArmConfig::arm_servos`), not yet checked
    /// (for uses that must not touch the servos first, such as a reboot).
    pub fn unchecked(bus: B, servos: Vec<ArmServo>, options: ArmOptions) -> Arm<B> {
        // One family a bus (the config checks it): the first servo's model
        // brings the table. An arm of no servos encodes nothing, so which
        // table it holds is never used; the first family's stands in.
        let table = servos
            .first()
            .map_or(Protocol::ALL[0].table(), |s| s.spec.model.table());
        Arm::new(bus, servos, table).with_options(options)
    }

    /// The arm of these servos (`ArmConfig::arm_servos`) on a bus, speaking
    /// their family's control table, with [`ArmOptions::for_table`]; nothing
    /// is sent. [`Arm::connect`] does this and then checks and sets up the
    /// servos.
    pub fn new(mut bus: B, servos: Vec<ArmServo>, table: &'static ControlTable) -> Arm<B> {
        let n = servos.len();
        let bus_has_fast_sync_read = bus.as_fast_sync_read().is_some();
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
            bus_has_fast_sync_read,
            ids: servos.iter().map(|s| s.spec.id).collect(),
            goals: Vec::with_capacity(n),
            wire: Vec::with_capacity(n * 8),
            replies: SyncReplies::with_capacity(n, 8),
            health: Vec::with_capacity(n),
            gripper: None,
            gripper_goal: None,
            gripper_current: None,
            last_stop: None,
            profile_pending: true,
            servos,
            options: ArmOptions::for_table(table),
            faults: Vec::new(),
            defer_settings: false,
            pending_settings: Vec::new(),
        }
    }

    /// The same arm, driven with `options`.
    pub fn with_options(mut self, options: ArmOptions) -> Arm<B> {
        self.options = options;
        // Its profile is written before the next goal.
        self.profile_pending = true;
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

    /// Present Position of every servo, raw ticks (one Sync Read).
    pub fn present_ticks(&mut self) -> Result<Vec<i64>, ArmError> {
        self.sync_read_item("sync read of Present Position", self.table.present_position)
    }

    /// The servos, in DOF order.
    pub fn servos(&self) -> &[ArmServo] {
        &self.servos
    }

    /// The arm's joints as a recording names them: its DOFs in arm order,
    /// then its gripper.
    pub fn joint_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.servos.iter().map(|s| s.dof_name.clone()).collect();
        names.extend(self.gripper.as_ref().map(|g| g.name.clone()));
        names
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

    /// Whether each servo holds (its torque on, as armctl last switched
    /// it), in the order of [`Arm::servos`], the gripper's last.
    pub fn holding(&self) -> &[bool] {
        let n = self.servos.len() + usize::from(self.gripper.is_some());
        &self.holding[..n.min(self.holding.len())]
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
    fn retry<T, E: Failure>(
        &mut self,
        op: &str,
        servo: Option<u8>,
        mut f: impl FnMut(&mut B) -> Result<T, E>,
    ) -> Result<T, ArmError> {
        let mut attempts = 0;
        let e = loop {
            attempts += 1;
            let e = match f(&mut self.bus) {
                Ok(v) => return Ok(v),
                Err(e) => e,
            };
            if !e.kind().is_transient() || attempts > self.options.retries {
                break e.into_failure();
            }
            // Late replies to this attempt must not pass for the next one's.
            if let Err(settle) = self.bus.settle() {
                break settle.into_failure();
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
            source: Some(e),
        })
    }

    /// Whether every servo answers Fast Sync Read: its family has it (the
    /// bus offers it and the table names the firmware that brought it) and
    /// each pinged servo's firmware is new enough.
    pub fn supports_fast_sync_read(&self) -> bool {
        if !self.bus_has_fast_sync_read {
            return false;
        }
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
            self.retry(op, None, |b| match b.as_fast_sync_read() {
                Some(fast) => fast.fast_sync_read(
                    SyncRead {
                        ids,
                        address,
                        length,
                    },
                    &mut out,
                ),
                None => Err(crate::servo::capability::lacking("fast sync read")),
            })
        } else {
            self.retry(op, None, |b| {
                b.sync_read(
                    SyncRead {
                        ids,
                        address,
                        length,
                    },
                    &mut out,
                )
            })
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
        let sent = self.retry(op, None, |b| {
            b.sync_write(SyncWrite {
                ids,
                address,
                length,
                data: &wire,
            })
        });
        self.wire = wire;
        sent
    }

    /// One servo's single-item read, decoded.
    fn read_item(&mut self, id: u8, op: &str, item: Register) -> Result<i64, ArmError> {
        let r = self.retry(op, Some(id), |b| b.read(id, item.address, item.size))?;
        decoded(item, id, &r.data)
    }
}

/// A failed call's error, as [`Arm::retry`] judges and keeps it: a
/// backend's own error, or a capability's [`BusFailure`] (already kept
/// whole).
trait Failure {
    fn kind(&self) -> ErrorKind;
    fn into_failure(self) -> BusFailure;
}

impl<E: BusError> Failure for E {
    fn kind(&self) -> ErrorKind {
        BusError::kind(self)
    }
    fn into_failure(self) -> BusFailure {
        BusFailure::new(self)
    }
}

impl Failure for BusFailure {
    fn kind(&self) -> ErrorKind {
        BusFailure::kind(self)
    }
    fn into_failure(self) -> BusFailure {
        self
    }
}
