//! `armctl setup` against a simulated chain in factory state, servos
//! plugged in one at a time.

mod common;

use common::SimProcess;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout};

struct Setup {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: BufReader<ChildStdout>,
}

impl Setup {
    fn start(port: &str, extra: &[&str]) -> Setup {
        let mut args = vec!["--port", port, "--baud", "57600,1000000", "setup"];
        args.extend_from_slice(extra);
        let mut child = common::spawn_armctl(&args);
        let stdin = child.stdin.take();
        let stdout = BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("stdout")));
        Setup {
            child,
            stdin,
            stdout,
        }
    }

    fn line(&mut self) -> String {
        let mut l = String::new();
        self.stdout
            .read_line(&mut l)
            .unwrap_or_else(|e| panic!("{e}"));
        l
    }

    fn enter(&mut self) {
        let stdin = self.stdin.as_mut().unwrap_or_else(|| panic!("stdin"));
        writeln!(stdin).unwrap_or_else(|e| panic!("{e}"));
        stdin.flush().unwrap_or_else(|e| panic!("{e}"));
    }

    /// Plugs in each factory servo in turn (`next` on the simulator's
    /// console) as `steps` asks for it, and checks it was found at
    /// `factory_baud` and became its id at 1 Mbps.
    fn plug_in_each(&mut self, sim: &mut SimProcess, steps: &[(&str, u8)], factory_baud: u32) {
        for (dof, id) in steps {
            let prompt = self.line();
            assert!(
                prompt.starts_with(&format!("Connect the servo for {dof} ")),
                "{prompt}"
            );
            // The rehearsal plugs in the servo the step asks for.
            let plugged = sim.say("next");
            assert!(
                plugged.contains("plugged in a factory-new")
                    && plugged.contains(&format!(" for {dof} (")),
                "{plugged}"
            );
            self.enter();
            let done = self.line();
            assert!(
                done.starts_with(&format!("{dof}: found id 1 at {factory_baud} baud"))
                    && done.contains(&format!("now id {id} at 1000000 baud")),
                "{done}"
            );
        }
    }

    fn finish(mut self) -> (i32, String) {
        drop(self.stdin.take());
        let status = self.child.wait().unwrap_or_else(|e| panic!("{e}"));
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        (status.code().unwrap_or(-1), err)
    }
}

#[test]
fn every_servo_gets_its_id_baud_and_return_delay() {
    let mut sim = SimProcess::start_with(&["--factory"]);
    let port = sim.device.clone();
    let mut setup = Setup::start(&port, &[]);
    let steps = [
        ("shoulder_yaw", 1),
        ("shoulder_pitch", 2),
        ("shoulder_roll", 3),
        ("elbow_flex", 4),
        ("forearm_twist", 5),
        ("wrist_flex", 6),
        ("wrist_deviation", 7),
    ];
    setup.plug_in_each(&mut sim, &steps, 57_600);
    assert_eq!(setup.line().trim(), "7 servos set up");
    let (code, err) = setup.finish();
    assert_eq!(code, 0, "{err}");
    // Every servo answers as configured; the arm connects.
    let scan = common::one_json(&common::armctl(&["--port", &port, "scan", "--json"], None));
    let ids: Vec<i64> = scan["servos"]
        .as_array()
        .map(|a| a.iter().filter_map(|s| s["id"].as_i64()).collect())
        .unwrap_or_default();
    assert_eq!(ids, vec![1, 2, 3, 4, 5, 6, 7]);
    let mut bus = dynamixel2::Bus::open(&port, 1_000_000).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        bus.read_u8(4, 9).map(|r| r.data).ok(),
        Some(0),
        "Return Delay Time 0 µs"
    );
    drop(bus);
    let status = common::armctl(&["--port", &port, "status"], None);
    assert_eq!(common::code(&status), 0, "{}", common::stderr(&status));
}

#[test]
fn a_second_new_servo_on_the_line_stops_it() {
    let mut sim = SimProcess::start_with(&["--factory"]);
    let mut setup = Setup::start(&sim.device.clone(), &[]);
    let _prompt = setup.line();
    assert!(sim.say("next").contains("plugged in"));
    assert!(sim.say("attach XL430-W250 9 57600").contains("plugged in"));
    setup.enter();
    let (code, err) = setup.finish();
    assert_eq!(code, 7, "{err}");
    assert!(err.contains("more than one new servo answers"), "{err}");
}

#[test]
fn an_id_already_taken_or_a_wrong_model_stops_it() {
    // Two factory servos both answer as id 1 at 57600.
    let mut sim = SimProcess::start_with(&["--factory"]);
    let mut setup = Setup::start(&sim.device.clone(), &[]);
    let _ = setup.line();
    sim.say("next");
    sim.say("factory XM430-W350");
    setup.enter();
    let (code, err) = setup.finish();
    assert_eq!(code, 7, "{err}");
    assert!(
        err.contains("two servos answer as id 1 at 57600 baud"),
        "{err}"
    );

    let mut sim = SimProcess::start_with(&["--factory"]);
    let mut setup = Setup::start(&sim.device.clone(), &["--dof", "shoulder_yaw"]);
    let _ = setup.line();
    sim.say("factory XL430-W250");
    setup.enter();
    let (code, err) = setup.finish();
    assert_eq!(code, 7, "{err}");
    assert!(
        err.contains(
            "the new servo is id 1 at 57600 baud (XL430-W250), but the config says XM430-W350"
        ),
        "{err}"
    );
}

#[test]
fn end_of_input_stops_cleanly() {
    let sim = SimProcess::start_with(&["--factory"]);
    let mut setup = Setup::start(&sim.device.clone(), &[]);
    let _ = setup.line();
    let (code, err) = setup.finish();
    assert_eq!(code, 6, "{err}");
    assert!(
        err.contains("setup interrupted before shoulder_yaw; set up so far: none"),
        "{err}"
    );
}

