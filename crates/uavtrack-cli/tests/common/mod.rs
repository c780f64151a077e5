//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};

/// A fresh, empty scratch directory `name` under Cargo's directory for the
/// tests' temporary files (`target/tmp`), so that no run leaves files in
/// the system's temporary directory. Names are unique per test; a
/// directory is emptied when its test starts again.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
