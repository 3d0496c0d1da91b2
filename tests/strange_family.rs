//! A family armctl has never seen, made deliberately strange: every item
//! somewhere else, Min Position Limit before Max with another setting
//! between them, big-endian items, positions and speeds in sign and
//! magnitude, 1024 ticks a turn, Present = actual − Homing Offset, an
//! EEPROM lock and no Drive Mode. The arm runs through connect, command,
//! status, stop and calibration on a bus that keeps each servo's table as
//! bytes, and every byte written is checked: it belongs to an item armctl
//! meant to write, and its value is inside that item's rule.

mod common;

use armctl::calibration::{seam_shift, zero_offset_for};
use armctl::servo::capability::{FastSyncRead, Reboot};
use armctl::servo::limits::servo_limits;
use armctl::servo::registers::{Access, Area, ByteOrder, Encoding, Register};
use armctl::servo::{
    Arm, Broadcast, BusError, ControlTable, ErrorKind, ModelInfo, OperatingMode, PingInfo,
    Protocol, ServoBus, ServoModel, Status, SyncReplies,
};
use armctl::servo::{SyncRead, SyncWrite};
use std::collections::BTreeMap;

const fn item(name: &'static str, address: u16, size: u16, area: Area, access: Access) -> Register {
    Register {
        name,
        address,
        size,
        area,
        access,
        encoding: Encoding::Unsigned,
        byte_order: ByteOrder::Big,
    }
}

const fn sm(mut r: Register, sign_bit: u8) -> Register {
    r.encoding = Encoding::SignMagnitude { sign_bit };
    r
}

use Access::{Read as R, ReadWrite as RW};
use Area::{Eeprom as E, Ram as M};

/// A setting between the two limits that armctl must never touch.
const GUARD: Register = item("Guard", 104, 2, E, RW);
/// The guard's bytes as the factory leaves them.
const GUARD_VALUE: i64 = 0x5A5A;

static STRANGE: ControlTable = ControlTable {
    family: "Strange series",
    protocol: Protocol::Dynamixel,
    model_number: item("Model Number", 200, 2, E, R),
    firmware_version: item("Firmware", 203, 1, E, R),
    id: item("ID", 90, 1, E, RW),
    baud_rate: item("Baud Rate", 91, 1, E, RW),
    return_delay_time: item("Return Delay Time", 92, 1, E, RW),
    return_delay_us_per_unit: 4,
    return_delay_max_units: 100,
    bauds: &[1_000_000, 500_000],
    factory: (1, 1_000_000),
    eeprom_lock: Some(item("Lock", 20, 1, M, RW)),
    drive_mode: None,
    operating_mode: item("Operating Mode", 95, 1, E, RW),
    secondary_id: None,
    secondary_id_off: 253,
    homing_offset: sm(item("Homing Offset", 96, 2, E, RW), 9),
    homing_offset_sign: -1,
    homing_offset_max_ticks: 500,
    zero_by_homing_offset: false,
    torque_enable: item("Torque Enable", 10, 1, M, RW),
    hardware_error_status: item("Error Bits", 14, 1, M, R),
    min_position_limit: item("Min Position Limit", 100, 2, E, RW),
    max_position_limit: item("Max Position Limit", 108, 2, E, RW),
    goal_current: None,
    profile_acceleration: item("Acceleration", 30, 2, M, RW),
    profile_velocity: sm(item("Speed", 36, 2, M, RW), 15),
    goal_position: sm(item("Goal Position", 32, 2, M, RW), 15),
    goal_time: Some(item("Goal Time", 34, 2, M, RW)),
    moving: item("Moving", 60, 1, M, R),
    present_load: sm(item("Present Load", 50, 2, M, R), 10),
    present_velocity: sm(item("Present Speed", 46, 2, M, R), 15),
    present_position: sm(item("Present Position", 44, 2, M, R), 15),
    present_input_voltage: item("Present Voltage", 52, 1, M, R),
    present_temperature: item("Present Temperature", 53, 1, M, R),
    voltage_v_per_unit: 0.1,
    ticks_per_turn: 1024.0,
    ticks_centre: 512,
    extended_position_max_ticks: 30_000,
    rpm_per_velocity_unit: 60.0 / 1024.0,
    rev_per_min2_per_acceleration_unit: 10.0 * 3600.0 / 1024.0,
    profile_acceleration_max_units: 1000,
    profile_velocity_max_units: 20_000,
    operating_modes: &[(OperatingMode::Position, 7)],
    hardware_errors: &[(0x10, "strange overload")],
    fast_sync_read_firmware: None,
    fault_clearing: armctl::servo::FaultClearing::Reboot,
};

