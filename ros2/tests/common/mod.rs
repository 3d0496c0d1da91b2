//! Helpers for the wire tests: the repository's top, and the tests' own
//! Python environment (shared with the library's tests).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

#[path = "../../../tests/common/python.rs"]
pub mod python;

/// The repository's top: the folder above this package's.
pub fn repo() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .find(|p| p.join("tests/peers/requirements.txt").exists())
        .unwrap_or(here)
        .to_path_buf()
}
