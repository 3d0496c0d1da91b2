//! `armctl serve` on loopback (`cargo bench -p armctl-cli --bench serve`):
//! a zenoh peer publishes 1,000 targets at 100 Hz, each with rmw_zenoh's
//! attachment (its publish time), to `armctl serve --dry-run` on the
//! simulated chain at 4 Mbps with joint states at 500 Hz; armctl measures
//! each target from that publish time to its Sync Write on the simulated
//! wire and reports median and p99 on `armctl/status`. The peer counts the
//! joint states it receives over the run for the rate held.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use zenoh::Wait;

#[path = "../tests/common/zenoh_peer.rs"]
mod zenoh_peer;

const JOINT_STATES: &str = "0/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";
const TARGET_POINT: &str = "0/armctl/target_point/geometry_msgs::msg::dds_::PointStamped_/RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897";
const STATUS: &str = "0/armctl/status/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
const TARGETS: usize = 1_000;
const TARGET_PERIOD: Duration = Duration::from_millis(10);
const RATE_HZ: f64 = 500.0;

fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// A PointStamped in little-endian CDR: stamp 0 (unstamped), base_link.
fn point_stamped(p: [f64; 3]) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend_from_slice(&0u32.to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    let frame = b"base_link\0";
    b.extend_from_slice(&(frame.len() as u32).to_le_bytes());
    b.extend_from_slice(frame);
    while (b.len() - 4) % 8 != 0 {
        b.push(0);
    }
    for v in p {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

fn attachment(seq: i64) -> Vec<u8> {
    let mut a = seq.to_le_bytes().to_vec();
    a.extend_from_slice(&now_ns().to_le_bytes());
    a.push(16);
    a.extend_from_slice(&[0xB7; 16]);
    a
}

/// The text of a std_msgs/String payload.
fn text_of(b: &[u8]) -> String {
    let n = b
        .get(4..8)
        .map_or(0, |l| u32::from_le_bytes([l[0], l[1], l[2], l[3]]) as usize);
    String::from_utf8_lossy(b.get(8..8 + n.saturating_sub(1)).unwrap_or(&[])).into_owned()
}

struct Served(Child);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn main() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("{e}"));
    let repo = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let _served = Served(
        Command::new(env!("CARGO_BIN_EXE_armctl"))
            .args([
                "-c",
                "config/arm.toml",
                "--dry-run",
                // A new chain at the bench's rate, not one a dry run left.
                "--fresh",
                "--baud",
                "4000000",
                "serve",
            ])
            .args(["--rate", &RATE_HZ.to_string()])
            .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
            .current_dir(repo)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run armctl: {e}")),
    );
    let session = zenoh_peer::zenoh_peer(port);
    // Counted as they come (a channel left unread would fill and push back).
    let frames = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counter = std::sync::Arc::clone(&frames);
    let _states = session
        .declare_subscriber(JOINT_STATES)
        .callback(move |_| {
            counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let status = session
        .declare_subscriber(STATUS)
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    // Wait for the node, then a second of warm-up.
    let deadline = Instant::now() + Duration::from_secs(60);
    while frames.load(std::sync::atomic::Ordering::Relaxed) == 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_secs(1));
    let before = frames.load(std::sync::atomic::Ordering::Relaxed);

    // Two reachable points in front of the desk arm, in turn.
    let points = [[0.25, 0.1, 0.2], [0.22, -0.08, 0.25]];
    let start = Instant::now();
    for i in 0..TARGETS {
        session
            .put(TARGET_POINT, point_stamped(points[i % 2]))
            .attachment(attachment(i as i64 + 1))
            .wait()
            .unwrap_or_else(|e| panic!("{e}"));
        let due = start + TARGET_PERIOD * (i as u32 + 1);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
    }
    let elapsed = start.elapsed().as_secs_f64();
    let frames = frames.load(std::sync::atomic::Ordering::Relaxed) - before;
    // The status after the last target.
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut last = serde_json::Value::Null;
    while Instant::now() < deadline {
        if let Ok(Some(s)) = status.recv_timeout(Duration::from_secs(2)) {
            last = serde_json::from_str(&text_of(&s.payload().to_bytes())).unwrap_or_default();
            if last["targets_sent"].as_u64() >= Some(TARGETS as u64) {
                break;
            }
        }
    }
    println!("| measure | value |");
    println!("|---|---|");
    println!(
        "| targets published (100 Hz) / sent to the servos | {TARGETS} / {} |",
        last["targets_sent"]
    );
    println!(
        "| publish → Sync Write, median | {:.3} ms |",
        last["latency"]["median_ms"].as_f64().unwrap_or(f64::NAN)
    );
    println!(
        "| publish → Sync Write, p99 | {:.3} ms |",
        last["latency"]["p99_ms"].as_f64().unwrap_or(f64::NAN)
    );
    println!(
        "| joint states received at the peer | {frames} in {elapsed:.2} s = {:.1} Hz (asked {RATE_HZ} Hz) |",
        frames as f64 / elapsed
    );
    println!(
        "| superseded / rejected | {} / {} |",
        last["superseded"], last["rejected"]
    );
}
