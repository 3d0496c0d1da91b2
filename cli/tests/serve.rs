//! `armctl serve` against a zenoh peer that is not armctl: this test opens
//! its own zenoh session (the zenoh crate, configured as an rmw_zenoh node
//! would be) and speaks to the node with its own CDR code and the key
//! expressions and type hashes rmw_zenoh and ROS 2 publish, written out
//! here. It decodes joint_states, sends a PointStamped and sees the arm
//! reach it (FK of the published positions within 1 mm), finds the
//! liveliness tokens, has bad samples refused and counted, and sees the
//! node leave the network on SIGTERM. A second node, under a namespace and
//! a domain from `ROS_DOMAIN_ID` with its session from `--zenoh-config`,
//! takes a full pose and joint commands. Over 30,000 targets published at
//! 4,000 a second, the node's resident memory stays flat.

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use zenoh::Wait;

const JOINT_STATES: &str = "0/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";
const TARGET_POINT: &str = "0/armctl/target_point/geometry_msgs::msg::dds_::PointStamped_/RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897";
const JOINT_COMMAND: &str = "0/armctl/joint_command/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";
const TARGET_POSE: &str = "0/armctl/target_pose/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8";
const STATUS: &str = "0/armctl/status/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";

/// Little-endian CDR, written here (not armctl's).
#[derive(Default)]
struct Out(Vec<u8>);

