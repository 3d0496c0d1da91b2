//! `cargo bench -p armctl-cli --bench panel`: the states a second each page
//! of `armctl panel` receives, and the packets a second the bus carries,
//! with 1, 4 and 16 pages watching at once. The panel runs against an
//! `armctl sim` of the desk arm (wire timing on) at `--rate 50`; the pages
//! are WebSocket clients (tokio-tungstenite) that count the states they
//! get for 3 s; the bus's packets are the simulator's own count. More pages
//! must not mean more packets: every state comes from the loop's one read
//! a cycle.

use futures_util::StreamExt;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

const WATCH: Duration = Duration::from_secs(3);

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// `armctl sim` of the desk arm: its pty and its console.
struct Sim {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    device: String,
}

impl Sim {
    fn start(state: &Path) -> Sim {
        let mut child = Command::new(env!("CARGO_BIN_EXE_armctl"))
            .current_dir(repo())
            .env("ARMCTL_STATE_DIR", state)
            .args(["sim", "--reset"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("{e}"));
        let stdin = child.stdin.take().unwrap_or_else(|| panic!("stdin"));
        let mut stdout = BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("stdout")));
        let mut device = String::new();
        stdout
            .read_line(&mut device)
            .unwrap_or_else(|e| panic!("{e}"));
        Sim {
            child,
            stdin,
            stdout,
            device: device.trim().to_string(),
        }
    }

    fn packets(&mut self) -> u64 {
        writeln!(self.stdin, "count").unwrap_or_else(|e| panic!("{e}"));
        loop {
            let mut line = String::new();
            self.stdout
                .read_line(&mut line)
                .unwrap_or_else(|e| panic!("{e}"));
            if line.contains("packets received") {
                return line
                    .split_whitespace()
                    .next()
                    .and_then(|n| n.parse().ok())
                    .unwrap_or(0);
            }
        }
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// States each of `pages` pages received in [`WATCH`].
async fn watch(url: &str, pages: usize) -> Vec<u64> {
    let mut tasks = Vec::new();
    for _ in 0..pages {
        let url = url.to_string();
        tasks.push(tokio::spawn(async move {
            let (mut ws, _) = tokio_tungstenite::connect_async(url)
                .await
                .unwrap_or_else(|e| panic!("{e}"));
            let end = tokio::time::Instant::now() + WATCH;
            let mut states = 0u64;
            while let Ok(Some(Ok(m))) = tokio::time::timeout_at(end, ws.next()).await {
                if m.to_text()
                    .is_ok_and(|t| t.starts_with("{\"type\":\"state\""))
                {
                    states += 1;
                }
            }
            states
        }));
    }
    let mut counts = Vec::new();
    for t in tasks {
        counts.push(t.await.unwrap_or(0));
    }
    counts
}

fn main() {
    if std::env::args().any(|a| a == "--test" || a == "--list") {
        return;
    }
    let state = repo().join("target/bench-panel");
    let _ = std::fs::remove_dir_all(&state);
    let mut sim = Sim::start(&state.join("sim"));
    let mut panel = Command::new(env!("CARGO_BIN_EXE_armctl"))
        .current_dir(repo())
        .env("ARMCTL_STATE_DIR", state.join("panel"))
        .args([
            "--port",
            &sim.device,
            "--json",
            "panel",
            "--listen",
            "127.0.0.1:0",
            "--rate",
            "50",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut line = String::new();
    BufReader::new(panel.stdout.take().unwrap_or_else(|| panic!("stdout")))
        .read_line(&mut line)
        .unwrap_or_else(|e| panic!("{e}"));
    let said: serde_json::Value =
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}"));
    let listen = said["listen"].as_str().unwrap_or_default().to_string();
    let url = format!("ws://{listen}/ws");
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
    println!("armctl panel --rate 50 on armctl sim (desk arm, 7 servos, wire timing on)");
    println!("pages  states/s a page (least, most)  bus packets/s");
    for pages in [1usize, 4, 16] {
        let before = sim.packets();
        let t0 = Instant::now();
        let counts = runtime.block_on(watch(&url, pages));
        let seconds = t0.elapsed().as_secs_f64();
        let after = sim.packets();
        let least = counts.iter().min().copied().unwrap_or(0) as f64 / WATCH.as_secs_f64();
        let most = counts.iter().max().copied().unwrap_or(0) as f64 / WATCH.as_secs_f64();
        println!(
            "{pages:>5}  {least:>10.1} {most:>10.1}            {:>8.1}",
            (after - before) as f64 / seconds
        );
    }
    let _ = panel.kill();
    let _ = panel.wait();
}