static STRANGE_ONE: ModelInfo = ModelInfo {
    name: "Strange-1",
    number: 4242,
    table: &STRANGE,
    current_ma_per_unit: None,
    max_current_units: 0,
    modes: &[OperatingMode::Position],
};

/// The items armctl may write, each with its rule.
fn writable() -> Vec<(Register, std::ops::RangeInclusive<i64>)> {
    let t = &STRANGE;
    let mut rules = vec![
        (t.torque_enable, 0..=1),
        (t.operating_mode, 7..=7),
        (t.homing_offset, -500..=500),
        (t.min_position_limit, 0..=1023),
        (t.max_position_limit, 0..=1023),
        (t.profile_acceleration, 0..=1000),
        (t.profile_velocity, 0..=20_000),
        (t.goal_position, 0..=1023),
    ];
    rules.extend(t.eeprom_lock.map(|lock| (lock, 0..=1)));
    rules.extend(t.goal_time.map(|time| (time, 0..=0)));
    rules
}

#[derive(Debug, Clone)]
struct NoReply(u8);

impl std::fmt::Display for NoReply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "servo {} did not answer", self.0)
    }
}

impl std::error::Error for NoReply {}

impl BusError for NoReply {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Timeout
    }
    fn servo(&self) -> Option<u8> {
        Some(self.0)
    }
}

/// Servos as tables of bytes: a write lands in the bytes after it is
/// checked, a read returns them; a goal is reached at once.
struct TableBus {
    servos: BTreeMap<u8, Vec<u8>>,
    /// Every write, as (servo, address, bytes).
    writes: Vec<(u8, u16, Vec<u8>)>,
    /// What went against the rules, in words.
    wrong: Vec<String>,
}

fn put(memory: &mut [u8], item: Register, value: i64) {
    let bytes = item.encode(value);
    let at = usize::from(item.address);
    memory[at..at + bytes.len()].copy_from_slice(&bytes);
}

fn get(memory: &[u8], item: Register) -> i64 {
    let at = usize::from(item.address);
    item.decode(&memory[at..at + usize::from(item.size)])
        .unwrap_or(i64::MIN)
}

impl TableBus {
    fn new(ids: &[u8], actual_ticks: i64) -> TableBus {
        let t = &STRANGE;
        let mut servos = BTreeMap::new();
        for &id in ids {
            let mut m = vec![0u8; 256];
            put(&mut m, t.model_number, 4242);
            put(&mut m, t.firmware_version, 3);
            put(&mut m, t.id, i64::from(id));
            put(&mut m, t.operating_mode, 7);
            put(&mut m, t.max_position_limit, 1023);
            put(&mut m, GUARD, GUARD_VALUE);
            put(&mut m, t.eeprom_lock.unwrap_or(t.torque_enable), 1);
            put(&mut m, t.present_position, actual_ticks);
            put(&mut m, t.present_input_voltage, 120);
            put(&mut m, t.present_temperature, 31);
            servos.insert(id, m);
        }
        TableBus {
            servos,
            writes: Vec::new(),
            wrong: Vec::new(),
        }
    }

