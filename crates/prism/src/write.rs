//! Image files on disk: written completely or not at all (SPEC 5), so a
//! failed or interrupted render never leaves a partial or clobbered file.

use prism_core::render::output::{self, FileFormat};
use prism_core::render::{Aov, Film};
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes the rendered image to `path`, in the format its extension names.
pub fn write_image(path: &Path, film: &Film) -> io::Result<()> {
    let bytes = output::encode(film, FileFormat::from_path(path)?)?;
    write_atomically(path, &bytes)
}

/// Writes an auxiliary image (raw values to `.pfm`/`.exr`, displayable
/// ones to 8-bit formats).
pub fn write_aov(path: &Path, film: &Film, aov: Aov) -> io::Result<()> {
    let bytes = output::encode_aov(film, aov, FileFormat::from_path(path)?)?;
    write_atomically(path, &bytes)
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over
/// `path`; on any failure the temporary file is removed and `path` is left
/// as it was.
fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let temp = temp_path(path)?;
    let result = fs::File::create(&temp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush()))
        .and_then(|_| fs::rename(&temp, path));
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}

/// `dir/.name.<pid>.tmp` for `dir/name`.
fn temp_path(path: &Path) -> io::Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}` does not name a file", path.display()),
        )
    })?;
    let mut temp = std::ffi::OsString::from(".");
    temp.push(name);
    temp.push(format!(".{}.tmp", std::process::id()));
    Ok(path.with_file_name(temp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use prism_core::scene::Color;

    fn film() -> Film {
        Film {
            width: 2,
            height: 1,
            pixels: vec![Color::new(1.5, -0.25, 0.5), Color::new(0.0, 1.0, 0.0)],
        }
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        // The target is an existing directory: the rename fails after the
        // temporary file was written; neither the temporary nor a partial
        // image may remain.
        let target = dir.join("out.png");
        fs::create_dir(&target).unwrap();
        assert!(write_image(&target, &film()).is_err());
        let names: Vec<_> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.png")]);
        assert!(target.is_dir());
        // A missing folder: nothing is created.
        let missing = dir.join("no/such/dir/out.png");
        assert!(write_image(&missing, &film()).is_err());
        assert!(!dir.join("no").exists());
        // An existing file is replaced only on success.
        let kept = dir.join("kept.pfm");
        fs::write(&kept, b"old").unwrap();
        assert!(write_image(&dir.join("kept.xyz"), &film()).is_err());
        assert_eq!(fs::read(&kept).unwrap(), b"old");
        write_image(&kept, &film()).unwrap();
        assert_eq!(
            output::decode_pfm(&fs::read(&kept).unwrap()).unwrap(),
            film()
        );
    }
}
