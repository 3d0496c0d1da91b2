//! The Python packages armctl is checked against (ROBOTIS's SDK, rosbags),
//! in one virtual environment under `target/test-python`, pinned by
//! `tests/peers/requirements.txt`. The first test that needs it makes it;
//! every other test binary waits on a lock meanwhile and then uses it, and
//! a complete one (its stamp equal to the requirements) is reused as it is.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The environment's folder, relative to the repository.
const DIR: &str = "target/test-python";
/// The requirements, relative to the repository.
const REQUIREMENTS: &str = "tests/peers/requirements.txt";

/// The environment's `python3`, made on first use; fails the test saying
/// what went wrong and the commands that make it by hand.
pub fn python3() -> PathBuf {
    static READY: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match READY.get_or_init(|| prepare(&super::repo())) {
        Ok(p) => p.clone(),
        Err(e) => panic!("{e}"),
    }
}

fn prepare(repo: &Path) -> Result<PathBuf, String> {
    let wanted = std::fs::read_to_string(repo.join(REQUIREMENTS))
        .map_err(|e| format!("{REQUIREMENTS}: {e}"))?;
    let dir = repo.join(DIR);
    let python = dir.join("bin/python3");
    let stamp = dir.join("armctl-requirements.txt");
    let complete = || python.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == wanted);
    if complete() {
        return Ok(python);
    }
    let target = repo.join("target");
    std::fs::create_dir_all(&target).map_err(|e| format!("{}: {e}", target.display()))?;
    let lock = Lock::take(&target.join("test-python.lock"))?;
    // Another test binary may have made it while this one waited.
    if complete() {
        return Ok(python);
    }
    let made = make(repo, &dir, &python).and_then(|()| {
        let part = dir.join("armctl-requirements.txt.part");
        std::fs::write(&part, &wanted)
            .and_then(|()| std::fs::rename(&part, &stamp))
            .map_err(|e| format!("{}: {e}", stamp.display()))
    });
    drop(lock);
    made.map(|()| python).map_err(|e| {
        format!(
            "the tests' Python environment could not be made: {e}\n\
             Make it by hand (it needs python3 with venv, and PyPI):\n  \
             python3 -m venv {DIR} && {DIR}/bin/python3 -m pip install -r {REQUIREMENTS}"
        )
    })
}

/// A fresh environment with the requirements installed.
fn make(repo: &Path, dir: &Path, python: &Path) -> Result<(), String> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    eprintln!("making the tests' Python environment in {DIR} (once; about 30 s)");
    run(Command::new("python3").arg("-m").arg("venv").arg(dir))?;
    run(Command::new(python)
        .args(["-m", "pip", "install", "--quiet", "--no-input"])
        .arg("--disable-pip-version-check")
        .arg("-r")
        .arg(repo.join(REQUIREMENTS)))
}

fn run(command: &mut Command) -> Result<(), String> {
    let shown = format!("{command:?}");
    let out = command
        .output()
        .map_err(|e| format!("`{shown}` did not start: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    let err = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = err.lines().rev().take(6).collect();
    Err(format!(
        "`{shown}` failed ({}):\n{}",
        out.status,
        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
    ))
}

/// An exclusive `flock` on a file, held until dropped: one test binary at a
/// time makes the environment.
struct Lock {
    _held: std::fs::File,
}

impl Lock {
    fn take(path: &Path) -> Result<Lock, String> {
        use std::os::unix::io::AsRawFd;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        // SAFETY: flock on a descriptor this File owns for its lifetime.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(format!(
                "{}: {}",
                path.display(),
                std::io::Error::last_os_error()
            ));
        }
        Ok(Lock { _held: file })
    }
}
