//! A control cycle allocates nothing: command (clamp, encode, one Sync
//! Write), read the pose back (one Fast Sync Read, or Sync Read), read the
//! motion (the gripper's too, where there is one) and check the servos'
//! health, on the real backend talking to the simulated chain
//! through a pty. Counted by a global allocator, on this thread only (the
//! simulator's thread allocates as it likes).

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::servo::capability::{self, FastSyncRead, Reboot};
use armctl::servo::{
    Arm, Broadcast, FamilyBus, FamilyBusError, PingInfo, ServoBus, Status, SyncReplies,
};
use armctl::servo::{BusFailure, SyncRead, SyncWrite};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::rc::Rc;

/// Cycles counted.
const CYCLES: usize = 200;
/// Cycles first run uncounted: they grow the buffers to the arm's size.
const WARM_UP: usize = 3;

struct Counting;

thread_local! {
    /// Whether this thread's allocations are counted, and how many were.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: every call is passed on to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - before
}

/// The real backend, counting the calls that failed: a reply lost to a
/// busy machine is retried, and the error the backend builds for it (its
/// cause kept in an `Arc`) allocates — a fault path, not a control cycle.
struct Watched {
    bus: FamilyBus,
    errors: Rc<Cell<usize>>,
}

impl Watched {
    fn count<T>(&self, r: Result<T, FamilyBusError>) -> Result<T, FamilyBusError> {
        if r.is_err() {
            self.errors.set(self.errors.get() + 1);
        }
        r
    }
}

/// The fast path the cycles take, counted as the rest.
impl FastSyncRead for Watched {
    fn fast_sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), BusFailure> {
        let r = match self.bus.as_fast_sync_read() {
            Some(fast) => fast.fast_sync_read(read, out),
            None => Err(capability::lacking("fast sync read")),
        };
        if r.is_err() {
            self.errors.set(self.errors.get() + 1);
        }
        r
    }
}

impl Reboot for Watched {
    fn reboot(&mut self, id: u8) -> Result<Status<()>, BusFailure> {
        let r = match self.bus.as_reboot() {
            Some(reboot) => reboot.reboot(id),
            None => Err(capability::lacking("reboot")),
        };
        if r.is_err() {
            self.errors.set(self.errors.get() + 1);
        }
        r
    }
}

impl ServoBus for Watched {
    type Error = FamilyBusError;
    fn ping(&mut self, id: u8) -> Result<Status<PingInfo>, FamilyBusError> {
        let r = self.bus.ping(id);
        self.count(r)
    }
    fn broadcast_ping(&mut self) -> Result<Broadcast<FamilyBusError>, FamilyBusError> {
        let r = self.bus.broadcast_ping();
        self.count(r)
    }
    fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Status<Vec<u8>>, Self::Error> {
        let r = self.bus.read(id, address, length);
        self.count(r)
    }
    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<Status<()>, FamilyBusError> {
        let r = self.bus.write(id, address, data);
        self.count(r)
    }
    fn sync_write(&mut self, write: SyncWrite) -> Result<(), Self::Error> {
        let r = self.bus.sync_write(write);
        self.count(r)
    }
    fn sync_read(&mut self, read: SyncRead, out: &mut SyncReplies) -> Result<(), Self::Error> {
        let r = self.bus.sync_read(read, out);
        self.count(r)
    }
    fn as_fast_sync_read(&mut self) -> Option<&mut dyn FastSyncRead> {
        self.bus.as_fast_sync_read()?;
        Some(self)
    }
    fn as_reboot(&mut self) -> Option<&mut dyn Reboot> {
        self.bus.as_reboot()?;
        Some(self)
    }
    fn baud(&self) -> u32 {
        self.bus.baud()
    }
    fn set_baud(&mut self, baud: u32) -> Result<(), FamilyBusError> {
        let r = self.bus.set_baud(baud);
        self.count(r)
    }
    fn settle(&mut self) -> Result<(), FamilyBusError> {
        let r = self.bus.settle();
        self.count(r)
    }
}

/// Runs `CYCLES` control cycles; returns the allocations of the cycles in
/// which no bus call failed, and how many cycles that was.
/// The config's arm on its simulated chain, connected through [`Watched`]
/// (its gripper attached): the config, the chain, the arm and the count of
/// failed calls.
fn connected(
    config_file: &str,
) -> (
    ArmConfig,
    Option<armctl::connection::Simulator>,
    Arm<Watched>,
    Rc<Cell<usize>>,
) {
    let root = env!("CARGO_MANIFEST_DIR");
    let config = ArmConfig::load(format!("{root}/config/{config_file}").as_ref())
        .unwrap_or_else(|e| panic!("{e}"));
    let connection = open(&config, &Where::Simulated, None).unwrap_or_else(|e| panic!("{e}"));
    let errors = Rc::new(Cell::new(0));
    let bus = Watched {
        bus: connection.bus,
        errors: Rc::clone(&errors),
    };
    let mut arm = Arm::connect(bus, config.arm_servos(), config.arm_options())
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(g) = &config.gripper {
        arm.attach_gripper(g.servo.clone())
            .unwrap_or_else(|e| panic!("{e}"));
    }
    (config, connection.simulator, arm, errors)
}