impl Out {
    fn new() -> Out {
        Out(vec![0, 1, 0, 0])
    }
    fn pad(&mut self, n: usize) {
        while (self.0.len() - 4) % n != 0 {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.pad(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.pad(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
    fn header(&mut self, sec: u32, nanosec: u32, frame: &str) {
        self.u32(sec);
        self.u32(nanosec);
        self.string(frame);
    }
}

struct In<'a>(&'a [u8], usize);

impl In<'_> {
    fn pad(&mut self, n: usize) {
        while (self.1 - 4) % n != 0 {
            self.1 += 1;
        }
    }
    fn u32(&mut self) -> u32 {
        self.pad(4);
        let v = u32::from_le_bytes(self.0[self.1..self.1 + 4].try_into().unwrap_or([0; 4]));
        self.1 += 4;
        v
    }
    fn f64(&mut self) -> f64 {
        self.pad(8);
        let v = f64::from_le_bytes(self.0[self.1..self.1 + 8].try_into().unwrap_or([0; 8]));
        self.1 += 8;
        v
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = String::from_utf8_lossy(&self.0[self.1..self.1 + n - 1]).into_owned();
        self.1 += n;
        s
    }
}

/// The fields of a JointState this test needs.
struct Joints {
    frame: String,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
}

fn decode_joints(b: &[u8]) -> Joints {
    assert_eq!(&b[..2], &[0, 1], "little-endian CDR");
    let mut r = In(b, 4);
    let (_sec, _nsec) = (r.u32(), r.u32());
    let frame = r.string();
    let n = r.u32();
    let name = (0..n).map(|_| r.string()).collect();
    let n = r.u32();
    let position = (0..n).map(|_| r.f64()).collect();
    let n = r.u32();
    let velocity = (0..n).map(|_| r.f64()).collect();
    Joints {
        frame,
        name,
        position,
        velocity,
    }
}

fn now() -> (u32, u32) {
    let d = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    (d.as_secs() as u32, d.subsec_nanos())
}

fn point_stamped(frame: &str, stamp: (u32, u32), p: [f64; 3]) -> Vec<u8> {
    let mut o = Out::new();
    o.header(stamp.0, stamp.1, frame);
    for v in p {
        o.f64(v);
    }
    o.0
}

/// The attachment rmw_zenoh sends: sequence, timestamp, GID length, GID.
fn attachment(seq: i64) -> Vec<u8> {
    let mut a = seq.to_le_bytes().to_vec();
    a.extend_from_slice(&0i64.to_le_bytes());
    a.push(16);
    a.extend_from_slice(&[0x5A; 16]);
    a
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn peer(port: u16) -> zenoh::Session {
    common::zenoh_peer::zenoh_peer(port)
}

struct Served(Child);

type Samples =
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// A subscriber on `session` to `key`.
fn subscribe(session: &zenoh::Session, key: impl Into<String>) -> Samples {
    session
        .declare_subscriber(key.into())
        .wait()
        .unwrap_or_else(|e| panic!("{e}"))
}

impl Served {
    /// Sees the node's token (`node`, a liveliness subscriber) deleted and
    /// the process end within `within`; its exit code and its stderr.
    fn leaves(&mut self, node: &Samples, within: Duration, why: &str) -> (Option<i32>, String) {
        let left = node.recv_timeout(within).ok().flatten().map(|s| s.kind());
        assert_eq!(left, Some(zenoh::sample::SampleKind::Delete), "after {why}");
        let deadline = Instant::now() + within;
        let status = loop {
            if let Ok(Some(st)) = self.0.try_wait() {
                break st;
            }
            assert!(Instant::now() < deadline, "serve went on after {why}");
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut err = String::new();
        if let Some(mut e) = self.0.stderr.take() {
            use std::io::Read;
            let _ = e.read_to_string(&mut err);
        }
        (status.code(), err)
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn serve(port: u16, config: &str) -> Served {
    serve_with(config, &["--listen", &format!("tcp/127.0.0.1:{port}")], &[])
}

fn serve_with(config: &str, extra: &[&str], env: &[(&str, &str)]) -> Served {
    serve_on(config, "--dry-run", extra, env)
}

/// `armctl serve` on `bus` (`--dry-run`, or a port given as `--port=P`).
fn serve_on(config: &str, bus: &str, extra: &[&str], env: &[(&str, &str)]) -> Served {
    let child = common::command()
        .args(["-c", config, bus, "serve", "--rate", "50"])
        .args(extra)
        .env_remove("ROS_DOMAIN_ID")
        .envs(env.iter().copied())
        .current_dir(common::repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run armctl: {e}"));
    Served(child)
}

#[test]
fn a_zenoh_peer_sees_the_arm_moves_it_and_sees_it_leave() {
    let config = common::arm();
    let port = free_port();
    let mut served = serve(port, "config/arm.toml");
    let session = peer(port);
    let states = subscribe(&session, JOINT_STATES);
    let status = subscribe(&session, STATUS);

    // joint_states: every servo-driven DOF by name, in the base frame,
    // with rmw_zenoh's 33-byte attachment counting up.
    let sample = states
        .recv_timeout(Duration::from_secs(30))
        .ok()
        .flatten()
        .unwrap_or_else(|| panic!("no joint_states within 30 s"));
    let js = decode_joints(&sample.payload().to_bytes());
    let dofs: Vec<String> = config
        .arm_servos()
        .iter()
        .map(|s| s.dof_name.clone())
        .collect();
    assert_eq!(js.name, dofs);
    assert_eq!(js.frame, "base_link");
    assert_eq!(js.position.len(), dofs.len());
    assert_eq!(js.velocity.len(), dofs.len());
    let att = sample
        .attachment()
        .map(|a| a.to_bytes().to_vec())
        .unwrap_or_default();
    assert_eq!(att.len(), 33);
    assert_eq!(att[16], 16);
    let seq = i64::from_le_bytes(att[..8].try_into().unwrap_or([0; 8]));
    assert!(seq >= 1);

    // The liveliness tokens: the node, its publisher, its subscriptions.
    let mut tokens = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline && tokens.len() < 6 {
        tokens.clear();
        let replies = session
            .liveliness()
            .get("@ros2_lv/0/**")
            .wait()
            .unwrap_or_else(|e| panic!("{e}"));
        while let Ok(Some(r)) = replies.recv_timeout(Duration::from_secs(2)) {
            if let Ok(s) = r.result() {
                tokens.push(s.key_expr().to_string());
            }
        }
    }
    let has = |part: &str| tokens.iter().any(|t| t.contains(part));
    assert!(has("/0/0/NN/%/%/armctl"), "{tokens:#?}");
    assert!(
        has("/MP/%/%/armctl/%joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e/"),
        "{tokens:#?}"
    );
    assert!(
        has("/MS/%/%/armctl/%armctl%target_point/geometry_msgs::msg::dds_::PointStamped_/RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897/"),
        "{tokens:#?}"
    );
    let node_token = tokens
        .iter()
        .find(|t| t.contains("/NN/"))
        .cloned()
        .unwrap_or_default();

    // A target the arm can reach (FK of an in-limit pose), sent as a ROS 2
    // node would: the arm goes there.
    let want = in_limits(&config, 0.35, 0.05);
    let target = config.ik.effector_m(&config.skeleton.forward(&want));
    session
        .put(
            TARGET_POINT,
            point_stamped("base_link", now(), target.to_array()),
        )
        .attachment(attachment(1))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut closest = f64::INFINITY;
    while Instant::now() < deadline && closest > 1e-3 {
        let Ok(Some(s)) = states.recv_timeout(Duration::from_secs(1)) else {
            continue;
        };
        let js = decode_joints(&s.payload().to_bytes());
        let pose = pose_of(&config, &js);
        let e = config.ik.effector_m(&config.skeleton.forward(&pose));
        closest = closest.min((e - target).length());
    }
    assert!(
        closest <= 1e-3,
        "the arm came no closer than {} mm",
        closest * 1e3
    );

    // Let it settle, and note where it stands.
    let latest = |states: &_| {
        newest(states, Duration::from_secs(2)).unwrap_or_else(|| panic!("no joint_states"))
    };
    let deadline = Instant::now() + Duration::from_secs(20);
    let settled = loop {
        let js = latest(&states);
        if js.velocity.iter().all(|v| v.abs() < 1e-6) {
            break js.position;
        }
        assert!(Instant::now() < deadline, "the arm never came to rest");
    };

    // Bad samples: refused, counted by reason; the node goes on.
    let bad: Vec<(&str, Vec<u8>)> = vec![
        (TARGET_POINT, vec![0, 1, 0, 0, 9]),
        (
            TARGET_POINT,
            point_stamped("base_link", now(), [f64::NAN, 0.0, 0.2]),
        ),
        (TARGET_POINT, point_stamped("world", now(), [0.2, 0.0, 0.2])),
        (
            TARGET_POINT,
            point_stamped("base_link", (now().0 - 600, 0), [0.2, 0.0, 0.2]),
        ),
        (JOINT_COMMAND, {
            let mut o = Out::new();
            o.header(0, 0, "");
            o.u32(1);
            o.string("no_such_joint");
            o.u32(1);
            o.f64(0.1);
            o.u32(0);
            o.u32(0);
            o.0
        }),
    ];
    for (i, (key, payload)) in bad.into_iter().enumerate() {
        session
            .put(key, payload)
            .attachment(attachment(2 + i as i64))
            .wait()
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let deadline = Instant::now() + Duration::from_secs(15);
    let mut last = serde_json::Value::Null;
    while Instant::now() < deadline {
        let Ok(Some(s)) = status.recv_timeout(Duration::from_secs(2)) else {
            continue;
        };
        let b = s.payload().to_bytes();
        let text = In(&b, 4).string();
        last = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
        if last["rejected"].as_u64() >= Some(5) {
            break;
        }
    }
    for reason in ["cdr", "not_finite", "wrong_frame", "stale", "unknown_joint"] {
        assert_eq!(
            last["rejected_by_reason"][reason].as_u64(),
            Some(1),
            "{reason}: {last}"
        );
    }
    // Nothing of them reached a servo: one target sent, the arm where it was.
    assert_eq!(last["targets_sent"].as_u64(), Some(1), "{last}");
    // Time for a move, had one been sent, to show: 25 cycles of the node.
    let after = cycles_later(&states, 25).position;
    for (a, b) in settled.iter().zip(&after) {
        assert!(
            (a - b).abs() < 1e-9,
            "the arm moved: {settled:?} -> {after:?}"
        );
    }

    // SIGTERM: the node's token goes, the process ends 0.
    let gone = session
        .liveliness()
        .declare_subscriber(node_token.as_str())
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let pid = served.0.id() as libc::pid_t;
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(pid, libc::SIGTERM);
    }
    let (code, err) = served.leaves(&gone, Duration::from_secs(15), "SIGTERM");
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("stopped by SIGTERM"), "{err}");
    assert!(err.contains("rejected armctl/target_point"), "{err}");
}

/// The newest joint_states `states` holds, waiting up to `wait` for one
/// if none is queued.
fn newest(states: &Samples, wait: Duration) -> Option<Joints> {
    let mut last = states.recv_timeout(wait).ok().flatten();
    while let Ok(Some(s)) = states.try_recv() {
        last = Some(s);
    }
    last.map(|s| decode_joints(&s.payload().to_bytes()))
}

/// The joint_states of `cycles` cycles of the node from now (it publishes
/// one a cycle): what the arm did meanwhile, whatever the machine's load.
fn cycles_later(states: &Samples, cycles: usize) -> Joints {
    while states.try_recv().ok().flatten().is_some() {}
    let mut last = None;
    for _ in 0..cycles {
        last = states.recv_timeout(Duration::from_secs(2)).ok().flatten();
        assert!(last.is_some(), "the node stopped publishing joint_states");
    }
    let last = last.unwrap_or_else(|| panic!("no joint_states"));
    decode_joints(&last.payload().to_bytes())
}

/// A pose inside every limit: movable DOF `i` at `first + step * i` of
/// the way from its minimum to its maximum.
fn in_limits(
    config: &armctl::config::ArmConfig,
    first: f64,
    step: f64,
) -> armctl::skeleton::JointAngles {
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    let mut want = config.skeleton.home_angles();
    for (i, id) in chain.movable_dofs().into_iter().enumerate() {
        let d = &config.skeleton.dofs()[id.0];
        want.set(
            id,
            d.limits.min_rad + (first + step * i as f64) * d.limits.span_rad(),
        );
    }
    want
}

/// The pose `js` names, on the config's home pose.
fn pose_of(config: &armctl::config::ArmConfig, js: &Joints) -> armctl::skeleton::JointAngles {
    let mut pose = config.skeleton.home_angles();
    for (name, a) in js.name.iter().zip(&js.position) {
        if let Some(i) = config.skeleton.dofs().iter().position(|d| &d.name == name) {
            pose.set(armctl::skeleton::DofId(i), *a);
        }
    }
    pose
}

/// The node under a namespace, its domain from `ROS_DOMAIN_ID`, its zenoh
/// session from `--zenoh-config`: a PoseStamped turns the WidowX's hand to
/// the asked orientation, a joint_command moves the named joints (the
/// gripper among them) and no other, and one outside a joint's limits is
/// refused.
#[test]
fn a_namespaced_node_takes_poses_and_joint_commands() {
    const DOMAIN: &str = "7";
    let config = common::load("config/wx250s.toml");
    let port = free_port();
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let zconf = dir.path().join("zenoh.json5");
    std::fs::write(
        &zconf,
        format!(
            "{{ mode: \"peer\", listen: {{ endpoints: [\"tcp/127.0.0.1:{port}\"] }},\n  \
             connect: {{ endpoints: [] }}, scouting: {{ multicast: {{ enabled: false }} }} }}\n"
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let zconf = zconf.display().to_string();
    let _served = serve_with(
        "config/wx250s.toml",
        &["--namespace", "/arm1", "--zenoh-config", &zconf],
        &[("ROS_DOMAIN_ID", DOMAIN)],
    );
    let session = peer(port);
    let key = |k: &str| format!("{DOMAIN}/arm1/{}", k.split_once('/').map_or(k, |(_, t)| t));
    let states = subscribe(&session, key(JOINT_STATES));
    let status = subscribe(&session, key(STATUS));
    let first = newest(&states, Duration::from_secs(30))
        .unwrap_or_else(|| panic!("no joint_states on {}", key(JOINT_STATES)));

    // The node's token carries the domain and the namespace.
    let replies = session
        .liveliness()
        .get(format!("@ros2_lv/{DOMAIN}/**"))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut tokens = Vec::new();
    while let Ok(Some(r)) = replies.recv_timeout(Duration::from_secs(2)) {
        if let Ok(s) = r.result() {
            tokens.push(s.key_expr().to_string());
        }
    }
    assert!(
        tokens.iter().any(|t| t.contains("/NN/%/%arm1/armctl")),
        "{tokens:#?}"
    );

    // A full pose the arm can take: FK of an in-limit pose.
    let want = in_limits(&config, 0.6, -0.04);
    let goal = config.ik.effector_frame(&config.skeleton.forward(&want));
    // Far from where the arm starts, so that arriving means it moved.
    let start = config
        .ik
        .effector_frame(&config.skeleton.forward(&pose_of(&config, &first)));
    assert!(
        (start.position_m - goal.position_m).length() > 0.02
            && start.rotation.angle_between(goal.rotation) > 10f64.to_radians()
    );
    let mut o = Out::new();
    let (sec, nsec) = now();
    o.header(sec, nsec, "base_link");
    let q = goal.rotation;
    for v in goal
        .position_m
        .to_array()
        .into_iter()
        .chain([q.x, q.y, q.z, q.w])
    {
        o.f64(v);
    }
    session
        .put(key(TARGET_POSE), o.0)
        .attachment(attachment(1))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let deadline = Instant::now() + Duration::from_secs(30);
    let (mut off_m, mut off_rad) = (f64::INFINITY, f64::INFINITY);
    while Instant::now() < deadline && (off_m > 1e-3 || off_rad > 0.5f64.to_radians()) {
        let Some(js) = newest(&states, Duration::from_millis(200)) else {
            continue;
        };
        let at = config
            .ik
            .effector_frame(&config.skeleton.forward(&pose_of(&config, &js)));
        off_m = (at.position_m - goal.position_m).length();
        off_rad = at.rotation.angle_between(goal.rotation);
    }
    assert!(
        off_m <= 1e-3 && off_rad <= 0.5f64.to_radians(),
        "the hand came to {:.3} mm and {:.3}° from the pose",
        off_m * 1e3,
        off_rad.to_degrees()
    );
    // A joint command by name: the named joints go there, the others stay.
    let deadline = Instant::now() + Duration::from_secs(20);
    let rest = loop {
        let js =
            newest(&states, Duration::from_secs(2)).unwrap_or_else(|| panic!("no joint_states"));
        if js.velocity.iter().all(|v| v.abs() < 1e-6) {
            break js;
        }
        assert!(Instant::now() < deadline, "the arm never came to rest");
    };
    // The gripper is the last joint, by its config name, in radians of its
    // servo (the WidowX's config maps no opening); it moves with the rest.
    let gripper = config
        .gripper
        .as_ref()
        .map(|g| g.servo.name.clone())
        .unwrap_or_else(|| panic!("the WidowX has a gripper"));
    assert_eq!(rest.name.last(), Some(&gripper), "{:?}", rest.name);
    assert_eq!(rest.position.len(), rest.name.len());
    let names = [rest.name[0].clone(), rest.name[2].clone(), gripper];
    let angles = [0.3, -0.4, 0.3];
    let command = |names: &[String], angles: &[f64]| {
        let mut o = Out::new();
        let (sec, nsec) = now();
        o.header(sec, nsec, "");
        o.u32(names.len() as u32);
        for n in names {
            o.string(n);
        }
        o.u32(angles.len() as u32);
        for a in angles {
            o.f64(*a);
        }
        o.u32(0);
        o.u32(0);
        o.0
    };
    session
        .put(key(JOINT_COMMAND), command(&names, &angles))
        .attachment(attachment(2))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let tick_rad = std::f64::consts::TAU / 4096.0;
    let deadline = Instant::now() + Duration::from_secs(30);
    let moved = loop {
        let js = newest(&states, Duration::from_millis(300))
            .unwrap_or_else(|| panic!("no joint_states"));
        let there = names.iter().zip(angles).all(|(n, a)| {
            let i = js.name.iter().position(|m| m == n).unwrap_or(usize::MAX);
            js.position
                .get(i)
                .is_some_and(|p| (p - a).abs() <= tick_rad)
        });
        if there && js.velocity.iter().all(|v| v.abs() < 1e-6) {
            break js;
        }
        assert!(
            Instant::now() < deadline,
            "the joints never arrived: {:?}",
            js.position
        );
    };
    for (i, name) in moved.name.iter().enumerate() {
        if !names.contains(name) {
            assert!(
                (moved.position[i] - rest.position[i]).abs() < 1e-9,
                "{name} moved: {} -> {}",
                rest.position[i],
                moved.position[i]
            );
        }
    }

    // Outside a joint's limits: refused (as `armctl pose` refuses it), the
    // arm untouched.
    session
        .put(key(JOINT_COMMAND), command(&names[..1], &[10.0]))
        .attachment(attachment(3))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let deadline = Instant::now() + Duration::from_secs(15);
    let mut last = serde_json::Value::Null;
    while Instant::now() < deadline && last["rejected"].as_u64() != Some(1) {
        if let Ok(Some(s)) = status.recv_timeout(Duration::from_secs(2)) {
            let b = s.payload().to_bytes();
            let text = In(&b, 4).string();
            last = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
        }
    }
    assert_eq!(
        last["rejected_by_reason"]["outside_limits"].as_u64(),
        Some(1),
        "{last}"
    );
    assert_eq!(last["targets_sent"].as_u64(), Some(2), "{last}");
    // Time for a move, had one been sent, to show: 25 cycles of the node.
    let after = cycles_later(&states, 25);
    assert_eq!(after.position, moved.position, "the arm moved");
}

/// A servo that fails while the node drives the arm stops every servo; the
/// node names the servo and why, leaves the network and exits 7, as every
/// command does on a fault.
#[test]
fn a_fault_while_serving_stops_the_arm_and_ends_the_node() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = common::slow_arm(dir.path()).display().to_string();
    let mut sim = common::SimProcess::spawn(&["-c", &config, "--no-wire-timing"]);
    let port = free_port();
    let mut served = serve_on(
        &config,
        &format!("--port={}", sim.device),
        &["--listen", &format!("tcp/127.0.0.1:{port}")],
        &[],
    );
    let session = peer(port);
    let states = subscribe(&session, JOINT_STATES);
    newest(&states, Duration::from_secs(30)).unwrap_or_else(|| panic!("no joint_states"));
    let node = session
        .liveliness()
        .declare_subscriber("@ros2_lv/0/**/NN/**")
        .history(true)
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let joined = node
        .recv_timeout(Duration::from_secs(10))
        .ok()
        .flatten()
        .map(|s| (s.kind(), s.key_expr().to_string()));
    assert!(
        matches!(joined, Some((zenoh::sample::SampleKind::Put, _))),
        "{joined:?}"
    );

    // A far target: at 3°/s the arm is still on its way when servo 6 fails.
    session
        .put(
            TARGET_POINT,
            point_stamped("base_link", now(), [0.25, 0.1, 0.2]),
        )
        .attachment(attachment(1))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let deadline = Instant::now() + Duration::from_secs(20);
    while !newest(&states, Duration::from_millis(300))
        .is_some_and(|js| js.velocity.iter().any(|v| v.abs() > 1e-3))
    {
        assert!(Instant::now() < deadline, "the arm never started moving");
    }
    sim.say("fault 6 overheating");

    let (code, err) = served.leaves(&node, Duration::from_secs(10), "the fault");
    assert_eq!(code, Some(7), "{err}");
    assert!(
        err.contains("servo 6 (") && err.contains("overheating"),
        "{err}"
    );
    sim.assert_still(&[6]);
}

/// An endpoint armctl cannot use is refused before the arm is touched:
/// a typo or another transport with exit 5, a port in use with exit 1
/// (zenoh's own reason said); torque stays off on every servo.
#[test]
fn a_bad_endpoint_leaves_the_arm_alone() {
    let mut sim = common::SimProcess::start();
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap_or_else(|e| panic!("{e}"));
    let in_use = format!(
        "tcp/{}",
        taken.local_addr().unwrap_or_else(|e| panic!("{e}"))
    );
    for (flag, endpoint, code, says) in [
        ("--listen", "127.0.0.1:7447", 5, "PROTOCOL/ADDRESS"),
        ("--connect", "udp/127.0.0.1:7447", 5, "TCP only"),
        ("--connect", "tcp/127.0.0.1:0", 5, "only for --listen"),
        ("--listen", in_use.as_str(), 1, "Address already in use"),
    ] {
        let out = common::armctl(&["--port", &sim.device, "serve", flag, endpoint], None);
        let err = common::stderr(&out);
        assert_eq!(common::code(&out), code, "{flag} {endpoint}: {err}");
        assert!(err.contains(says), "{flag} {endpoint}: {err}");
        assert!(!err.contains(".rs:"), "zenoh's source lines shown: {err}");
        let listed = sim.list(7);
        assert!(listed.iter().all(|s| !s.torque_on), "{listed:?}");
    }
}

/// The status's JSON from one sample.
fn status_of(s: &zenoh::sample::Sample) -> serde_json::Value {
    let b = s.payload().to_bytes();
    let text = In(&b, 4).string();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// The attachment rmw_zenoh sends, stamped with the time of publishing, so
/// the node records each target's latency.
fn attachment_now(seq: i64) -> Vec<u8> {
    let ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default()
        .as_nanos() as i64;
    let mut a = attachment(seq);
    a[8..16].copy_from_slice(&ns.to_le_bytes());
    a
}

#[test]
fn serving_30000_targets_grows_by_at_most_1_mb() {
    // The desk arm at 4 Mbps: little simulated wire time per target, so the
    // node solves and sends most of what comes.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = dir.path().join("fast.toml");
    let text = std::fs::read_to_string(common::repo_path("config/arm.toml")).unwrap_or_default();
    std::fs::write(&config, text.replace("baud = 1000000", "baud = 4000000"))
        .unwrap_or_else(|e| panic!("{e}"));
    let port = free_port();
    let served = serve(port, &config.display().to_string());
    let session = peer(port);
    let status = subscribe(&session, STATUS);
    // Published at 4,000 a second, a small circle in front of the arm; the
    // RSS is read once 3,000 have come, and then as each status says more.
    let publishing = session.clone();
    let publisher = std::thread::spawn(move || {
        let start = Instant::now();
        for i in 0..30_000u32 {
            let at = start + Duration::from_micros(250 * u64::from(i));
            if let Some(wait) = at.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            let t = f64::from(i) * 0.01;
            let p = [0.3, 0.05 * t.sin(), 0.2 + 0.03 * t.cos()];
            let put = publishing
                .put(TARGET_POINT, point_stamped("base_link", now(), p))
                .attachment(attachment_now(i64::from(i) + 1))
                .wait();
            if put.is_err() {
                return;
            }
        }
    });
    let published = || publisher.is_finished();
    let pid = served.0.id();
    let (mut base, mut peak, mut last) = (0, 0, serde_json::Value::Null);
    let mut before = 0;
    let deadline = Instant::now() + Duration::from_secs(60);
    while Instant::now() < deadline {
        let Ok(Some(s)) = status.recv_timeout(Duration::from_secs(2)) else {
            continue;
        };
        last = status_of(&s);
        let received = last["received"].as_u64().unwrap_or(0);
        if base == 0 && received >= 3_000 {
            base = common::rss_kb(pid);
        } else if base > 0 {
            peak = peak.max(common::rss_kb(pid));
        }
        // All sent, and the node has taken what it will (zenoh drops
        // samples a congested link cannot carry): two statuses agree.
        if published() && received == before {
            break;
        }
        before = received;
    }
    assert!(published(), "the publisher did not finish: {last}");
    assert!(last["received"].as_u64() >= Some(20_000), "{last}");
    assert_eq!(last["rejected"].as_u64(), Some(0), "{last}");
    // Solved and sent: most on an idle machine (16,504 of 27,893 seen), a
    // fifth with both cores busy beside it (6,413); the rest superseded.
    assert!(last["targets_sent"].as_u64() >= Some(3_000), "{last}");
    assert!(base > 0 && peak > 0, "RSS not read: {base} {peak}");
    assert!(
        peak <= base + 1024,
        "serve's RSS grew from {base} kB (3,000 targets) to {peak} kB: {last}"
    );
}
