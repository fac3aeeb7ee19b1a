//! SIGINT and SIGTERM while `prism render` runs: the render is cancelled,
//! every temporary output file is removed, and the process exits with
//! 128 + the signal's number (130, 143), as a shell reports a process the
//! signal killed.
//!
//! The temporary files live in one list behind a lock; creating one,
//! renaming one over its target and removing one all happen under that
//! lock, and the handler takes it before removing them and never gives it
//! back. So a temporary file is either renamed (a complete image) or
//! removed, whatever moment the signal arrives at.

use prism_core::render::CancelToken;
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn temps() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while the lock was held leaves the list as it was; use it.
    TEMPS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Starts the thread that waits for SIGINT or SIGTERM and then cancels
/// `cancel`, removes the temporary files and exits.
pub fn install(cancel: CancelToken) -> io::Result<()> {
    let mut signals = Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("prism-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                cancel.cancel();
                let held = temps();
                for t in held.iter() {
                    let _ = fs::remove_file(t);
                }
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Creates a new temporary file beside `target` (`.name.<pid>.<n>.tmp`,
/// hidden, never an existing file) and registers it.
pub fn create_temp(target: &Path) -> io::Result<(PathBuf, fs::File)> {
    let name = target.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}` does not name a file", target.display()),
        )
    })?;
    let mut held = temps();
    for n in 0.. {
        let mut temp = std::ffi::OsString::from(".");
        temp.push(name);
        temp.push(format!(".{}.{n}.tmp", std::process::id()));
        let temp = target.with_file_name(temp);
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
        {
            Ok(file) => {
                held.push(temp.clone());
                return Ok((temp, file));
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    unreachable!("the temporary names are unbounded")
}

/// Renames the registered `temp` over `target`; on success it is no longer
/// a temporary file.
pub fn commit_temp(temp: &Path, target: &Path) -> io::Result<()> {
    let mut held = temps();
    fs::rename(temp, target)?;
    held.retain(|t| t != temp);
    Ok(())
}

/// Removes `temp` if it is still a registered temporary file.
pub fn remove_temp(temp: &Path) {
    let mut held = temps();
    if let Some(at) = held.iter().position(|t| t == temp) {
        let _ = fs::remove_file(temp);
        held.remove(at);
    }
}
