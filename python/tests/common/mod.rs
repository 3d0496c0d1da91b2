//! The tests' Python environment with the package installed from this
//! checkout as the README says (`pip install ./python`), for the pytest
//! runner and the benchmark.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "../../../tests/common/python.rs"]
mod python;

/// The repository.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(".."))
}

pub fn shown(out: &Output) -> String {
    format!(
        "{}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The environment's python3 with the package installed from this
/// checkout (once per test binary; pip rebuilds what changed).
pub fn installed() -> PathBuf {
    static READY: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let ready = READY.get_or_init(|| {
        let py = python::python3();
        // maturin's build hook runs the `maturin` of the environment.
        let bin = py.parent().map(Path::to_path_buf).unwrap_or_default();
        let path = std::env::var_os("PATH").unwrap_or_default();
        let mut paths = vec![bin];
        paths.extend(std::env::split_paths(&path));
        let path = std::env::join_paths(paths).map_err(|e| format!("PATH: {e}"))?;
        let out = Command::new(&py)
            .env("PATH", path)
            .current_dir(repo())
            .args(["-m", "pip", "install", "--quiet", "--no-input"])
            .args([
                "--disable-pip-version-check",
                "--no-build-isolation",
                "--no-deps",
            ])
            .arg("--force-reinstall")
            .arg("./python")
            // A target folder of its own: the release build does not wait
            // on the lock of the build the tests run from.
            .env("CARGO_TARGET_DIR", repo().join("target/python"))
            // The tests need no debug info in the module: a quicker build
            // on two cores (the release profile keeps it for profiling).
            .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
            .output()
            .map_err(|e| format!("pip did not start: {e}"))?;
        if out.status.success() {
            Ok(py)
        } else {
            Err(format!("`pip install ./python` failed: {}", shown(&out)))
        }
    });
    match ready {
        Ok(py) => py.clone(),
        Err(e) => panic!("{e}"),
    }
}

/// Runs the environment's python3 with `args` in the repository, the
/// simulated arms' memory in a folder of the test's own.
pub fn run(args: &[&str]) -> Output {
    // One at a time: the suite measures how a second thread runs, and two
    // cores are not shared well with a type checker.
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = ONE.lock().unwrap_or_else(|e| e.into_inner());
    let py = installed();
    let state = tempfile_dir();
    let out = Command::new(py)
        .current_dir(repo())
        .args(args)
        .env("ARMCTL_STATE_DIR", &state)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output();
    let _ = std::fs::remove_dir_all(&state);
    match out {
        Ok(o) => o,
        Err(e) => panic!("python3 did not start: {e}"),
    }
}

/// A new empty folder under target/.
fn tempfile_dir() -> PathBuf {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = repo().join(format!(
        "target/python-state-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("{}: {e}", dir.display());
    }
    dir
}
