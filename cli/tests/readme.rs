//! Every `armctl` command in README.md and the pages of `docs/` runs, in a scratch copy of the
//! repository's configs. Commands shown with `--port /dev/ttyUSB0` run on
//! the simulated bus (`--dry-run`) instead (and `--port /dev/ttyDXL`, the
//! Interbotix arms' port, and `--port /dev/ttyACM0`, the SO-101's); `serve` and `panel` commands are started, seen serving and
//! stopped with SIGTERM. The `cargo` commands are run by `.ci/run`.

use std::path::Path;
use std::process::{Command, Stdio};

/// The README and the pages of `docs/` it links to.
fn readme_commands() -> Vec<String> {
    let repo = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let mut text = std::fs::read_to_string(repo.join("README.md")).unwrap_or_default();
    let mut pages: Vec<_> = std::fs::read_dir(repo.join("docs"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    for page in pages {
        text.push_str(&std::fs::read_to_string(page).unwrap_or_default());
    }
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in text.lines() {
        if line.starts_with("```") {
            in_sh = !in_sh && line.trim() == "```sh";
            continue;
        }
        if in_sh && line.contains("armctl ") && !line.trim_start().starts_with("cargo ") {
            out.push(line.trim().to_string());
        }
    }
    out
}

#[test]
fn every_readme_command_runs() {
    let commands = readme_commands();
    assert!(
        commands.len() >= 25,
        "found only {} commands",
        commands.len()
    );
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let repo = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    // The configs and the makers' URDFs, as the README's commands name them.
    for folder in ["config", "tests/robots"] {
        std::fs::create_dir_all(dir.path().join(folder)).unwrap_or_else(|e| panic!("{e}"));
        for entry in std::fs::read_dir(repo.join(folder)).unwrap_or_else(|e| panic!("{e}")) {
            let path = entry.unwrap_or_else(|e| panic!("{e}")).path();
            if path.extension().is_some_and(|e| e == "toml" || e == "urdf") {
                let name = path.file_name().unwrap_or_default();
                std::fs::copy(&path, dir.path().join(folder).join(name))
                    .unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_armctl"))
        .parent()
        .unwrap_or(Path::new("."));
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for cmd in commands {
        let line = cmd
            .replace("--port /dev/ttyUSB0", "--dry-run")
            .replace("--port /dev/ttyDXL", "--dry-run")
            .replace("--port /dev/ttyACM0", "--dry-run");
        if line.contains(" serve") || line.contains(" panel") {
            serves_until_stopped(&line, &path, dir.path());
            continue;
        }
        let out = Command::new("sh")
            .args(["-c", &line])
            .env("PATH", &path)
            // One session: each dry run continues where the last left off.
            .env("ARMCTL_STATE_DIR", dir.path().join("state"))
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("{line}: {e}"));
        let code = out.status.code().unwrap_or(-1);
        // `setup` waits for Enter before each servo: with no input it stops
        // cleanly (its whole flow runs against a factory chain in setup_cli).
        let expected = if line.contains("armctl setup") { 6 } else { 0 };
        assert_eq!(
            code,
            expected,
            "`{line}` exited {code}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The calibration steps left their file beside the config.
    assert!(dir.path().join("config/arm.calibration.toml").exists());
    assert!(dir.path().join("figure7.svg").exists() && dir.path().join("arm.urdf").exists());
}

/// `serve` and `panel` run until stopped: each must come up (say it is serving)
/// and leave on SIGTERM with exit 0, as the README says.
fn serves_until_stopped(line: &str, path: &str, dir: &Path) {
    use std::io::{BufRead, BufReader};
    // `exec`, so that the signal reaches armctl and not the shell.
    let mut child = Command::new("sh")
        .args(["-c", &format!("exec {line}")])
        .env("PATH", path)
        .env("ARMCTL_STATE_DIR", dir.join("state"))
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{line}: {e}"));
    let stderr = child
        .stderr
        .take()
        .unwrap_or_else(|| panic!("{line}: no stderr"));
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for text in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(text);
        }
    });
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let mut seen = Vec::new();
    let serving = loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(text) if text.contains(" serving") => break true,
            Ok(text) => seen.push(text),
            Err(_) => break false,
        }
    };
    let pid = child.id() as libc::pid_t;
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(pid, libc::SIGTERM);
    }
    let status = child.wait().unwrap_or_else(|e| panic!("{line}: {e}"));
    assert!(serving, "`{line}` never said it was serving: {seen:?}");
    assert_eq!(status.code(), Some(0), "`{line}` after SIGTERM: {seen:?}");
}
