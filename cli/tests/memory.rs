//! Memory stays flat however long armctl runs: a stream of targets at 100 Hz
//! runs for days, `armctl sim` serves a chain for hours. Each test reads
//! the real process's resident memory early and late in a long run.

mod common;

use common::{rss_kb, SimProcess};
use std::io::{BufRead, BufReader, Write};
use std::process::Child;

/// Target `i` of a small circle, as a stream line.
fn target(i: usize) -> String {
    let t = i as f64 * 0.01;
    format!("0.3 {:.4} {:.4}", 0.05 * t.sin(), 0.2 + 0.03 * t.cos())
}

/// Feeds `lines` targets to `child`'s stdin from another thread: the first
/// `first` of them, then, once `go` says so, the rest as fast as the pipe
/// takes them (a producer that outruns the arm).
fn feed(
    child: &mut Child,
    first: usize,
    lines: usize,
    go: std::sync::mpsc::Receiver<()>,
) -> std::thread::JoinHandle<()> {
    let mut stdin = child.stdin.take().unwrap_or_else(|| panic!("stdin"));
    std::thread::spawn(move || {
        for i in 0..lines {
            if i == first && go.recv().is_err() {
                return;
            }
            if writeln!(stdin, "{}", target(i)).is_err() {
                return;
            }
        }
    })
}

/// Reads `child`'s JSON lines (each target reached); after line `first`
/// says `go`, and reads the RSS of `watched` then and after every
/// `every` lines from there: the first reading and the largest, kB.
fn rss_over(
    child: &mut Child,
    watched: u32,
    first: usize,
    every: usize,
    go: std::sync::mpsc::Sender<()>,
) -> (u64, u64) {
    let out = child.stdout.take().unwrap_or_else(|| panic!("stdout"));
    let (mut base, mut peak) = (0, 0);
    for (n, line) in BufReader::new(out).lines().enumerate() {
        let Ok(line) = line else { break };
        assert!(line.contains("\"reached\":true"), "line {}: {line}", n + 1);
        let n = n + 1;
        if n == first {
            base = rss_kb(watched);
            let _ = go.send(());
        }
        if n > first && (n - first) % every == 0 {
            peak = peak.max(rss_kb(watched));
        }
    }
    assert!(base > 0 && peak > 0, "RSS not read: {base} {peak}");
    (base, peak)
}

/// A copy of the desk arm at 4 Mbps, so the simulated wire time per target
/// is small.
fn fast_arm(dir: &std::path::Path) -> String {
    let fast = dir.join("fast.toml");
    let text = std::fs::read_to_string(common::repo_path("config/arm.toml")).unwrap_or_default();
    std::fs::write(&fast, text.replace("baud = 1000000", "baud = 4000000"))
        .unwrap_or_else(|e| panic!("{e}"));
    fast.display().to_string()
}

#[test]
fn a_dry_run_stream_of_200000_targets_grows_by_at_most_1_mb() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = fast_arm(dir.path());
    let mut child = common::spawn_armctl(&["-c", &config, "--dry-run", "--json", "reach", "-"]);
    let (go, wait) = std::sync::mpsc::channel();
    let feeder = feed(&mut child, 20_000, 200_000, wait);
    let pid = child.id();
    let (base, peak) = rss_over(&mut child, pid, 20_000, 10_000, go);
    let _ = feeder.join();
    let status = child.wait().unwrap_or_else(|e| panic!("{e}"));
    assert!(status.success(), "{status}");
    // Stdin read ahead without bound queued what the producer sent ahead
    // of the arm: 12 MB more for 180,000 lines.
    assert!(
        peak <= base + 1024,
        "RSS grew from {base} kB (target 20,000) to {peak} kB by target 200,000"
    );
}

#[test]
fn armctl_sim_serving_a_long_stream_stays_flat() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let config = fast_arm(dir.path());
    let sim = SimProcess::spawn(&["-c", &config, "--no-wire-timing"]);
    let mut child =
        common::spawn_armctl(&["-c", &config, "--port", &sim.device, "--json", "reach", "-"]);
    let (go, wait) = std::sync::mpsc::channel();
    let feeder = feed(&mut child, 4_000, 40_000, wait);
    let (base, peak) = rss_over(&mut child, sim.child.id(), 4_000, 4_000, go);
    let _ = feeder.join();
    let status = child.wait().unwrap_or_else(|e| panic!("{e}"));
    assert!(status.success(), "{status}");
    // Every packet is logged for `trace`; the log is drained and bounded.
    assert!(
        peak <= base + 1024,
        "armctl sim's RSS grew from {base} kB (target 4,000) to {peak} kB by target 40,000"
    );
}
