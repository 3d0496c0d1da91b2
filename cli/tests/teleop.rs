//! `armctl teleop` end to end: an SO-101 leader and follower, each an
//! `armctl sim` of its own, the leader moved by hand through the console,
//! the follower watched through its simulator: it eases in, tracks, holds
//! on a jump or a leader that drops out and follows again, stops on a
//! fault and on Ctrl-C; a recording holds both arms.

mod common;

use armctl_ros2::bag::read_joint_states;
use common::{code, kill, stderr, SimProcess};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const FOLLOWER: &str = "config/so101.toml";
const LEADER: &str = "config/so101_leader.toml";

fn tmp(name: &str) -> PathBuf {
    common::scratch("teleop", name)
}

fn sim(config: &str, dir: &Path) -> SimProcess {
    let mut s = SimProcess::spawn_remembering(&["-c", config, "--no-wire-timing", "--reset"], dir);
    s.servos = 6;
    s
}

struct Pair {
    leader: SimProcess,
    follower: SimProcess,
    dir: PathBuf,
}

fn pair(name: &str) -> Pair {
    let dir = tmp(name);
    Pair {
        leader: sim(LEADER, &dir.join("leader")),
        follower: sim(FOLLOWER, &dir.join("follower")),
        dir,
    }
}

impl Pair {
    fn teleop(&self, extra: &[&str]) -> std::process::Child {
        let mut args = vec![
            "-c",
            FOLLOWER,
            "--port",
            &self.follower.device,
            "teleop",
            "--leader",
            LEADER,
            "--leader-port",
            &self.leader.device,
        ];
        args.extend_from_slice(extra);
        common::spawn_remembering(&args, &self.dir)
    }
}

/// Servo `id`'s present position on a simulator.
fn ticks(sim: &mut SimProcess, id: u8) -> i64 {
    sim.list(6)[usize::from(id - 1)].present_ticks
}

