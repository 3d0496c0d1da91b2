//! The library's control cycle ([`armctl::motion::Cycle`]) on the real
//! backend over a pty to the simulated chain: its pace and figures, one
//! goal a cycle through the safe path, a stop flag raised by another
//! thread, an update that asks to stop, and a servo's fault mid-run — each
//! ending with the simulated servos themselves at rest.

mod common;

use armctl::config::ArmConfig;
use armctl::motion::{Cycle, Ended, Flow, MoveError, Mover, NotSent, Refusal};
use armctl::servo::{ArmError, Dynamixel2Bus};
use armctl::skeleton::JointAngles;
use armctl_sim::serve::Server;
use armctl_sim::Fault;
use std::time::Duration;

/// The desk arm with a floor to keep above, on a simulated chain.
fn mover(cfg: &ArmConfig) -> (Mover<'_, Dynamixel2Bus>, Server) {
    common::sim_mover(cfg)
}

fn dof(cfg: &ArmConfig, name: &str) -> armctl::skeleton::DofId {
    cfg.skeleton
        .find_dof(name)
        .unwrap_or_else(|| panic!("no {name}"))
}

/// Whether the desk arm's seven simulated servos stand still.
fn at_rest(server: &Server) -> bool {
    common::at_rest(server, 7)
}

/// An overload on servo `id` of the simulated chain.
fn overload(server: &Server, id: u8) {
    let _ = server
        .chain()
        .servo_mut(id)
        .map(|s| s.inject(Fault::Overload));
}

#[test]
fn a_paced_loop_keeps_its_rate_reads_every_cycle_and_counts_its_timing() {
    let cfg = common::arm();
    let (mut mover, _server) = mover(&cfg);
    let elbow = dof(&cfg, "elbow_flex");
    let mut goal = mover.current().clone();
    let mut cycle = Cycle::paced(100.0);
    let mut reads = 0;
    let started = std::time::Instant::now();
    let ended = cycle.run(&mut mover, |io| {
        assert!(io.reading().is_some() && io.read_this_cycle());
        reads += 1;
        goal.set(elbow, 0.2 * io.index() as f64 / 50.0);
        assert_eq!(io.send(&goal).map_err(|e| format!("{e:?}")), Ok(0));
        // One goal a cycle.
        assert!(matches!(io.send(&goal), Err(NotSent::AlreadySent)));
        if io.index() + 1 == 50 {
            Flow::Finish
        } else {
            Flow::Continue
        }
    });
    assert_eq!(ended.map_err(|e| e.to_string()), Ok(Ended::Finished));
    let took = started.elapsed();
    // 50 cycles at 100 Hz: 49 periods after the first.
    assert!(took >= Duration::from_millis(480), "{took:?}");
    assert_eq!(reads, 50);
    let s = cycle.stats().summary();
    assert_eq!(s.cycles, 50);
    assert!(s.cycle_median_us > 0.0 && s.cycle_median_us <= s.cycle_p99_us);
    assert!(s.cycle_p99_us <= s.cycle_p999_us && s.cycle_p999_us <= s.cycle_max_us);
    assert_eq!(cycle.stats().lateness.count(), 50);
    // The last goal was what the arm was sent.
    assert!((mover.current().get(elbow) - 0.2 * 49.0 / 50.0).abs() < 1e-12);
}

#[test]
fn a_reading_on_a_schedule_is_taken_only_when_due() {
    let cfg = common::arm();
    let (mut mover, _server) = mover(&cfg);
    let mut cycle = Cycle::unpaced().reading_every(Duration::from_secs(3600));
    let mut fresh = Vec::new();
    let ended = cycle.run(&mut mover, |io| {
        fresh.push(io.read_this_cycle());
        assert!(io.reading().is_some());
        if io.index() == 9 {
            Flow::Finish
        } else {
            Flow::Continue
        }
    });
    assert!(ended.is_ok());
    assert_eq!(fresh.iter().filter(|f| **f).count(), 1, "{fresh:?}");
    assert!(fresh[0]);
}

#[test]
fn a_goal_into_a_zone_is_refused_and_the_loop_goes_on() {
    let cfg = common::arm();
    let (mut mover, _server) = mover(&cfg);
    let pitch = dof(&cfg, "shoulder_pitch");
    // The shoulder pitched down into the floor of `[workspace]`.
    let below = (-170..=170)
        .map(|deg| {
            let mut p = mover.current().clone();
            p.set(pitch, f64::from(deg).to_radians());
            p
        })
        .find(|p| cfg.intrusion(p).is_some())
        .unwrap_or_else(|| panic!("no pitch of the shoulder enters the floor"));
    let mut refused = 0;
    let sent_before = mover.current().clone();
    let ended = cycle_n(&mut mover, 5, |io| {
        match io.send(&below) {
            Err(NotSent::Goal(MoveError::Refused(Refusal::JointsEnterZone(_)))) => refused += 1,
            other => panic!("{other:?}"),
        }
        // The write refused is the cycle's still.
        assert!(!io.has_sent());
    });
    assert_eq!(ended, Ok(Ended::Finished));
    assert_eq!(refused, 5);
    assert_eq!(mover.current(), &sent_before);
}

/// Runs `n` unpaced cycles of `each`, then finishes.
fn cycle_n<B: armctl::servo::ServoBus>(
    mover: &mut Mover<'_, B>,
    n: u64,
    mut each: impl FnMut(&mut armctl::motion::Io<'_, '_, B>),
) -> Result<Ended, String> {
    Cycle::unpaced()
        .run(mover, |io| {
            each(io);
            if io.index() + 1 >= n {
                Flow::Finish
            } else {
                Flow::Continue
            }
        })
        .map_err(|e| e.to_string())
}