fn cycles_allocate(config_file: &str, fast: bool) -> (usize, usize) {
    let (config, simulator, mut arm, errors) = connected(config_file);
    assert_eq!(arm.use_fast_sync_read(fast), fast);
    let mut motion = armctl::servo::MotionReading::default();
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = config.skeleton.home_angles();
    let mut cycle = |pose: &mut armctl::skeleton::JointAngles| {
        arm.command(pose).unwrap_or_else(|e| panic!("{e}"));
        arm.read_angles_into(pose).unwrap_or_else(|e| panic!("{e}"));
        arm.read_motion_into(&mut motion)
            .unwrap_or_else(|e| panic!("{e}"));
        arm.check_health().unwrap_or_else(|e| panic!("{e}"));
    };
    for _ in 0..WARM_UP {
        cycle(&mut pose);
    }
    let (mut allocations, mut clean) = (0, 0);
    for _ in 0..CYCLES {
        let before = errors.get();
        let n = allocations_in(|| cycle(&mut pose));
        if errors.get() == before {
            allocations += n;
            clean += 1;
        }
    }
    drop(simulator);
    (allocations, clean)
}

fn assert_allocates_nothing(config_file: &str, fast: bool) {
    let (allocations, clean) = cycles_allocate(config_file, fast);
    assert_eq!(allocations, 0, "allocations in {clean} clean cycles");
    assert!(
        clean >= CYCLES * 9 / 10,
        "only {clean} of {CYCLES} cycles ran without a retry"
    );
}

#[test]
fn a_control_cycle_with_fast_sync_read_allocates_nothing() {
    assert_allocates_nothing("arm.toml", true);
}

#[test]
fn a_control_cycle_with_a_gripper_and_shadow_servos_allocates_nothing() {
    assert_allocates_nothing("wx250s.toml", true);
}

#[test]
fn a_feetech_control_cycle_allocates_nothing() {
    // The SO-101: the Feetech backend, its Sync Read (no Fast Sync Read in
    // the family) and its gripper.
    assert_allocates_nothing("so101.toml", false);
}

#[test]
fn a_control_cycle_with_sync_read_allocates_nothing() {
    assert_allocates_nothing("arm.toml", false);
}

#[test]
fn the_counter_counts() {
    // A check that could not fail would prove nothing.
    let n = allocations_in(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert_eq!(n, 1);
}

/// The library's control cycle ([`armctl::motion::Cycle`]) over a mover:
/// read, a joint goal through the safe path (keep-out zones checked,
/// clamped, one Sync Write), the health check on its schedule and the
/// cycle's figures. A run with a retried reply (the fault path allocates)
/// is run again.
fn motion_cycles_allocate(config_file: &str) -> usize {
    use armctl::motion::{Cycle, Flow, Mover};
    let (config, simulator, arm, errors) = connected(config_file);
    let mut mover = Mover::new(&config, arm).unwrap_or_else(|e| panic!("{e}"));
    let mut goal = mover.current().clone();
    let mut cycle = Cycle::unpaced();
    let mut run = |n: u64, cycle: &mut Cycle| {
        cycle
            .run(&mut mover, |io| {
                // A small swing of the first DOF, so every goal is new.
                let wobble = 0.01 * (io.index() as f64 * 0.1).sin();
                goal.set(armctl::skeleton::DofId(0), wobble);
                if let Err(e) = io.send(&goal) {
                    panic!("{e:?}");
                }
                if io.index() + 1 >= n {
                    Flow::Finish
                } else {
                    Flow::Continue
                }
            })
            .unwrap_or_else(|e| panic!("{e}"))
    };
    run(WARM_UP as u64, &mut cycle);
    for _ in 0..5 {
        let before = errors.get();
        let n = allocations_in(|| {
            run(CYCLES as u64, &mut cycle);
        });
        if errors.get() == before {
            assert!(cycle.stats().cycle.count() >= CYCLES as u64);
            drop(simulator);
            return n;
        }
    }
    panic!("no run of {CYCLES} cycles without a retry in five");
}

#[test]
fn the_librarys_control_cycle_allocates_nothing() {
    assert_eq!(motion_cycles_allocate("arm.toml"), 0);
}

#[test]
fn the_librarys_control_cycle_on_a_feetech_arm_allocates_nothing() {
    assert_eq!(motion_cycles_allocate("so101.toml"), 0);
}