#[test]
fn a_doubled_joint_s_shadow_is_set_up_to_follow_and_the_arm_connects() {
    let wx = ["-c", "config/wx250s.toml"];
    let mut sim = SimProcess::start_with(&["--factory", wx[0], wx[1]]);
    let port = sim.device.clone();
    let mut setup = Setup::start(&port, &wx);
    let steps = [
        ("waist", 1),
        ("shoulder", 2),
        ("shoulder's shadow", 3),
        ("elbow", 4),
        ("elbow's shadow", 5),
        ("forearm_roll", 6),
        ("wrist_angle", 7),
        ("wrist_rotate", 8),
        ("gripper", 9),
    ];
    setup.plug_in_each(&mut sim, &steps, 57_600);
    assert_eq!(setup.line().trim(), "9 servos set up");
    let (code, err) = setup.finish();
    assert_eq!(code, 0, "{err}");
    // The shadows follow their primaries: Drive Mode (reversed), Operating
    // Mode, Secondary ID.
    let mut bus = dynamixel2::Bus::open(&port, 1_000_000).unwrap_or_else(|e| panic!("{e}"));
    for (shadow, primary) in [(3u8, 2u8), (5, 4)] {
        let got = bus.read(shadow, 10, 3).map(|r| r.data).ok();
        assert_eq!(got, Some(vec![1, 3, primary]), "servo {shadow}");
    }
    drop(bus);
    // The arm connects (connect checks the shadows) and drives.
    let out = common::armctl(
        &[
            wx[0], wx[1], "--port", &port, "reach", "0.3", "0.1", "0.2", "--wait",
        ],
        None,
    );
    assert_eq!(common::code(&out), 0, "{}", common::stderr(&out));
}

#[test]
fn an_so101_s_factory_servos_get_ids_1_to_6_through_the_eeprom_lock() {
    // Feetech's factory servos all answer as id 1 at 1 Mbps, their EEPROM
    // locked: setup opens the lock for its writes and closes it after, and
    // sets up the servo that becomes id 1 last (before, every new servo
    // would answer with it).
    let so101 = ["-c", "config/so101.toml"];
    let mut sim = SimProcess::start_with(&["--factory", "-c", "config/so101.toml"]);
    let port = sim.device.clone();
    let mut setup = Setup::start(&port, &so101);
    let dofs = [
        ("shoulder_lift", 2),
        ("elbow_flex", 3),
        ("wrist_flex", 4),
        ("wrist_roll", 5),
        ("gripper", 6),
        ("shoulder_pan", 1),
    ];
    setup.plug_in_each(&mut sim, &dofs, 1_000_000);
    assert_eq!(setup.line().trim(), "6 servos set up");
    let (code, err) = setup.finish();
    assert_eq!(code, 0, "{err}");
    let listed = sim.list(6);
    // In the order plugged in.
    let ids: Vec<u8> = listed.iter().map(|s| s.id).collect();
    assert_eq!(ids, [2, 3, 4, 5, 6, 1]);
    let mut all = vec!["--port", port.as_str()];
    all.extend(so101);
    all.push("status");
    let status = common::armctl(&all, None);
    assert_eq!(common::code(&status), 0, "{}", common::stderr(&status));
}

#[test]
fn two_new_feetech_servos_on_the_line_at_once_are_refused_before_anything_is_written() {
    // No broadcast ping: both answer the one ping of id 1, and both are heard.
    let so101 = ["-c", "config/so101.toml"];
    let mut sim = SimProcess::start_with(&["--factory", "-c", "config/so101.toml"]);
    let mut setup = Setup::start(&sim.device.clone(), &so101);
    let _prompt = setup.line();
    assert!(sim.say("next").contains("plugged in"));
    assert!(sim.say("next").contains("plugged in"));
    setup.enter();
    let (code, err) = setup.finish();
    assert_eq!(code, 7, "{err}");
    // Heard twice, or garbling each other: refused either way.
    assert!(
        err.contains("two servos answer as id 1 at 1000000 baud")
            || err.contains("replies at 1000000 baud stayed garbled"),
        "{err}"
    );
    // Both still factory-new.
    let ids: Vec<u8> = sim.list(2).iter().map(|s| s.id).collect();
    assert_eq!(ids, [1, 1]);
}

#[test]
fn a_run_goes_on_after_the_servos_it_is_told_are_done() {
    let so101 = ["-c", "config/so101.toml"];
    let mut sim = SimProcess::start_with(&["--factory", "-c", "config/so101.toml"]);
    let port = sim.device.clone();
    // The first servo, then the end of input: the message says how to go on.
    let mut setup = Setup::start(&port, &so101);
    setup.plug_in_each(&mut sim, &[("shoulder_lift", 2)], 1_000_000);
    let _next_prompt = setup.line();
    let (code, err) = setup.finish();
    assert_eq!(code, 6, "{err}");
    let hint = format!(
        "go on with `armctl -c config/so101.toml --port {port} setup --done shoulder_lift`"
    );
    assert!(err.contains(&hint), "{err}");
    // Run as said: shoulder_lift is not set up again; the next is elbow_flex.
    let mut setup = Setup::start(&port, &[&so101[..], &["--done", "shoulder_lift"]].concat());
    setup.plug_in_each(&mut sim, &[("elbow_flex", 3)], 1_000_000);
    let (code, err) = setup.finish();
    assert_eq!(code, 6, "{err}");
    let ids: Vec<u8> = sim.list(2).iter().map(|s| s.id).collect();
    assert_eq!(ids, [2, 3]);
}
