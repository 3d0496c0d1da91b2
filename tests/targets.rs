//! The library's target loop ([`armctl::motion::targets::serve`]) on the
//! real backend over a pty to the simulated chain: a target is sent the
//! moment it is filed, not at the next cycle; a target the arm cannot take
//! and one the checks refuse are counted by reason and said; a stop from
//! another thread brings the simulated servos themselves to rest.

mod common;

use armctl::motion::targets::{self, Mailbox, Outlet, TargetChecks};
use armctl::motion::{Cycle, Ended, Flow};
use armctl::servo::MotionReading;
use glam::DVec3;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Counts the cycles and keeps what the loop said it refused.
#[derive(Default)]
struct Counting {
    cycles: Arc<AtomicU64>,
    refused: Arc<Mutex<Vec<String>>>,
}

impl Outlet for Counting {
    fn cycle(&mut self, reading: &MotionReading) -> Flow {
        assert!(!reading.position_rad.is_empty());
        self.cycles.fetch_add(1, Ordering::SeqCst);
        Flow::Continue
    }

    fn refused(&mut self, text: &str) {
        self.refused
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(text.to_string());
    }
}

/// Waits (up to 10 s) until `done`.
fn wait_for(what: &str, done: impl Fn() -> bool) {
    let until = Instant::now() + Duration::from_secs(10);
    while !done() {
        assert!(Instant::now() < until, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn targets_go_out_as_they_arrive_refusals_are_counted_and_a_stop_rests_the_arm() {
    let cfg = common::arm();
    let (mut mover, server) = common::sim_mover(&cfg);
    let home = mover.current().clone();

    let mailbox = Mailbox::new();
    let checks = TargetChecks::new(&cfg);
    let stop = Arc::new(AtomicBool::new(false));
    let mut outlet = Counting::default();
    let (cycles, refused) = (Arc::clone(&outlet.cycles), Arc::clone(&outlet.refused));
    // Two cycles a second: a target sent at once is sent long before the
    // second cycle is due.
    let mut cycle = Cycle::paced(2.0).woken_by(mailbox.wake());
    let sender = {
        let (mailbox, stop) = (Arc::clone(&mailbox), Arc::clone(&stop));
        std::thread::spawn(move || {
            wait_for("the first cycle", || cycles.load(Ordering::SeqCst) == 1);
            let point = checks.point(DVec3::new(0.2, 0.05, 0.15));
            assert!(mailbox.file("point", point, None).is_none());
            wait_for("the point sent", || mailbox.lock().counts.targets_sent == 1);
            let cycles_when_sent = cycles.load(Ordering::SeqCst);
            // Far out of reach: the arm refuses it, nothing is sent.
            let far = checks.point(DVec3::new(5.0, 0.0, 0.0));
            mailbox.file("point", far, None);
            wait_for("the far point refused", || {
                mailbox.lock().counts.rejected == 1
            });
            // The checks refuse a joint past its limit before it is filed.
            let bent = checks.joints(&["elbow_flex".to_string()], &[9.0]);
            let said = mailbox.file("joint_command", bent, None);
            stop.store(true, Ordering::SeqCst);
            (cycles_when_sent, said)
        })
    };
    let ended = targets::serve(&mut cycle, &mut mover, &mailbox, &stop, &mut outlet);
    let (cycles_when_sent, said) = sender.join().unwrap_or_else(|_| panic!("the sender"));
    assert_eq!(ended.map_err(|e| e.to_string()), Ok(Ended::Stopped));
    assert_eq!(cycles_when_sent, 1, "the target waited for a cycle");
    assert!(
        said.as_deref()
            .is_some_and(|s| s.starts_with("joint_command: elbow_flex")),
        "{said:?}"
    );
    let inbox = mailbox.lock();
    let c = &inbox.counts;
    assert_eq!((c.received, c.accepted, c.rejected), (3, 2, 2));
    assert_eq!((c.targets_sent, c.not_reached), (1, 0));
    assert_eq!(c.by_reason.get("too_far"), Some(&1));
    assert_eq!(c.by_reason.get("outside_limits"), Some(&1));
    let heard = refused.lock().unwrap_or_else(|e| e.into_inner()).clone();
    assert!(
        heard.len() == 1 && heard[0].starts_with("target: "),
        "{heard:?}"
    );
    // The point was sent: the arm left home.
    assert_ne!(mover.current(), &home);
    // At rest on the servos themselves, read twice 50 ms apart.
    assert!(common::at_rest(&server, 7));
}
