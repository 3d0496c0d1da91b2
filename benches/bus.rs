//! The control loop against the simulated chain with wire timing on: one
//! Sync Write of 7 goals and one read of 7 positions per cycle, at 1 Mbps
//! and 4 Mbps, Return Delay Time 0, the read a plain Sync Read and a Fast
//! Sync Read side by side. The wire allows baud / (10 bits × bytes)
//! cycles per second: 14 + 5·7 bytes of Sync Write, 14 + 7 of read
//! request, then 7 replies of 15 (Sync Read, 175 bytes a cycle) or one
//! packet of 8 + 7·8 (Fast Sync Read, 134 bytes a cycle).
//!
//! Each baud runs with the CPUs as they are and, when this process may hold
//! `/dev/cpu_dma_latency`, held awake as `--low-latency` holds them.
//!
//! Then the Feetech family: the SO-101 (`config/so101.toml`) through the
//! Feetech backend to the simulated STS3215 chain at 1 Mbps, one cycle a
//! Sync Write of the five arm goals and one Sync Read of the six servos'
//! motion (arm and gripper: Present Position, Speed, Load), its wire
//! ceiling from the bytes the cycle puts on the wire.

use armctl::config::ArmConfig;
use armctl::servo::cpu_latency::CpuLatencyRequest;
use armctl::servo::{Arm, Dynamixel2Bus, FamilyBus, MotionReading};
use armctl::skeleton::JointAngles;
use armctl_sim::protocol::Instruction;
use armctl_sim::serve::{Clock, Server};
use armctl_sim::Chain;
use criterion::Criterion;
use std::path::Path;
use std::time::Instant;

/// Bytes of one cycle on the wire for 7 servos, with a plain or a Fast Sync
/// Read.
fn cycle_bytes(fast: bool) -> u32 {
    let read_replies = if fast { 8 + 7 * (4 + 4) } else { 7 * 15 };
    (14 + 5 * 7) + (14 + 7) + read_replies
}

/// The read's name in the tables.
fn read_name(fast: bool) -> &'static str {
    if fast {
        "Fast Sync Read"
    } else {
        "Sync Read"
    }
}

/// The configured chain with wire timing on and Return Delay Time 0.
fn chain(config: &ArmConfig, baud: u32) -> Chain {
    let mut chain = armctl::connection::simulated::simulated_chain(config, baud);
    chain.set_wire_timing(true);
    for s in chain.servos_mut() {
        let at = s.model().layout.return_delay_time;
        s.poke(at, 0);
    }
    chain
}

/// The bytes of the Feetech status packets an instruction draws (6 bytes
/// plus data each).
fn feetech_replies(instruction: &Instruction) -> usize {
    match instruction {
        Instruction::Read { length, .. } => 6 + usize::from(*length),
        Instruction::SyncRead { ids, length, .. } => ids.len() * (6 + usize::from(*length)),
        Instruction::Ping | Instruction::Write { .. } => 6,
        _ => 0,
    }
}