/// Waits (5 s at most) until servo `id` of `sim` is within 3 ticks of
/// `want`.
fn wait_for(sim: &mut SimProcess, id: u8, want: i64) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while (ticks(sim, id) - want).abs() > 3 {
        assert!(
            Instant::now() < deadline,
            "servo {id} at {} not {want}",
            ticks(sim, id)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits (10 s at most) until teleop runs its loop: every servo of the
/// follower but the gripper (listed last) with its torque on and its goal
/// where it stands (the ease-in from a leader where the follower is, done),
/// and both arms' buses busy with the loop's reads and writes since.
fn wait_following(follower: &mut SimProcess, leader: &mut SimProcess) {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let servos = follower.list(follower.servos);
        let arm = &servos[..servos.len() - 1];
        if arm
            .iter()
            .all(|s| s.torque_on && (s.goal_ticks - s.present_ticks).abs() <= 3)
        {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "teleop never held the arm: {arm:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Some 20 cycles of the loop on each bus.
    let (f0, l0) = (follower.packets_received(), leader.packets_received());
    while follower.packets_received() < f0 + 40 || leader.packets_received() < l0 + 20 {
        assert!(Instant::now() < deadline, "teleop's loop never ran");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits (10 s at most) until servo `id` of `sim` has moved past `ticks`
/// (upward).
fn wait_past(sim: &mut SimProcess, id: u8, ticks_past: i64) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while ticks(sim, id) <= ticks_past {
        assert!(
            Instant::now() < deadline,
            "servo {id} never passed {ticks_past}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_follower_eases_in_then_tracks_the_leader_and_both_are_recorded() {
    let mut p = pair("track");
    // The leader starts away from the follower: 600 ticks (53°) on the pan.
    p.leader.say("move 1 2648");
    let file = p.dir.join("take.mcap");
    let child = p.teleop(&["--duration", "5", "--record", &file.display().to_string()]);
    // The ease-in starts once the follower's torque is on.
    let deadline = Instant::now() + Duration::from_secs(10);
    while !p.follower.list(6)[0].torque_on {
        assert!(
            Instant::now() < deadline,
            "the follower's torque never came on"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Easing in, not jumping: seen on its way, part of the way there (the
    // ease-in takes near 2 s; a jump would be seen at the leader's 2648).
    let deadline = Instant::now() + Duration::from_secs(10);
    let early = loop {
        let now = ticks(&mut p.follower, 1);
        if now > 2060 {
            break now;
        }
        assert!(
            Instant::now() < deadline,
            "the follower did not move: {now}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(early < 2600, "the follower jumped: {early}");
    wait_for(&mut p.follower, 1, 2648);
    // Tracking a hand: the follower's pan and elbow follow the leader's.
    p.leader.say("path 1 2400 2200 over 1000");
    p.leader.say("path 3 1900 over 800");
    wait_for(&mut p.follower, 1, 2200);
    wait_for(&mut p.follower, 3, 1900);
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    p.follower.assert_still(&[]);

    let read = read_joint_states(&std::fs::read(&file).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let follower: Vec<_> = read.on("/joint_states");
    let leader: Vec<_> = read.on("/leader/joint_states");
    assert!(
        follower.len() > 200 && follower.len() == leader.len(),
        "{} {}",
        follower.len(),
        leader.len()
    );
    assert_eq!(leader[0].state.name, follower[0].state.name);
    // Within the lag bound: the follower's pan never further from the
    // leader's than two cycles of the hand's speed (0.48 rad/s here) and
    // the servo's own lag behind its goal; after the ease-in.
    let tracked: Vec<f64> = follower
        .iter()
        .zip(&leader)
        .skip(150)
        .map(|(f, l)| (f.state.position[0] - l.state.position[0]).abs())
        .collect();
    let worst = tracked.iter().fold(0.0f64, |m, d| m.max(*d));
    assert!(
        worst < 0.08,
        "the follower trailed the leader by {worst} rad"
    );

    // The take as a dataset: the leader's joints are the actions.
    let ds = p.dir.join("dataset");
    let out = common::armctl(
        &[
            "--json",
            "export",
            "lerobot",
            &file.display().to_string(),
            "-o",
            &ds.display().to_string(),
        ],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let said = common::one_json(&out);
    assert_eq!(said["action"], "leader");
    assert!(said["frames"].as_u64().unwrap_or(0) > 120, "{said}");
}

#[test]
fn a_jump_of_the_leader_is_eased_to_once_its_readings_agree_and_then_followed() {
    let mut p = pair("jump");
    let child = p.teleop(&["--duration", "9", "--json"]);
    wait_following(&mut p.follower, &mut p.leader);
    let held = ticks(&mut p.follower, 1);
    // A jump: the leader's pan reads 1000 ticks (88°) away at once, and
    // stays there.
    let jumped = Instant::now();
    p.leader.say("move 1 3048");
    // Some cycles of the loop read the jump (two reads of the leader's
    // block each): not followed in a jump, at most the ease-in's 0.5 rad/s
    // since.
    p.leader.wait_packets(10);
    let early = ticks(&mut p.follower, 1);
    let eased_most =
        (0.55 * jumped.elapsed().as_secs_f64() / std::f64::consts::TAU * 4096.0) as i64;
    assert!(
        (early - held).abs() <= eased_most.max(60),
        "the follower jumped: {held} → {early}"
    );
    // Its readings agree again: the follower eases there (88° at 0.5 rad/s:
    // about 3 s), at no more than the ease-in speed.
    let t0 = Instant::now();
    let a = ticks(&mut p.follower, 1);
    wait_past(&mut p.follower, 1, a + 300);
    let b = ticks(&mut p.follower, 1);
    let speed_rad_s =
        ((b - a) as f64 / 4096.0 * std::f64::consts::TAU) / t0.elapsed().as_secs_f64();
    assert!(speed_rad_s <= 0.55, "{speed_rad_s} rad/s");
    wait_for(&mut p.follower, 1, 3048);
    // And followed again wherever the leader goes next: never frozen.
    p.leader.say("path 1 2600 over 800");
    wait_for(&mut p.follower, 1, 2600);
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("holding: the leader's shoulder_pan jumped"),
        "{err}"
    );
    assert!(err.contains("readings agree again; easing to it"), "{err}");
    assert!(err.contains("following again"), "{err}");
    // The summary closes the JSON: the run's figures.
    let said = common::json_lines(&out);
    let last = said.last().cloned().unwrap_or_default();
    assert_eq!(last["summary"], true, "{last}");
    assert!(last["goals_sent"].as_u64().unwrap_or(0) > 100, "{last}");
    assert!(
        last["worst_error_deg"].as_f64().unwrap_or(0.0) > 1.0,
        "{last}"
    );
    // "simulated bus" is never said for these real ports.
    assert!(!err.contains("simulated bus"), "{err}");
}

#[test]
fn a_brisk_hand_is_trailed_at_the_speed_cap_and_the_live_figures_say_so() {
    let mut p = pair("brisk");
    // No --record: the worst joint error is the follower's own all the same.
    let child = p.teleop(&["--duration", "3.5", "--json"]);
    wait_following(&mut p.follower, &mut p.leader);
    // 1000 ticks (88°) in 150 ms: near 600 °/s, past any servo's cap.
    p.leader.say("path 1 3048 over 150");
    wait_for(&mut p.leader, 1, 3048);
    p.leader.say("path 1 2048 over 150");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let said = common::json_lines(&out);
    let seconds: Vec<_> = said.iter().filter(|j| j["summary"] != true).collect();
    let worst = seconds
        .iter()
        .filter_map(|j| j["worst_error_deg"].as_f64())
        .fold(0.0, f64::max);
    assert!(worst > 5.0, "the follower trails a brisk hand: {seconds:?}");
    let capped: Vec<_> = seconds
        .iter()
        .filter(|j| !j["speed_capped"].is_null())
        .collect();
    assert!(!capped.is_empty(), "{seconds:?}");
    assert_eq!(capped[0]["speed_capped"]["dof"], "shoulder_pan");
    let cap = capped[0]["speed_capped"]["cap_dps"].as_f64().unwrap_or(0.0);
    assert!(
        capped[0]["speed_capped"]["wanted_dps"]
            .as_f64()
            .unwrap_or(0.0)
            > cap
    );
    let last = said.last().cloned().unwrap_or_default();
    assert!(last["speed_capped_s"].as_u64().unwrap_or(0) >= 1, "{last}");
}

#[test]
fn a_leader_servo_that_drops_out_is_held_on_then_followed_again() {
    let mut p = pair("dropout");
    let child = p.teleop(&["--duration", "3"]);
    wait_following(&mut p.follower, &mut p.leader);
    p.leader.say("absent 2");
    // Some cycles of the loop find it silent.
    p.leader.wait_packets(20);
    p.leader.say("present 2");
    p.leader.say("move 1 2150");
    wait_for(&mut p.follower, 1, 2150);
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("holding: the leader does not answer"),
        "{}",
        stderr(&out)
    );
    // Gone for good: the follower stops, saying so.
    let child = p.teleop(&["--duration", "4"]);
    wait_following(&mut p.follower, &mut p.leader);
    p.leader.say("absent 2");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the leader has not answered for 1 s"),
        "{}",
        stderr(&out)
    );
    p.follower.assert_still(&[]);
}

#[test]
fn a_follower_fault_stops_it_and_names_the_servo() {
    let mut p = pair("fault");
    let child = p.teleop(&[]);
    wait_following(&mut p.follower, &mut p.leader);
    p.leader.say("path 1 2600 over 2000");
    // A fault while it moves.
    wait_past(&mut p.follower, 1, 2100);
    p.follower.say("fault 3 overload");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("servo 3 (elbow_flex)"),
        "{}",
        stderr(&out)
    );
    p.follower.assert_still(&[3]);
}

#[test]
fn a_leader_fault_stops_the_follower_and_names_the_leader_and_its_servo() {
    let mut p = pair("leader-fault");
    let child = p.teleop(&[]);
    // Following: the follower has come to where the leader was moved.
    p.leader.say("move 1 2248");
    wait_for(&mut p.follower, 1, 2248);
    p.leader.say("path 1 2600 over 2000");
    p.leader.say("fault 2 overload");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let err = stderr(&out);
    // The table's code for a servo fault, as for the follower's.
    assert_eq!(code(&out), 7, "{err}");
    assert!(
        err.contains("the leader: ") && err.contains("servo 2 (shoulder_lift)"),
        "{err}"
    );
    // The hint clears it on the leader, not on the follower, at the port
    // it was given.
    let hinted = format!("armctl -c {LEADER} --port {} clear-fault", p.leader.device);
    assert!(
        err.contains(&format!(
            "on the leader: once the cause is gone, `{hinted}`"
        )),
        "{err}"
    );
    p.follower.assert_still(&[]);
    // Followed to its end: the leader's servo is cleared.
    let words: Vec<&str> = hinted.split_whitespace().skip(1).collect();
    let cleared = common::spawn_remembering(&words, &p.dir)
        .wait_with_output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&cleared), 0, "{}", stderr(&cleared));
    assert_eq!(p.leader.list(6)[1].hardware_error, 0, "servo 2 cleared");
}

#[test]
fn ctrl_c_ends_teleop_with_the_follower_at_rest() {
    let mut p = pair("sigint");
    let child = p.teleop(&[]);
    wait_following(&mut p.follower, &mut p.leader);
    p.leader.say("path 1 2800 over 3000");
    wait_past(&mut p.follower, 1, 2200);
    kill("-INT", child.id());
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    p.follower.assert_still(&[]);
    let pan = ticks(&mut p.follower, 1);
    assert!(pan > 2060 && pan < 2790, "stopped on the way: {pan}");
}

#[test]
fn a_leader_with_other_dofs_is_refused() {
    let out = common::armctl(
        &[
            "-c",
            FOLLOWER,
            "--dry-run",
            "teleop",
            "--leader",
            "config/arm.toml",
            "--duration",
            "1",
        ],
        None,
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("has no DOF named shoulder_pan"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn an_so101_leader_drives_a_widowx_by_its_tool() {
    use armctl::config::ArmConfig;
    use armctl::skeleton::JointAngles;
    let dir = tmp("cartesian");
    let mut leader = sim(LEADER, &dir.join("leader"));
    let mut follower = SimProcess::spawn_remembering(
        &["-c", "config/wx250s.toml", "--no-wire-timing", "--reset"],
        &dir.join("follower"),
    );
    follower.servos = 9;
    let file = dir.join("take.mcap");
    let child = common::spawn_remembering(
        &[
            "-c",
            "config/wx250s.toml",
            "--port",
            &follower.device,
            "teleop",
            "--leader",
            LEADER,
            "--leader-port",
            &leader.device,
            "--cartesian",
            "--duration",
            "4",
            "--record",
            &file.display().to_string(),
        ],
        &dir,
    );
    wait_following(&mut follower, &mut leader);
    // The leader's pan 15° and its elbow a little: the tool moves sideways and in.
    leader.say("path 1 2219 over 800");
    leader.say("path 3 2148 over 800");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let read = read_joint_states(&std::fs::read(&file).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let so101 = ArmConfig::load(&root.join(LEADER)).unwrap_or_else(|e| panic!("{e}"));
    let wx = ArmConfig::load(&root.join("config/wx250s.toml")).unwrap_or_else(|e| panic!("{e}"));
    let tool = |config: &ArmConfig, names: &[String], position: &[f64]| {
        let mut pose = config.skeleton.home_angles();
        for (n, p) in names.iter().zip(position) {
            if let Some(d) = config.skeleton.find_dof(n) {
                pose.set(d, *p);
            }
        }
        config.ik.effector_m(&config.skeleton.forward(&pose))
    };
    let home = |config: &ArmConfig| {
        config.ik.effector_m(
            &config
                .skeleton
                .forward(&JointAngles::clone(&config.skeleton.home_angles())),
        )
    };
    let last = |topic: &str| {
        read.states
            .iter()
            .rev()
            .find(|s| s.topic == topic)
            .unwrap_or_else(|| panic!("no {topic}"))
            .state
            .clone()
    };
    let (f, l) = (last("/joint_states"), last("/leader/joint_states"));
    let leader_moved = tool(&so101, &l.name, &l.position) - home(&so101);
    let follower_moved = tool(&wx, &f.name, &f.position) - home(&wx);
    assert!(
        leader_moved.length() > 0.03,
        "the leader's tool moved {leader_moved}"
    );
    assert!(
        (leader_moved - follower_moved).length() < 0.003,
        "the leader's tool moved {leader_moved}, the follower's {follower_moved}"
    );
}

#[test]
fn two_pairs_run_at_once_each_on_its_buses_and_a_fault_stops_both() {
    let mut a = pair("pairs-a");
    let mut b = pair("pairs-b");
    let spec = |p: &Pair| {
        format!(
            "{FOLLOWER}@{}:{LEADER}@{}",
            p.follower.device, p.leader.device
        )
    };
    let file = a.dir.join("both.mcap");
    let (sa, sb, f) = (spec(&a), spec(&b), file.display().to_string());
    let args = [
        "--json",
        "teleop",
        "--pair",
        &sa,
        "--pair",
        &sb,
        "--duration",
        "4",
        "--record",
        &f,
    ];
    let child = common::spawn_remembering(&args, &a.dir);
    wait_following(&mut a.follower, &mut a.leader);
    wait_following(&mut b.follower, &mut b.leader);
    // Each leader moved by hand; each follower follows its own.
    a.leader.say("path 1 2300 over 600");
    b.leader.say("path 3 1800 over 600");
    wait_for(&mut a.follower, 1, 2300);
    wait_for(&mut b.follower, 3, 1800);
    assert!((ticks(&mut a.follower, 3) - 2048).abs() <= 3);
    assert!((ticks(&mut b.follower, 1) - 2048).abs() <= 3);
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // A JSON object a second for each pair, named.
    let said = common::json_lines(&out);
    for name in ["so101-1", "so101-2"] {
        assert!(
            said.iter().filter(|j| j["pair"] == name).count() >= 2,
            "{name}: {said:?}"
        );
    }
    // Each pair recorded under its name; exported as one dataset of both.
    let read = read_joint_states(&std::fs::read(&file).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    for topic in [
        "/so101-1/joint_states",
        "/so101-1/leader/joint_states",
        "/so101-2/joint_states",
        "/so101-2/leader/joint_states",
    ] {
        assert!(read.on(topic).len() > 200, "{topic}");
    }
    let ds = a.dir.join("dataset");
    let out = common::armctl(
        &["export", "lerobot", &f, "-o", &ds.display().to_string()],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let info: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(ds.join("meta/info.json")).unwrap_or_default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let names = &info["features"]["observation.state"]["names"];
    assert_eq!(names.as_array().map(Vec::len), Some(12), "{names}");
    assert_eq!(names[0], "so101-1/shoulder_pan");
    assert_eq!(names[6], "so101-2/shoulder_pan");

    // A fault on the second follower stops both, naming the pair and servo.
    let child = common::spawn_remembering(&["teleop", "--pair", &sa, "--pair", &sb], &a.dir);
    wait_following(&mut a.follower, &mut a.leader);
    wait_following(&mut b.follower, &mut b.leader);
    a.leader.say("path 1 2600 over 3000");
    wait_past(&mut a.follower, 1, 2100);
    b.follower.say("fault 2 overload");
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 7, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("so101-2 failed; every pair was stopped"),
        "{err}"
    );
    assert!(err.contains("servo 2"), "{err}");
    a.follower.assert_still(&[]);
    b.follower.assert_still(&[2]);
}

#[test]
fn a_bimanual_dry_run_of_two_pairs_of_one_model_runs_each_on_its_own_arms() {
    // ALOHA-style: the same two configs twice, on the simulated bus.
    let dir = tmp("bimanual-dry");
    let spec = format!("{FOLLOWER}:{LEADER}");
    let args = [
        "--dry-run",
        "--json",
        "teleop",
        "--pair",
        &spec,
        "--pair",
        &spec,
        "--duration",
        "1.5",
    ];
    let out = common::armctl_remembering(&args, b"", &dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(!err.contains("held by pid"), "{err}");
    assert_eq!(
        err.matches("simulated bus: no hardware is moving").count(),
        1,
        "{err}"
    );
    // The second pair's arms are the configs' second ones, said once each.
    for arm in ["so101", "so101_leader"] {
        let said = err
            .lines()
            .filter(|l| l.contains("remembered as arm 2") && l.contains(&format!("/{arm}-")))
            .count();
        assert_eq!(said, 1, "{arm}: {err}");
    }
    let said = common::json_lines(&out);
    for name in ["so101-1", "so101-2"] {
        assert!(said.iter().any(|j| j["pair"] == name), "{name}: {said:?}");
    }
}

#[test]
fn one_port_given_to_two_arms_is_said_as_such() {
    let p = pair("one-port");
    let spec = format!(
        "{FOLLOWER}@{}:{LEADER}@{}",
        p.follower.device, p.follower.device
    );
    let out = common::armctl_remembering(&["teleop", "--pair", &spec], b"", &p.dir);
    assert_eq!(code(&out), 8, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("this program already has it open"), "{err}");
    assert!(!err.contains("held by pid"), "{err}");
    assert!(err.contains("give each its own"), "{err}");
}

#[test]
fn a_pair_is_given_as_two_configs() {
    for bad in [
        "config/so101.toml",
        "a.toml:b.toml:c.toml",
        ":config/so101.toml",
        "a.toml@:b.toml",
    ] {
        let out = common::armctl(&["--dry-run", "teleop", "--pair", bad], None);
        assert_eq!(code(&out), 5, "{bad}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("give FOLLOWER.toml:LEADER.toml"),
            "{}",
            stderr(&out)
        );
    }
    let out = common::armctl(
        &[
            "teleop",
            "--pair",
            "config/so101.toml:config/so101_leader.toml",
            "--leader",
            "config/so101_leader.toml",
        ],
        None,
    );
    assert_eq!(code(&out), 2, "{}", stderr(&out));
}

#[test]
fn a_leader_held_at_a_current_stays_where_the_hand_leaves_it() {
    let dir = tmp("held");
    const OMX: &str = "config/open_manipulator_x.toml";
    let text = std::fs::read_to_string(common::repo().join(OMX)).unwrap_or_else(|e| panic!("{e}"));
    let leader_config = dir.join("omx_leader.toml");
    std::fs::write(
        &leader_config,
        text.replacen(
            "\n[bus]",
            "role = \"leader\"\n\n[teleop]\nhold_current_ma = 40\n\n[bus]",
            1,
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let lc = leader_config.display().to_string();
    let mut leader =
        SimProcess::spawn_remembering(&["-c", &lc, "--no-wire-timing", "--reset"], &dir.join("l"));
    leader.servos = 5;
    let mut follower = sim(OMX, &dir.join("f"));
    follower.servos = 5;
    let child = common::spawn_remembering(
        &[
            "-c",
            OMX,
            "--port",
            &follower.device,
            "teleop",
            "--leader",
            &lc,
            "--leader-port",
            &leader.device,
            "--duration",
            "4",
        ],
        &dir,
    );
    // Held (torque on, at 40 mA), yet a hand moves it.
    wait_following(&mut follower, &mut leader);
    let first = leader.list(5)[0];
    assert!(first.torque_on, "{first:?}");
    let said = leader.say("path 11 2300 over 500");
    assert!(said.contains("moving by hand"), "{said}");
    // Where the hand left it (its goal went with the hand), not back where
    // it started; and the follower there too. Stayed there: read again
    // after the hand has let go for a while.
    let settled = |leader: &mut SimProcess, follower: &mut SimProcess| {
        let now = leader.list(5)[0];
        let followed = follower.list(5)[0];
        (now.present_ticks - 2300).abs() <= 12
            && (now.goal_ticks - 2300).abs() <= 12
            && (followed.present_ticks - now.present_ticks).abs() <= 3
    };
    let deadline = Instant::now() + Duration::from_secs(10);
    while !settled(&mut leader, &mut follower) {
        assert!(
            Instant::now() < deadline,
            "{:?} {:?}",
            leader.list(5)[0],
            follower.list(5)[0]
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Still there some 30 cycles of the loop later.
    follower.wait_packets(60);
    assert!(
        settled(&mut leader, &mut follower),
        "{:?} {:?}",
        leader.list(5)[0],
        follower.list(5)[0]
    );
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("holds itself at 40 mA"),
        "{}",
        stderr(&out)
    );
    // It still holds itself after.
    assert!(leader.list(5)[0].torque_on);
}
