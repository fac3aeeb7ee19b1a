//! Helpers shared by the unit tests.

use std::path::{Path, PathBuf};

mod layering;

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

/// The shared folder beside the clone (`../shared`: scenes, models), found
/// as the integration tests find it (`tests/common/mod.rs`): the
/// `PRISM_SHARED` variable, else the first `shared/` with a `scenes/` folder
/// among the ancestors of this crate. Panics, saying where it looked, when
/// there is none: a test that reads the corpus fails without it instead of
/// passing unseen.
pub fn shared() -> PathBuf {
    if let Some(p) = std::env::var_os("PRISM_SHARED") {
        let p = PathBuf::from(p);
        assert!(
            p.join("scenes").is_dir(),
            "PRISM_SHARED={} has no scenes/ folder: point it at the shared folder (scenes, models)",
            p.display()
        );
        return p;
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("scenes").is_dir())
        .unwrap_or_else(|| {
            panic!(
                "no shared folder (a `shared/` with `scenes/`) above {}: set PRISM_SHARED to it",
                manifest.display()
            )
        })
}

/// The file or folder `relative` to [`shared`], which must exist (panics
/// naming it otherwise).
pub fn shared_path(relative: &str) -> PathBuf {
    let path = shared().join(relative);
    assert!(
        path.exists(),
        "{} is missing from the shared folder",
        path.display()
    );
    path
}