/// The SO-101's cycle against its wire ceiling, the CPUs as `cpus` says.
fn measure_feetech(config: &ArmConfig, cpus: &str) {
    let baud = config.bus.baud;
    let (port, server) = port_to_chain(config, baud);
    let bus = match FamilyBus::from_port(config.bus.family, port, baud) {
        Ok(b) => b,
        Err(e) => panic!("{e}"),
    };
    let mut arm = match Arm::connect(bus, config.arm_servos(), config.arm_options()) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    if let Some(g) = &config.gripper {
        if let Err(e) = arm.attach_gripper(g.servo.clone()) {
            panic!("{e}");
        }
    }
    let home = config.skeleton.home_angles();
    let mut motion = MotionReading::default();
    let mut cycle = |arm: &mut Arm<FamilyBus>| {
        let sent = arm.command(&home).is_ok();
        sent && arm.read_motion_into(&mut motion).is_ok()
    };
    for _ in 0..200 {
        cycle(&mut arm);
    }
    // The bytes of one cycle, from the simulator's own log.
    let _ = server.chain().take_log();
    let sample = 100;
    for _ in 0..sample {
        cycle(&mut arm);
    }
    let bytes = wire_bytes_of(&server, feetech_replies) as f64 / f64::from(sample);
    let _ = server.chain().take_log();
    let ceiling = f64::from(baud) / (10.0 * bytes);
    let cycles = 3000;
    let t0 = Instant::now();
    let mut failed = 0;
    for _ in 0..cycles {
        if !cycle(&mut arm) {
            failed += 1;
        }
    }
    let rate = f64::from(cycles) / t0.elapsed().as_secs_f64();
    let mut us: Vec<f64> = (0..1000)
        .map(|_| {
            let a = Instant::now();
            cycle(&mut arm);
            a.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    us.sort_by(f64::total_cmp);
    println!(
        "| {baud} | {cpus} | {bytes:.0} | {ceiling:.0} | {rate:.0} | {:.1} % | {:.1} | {:.1} | {failed} |",
        100.0 * rate / ceiling,
        us[us.len() / 2],
        us[us.len() * 9 / 10]
    );
}

/// The configured chain served at `baud`, and the port to it.
fn port_to_chain(config: &ArmConfig, baud: u32) -> (serial2::SerialPort, Server) {
    match Server::pair(chain(config, baud), Clock::RealTime) {
        Ok(x) => x,
        Err(e) => panic!("{e}"),
    }
}

/// The configured chain served at `baud`, and a bus to it.
fn bus_to_chain(config: &ArmConfig, baud: u32) -> (Dynamixel2Bus, Server) {
    let (port, server) = port_to_chain(config, baud);
    match Dynamixel2Bus::from_port(port, baud) {
        Ok(b) => (b, server),
        Err(e) => panic!("{e}"),
    }
}

fn connect(config: &ArmConfig, baud: u32) -> (Arm<Dynamixel2Bus>, Server) {
    let (bus, server) = bus_to_chain(config, baud);
    match Arm::connect(bus, config.arm_servos(), config.arm_options()) {
        Ok(a) => (a, server),
        Err(e) => panic!("{e}"),
    }
}

/// Bytes on the wire for the packets logged: each instruction as sent, and
/// the status packets it draws (`replies`, the family's sizes).
fn wire_bytes_of(server: &Server, replies: fn(&Instruction) -> usize) -> usize {
    server
        .chain()
        .packets()
        .iter()
        .map(|p| p.raw.len() + replies(&p.instruction))
        .sum()
}

/// The bytes of the Dynamixel status packets an instruction draws (11
/// bytes plus data each; a Fast Sync Read's one packet, 8 plus 4 and the
/// data a servo).
fn dynamixel_replies(instruction: &Instruction) -> usize {
    match instruction {
        Instruction::Ping => 14,
        Instruction::Read { length, .. } => 11 + usize::from(*length),
        Instruction::SyncRead { ids, length, .. } => ids.len() * (11 + usize::from(*length)),
        Instruction::FastSyncRead { ids, length, .. } => 8 + ids.len() * (4 + usize::from(*length)),
        Instruction::Write { .. } | Instruction::Reboot | Instruction::RegWrite { .. } => 11,
        _ => 0,
    }
}

/// Bytes on the wire of the Dynamixel packets logged.
fn wire_bytes(server: &Server) -> usize {
    wire_bytes_of(server, dynamixel_replies)
}

/// Runs the control loop at `baud` and prints its table row and, as HTML
/// comments, where a cycle's time goes.
fn measure(config: &ArmConfig, home: &JointAngles, baud: u32, cpus: &str, fast: bool) {
    let (mut arm, server) = connect(config, baud);
    assert_eq!(
        arm.use_fast_sync_read(fast),
        fast,
        "the chain's firmware answers 0x8A"
    );
    let ceiling = f64::from(baud) / f64::from(10 * cycle_bytes(fast));
    let read = read_name(fast);
    for _ in 0..200 {
        let _ = arm.command(home);
        let _ = arm.read_angles(home);
    }
    let cycles = 3000;
    let t0 = Instant::now();
    for _ in 0..cycles {
        let _ = arm.command(home);
        let _ = arm.read_angles(home);
    }
    let rate = f64::from(cycles) / t0.elapsed().as_secs_f64();
    // Where a cycle's time goes: the Sync Write returns as soon as it is
    // written; the Sync Read waits for the wire and the replies. How long
    // after the Sync Write began the simulator read the host's packets (its
    // wire clock starts then), and how long after the simulator began
    // writing the last reply the client had it.
    let before = server.timing();
    let (mut write_s, mut read_s, mut to_sim_s, mut to_host_s) = (0.0, 0.0, 0.0, 0.0);
    let mut cycle_us = Vec::with_capacity(1000);
    for _ in 0..1000 {
        let a = Instant::now();
        let _ = arm.command(home);
        let b = Instant::now();
        let _ = arm.read_angles(home);
        let done = Instant::now();
        write_s += (b - a).as_secs_f64();
        read_s += (done - b).as_secs_f64();
        cycle_us.push((done - a).as_secs_f64() * 1e6);
        let t = server.timing();
        if let (Some(read), Some(reply)) = (t.last_read, t.last_reply) {
            to_sim_s += read.saturating_duration_since(a).as_secs_f64();
            to_host_s += done.saturating_duration_since(reply).as_secs_f64();
        }
    }
    let after = server.timing();
    let replies = (after.replies - before.replies).max(1);
    let late_us = (after.total_late - before.total_late).as_secs_f64() * 1e6 / replies as f64;
    let reads = (after.reads - before.reads) as f64 / 1000.0;
    cycle_us.sort_by(f64::total_cmp);
    println!(
        "<!-- {baud}, {read}, CPUs {cpus}: the simulator read the host's packets {:.1} µs after the Sync Write began ({reads:.2} reads a cycle); \
         the client had the last reply {:.1} µs after its writing began; the simulator's replies left {late_us:.2} µs after their wire time on average -->",
        to_sim_s * 1e3,
        to_host_s * 1e3
    );
    println!(
        "<!-- {baud}, {read}, CPUs {cpus}: command {:.1} µs, read_angles {:.1} µs per cycle; wire time {:.1} µs -->",
        write_s * 1e3,
        read_s * 1e3,
        1e6 / ceiling
    );
    println!(
        "| {baud} | {read} | {cpus} | {ceiling:.0} | {rate:.0} | {:.1} % | {:.1} | {:.1} |",
        100.0 * rate / ceiling,
        cycle_us[cycle_us.len() / 2],
        cycle_us[cycle_us.len() * 9 / 10]
    );
}

/// Connecting, as every command does first: instructions and bytes on the
/// wire, and the time at `baud` with wire timing, on a chain fresh from the
/// factory (the position limits to write) and on one already set up.
fn connect_figures(config: &ArmConfig, baud: u32) {
    println!(
        "Connect ({} servos, {} bps, Return Delay Time 0):",
        config.arm_servos().len(),
        baud
    );
    println!("| chain | instructions | bytes on the wire | median ms | p90 ms |");
    println!("|---|---|---|---|---|");
    for set_up in [false, true] {
        let mut ms = Vec::new();
        let (mut instructions, mut bytes) = (0, 0);
        for _ in 0..30 {
            let (bus, server) = bus_to_chain(config, baud);
            let mut bus = Some(bus);
            if set_up {
                // Connect once, so limits and settings are in place.
                let mut arm = Arm::connect(
                    bus.take().unwrap_or_else(|| panic!("bus")),
                    config.arm_servos(),
                    config.arm_options(),
                )
                .unwrap_or_else(|e| panic!("{e}"));
                let _ = arm.read_angles(&config.skeleton.home_angles());
                bus = Some(arm.into_bus());
                let _ = server.chain().take_log();
            }
            let t0 = Instant::now();
            let mut arm = Arm::connect(
                bus.take().unwrap_or_else(|| panic!("bus")),
                config.arm_servos(),
                config.arm_options(),
            )
            .unwrap_or_else(|e| panic!("{e}"));
            ms.push(t0.elapsed().as_secs_f64() * 1e3);
            // A round trip, so the connect's last (unanswered) Sync Write
            // is logged; then it is taken off the count.
            let home = config.skeleton.home_angles();
            let _ = arm.read_angles(&home);
            let log = server.chain().packets().len();
            instructions = log - 1;
            bytes = wire_bytes(&server) - (14 + 7 + 8 + 7 * 8);
        }
        ms.sort_by(f64::total_cmp);
        println!(
            "| {} | {instructions} | {bytes} | {:.2} | {:.2} |",
            if set_up {
                "set up already"
            } else {
                "factory limits"
            },
            ms[ms.len() / 2],
            ms[ms.len() * 9 / 10]
        );
    }
    println!();
}

/// The SO-101's table: each CPU mode of `modes` in turn.
fn feetech_figures(modes: &[(&str, bool)]) {
    // The Feetech family: the SO-101's cycle.
    let so101 = match ArmConfig::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/so101.toml"
    ))) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    println!("Feetech (SO-101, 5 goals written, 6 servos' motion read):");
    println!("| baud | CPUs | bytes a cycle | wire ceiling cycles/s | measured cycles/s | of ceiling | median cycle µs | p90 µs | failed cycles |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for &(name, awake) in modes {
        let _request = awake.then(|| CpuLatencyRequest::hold(0));
        measure_feetech(&so101, name);
    }
    println!();
}

