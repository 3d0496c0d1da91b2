//! Faults while the arm moves, through `armctl sim`'s pty: a servo that
//! fails, goes silent or leaves the bus mid-stream or mid-wait stops every
//! servo; signals stop the arm; a second program cannot take the port.

mod common;

use common::{armctl, code, kill, slow_arm, stderr, SimProcess};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, Stdio};
use std::time::{Duration, Instant};

/// A running `armctl` with stdin to feed and stderr to read.
struct Driver {
    child: Child,
    stdin: Option<ChildStdin>,
}

impl Driver {
    fn start(args: &[&str]) -> Driver {
        let mut child = common::spawn_armctl(args);
        let stdin = child.stdin.take();
        Driver { child, stdin }
    }

    fn send(&mut self, line: &str) {
        let stdin = self
            .stdin
            .as_mut()
            .unwrap_or_else(|| panic!("stdin closed"));
        writeln!(stdin, "{line}").unwrap_or_else(|e| panic!("{e}"));
        stdin.flush().unwrap_or_else(|e| panic!("{e}"));
    }

    /// Reads stdout until a line contains `what` (the process is then past
    /// that point).
    fn stdout_until(&mut self, what: &str) -> String {
        let out = self
            .child
            .stdout
            .as_mut()
            .unwrap_or_else(|| panic!("stdout"));
        let mut reader = BufReader::new(out);
        let mut seen = String::new();
        while !seen.contains(what) {
            let mut line = String::new();
            if reader.read_line(&mut line).unwrap_or(0) == 0 {
                break;
            }
            seen.push_str(&line);
        }
        seen
    }

