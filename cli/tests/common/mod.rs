//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

#[path = "../../../tests/common/mod.rs"]
mod library;
pub mod zenoh_peer;

pub use library::*;

/// A state directory of its own for one armctl run (under cargo's
/// `target/tmp`): the simulated arm it remembers is nobody else's, so a
/// test's dry runs start as a fresh arm and run beside other tests'.
pub fn state_dir() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("armctl-state")
        .join(format!("{}-{n}", std::process::id()))
}

/// The `armctl` binary, to run in the repository with a state directory
/// of its own ([`state_dir`]).
pub fn command() -> std::process::Command {
    command_remembering(&state_dir())
}

/// The `armctl` binary, to run in the repository with the simulated arms
/// remembered in `dir` (a test of what a dry run remembers shares one).
pub fn command_remembering(dir: &Path) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_armctl"));
    c.current_dir(repo()).env("ARMCTL_STATE_DIR", dir);
    c
}

/// Starts `armctl` with `args` in the repository, stdin, stdout and stderr
/// piped.
pub fn spawn_armctl(args: &[&str]) -> std::process::Child {
    spawn_remembering(args, &state_dir())
}

/// As [`spawn_armctl`], the simulated arms remembered in `dir`.
pub fn spawn_remembering(args: &[&str], dir: &Path) -> std::process::Child {
    use std::process::Stdio;
    command_remembering(dir)
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run armctl: {e}"))
}

/// Runs the `armctl` binary in the repository with `args`, feeding `stdin`.
pub fn armctl(args: &[&str], stdin: Option<&str>) -> std::process::Output {
    armctl_bytes(args, stdin.unwrap_or("").as_bytes())
}

/// The words of a command line (split at whitespace: the tests' paths
/// have none), for [`armctl`] and its kin.
pub fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// Runs `armctl` with the words of `line` ([`words`]), feeding `stdin`.
pub fn armctl_line(line: &str, stdin: Option<&str>) -> std::process::Output {
    armctl(&words(line), stdin)
}

