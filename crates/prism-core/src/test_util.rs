//! Helpers shared by the unit tests.

use std::path::PathBuf;

/// A fresh, empty folder for the files one test writes; `tag` keeps
/// tests apart, the process id keeps concurrent runs apart.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("prism-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
