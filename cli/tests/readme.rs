//! Every `armctl` command in README.md runs, in a scratch copy of the
//! repository's configs. Commands shown with `--port /dev/ttyUSB0` run on
//! the simulated bus (`--dry-run`) instead (and `--port /dev/ttyDXL`, the
//! Interbotix arms' port). The `cargo` commands are run by
//! `.ci/run`.

use std::path::Path;
use std::process::{Command, Stdio};

fn readme_commands() -> Vec<String> {
    let text = std::fs::read_to_string(concat!(
        concat!(env!("CARGO_MANIFEST_DIR"), "/.."),
        "/README.md"
    ))
    .unwrap_or_default();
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
            .replace("--port /dev/ttyDXL", "--dry-run");
        let out = Command::new("sh")
            .args(["-c", &line])
            .env("PATH", &path)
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
