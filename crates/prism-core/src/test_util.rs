//! Helpers shared by the unit tests.

use std::path::Path;

/// A fresh, empty folder for the files one test writes, removed with
/// everything in it when the value is dropped; it reads as its `Path`.
pub struct TempDir(tempfile::TempDir);

impl std::ops::Deref for TempDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

/// A `TempDir` whose name starts with `prism-test-{tag}-`, so a test's
/// leftovers (if the process is killed) say where they came from.
pub fn temp_dir(tag: &str) -> TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("prism-test-{tag}-"))
        .tempdir()
        .expect("create a temporary folder");
    TempDir(dir)
}