/// The CPU modes to measure in: as they are, and held awake when this
/// process may.
fn cpu_modes() -> Vec<(&'static str, bool)> {
    let mut modes = vec![("as they are", false)];
    match CpuLatencyRequest::hold(0) {
        Ok(_) => modes.push(("held awake", true)),
        Err(e) => println!("<!-- no --low-latency figures: {e} -->"),
    }
    modes
}

fn main() {
    // `ARMCTL_BENCH_ONLY=feetech`: the Feetech family's table alone.
    if std::env::var_os("ARMCTL_BENCH_ONLY").is_some_and(|v| v == "feetech") {
        feetech_figures(&cpu_modes());
        return;
    }
    let config = match ArmConfig::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/arm.toml"
    ))) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    let home = config.skeleton.home_angles();
    connect_figures(&config, 1_000_000);

    // Each baud twice: as the host is, then holding CPUs awake through
    // PM QoS as `--low-latency` does (when this process may).
    println!("| baud | read | CPUs | wire ceiling cycles/s | measured cycles/s | of ceiling | median cycle µs | p90 µs |");
    println!("|---|---|---|---|---|---|---|---|");
    let modes = cpu_modes();
    for baud in [1_000_000u32, 4_000_000] {
        for &(name, awake) in &modes {
            let _request = awake.then(|| CpuLatencyRequest::hold(0));
            for fast in [false, true] {
                measure(&config, &home, baud, name, fast);
            }
        }
    }
    println!();

    // The controller's own work in a cycle, without the wait for replies:
    // clamping and encoding 7 goals and writing one Sync Write.
    {
        let (mut arm, _server) = connect(&config, 4_000_000);
        let mut us: Vec<f64> = (0..5000)
            .map(|_| {
                let a = Instant::now();
                let _ = arm.command(&home);
                a.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        us.sort_by(f64::total_cmp);
        println!(
            "Arm::command (clamp, encode, one Sync Write of 7 goals), 5000 back to back: median {:.1} µs, p90 {:.1} µs",
            us[us.len() / 2],
            us[us.len() * 9 / 10]
        );
    }

    // The safety check a stream or a wait makes every 50 ms: one Sync Read
    // of Torque Enable..Hardware Error Status (7 bytes) from 7 servos,
    // against one control cycle (7 goals written, 7 positions read).
    println!("Health check (Fast Sync Read of 7 × 7 bytes):");
    println!("| baud | health check median µs | p90 µs | control cycle median µs | check / cycle | bus time at one check per 50 ms |");
    println!("|---|---|---|---|---|---|");
    for baud in [1_000_000u32, 4_000_000] {
        let (mut arm, _server) = connect(&config, baud);
        let _ = arm.set_torque(true, None);
        let median_p90 = |mut us: Vec<f64>| {
            us.sort_by(f64::total_cmp);
            (us[us.len() / 2], us[us.len() * 9 / 10])
        };
        let time = |f: &mut dyn FnMut()| {
            let a = Instant::now();
            f();
            a.elapsed().as_secs_f64() * 1e6
        };
        let check: Vec<f64> = (0..2000)
            .map(|_| time(&mut || assert!(arm.check_health().is_ok())))
            .collect();
        let cycle: Vec<f64> = (0..2000)
            .map(|_| {
                time(&mut || {
                    let _ = arm.command(&home);
                    let _ = arm.read_angles(&home);
                })
            })
            .collect();
        let ((check_med, check_p90), (cycle_med, _)) = (median_p90(check), median_p90(cycle));
        let period_us = armctl::servo::HEALTH_CHECK_PERIOD.as_secs_f64() * 1e6;
        println!(
            "| {} Mbps | {check_med:.0} | {check_p90:.0} | {cycle_med:.0} | {:.0} % | {:.2} % |",
            baud / 1_000_000,
            100.0 * check_med / cycle_med,
            100.0 * check_med / period_us
        );
    }
    println!();

    // Bytes on the wire for a `reach` after connecting: read the present
    // pose, torque on (and read back), one goal Sync Write.
    let (mut arm, server) = connect(&config, 1_000_000);
    // A round trip first, so the connect's last (unanswered) Sync Write is logged.
    let _ = arm.read_angles(&home);
    let connect_bytes = wire_bytes(&server) - (14 + 7 + 8 + 7 * 8);
    let _ = server.chain().take_log();
    let pose = arm.read_angles(&home).unwrap_or_else(|e| panic!("{e}"));
    let _ = arm.set_torque(true, None);
    let _ = arm.command(&pose);
    let _ = arm.read_angles(&home); // a round trip so the last write is logged
    let reach_bytes = wire_bytes(&server) - (14 + 7 + 8 + 7 * 8);
    let minimum = (14 + 7 + 8 + 7 * 8) + (14 + 5 * 7);
    println!(
        "bytes on the wire (Fast Sync Read): connect {connect_bytes}; reach {reach_bytes} (minimum {minimum}: one Fast Sync Read of 7 positions + one Sync Write of 7 goals; \
         the rest is the Torque Enable Sync Write, {} bytes, and its read-back, {} bytes)",
        14 + 2 * 7,
        14 + 7 + 8 + 7 * 11
    );
    println!();

    feetech_figures(&modes);

    let mut c = Criterion::default().configure_from_args();
    for baud in [1_000_000u32, 4_000_000] {
        for &(name, awake) in &modes {
            let _request = awake.then(|| CpuLatencyRequest::hold(0));
            let (mut arm, _server) = connect(&config, baud);
            let id = format!(
                "control_cycle_7_servos/{baud}_bps/cpus_{}",
                name.replace(' ', "_")
            );
            c.bench_function(&id, |b| {
                b.iter(|| {
                    let _ = arm.command(&home);
                    arm.read_angles(&home).is_ok()
                })
            });
        }
    }
    c.final_summary();
}
