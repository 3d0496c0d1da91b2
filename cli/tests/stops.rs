//! Controlled stops, watched from the simulator's own console (not through
//! the port armctl holds): for a signal or a fault while the arm moves at its
//! configured speed, every servo that was moving comes to rest within 300 ms
//! of the event (350 ms where a fault must first be noticed) and none goes
//! more than 3 ticks back against the way it was going.
//!
//! A stop that wrote Goal Position := Present Position would fail here: at
//! the default profile the arm brakes at 360 °/s², passes that goal by about
//! 130 ticks and comes back, at rest only about 0.6 s after the event.

mod common;

use common::{kill, stderr_of, ListedServo, SimProcess};
use std::process::Child;
use std::time::{Duration, Instant};

/// The simulator's console sampled as fast as it answers: when, and each
/// servo as `list` shows it.
struct Track {
    samples: Vec<(Instant, Vec<ListedServo>)>,
}

impl Track {
    fn new() -> Track {
        Track {
            samples: Vec::new(),
        }
    }

    /// Samples `servos` servos for `span`.
    fn sample_for(&mut self, sim: &mut SimProcess, servos: usize, span: Duration) {
        let until = Instant::now() + span;
        while Instant::now() < until {
            self.sample(sim, servos);
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn sample(&mut self, sim: &mut SimProcess, servos: usize) {
        let listed = sim.list(servos);
        self.samples.push((Instant::now(), listed));
    }

    /// Samples until some servo has been moving (its position changing
    /// between looks) for `moving_for`; `None` if none moves within 5 s.
    fn until_moving(
        &mut self,
        sim: &mut SimProcess,
        servos: usize,
        moving_for: Duration,
    ) -> Option<()> {
        let deadline = Instant::now() + Duration::from_secs(5);
        let mut since: Option<Instant> = None;
        while Instant::now() < deadline {
            let before = self.samples.last().map(|(_, l)| l.clone());
            self.sample(sim, servos);
            let now = &self.samples[self.samples.len() - 1].1;
            let moved = before.is_some_and(|b| {
                b.iter()
                    .zip(now)
                    .any(|(a, c)| a.present_ticks != c.present_ticks)
            });
            match (moved, since) {
                (true, None) => since = Some(Instant::now()),
                (true, Some(t)) if t.elapsed() >= moving_for => return Some(()),
                _ => {}
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        None
    }

    /// Servo `id`'s positions, with the time since `event` (negative
    /// before it), ms.
    fn of(&self, id: u8, event: Instant) -> Vec<(f64, i64)> {
        self.samples
            .iter()
            .filter_map(|(at, listed)| {
                let ms = if *at >= event {
                    at.duration_since(event).as_secs_f64() * 1000.0
                } else {
                    -(event.duration_since(*at).as_secs_f64() * 1000.0)
                };
                listed
                    .iter()
                    .find(|s| s.id == id)
                    .map(|s| (ms, s.present_ticks))
            })
            .collect()
    }

    /// Checks the stop of every servo but those in `skip`, seen from the
    /// event: each one that was moving (more than 2 ticks in the 40 ms
    /// before) at rest within `limit_ms` and never more than 3 ticks back
    /// against its way. Returns how many were moving and the latest rest, ms.
    fn assert_stopped(&self, ids: &[u8], event: Instant, limit_ms: f64) -> (usize, f64) {
        let mut moving = 0;
        let mut latest: f64 = 0.0;
        for &id in ids {
            let track = self.of(id, event);
            let before: Vec<&(f64, i64)> = track
                .iter()
                .filter(|(ms, _)| (-40.0..=0.0).contains(ms))
                .collect();
            let (Some(first), Some(last)) = (before.first(), before.last()) else {
                panic!("servo {id}: no look just before the event");
            };
            let way = (last.1 - first.1).signum();
            if (last.1 - first.1).abs() <= 2 {
                continue;
            }
            moving += 1;
            let after: Vec<&(f64, i64)> = track.iter().filter(|(ms, _)| *ms >= 0.0).collect();
            let rest = after.last().map_or(0, |s| s.1);
            let farthest = after.iter().map(|s| s.1 * way).max().unwrap_or(rest * way);
            let back = farthest - rest * way;
            assert!(
                back <= 3,
                "servo {id} went {back} ticks back against its way after the stop: {after:?}"
            );
            // The first look from which it stays where it ends.
            let settled = after
                .iter()
                .rposition(|s| s.1 != rest)
                .map_or(0.0, |i| after.get(i + 1).map_or(f64::INFINITY, |s| s.0));
            assert!(
                settled <= limit_ms,
                "servo {id} at rest only {settled:.0} ms after the event: {after:?}"
            );
            latest = latest.max(settled);
        }
        (moving, latest)
    }
}

/// Waits (5 s at most) for `child` to end: its exit code and stderr.
fn ended(mut child: Child) -> (Option<i32>, String) {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Ok(Some(status)) = child.try_wait() {
            return (status.code(), stderr_of(&mut child));
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("armctl still running: {}", stderr_of(&mut child));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

const ARM: [u8; 7] = [1, 2, 3, 4, 5, 6, 7];

/// A far target for the desk arm: at 90 °/s the move takes about 1.5 s.
const FAR: [&str; 3] = ["0.05", "-0.3", "0.15"];

/// Drives `args` on a default-speed desk arm, brings about `event` once the
/// arm has moved for 300 ms, and checks the stop from the console.
fn stop_is_controlled(
    args: &[&str],
    event: impl FnOnce(&mut SimProcess, u32),
    code: i32,
    says: &str,
    limit_ms: f64,
) {
    stop_is_controlled_on(None, &ARM, args, event, code, says, limit_ms);
}

/// [`stop_is_controlled`] on the arm of `config` (the desk arm's if
/// `None`), whose servos are `ids`.
fn stop_is_controlled_on(
    config: Option<&str>,
    ids: &[u8],
    args: &[&str],
    event: impl FnOnce(&mut SimProcess, u32),
    code: i32,
    says: &str,
    limit_ms: f64,
) {
    let mut sim = match config {
        Some(c) => SimProcess::start_with(&["-c", c]),
        None => SimProcess::start(),
    };
    let mut all = vec!["--port", sim.device.as_str()];
    if let Some(c) = config {
        all.extend(["-c", c]);
    }
    all.extend_from_slice(args);
    let child = common::spawn_armctl(&all);
    let mut track = Track::new();
    track
        .until_moving(&mut sim, ids.len(), Duration::from_millis(300))
        .unwrap_or_else(|| panic!("the arm never moved"));
    let at = Instant::now();
    event(&mut sim, child.id());
    track.sample_for(&mut sim, ids.len(), Duration::from_millis(700));
    let (exit, err) = ended(child);
    let (moving, latest) = track.assert_stopped(ids, at, limit_ms);
    assert_eq!(exit, Some(code), "{err}");
    assert!(err.contains(says), "{err}");
    assert!(err.contains("decelerated to rest in"), "{err}");
    assert!(moving >= 2, "only {moving} servos were moving at the event");
    eprintln!("{moving} servos moving, all at rest {latest:.0} ms after the event");
}

fn reach_wait() -> Vec<&'static str> {
    let mut args = vec!["reach"];
    args.extend_from_slice(&FAR);
    args.push("--wait");
    args
}

#[test]
fn sigterm_during_reach_wait_decelerates_to_rest() {
    stop_is_controlled(
        &reach_wait(),
        |_, pid| kill("-TERM", pid),
        6,
        "interrupted by SIGTERM",
        300.0,
    );
}

#[test]
fn sigint_during_reach_wait_decelerates_to_rest() {
    stop_is_controlled(
        &reach_wait(),
        |_, pid| kill("-INT", pid),
        6,
        "interrupted by SIGINT",
        300.0,
    );
}

#[test]
fn a_fault_during_reach_wait_decelerates_every_servo_to_rest() {
    stop_is_controlled(
        &reach_wait(),
        |sim, _| assert!(!sim.say("fault 3 overload").starts_with("error")),
        7,
        "servo 3 (",
        350.0,
    );
}

/// The SO-101's arm servos and gripper (Feetech STS3215s).
const SO101: [u8; 6] = [1, 2, 3, 4, 5, 6];

#[test]
fn sigint_during_an_so101_reach_decelerates_its_feetech_servos_to_rest() {
    stop_is_controlled_on(
        Some("config/so101.toml"),
        &SO101,
        &["reach", "0.2", "0.05", "0.15", "--wait"],
        |_, pid| kill("-INT", pid),
        6,
        "interrupted by SIGINT",
        300.0,
    );
}

#[test]
fn a_fault_during_an_so101_reach_decelerates_every_servo_to_rest() {
    stop_is_controlled_on(
        Some("config/so101.toml"),
        &SO101,
        &["reach", "0.2", "0.05", "0.15", "--wait"],
        |sim, _| assert!(!sim.say("fault 3 overload").starts_with("error")),
        7,
        "servo 3 (",
        350.0,
    );
}

#[test]
fn a_fault_during_a_stream_decelerates_every_servo_to_rest() {
    let mut sim = SimProcess::start();
    let mut child = common::spawn_armctl(&["--port", &sim.device, "reach", "-"]);
    {
        use std::io::Write;
        let stdin = child.stdin.as_mut().unwrap_or_else(|| panic!("stdin"));
        writeln!(stdin, "{}", FAR.join(" ")).unwrap_or_else(|e| panic!("{e}"));
    }
    let mut track = Track::new();
    track
        .until_moving(&mut sim, ARM.len(), Duration::from_millis(300))
        .unwrap_or_else(|| panic!("the arm never moved"));
    let at = Instant::now();
    assert!(!sim.say("fault 5 overload").starts_with("error"));
    track.sample_for(&mut sim, ARM.len(), Duration::from_millis(700));
    let (exit, err) = ended(child);
    let (moving, _) = track.assert_stopped(&ARM, at, 350.0);
    assert_eq!(exit, Some(7), "{err}");
    assert!(
        err.contains("servo 5 (") && err.contains("decelerated to rest in"),
        "{err}"
    );
    assert!(moving >= 2, "only {moving} servos were moving at the fault");
}

#[test]
fn sigint_during_reach_linear_decelerates_to_rest() {
    let mut args = vec!["reach"];
    args.extend_from_slice(&FAR);
    args.extend_from_slice(&["--linear", "--duration", "2"]);
    stop_is_controlled(
        &args,
        |_, pid| kill("-INT", pid),
        6,
        "interrupted by SIGINT",
        300.0,
    );
}

#[test]
fn sigterm_during_grip_decelerates_the_gripper_to_rest() {
    // The OpenMANIPULATOR-X: four arm servos and the gripper (id 15).
    let mut sim = SimProcess::spawn(&["-c", "config/open_manipulator_x.toml", "--no-wire-timing"]);
    let servos = [11, 12, 13, 14, 15];
    let child = common::spawn_armctl(&common::words(&format!(
        "-c config/open_manipulator_x.toml --port {} grip close --wait",
        sim.device
    )));
    let mut track = Track::new();
    track
        .until_moving(&mut sim, servos.len(), Duration::from_millis(300))
        .unwrap_or_else(|| panic!("the gripper never moved"));
    let at = Instant::now();
    kill("-TERM", child.id());
    track.sample_for(&mut sim, servos.len(), Duration::from_millis(700));
    let (exit, err) = ended(child);
    let (moving, _) = track.assert_stopped(&servos, at, 300.0);
    assert_eq!(exit, Some(6), "{err}");
    assert!(err.contains("decelerated to rest in"), "{err}");
    assert_eq!(moving, 1, "the gripper alone was moving");
}
