//! A control cycle allocates nothing: command (clamp, encode, one Sync
//! Write), read the pose back (one Fast Sync Read, or Sync Read) and check
//! the servos' health, on the real backend talking to the simulated chain
//! through a pty. Counted by a global allocator, on this thread only (the
//! simulator's thread allocates as it likes).

use armctl::config::ArmConfig;
use armctl::link::{open, Where};
use armctl::servo::Arm;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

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

fn cycles_allocate(fast: bool) -> usize {
    let root = env!("CARGO_MANIFEST_DIR");
    let config = ArmConfig::load(format!("{root}/config/arm.toml").as_ref())
        .unwrap_or_else(|e| panic!("{e}"));
    let link = open(&config, &Where::Simulated, None).unwrap_or_else(|e| panic!("{e}"));
    let mut arm = Arm::connect(link.bus, config.arm_servos(), config.arm_options())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(arm.use_fast_sync_read(fast), fast);
    arm.set_torque(true, None).unwrap_or_else(|e| panic!("{e}"));
    let mut pose = config.skeleton.home_pose();
    let mut cycle = |pose: &mut armctl::skeleton::Pose| {
        arm.command(pose).unwrap_or_else(|e| panic!("{e}"));
        arm.read_pose_into(pose).unwrap_or_else(|e| panic!("{e}"));
        arm.check_health().unwrap_or_else(|e| panic!("{e}"));
    };
    for _ in 0..WARM_UP {
        cycle(&mut pose);
    }
    let n = allocations_in(|| {
        for _ in 0..CYCLES {
            cycle(&mut pose);
        }
    });
    drop(link.simulator);
    n
}

#[test]
fn a_control_cycle_with_fast_sync_read_allocates_nothing() {
    assert_eq!(cycles_allocate(true), 0, "allocations in {CYCLES} cycles");
}

#[test]
fn a_control_cycle_with_sync_read_allocates_nothing() {
    assert_eq!(cycles_allocate(false), 0, "allocations in {CYCLES} cycles");
}

#[test]
fn the_counter_counts() {
    // A check that could not fail would prove nothing.
    let n = allocations_in(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert_eq!(n, 1);
}