    /// Waits (at most `limit`) for it to exit: its code, its stderr, and how
    /// long it took from the call.
    fn exit_within(mut self, limit: Duration) -> (Option<i32>, String, Duration) {
        let began = Instant::now();
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                let mut err = String::new();
                if let Some(mut e) = self.child.stderr.take() {
                    let _ = e.read_to_string(&mut err);
                }
                return (status.code(), err, began.elapsed());
            }
            if began.elapsed() > limit {
                let _ = self.child.kill();
                let _ = self.child.wait();
                let mut err = String::new();
                if let Some(mut e) = self.child.stderr.take() {
                    let _ = e.read_to_string(&mut err);
                }
                panic!("armctl still running after {limit:?}; stderr: {err}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// A far target from home: at 3°/s the move takes many seconds.
const FAR: &str = "0.25 0.1 0.2";

/// A `reach -` stream on the slow arm, its first (far) target sent and
/// said to be sent.
fn streaming() -> (tempfile::TempDir, SimProcess, Driver) {
    let (dir, config, sim) = slow_sim();
    let mut drive = Driver::start(&["-c", &config, "--port", &sim.device, "reach", "-"]);
    drive.send(FAR);
    drive.stdout_until("sent in one sync write");
    (dir, sim, drive)
}

/// The slow arm (3°/s) served by `armctl sim`, and its config.
fn slow_sim() -> (tempfile::TempDir, String, SimProcess) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = slow_arm(dir.path()).display().to_string();
    let sim = SimProcess::spawn(&["-c", &config, "--no-wire-timing"]);
    (dir, config, sim)
}

/// Injects `fault` while a `reach -` stream is idle, waiting for its next
/// line: the stream notices within a bounded time, stops every servo, names
/// the servo and exits 7.
fn stream_notices(fault: &str, id: u8, says: &str) {
    let (_dir, mut sim, drive) = streaming();
    sim.wait_for_motion();
    assert!(!sim.say(fault).starts_with("error"), "{fault}");
    sim.unplugged = fault.starts_with("detach");
    let (code, err, took) = drive.exit_within(Duration::from_secs(5));
    assert_eq!(code, Some(7), "{err}");
    assert!(
        err.contains(&format!("servo {id} (")) && err.contains(says),
        "{err}"
    );
    assert!(err.contains("decelerated to rest in"), "{err}");
    // Noticed within a bounded time: the check period (50 ms) plus, for a
    // silent servo, the retries' timeouts.
    assert!(took < Duration::from_millis(1500), "took {took:?}: {err}");
    sim.assert_still(&[id]);
}

#[test]
fn a_stream_stops_the_arm_on_a_hardware_error() {
    stream_notices("fault 3 overload", 3, "overload");
}

#[test]
fn a_stream_stops_the_arm_when_a_servo_is_unplugged() {
    stream_notices("detach 1", 1, "does not answer");
}

#[test]
fn a_stream_stops_the_arm_when_a_servo_goes_silent() {
    stream_notices("absent 4", 4, "does not answer");
}

#[test]
fn a_stream_that_gets_lines_fast_still_checks() {
    let (_dir, mut sim, mut drive) = streaming();
    sim.say("fault 6 overheating");
    // Lines keep coming; the fault still ends the stream.
    for _ in 0..100 {
        if drive.child.try_wait().ok().flatten().is_some() {
            break;
        }
        let stdin = drive.stdin.as_mut().unwrap_or_else(|| panic!("stdin"));
        if writeln!(stdin, "0.25 0.1 0.2").is_err() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let (code, err, _) = drive.exit_within(Duration::from_secs(5));
    assert_servo_stopped(code, &err, 6, "overheating");
    sim.assert_still(&[6]);
}

/// A simulated arm with its torque switched `torque` (`on`, `off`), then
/// the console's `fault` given; and its port.
fn faulted(torque: &str, fault: &str) -> (SimProcess, String) {
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    assert_eq!(code(&armctl(&["--port", &port, "torque", torque], None)), 0);
    sim.say(fault);
    (sim, port)
}

/// That armctl ended with exit 7 (a servo fault), naming servo `id` and
/// `why` on stderr.
fn assert_servo_stopped(code: Option<i32>, err: &str, id: u8, why: &str) {
    assert_eq!(code, Some(7), "{err}");
    assert!(
        err.contains(&format!("servo {id} (")) && err.contains(why),
        "{err}"
    );
}

/// Starts a slow `reach … --wait`, gives the console `fault` mid-move, and
/// returns armctl's exit code and stderr once every servo but `id` is
/// checked to be still.
fn during_wait(fault: &str, id: u8) -> (Option<i32>, String) {
    let (_dir, config, mut sim) = slow_sim();
    let drive = Driver::start(&common::words(&format!(
        "-c {config} --port {} reach 0.25 0.1 0.2 --wait",
        sim.device
    )));
    sim.wait_for_motion();
    sim.say(fault);
    let (code, err, _) = drive.exit_within(Duration::from_secs(5));
    sim.assert_still(&[id]);
    (code, err)
}

#[test]
fn a_fault_during_wait_stops_every_servo() {
    let (code, err) = during_wait("fault 3 overload", 3);
    assert_servo_stopped(code, &err, 3, "overload");
    assert!(err.contains("decelerated to rest in"), "{err}");
    // The library's hint, said as the command that does it.
    assert!(
        err.contains("hint: `armctl -c ") && err.contains(" reboot` clears"),
        "{err}"
    );
}

#[test]
fn a_servo_gone_during_wait_stops_the_others_and_exits_7() {
    let (code, err) = during_wait("absent 2", 2);
    assert_servo_stopped(code, &err, 2, "does not answer");
    assert!(err.contains("servo 2 could not be read"), "{err}");
}

#[test]
fn sigterm_sighup_and_sigquit_stop_a_move_like_ctrl_c() {
    for (signal, name) in [
        ("-TERM", "SIGTERM"),
        ("-HUP", "SIGHUP"),
        ("-QUIT", "SIGQUIT"),
    ] {
        let (_dir, config, mut sim) = slow_sim();
        let drive = Driver::start(&common::words(&format!(
            "-c {config} --port {} reach 0.25 0.1 0.2 --wait",
            sim.device
        )));
        sim.wait_for_motion();
        kill(signal, drive.child.id());
        let (code, err, _) = drive.exit_within(Duration::from_secs(5));
        assert_eq!(code, Some(6), "{signal}: {err}");
        assert!(
            err.contains(&format!(
                "interrupted by {name}; the arm decelerated to rest in"
            )),
            "{err}"
        );
        sim.assert_still(&[]);
    }
}

#[test]
fn ctrl_c_while_a_stream_waits_for_a_line_acts_at_once() {
    let (_dir, mut sim, drive) = streaming();
    sim.wait_for_motion();
    kill("-INT", drive.child.id());
    let (code, err, took) = drive.exit_within(Duration::from_secs(5));
    assert_eq!(code, Some(6), "{err}");
    assert!(took < Duration::from_millis(500), "took {took:?}");
    assert!(err.contains("interrupted by SIGINT (Ctrl-C)"), "{err}");
    sim.assert_still(&[]);
}

#[test]
fn torque_on_a_servo_in_a_hardware_error_is_refused_naming_it() {
    let (mut sim, port) = faulted("off", "fault 5 overload");
    let out = armctl(&["--port", &port, "torque", "on"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 5 (forearm_twist): overload"),
        "{}",
        stderr(&out)
    );
    let listed = sim.list(7);
    assert!(!listed[4].torque_on, "{listed:?}");
}

#[test]
fn a_second_armctl_on_the_port_is_told_who_holds_it() {
    let mut sim = SimProcess::start();
    let mut first = Driver::start(&["--port", &sim.device, "reach", "-"]);
    first.send("0.3 0 0.2");
    first.stdout_until("sent in one sync write");
    let out = armctl(&["--port", &sim.device, "status"], None);
    assert_eq!(code(&out), 8, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!("port busy: held by pid {}", first.child.id())),
        "{}",
        stderr(&out)
    );
    drop(first.stdin.take());
    let (code_first, err, _) = first.exit_within(Duration::from_secs(5));
    assert_eq!(code_first, Some(0), "{err}");
    // Free again once the holder is done.
    let out = armctl(&["--port", &sim.device, "status"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    drop(sim.say("list"));
}

#[test]
fn a_link_a_live_simulator_serves_is_refused() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("arm-port").display().to_string();
    let first = SimProcess::spawn(&["--link", &link, "--no-wire-timing"]);
    let out = common::command()
        .args(["sim", "--link", &link])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 8, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!(
            "a live simulator already serves it (pid {})",
            first.child.id()
        )),
        "{}",
        stderr(&out)
    );
    // The first one's link is untouched.
    assert_eq!(
        std::fs::read_link(&link)
            .ok()
            .map(|p| p.display().to_string()),
        Some(first.device.clone())
    );
    // A link left by a simulator killed with -9 is taken over.
    let mut first = first;
    let _ = first.child.kill();
    let _ = first.child.wait();
    let second = SimProcess::spawn(&["--link", &link, "--no-wire-timing"]);
    assert_eq!(
        std::fs::read_link(&link)
            .ok()
            .map(|p| p.display().to_string()),
        Some(second.device.clone())
    );
    let status = second.finish();
    assert!(status.success());
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "link removed at exit"
    );
}

/// The ids `scan --json` lists, in order, and what it could not read.
fn scanned(out: &std::process::Output) -> (Vec<u64>, usize) {
    let v = common::one_json(out);
    let ids = v["servos"]
        .as_array()
        .map(|a| a.iter().filter_map(|s| s["id"].as_u64()).collect())
        .unwrap_or_default();
    let bad = v["unreadable"].as_array().map_or(99, Vec::len);
    (ids, bad)
}

#[test]
fn scan_tries_a_garbled_reply_again_and_lists_each_servo_once() {
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    // Broadcast: one garbled reply cuts the first pass short.
    sim.say("corrupt 3 1");
    let out = armctl(&["--port", &port, "scan", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(scanned(&out), (vec![1, 2, 3, 4, 5, 6, 7], 0));
    // Every baud after a cut-short pass: no late reply passes for another
    // baud's servo.
    sim.say("corrupt 2 1");
    let out = armctl(&["--port", &port, "scan", "--baud", "all", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(scanned(&out), (vec![1, 2, 3, 4, 5, 6, 7], 0));
    // By id, a garbled reply and a dropped one are tried again.
    sim.say("corrupt 5 1");
    sim.say("drop 6 1");
    let out = armctl(&["--port", &port, "scan", "--ids", "1-7", "--json"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(scanned(&out), (vec![1, 2, 3, 4, 5, 6, 7], 0));
}

#[test]
fn scan_reports_what_stayed_unreadable_and_exits_7() {
    let mut sim = SimProcess::start();
    let port = sim.device.clone();
    sim.say("corrupt 4 100");
    let out = armctl(&["--port", &port, "scan", "--ids", "1-7", "--json"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert_eq!(scanned(&out), (vec![1, 2, 3, 5, 6, 7], 1));
    let v = common::one_json(&out);
    assert_eq!(v["unreadable"][0]["id"], 4);
    assert!(
        stderr(&out).contains("servo 4 could not be read after 3 attempt(s)"),
        "{}",
        stderr(&out)
    );
    let out = armctl(&["--port", &port, "scan", "--json"], None);
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let (ids, bad) = scanned(&out);
    assert_eq!(bad, 1);
    let mut unique = ids.clone();
    unique.dedup();
    assert_eq!(unique, ids, "an id listed twice");
}

#[test]
fn reboot_says_which_servo_and_bit_and_leaves_torque_off_unless_asked() {
    let (mut sim, port) = faulted("on", "fault 4 overload");
    let out = armctl(&["--port", &port, "reboot", "elbow_flex"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = common::stdout(&out);
    assert!(
        text.contains("before the reboot: servo 4 (elbow_flex): overload (0x20)"),
        "{text}"
    );
    assert!(text.contains("torque is off"), "{text}");
    let listed = sim.list(7);
    assert!(
        !listed[3].torque_on && listed[3].hardware_error == 0,
        "{listed:?}"
    );
    // Asked to, it switches torque back on, holding where it stands.
    let out = armctl(&["--port", &port, "reboot", "--torque-on"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(common::stdout(&out).contains("no hardware error before the reboot"));
    let listed = sim.list(7);
    assert!(listed.iter().all(|s| s.torque_on), "{listed:?}");
    assert!(
        listed.iter().all(|s| s.goal_ticks == s.present_ticks),
        "{listed:?}"
    );
}

#[test]
fn ctrl_c_during_a_linear_move_stops_the_arm_where_it_is() {
    let (_dir, config, mut sim) = slow_sim();
    let drive = Driver::start(&common::words(&format!(
        "-c {config} --port {} reach 0.25 0.1 0.2 --linear --duration 4",
        sim.device
    )));
    // The path is solved, then goals go out at 100 Hz for 4 s.
    sim.wait_for_motion();
    kill("-INT", drive.child.id());
    let (code, err, took) = drive.exit_within(Duration::from_secs(5));
    assert_eq!(code, Some(6), "{err}");
    assert!(took < Duration::from_millis(500), "took {took:?}");
    assert!(err.contains("interrupted by SIGINT (Ctrl-C)"), "{err}");
    // It says how far it got: soon after the start of a 4 s move.
    let pct: Option<f64> = err
        .split("was stopped ")
        .nth(1)
        .and_then(|rest| rest.split(" %").next())
        .and_then(|n| n.trim().parse().ok());
    assert!(pct.is_some_and(|p| p < 90.0), "{err}");
    sim.assert_still(&[]);
}