    /// Carries out one write to one servo, checking every byte.
    fn apply(&mut self, id: u8, address: u16, data: &[u8]) -> Result<(), NoReply> {
        let t = &STRANGE;
        let rules = writable();
        let memory = self.servos.get_mut(&id).ok_or(NoReply(id))?;
        self.writes.push((id, address, data.to_vec()));
        let end = address + data.len() as u16;
        let mut covered = address;
        let mut sorted = rules.clone();
        sorted.sort_by_key(|(i, _)| i.address);
        for (item, rule) in &sorted {
            if item.address < address || item.address + item.size > end {
                continue;
            }
            if item.address != covered {
                self.wrong.push(format!(
                    "write at {address} of servo {id}: bytes {covered}..{} belong to no item armctl writes",
                    item.address
                ));
            }
            let from = usize::from(item.address - address);
            let value = item
                .decode(&data[from..from + usize::from(item.size)])
                .unwrap_or(i64::MIN);
            if !rule.contains(&value) {
                self.wrong.push(format!(
                    "servo {id}: {} written {value}, outside {rule:?}",
                    item.name
                ));
            }
            let locked = get(memory, t.eeprom_lock.unwrap_or(t.torque_enable)) != 0;
            if item.area == Area::Eeprom && (locked || get(memory, t.torque_enable) != 0) {
                self.wrong.push(format!(
                    "servo {id}: {} written with the EEPROM locked or torque on",
                    item.name
                ));
            }
            covered = item.address + item.size;
        }
        if covered != end {
            self.wrong.push(format!(
                "write at {address} of servo {id}: bytes {covered}..{end} belong to no item armctl writes"
            ));
        }
        let at = usize::from(address);
        memory[at..at + data.len()].copy_from_slice(data);
        // The goal is reached at once: Present = the goal.
        if (address..end).contains(&t.goal_position.address) {
            let goal = get(memory, t.goal_position);
            put(memory, t.present_position, goal);
        }
        Ok(())
    }

    fn bytes(&self, id: u8, address: u16, length: u16) -> Result<Vec<u8>, NoReply> {
        let m = self.servos.get(&id).ok_or(NoReply(id))?;
        let at = usize::from(address);
        Ok(m[at..at + usize::from(length)].to_vec())
    }
}

impl ServoBus for TableBus {
    type Error = NoReply;
    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, NoReply> {
        self.bytes(id, 0, 1)?;
        Ok(Status {
            id,
            alert: false,
            data: PingInfo {
                model: 4242,
                firmware: 3,
            },
        })
    }
    fn broadcast_ping(&mut self) -> Result<Broadcast<NoReply>, NoReply> {
        let ids: Vec<u8> = self.servos.keys().copied().collect();
        let mut replies = Vec::new();
        for id in ids {
            replies.push(self.ping(id)?);
        }
        Ok(Broadcast {
            replies,
            cut_short: None,
        })
    }
    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        Ok(Status {
            id,
            alert: false,
            data: self.bytes(id, address, length)?,
        })
    }
    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, NoReply> {
        self.apply(id, address, data)?;
        Ok(Status::without_alert(id, ()))
    }
    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let (ids, address, length, data) = (write.ids, write.address, write.length, write.data);
        assert_eq!(data.len(), ids.len() * usize::from(length));
        for (&id, bytes) in ids.iter().zip(data.chunks_exact(usize::from(length))) {
            self.apply(id, address, bytes)?;
        }
        Ok(())
    }
    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let (ids, address, length) = (read.ids, read.address, read.length);
        out.clear();
        for &id in ids {
            let b = self.bytes(id, address, length)?;
            out.push(id, false, &b);
        }
        Ok(())
    }
    // The strange family has neither: an arm on it must never ask.
    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        None
    }
    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        None
    }
    fn baud(&self) -> u32 {
        1_000_000
    }
    fn set_baud(&mut self, _baud: u32) -> Result<(), NoReply> {
        Ok(())
    }
    fn settle(&mut self) -> Result<(), NoReply> {
        Ok(())
    }
}

/// The two-servo arm with strange servos, limits ±120° (in 1024 ticks).
fn strange_arm() -> (armctl::config::ArmConfig, Vec<armctl::servo::ArmServo>) {
    let config = common::two_servos();
    let servos = config
        .arm_servos()
        .into_iter()
        .map(|mut s| {
            s.spec.model = ServoModel::new(&STRANGE_ONE);
            s.joint_limits.min_rad = (-120f64).to_radians();
            s.joint_limits.max_rad = 120f64.to_radians();
            s.limits_ticks = servo_limits(&s.spec, s.joint_limits);
            s
        })
        .collect();
    (config, servos)
}

