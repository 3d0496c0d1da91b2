//! The Python package's tests, from `cargo test`: the package is built and
//! installed into the tests' own Python environment exactly as the README
//! says (`pip install ./python`), then pytest runs `python/tests/`, and
//! mypy's stubtest checks the type stubs against the module itself.

mod common;

use common::{run, shown};

#[test]
fn the_pytest_suite_passes() {
    let out = run(&[
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "python/tests",
    ]);
    eprintln!("{}", String::from_utf8_lossy(&out.stdout));
    assert!(out.status.success(), "pytest failed: {}", shown(&out));
}

#[test]
fn the_type_stubs_match_the_module() {
    // stubtest imports the module and compares every name, signature and
    // attribute with armctl/_armctl.pyi.
    let out = run(&["-m", "mypy.stubtest", "armctl"]);
    assert!(out.status.success(), "stubtest: {}", shown(&out));
}

#[test]
fn the_examples_type_check() {
    let out = run(&[
        "-m",
        "mypy",
        "--strict",
        "--no-incremental",
        "--cache-dir=/dev/null",
        "examples/python",
        "python/tests",
    ]);
    assert!(out.status.success(), "mypy --strict: {}", shown(&out));
}
