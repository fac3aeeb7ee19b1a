//! What every test of the `prism` command needs: running it in a folder,
//! a scratch folder per test, its output as text.

#![allow(dead_code)] // each test binary uses its own subset

use std::path::Path;
use std::process::{Command, Output};

/// `prism ARGS` ready to run in `dir`.
pub fn prism_cmd(args: &[&str], dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_prism"));
    c.args(args).current_dir(dir);
    c
}

/// Runs `prism ARGS` in `dir` and waits for it.
pub fn prism(args: &[&str], dir: &Path) -> Output {
    prism_cmd(args, dir).output().expect("run prism")
}

/// A fresh folder for one test's files, removed when the value is dropped.
pub fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("prism-test-{name}-"))
        .tempdir()
        .expect("create a temporary folder")
}

/// Its standard output, lossily as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its standard error, lossily as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