#[test]
fn a_strange_family_is_driven_by_its_table_alone() {
    let (config, servos) = strange_arm();
    let t = &STRANGE;
    // 120° either side of the centre, 1024 ticks a turn.
    assert_eq!(servos[0].limits_ticks, (171, 853));
    let options = armctl::servo::ArmOptions {
        profile_velocity: 300,
        profile_acceleration: 40,
        stop_deceleration: 60,
        ..config.arm_options()
    };
    let bus = TableBus::new(&[1, 2], 512);
    let mut arm =
        Arm::connect(bus, servos.clone(), options.clone()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.table().family, "Strange series");
    for id in [1u8, 2] {
        let m = &arm.bus().servos[&id];
        assert_eq!(get(m, t.min_position_limit), 171, "servo {id}");
        assert_eq!(get(m, t.max_position_limit), 853, "servo {id}");
        assert_eq!(
            get(m, GUARD),
            GUARD_VALUE,
            "servo {id}: the setting between the limits"
        );
        assert_eq!(get(m, t.profile_velocity), 300);
        assert_eq!(get(m, t.profile_acceleration), 40);
        assert_eq!(
            get(m, t.eeprom_lock.unwrap_or(t.torque_enable)),
            1,
            "locked again"
        );
    }
    // The limits in one write each (Min and Max apart), big-endian.
    assert!(arm
        .bus()
        .writes
        .contains(&(1, 100, 171u16.to_be_bytes().to_vec())));
    assert!(arm
        .bus()
        .writes
        .contains(&(1, 108, 853u16.to_be_bytes().to_vec())));

    // Command: a negative and a positive angle, in 1024 ticks a turn.
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = config.skeleton.home_angles();
    let dofs: Vec<_> = arm.servos().iter().map(|s| s.dof).collect();
    pose.set(dofs[0], (-45f64).to_radians());
    pose.set(dofs[1], 90f64.to_radians());
    arm.bus_mut().writes.clear();
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    let goal = |bus: &TableBus, id| get(&bus.servos[&id], t.goal_position);
    assert_eq!(goal(arm.bus(), 1), 512 - 128);
    assert_eq!(goal(arm.bus(), 2), 512 + 256);
    assert_eq!(
        arm.bus().writes,
        [
            (1, 32, (384u16).to_be_bytes().to_vec()),
            (2, 32, (768u16).to_be_bytes().to_vec()),
        ]
    );
    // Beyond the limits: clamped to them before the wire.
    pose.set(dofs[0], (-170f64).to_radians());
    arm.command(&pose).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(goal(arm.bus(), 1), 171);

    // Read back and status, through the strange encoding.
    let read = arm.read_angles(&pose).unwrap_or_else(|e| panic!("{e}"));
    assert!((read.get(dofs[1]) - 90f64.to_radians()).abs() < 1e-9);
    let status = arm.status().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(status[1].position_ticks, 768);
    assert!((status[0].voltage_v - 12.0).abs() < 1e-9);
    assert_eq!(status[0].temperature_c, 31);
    assert!(status[0].torque_on);

    // A controlled stop: at rest already, each servo holds where it is,
    // its stop in one write (Acceleration, Goal Position, Goal Time 0,
    // Speed lie together).
    arm.bus_mut().writes.clear();
    let halt = arm.stop().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(halt.held, [1, 2]);
    let stop_writes: Vec<_> = arm
        .bus()
        .writes
        .iter()
        .filter(|(_, address, _)| *address == 30)
        .collect();
    assert_eq!(stop_writes.len(), 2, "{:?}", arm.bus().writes);
    assert_eq!(stop_writes[0].2.len(), 8);
    assert_eq!(goal(arm.bus(), 1), 171, "held where it stood");

    // Calibration: the zero offset from where the servo stands, the seam
    // moved with a Homing Offset of the family's sign, the limits written.
    let ticks = arm.present_ticks().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ticks, [171, 768]);
    let zero = zero_offset_for(t, ticks[1], 0.0, servos[1].spec.direction);
    assert_eq!(zero, 256);
    // A travel across the seam, 900..1100 (past 1023): Present must move
    // down by 488 to centre it, so the offset goes up by 488.
    let shift = seam_shift(t, 900, 1100, 0, t.homing_offset_max_ticks);
    assert_eq!(shift, Some(-488));
    assert_eq!(t.homing_offset_shifted(0, -488), 488);
    arm.set_torque(false, None)
        .unwrap_or_else(|e| panic!("{e}"));
    let written = arm
        .write_position_limits()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written.len(), 2);
    let bus = arm.into_bus();
    assert!(bus.wrong.is_empty(), "{:#?}", bus.wrong);
    for m in bus.servos.values() {
        assert_eq!(get(m, GUARD), GUARD_VALUE);
    }
}