/// A goal far from where the arm stands, so it is moving when stopped.
fn far(cfg: &ArmConfig, from: &JointAngles) -> JointAngles {
    let mut goal = from.clone();
    goal.set(dof(cfg, "shoulder_yaw"), 1.2);
    goal.set(dof(cfg, "elbow_flex"), 0.8);
    goal
}

#[test]
fn a_stop_raised_by_another_thread_brings_the_arm_to_rest() {
    let cfg = common::arm();
    let (mut mover, server) = mover(&cfg);
    let goal = far(&cfg, mover.current());
    let mut cycle = Cycle::paced(200.0);
    let stop = cycle.stop_flag();
    // Raised once the arm is on its way (30 cycles after the goal), by a
    // thread that knows nothing of the cycle but the flag.
    let (moving, on_its_way) = std::sync::mpsc::channel();
    let raiser = std::thread::spawn(move || {
        if on_its_way.recv().is_ok() {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    });
    let ended = cycle.run(&mut mover, |io| {
        match io.index() {
            0 => assert!(io.send(&goal).is_ok()),
            30 => assert!(moving.send(()).is_ok()),
            _ => {}
        }
        Flow::Continue
    });
    assert!(raiser.join().is_ok());
    assert_eq!(ended.map_err(|e| e.to_string()), Ok(Ended::Stopped));
    assert!(mover.arm().last_stop().is_some(), "a controlled stop");
    common::wait_until("the arm at rest", Duration::from_secs(5), || {
        at_rest(&server)
    });
    // Stopped short of the goal: it did not go on to it.
    let pan = server
        .chain()
        .servo(1)
        .map(|s| s.goal_position())
        .unwrap_or_default();
    let goal_ticks = mover.arm().servos()[0].spec.ticks_for(1.2);
    assert_ne!(pan, goal_ticks);
}

#[test]
fn an_update_that_asks_to_stop_gets_a_controlled_stop() {
    let cfg = common::arm();
    let (mut mover, _server) = mover(&cfg);
    let ended = Cycle::unpaced().run(&mut mover, |io| {
        if io.index() < 3 {
            Flow::Continue
        } else {
            Flow::Stop
        }
    });
    assert_eq!(ended.map_err(|e| e.to_string()), Ok(Ended::Stopped));
    assert!(mover.arm().last_stop().is_some());
}

#[test]
fn a_fault_mid_run_stops_every_servo_and_names_the_arm_and_the_servo() {
    let cfg = common::arm();
    let (mut mover, server) = mover(&cfg);
    let goal = far(&cfg, mover.current());
    let mut cycle = Cycle::paced(200.0).named("left");
    let ended = cycle.run(&mut mover, |io| {
        match io.index() {
            0 => assert!(io.send(&goal).is_ok()),
            10 => overload(&server, 4),
            // Long enough for a health check to see it.
            2000.. => panic!("the fault was never seen"),
            _ => {}
        }
        Flow::Continue
    });
    let err = match ended {
        Err(e) => e,
        Ok(e) => panic!("ended {e:?}"),
    };
    assert_eq!(err.arm, "left");
    assert!(
        matches!(&err.error, MoveError::Arm(a) if matches!(a.root(), ArmError::Hardware(_))),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.starts_with("left: ") && text.contains("servo 4 (elbow_flex): overload"),
        "{text}"
    );
    assert!(mover.arm().last_stop().is_some(), "the others stopped");
    common::wait_until("the arm at rest", Duration::from_secs(5), || {
        at_rest(&server)
    });
}

#[test]
fn a_loop_that_rides_out_a_fault_shows_it_stops_the_arm_and_goes_on_to_clear_it() {
    let cfg = common::arm();
    let (mut mover, server) = mover(&cfg);
    let goal = far(&cfg, mover.current());
    let mut cycle = Cycle::paced(200.0)
        .reading_vitals()
        .riding_out_servo_faults();
    let mut seen: Option<String> = None;
    let mut cleared_at = None;
    let ended = cycle.run(&mut mover, |io| {
        assert!(io.vitals().is_some_and(|v| !v.temperature_c.is_empty()));
        if let Some(f) = io.fault() {
            // Seen once, the arm already stopped; cleared from the loop.
            if seen.is_none() {
                seen = Some(f.to_string());
                assert!(
                    io.mover().arm().last_stop().is_some(),
                    "the arm was stopped"
                );
                let cleared = io.mover_mut().clear_faults(Some(&[4]));
                assert!(cleared.is_ok(), "{cleared:?}");
                cleared_at = Some(io.index());
            }
        }
        match io.index() {
            0 => assert!(io.send(&goal).is_ok()),
            10 => overload(&server, 4),
            2000.. => panic!("the fault was never seen"),
            _ => {}
        }
        // Some cycles after the fault was cleared, without another.
        match cleared_at {
            Some(at) if io.index() > at + 30 => Flow::Finish,
            _ => Flow::Continue,
        }
    });
    assert_eq!(ended.map_err(|e| e.to_string()), Ok(Ended::Finished));
    let seen = seen.unwrap_or_default();
    assert!(seen.contains("servo 4 (elbow_flex): overload"), "{seen}");
    assert!(
        mover.arm().faults().is_empty(),
        "{:?}",
        mover.arm().faults()
    );
    common::wait_until("the arm at rest", Duration::from_secs(5), || {
        at_rest(&server)
    });
}