/// Runs the `armctl` binary with `args`, feeding raw bytes on stdin.
pub fn armctl_bytes(args: &[&str], stdin: &[u8]) -> std::process::Output {
    let dir = state_dir();
    let out = armctl_remembering(args, stdin, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// As [`armctl_bytes`], the simulated arms remembered in `dir` (kept).
pub fn armctl_remembering(args: &[&str], stdin: &[u8], dir: &Path) -> std::process::Output {
    use std::io::Write;
    let mut child = spawn_remembering(args, dir);
    // Fed from another thread while the output is read, as a shell pipe
    // does: armctl reads a stream only a few lines ahead of its output.
    let feeder = child.stdin.take().map(|mut input| {
        let bytes = stdin.to_vec();
        std::thread::spawn(move || {
            let _ = input.write_all(&bytes);
        })
    });
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    if let Some(f) = feeder {
        let _ = f.join();
    }
    out
}

/// The exit code (-1 for a signal).
pub fn code(out: &std::process::Output) -> i32 {
    out.status.code().unwrap_or(-1)
}

/// Standard output as text.
pub fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every stdout line parsed as JSON (fails if any line is not JSON).
pub fn json_lines(out: &std::process::Output) -> Vec<serde_json::Value> {
    stdout(out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

/// The one JSON object on stdout.
pub fn one_json(out: &std::process::Output) -> serde_json::Value {
    let mut lines = json_lines(out);
    assert_eq!(lines.len(), 1, "expected one JSON line: {}", stdout(out));
    lines.remove(0)
}

/// One servo as the simulator's `list` shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ListedServo {
    /// Its id.
    pub id: u8,
    /// Torque Enable.
    pub torque_on: bool,
    /// Present Position.
    pub present_ticks: i64,
    /// Goal Position.
    pub goal_ticks: i64,
    /// Hardware Error Status.
    pub hardware_error: u8,
}

/// A copy of `config/arm.toml` in `dir` whose moves are slow (3°/s), so a
/// test has seconds to act while the arm is moving.
pub fn slow_arm(dir: &Path) -> PathBuf {
    let slow = dir.join("slow.toml");
    let text = std::fs::read_to_string(repo_path("config/arm.toml")).unwrap_or_default();
    std::fs::write(
        &slow,
        text.replace("max_velocity_dps = 90", "max_velocity_dps = 3"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    slow
}

/// Sends `signal` (e.g. `-TERM`) to a process.
pub fn kill(signal: &str, pid: u32) {
    let sent = std::process::Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(sent, "kill {signal} {pid}");
}

/// `armctl sim` in another process.
pub struct SimProcess {
    /// The process.
    pub child: std::process::Child,
    stdin: Option<std::process::ChildStdin>,
    stdout: std::io::BufReader<std::process::ChildStdout>,
    /// The pty path it printed.
    pub device: String,
    /// Set by a test that unplugged a servo (`detach`), so `list` shows one
    /// fewer.
    pub unplugged: bool,
    /// The servos its config has (the desk arm's 7 unless a test says).
    pub servos: usize,
}

impl SimProcess {
    /// Starts `armctl sim` with the default config, no wire timing.
    pub fn start() -> SimProcess {
        SimProcess::start_with(&[])
    }

    /// Starts `armctl sim --no-wire-timing` with more options.
    pub fn start_with(extra: &[&str]) -> SimProcess {
        let mut args = vec!["--no-wire-timing"];
        args.extend_from_slice(extra);
        SimProcess::spawn(&args)
    }

    /// Starts `armctl sim` with exactly these options.
    pub fn spawn(args: &[&str]) -> SimProcess {
        SimProcess::spawn_remembering(args, &state_dir())
    }

    /// As [`SimProcess::spawn`], the simulated arms remembered in `dir`.
    pub fn spawn_remembering(args: &[&str], dir: &Path) -> SimProcess {
        use std::io::BufRead;
        use std::process::Stdio;
        let mut child = command_remembering(dir)
            .arg("sim")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start armctl sim: {e}"));
        let stdin = child.stdin.take();
        let mut stdout =
            std::io::BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("stdout")));
        let mut device = String::new();
        stdout
            .read_line(&mut device)
            .unwrap_or_else(|e| panic!("{e}"));
        SimProcess {
            child,
            stdin,
            stdout,
            device: device.trim().to_string(),
            unplugged: false,
            servos: 7,
        }
    }

    /// Sends a console command; returns the first line it prints.
    pub fn say(&mut self, line: &str) -> String {
        use std::io::{BufRead, Write};
        let stdin = self
            .stdin
            .as_mut()
            .unwrap_or_else(|| panic!("stdin closed"));
        writeln!(stdin, "{line}").unwrap_or_else(|e| panic!("{e}"));
        let mut reply = String::new();
        self.stdout
            .read_line(&mut reply)
            .unwrap_or_else(|e| panic!("{e}"));
        reply
    }

    /// How many packets the chain has received (the console's `count`).
    pub fn packets_received(&mut self) -> u64 {
        let reply = self.say("count");
        reply
            .split_whitespace()
            .next()
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("count said {reply:?}"))
    }

    /// Waits (10 s at most) until the chain has received `more` packets
    /// more than now: that many more turns of whatever loop drives it, a
    /// measure of the loop's progress no loaded machine outruns.
    pub fn wait_packets(&mut self, more: u64) {
        let from = self.packets_received();
        wait_until(
            &format!("{more} packets more than {from}"),
            std::time::Duration::from_secs(10),
            || self.packets_received() >= from + more,
        );
    }

    /// Sends a console command and returns the `n` lines it prints.
    pub fn say_lines(&mut self, line: &str, n: usize) -> Vec<String> {
        use std::io::BufRead;
        let mut lines = vec![self.say(line)];
        for _ in 1..n {
            let mut more = String::new();
            self.stdout
                .read_line(&mut more)
                .unwrap_or_else(|e| panic!("{e}"));
            lines.push(more);
        }
        lines
    }

    /// The console's `list` of a chain of `servos` servos: per servo, its
    /// id, whether its torque is on, its present and goal positions (ticks)
    /// and its Hardware Error Status.
    pub fn list(&mut self, servos: usize) -> Vec<ListedServo> {
        self.say_lines("list", servos + 1)
            .iter()
            .skip(1)
            .map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                let num = |i: usize| -> i64 {
                    w.get(i)
                        .and_then(|v| v.parse().ok())
                        .unwrap_or_else(|| panic!("column {i} of `{l}`"))
                };
                ListedServo {
                    id: num(0) as u8,
                    torque_on: w.get(3) == Some(&"on"),
                    present_ticks: num(4),
                    goal_ticks: num(5),
                    hardware_error: u8::from_str_radix(
                        w.get(6).map_or("", |h| h.trim_start_matches("0x")),
                        16,
                    )
                    .unwrap_or_else(|_| panic!("hw error of `{l}`")),
                }
            })
            .collect()
    }

    /// The number of servos `list` shows (an unplugged one is not listed).
    fn listed(&self) -> usize {
        self.servos - usize::from(self.unplugged)
    }

    /// Waits (5 s at most) until a move is under way on the desk arm: some
    /// servo holding torque more than 2 ticks from its goal.
    pub fn wait_for_motion(&mut self) {
        let servos = self.listed();
        wait_until("a servo to move", std::time::Duration::from_secs(5), || {
            self.list(servos)
                .iter()
                .any(|s| s.torque_on && (s.goal_ticks - s.present_ticks).abs() > 2)
        });
    }

    /// Nothing moves: once two looks at the chain 100 ms apart find every
    /// servo but those in `skip` where it was (within 3 s), every servo that
    /// answers holds its goal.
    pub fn assert_still(&mut self, skip: &[u8]) {
        use std::time::Duration;
        let servos = self.listed();
        let mut before = self.list(servos);
        let mut after = before.clone();
        wait_until("the arm to be still", Duration::from_secs(3), || {
            std::thread::sleep(Duration::from_millis(100));
            after = self.list(servos);
            let still = before
                .iter()
                .zip(&after)
                .all(|(b, a)| skip.contains(&b.id) || b.present_ticks == a.present_ticks);
            before.clone_from(&after);
            still
        });
        for a in &after {
            if skip.contains(&a.id) {
                continue;
            }
            assert!(
                (a.goal_ticks - a.present_ticks).abs() <= 2,
                "servo {} is heading elsewhere: {a:?}",
                a.id
            );
        }
    }

    /// Closes its input, reads everything else it prints (a trace), and
    /// waits for it to stop.
    #[allow(dead_code)]
    pub fn finish_with_output(mut self) -> (std::process::ExitStatus, String) {
        use std::io::Read;
        drop(self.stdin.take());
        let mut rest = String::new();
        let _ = self.stdout.read_to_string(&mut rest);
        let status = self
            .wait_for_exit(std::time::Duration::from_secs(5))
            .unwrap_or_else(|| panic!("armctl sim did not stop at the end of its input"));
        (status, rest)
    }

    /// Closes its input and waits (5 s at most) for it to stop.
    pub fn finish(mut self) -> std::process::ExitStatus {
        drop(self.stdin.take());
        self.wait_for_exit(std::time::Duration::from_secs(5))
            .unwrap_or_else(|| panic!("armctl sim did not stop at the end of its input"))
    }

    /// Its exit status once it stops, or `None` if it is still running after
    /// `timeout`.
    pub fn wait_for_exit(
        &mut self,
        timeout: std::time::Duration,
    ) -> Option<std::process::ExitStatus> {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            if std::time::Instant::now() > deadline {
                return None;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

impl Drop for SimProcess {
    fn drop(&mut self) {
        use std::io::Write;
        if let Some(stdin) = self.stdin.as_mut() {
            let _ = writeln!(stdin, "quit");
        }
        if self
            .wait_for_exit(std::time::Duration::from_secs(3))
            .is_none()
        {
            let _ = self.child.kill();
        }
    }
}

/// Everything a child that has ended printed on stderr.
pub fn stderr_of(child: &mut std::process::Child) -> String {
    use std::io::Read;
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    err
}

/// Resident memory of a process, kB (0 when it cannot be read).
pub fn rss_kb(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Apache Arrow's own reader (pyarrow) on a LeRobot dataset: its metadata,
/// the data file's column types and rows, the episodes (their statistics'
/// column names apart), the tasks and the pandas index they carry, and the
/// first state element's mean and standard deviation as Python computes
/// them from the rows.
const LEROBOT_READS: &str = r#"
import json, pathlib, sys
import pyarrow.parquet as pq
root = pathlib.Path(sys.argv[1])
data = pq.read_table(root / "data/chunk-000/file-000.parquet")
episodes = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet")
tasks = pq.read_table(root / "meta/tasks.parquet")
rows = data.to_pylist()
first = [r["observation.state"][0] for r in rows]
mean = sum(first) / len(first)
plain = [c for c in episodes.column_names if not c.startswith("stats/")]
print(json.dumps({
    "info": json.loads((root / "meta/info.json").read_text()),
    "stats": json.loads((root / "meta/stats.json").read_text()),
    "types": {f.name: str(f.type) for f in data.schema},
    "rows": rows,
    "episodes": episodes.select(plain).to_pylist(),
    "episode_stats": [c for c in episodes.column_names if c.startswith("stats/")],
    "tasks": tasks.to_pylist(),
    "task_index": tasks.schema.pandas_metadata["index_columns"],
    "state0_mean": mean,
    "state0_std": (sum((v - mean) ** 2 for v in first) / len(first)) ** 0.5,
}))
"#;

/// A LeRobot dataset as pyarrow reads it (see `LEROBOT_READS`).
pub fn read_lerobot(dir: &Path) -> serde_json::Value {
    let out = std::process::Command::new(python::python3())
        .arg("-c")
        .arg(LEROBOT_READS)
        .arg(dir)
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.status.success(),
        "pyarrow could not read {}: {}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh scratch folder for one test, `group/PID-name` under cargo's
/// `target/tmp` (emptied first).
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(format!("{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}
