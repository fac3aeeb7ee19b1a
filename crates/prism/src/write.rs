//! Image files on disk: written completely or not at all (SPEC 5), so a
//! failed or interrupted render never leaves a partial or clobbered file.
//!
//! An output is opened before the render starts ([`Output::open`]), so a
//! bad extension, a missing or read-only folder or a directory in the way
//! is reported before any work. What happens then depends on what the path
//! names, symbolic links followed to the end:
//!
//! * nothing yet, or a regular file: the image goes to a temporary file
//!   beside the target (created at open, so the folder is known writable),
//!   which is renamed over the target once complete;
//! * a character device or a FIFO (`/dev/null`, `/dev/stdout`, a named
//!   pipe): written directly, since renaming over it would replace the
//!   device node with a regular file;
//! * a directory, a block device or a socket: refused.
//!
//! Temporary files are registered with [`crate::signals`], which removes
//! them when SIGINT or SIGTERM ends the process; every other path out
//! (an error, a panic unwinding) removes them in `Drop`.

use crate::signals;
use prism_core::render::output::{self, FileFormat};
use prism_core::render::{Aov, Film};
use std::fs;
use std::io::{self, Write};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

/// Symbolic links followed before giving up (Linux's own limit).
const MAX_LINKS: usize = 40;

/// An output file, opened and checked, not yet written.
pub struct Output {
    /// The path as the user gave it (what messages print).
    path: PathBuf,
    format: FileFormat,
    how: How,
}

enum How {
    /// Write `temp`, then rename it to `target`.
    Replace {
        target: PathBuf,
        temp: PathBuf,
        file: Option<fs::File>,
    },
    /// Open `target` for writing and write the bytes into it.
    Direct { target: PathBuf },
}

impl Output {
    /// Checks `path` as an image output and prepares the write; the error
    /// says what is wrong with it.
    pub fn open(path: &Path) -> Result<Output, String> {
        let shown = path.display();
        let target = follow_links(path)?;
        let kind = match fs::metadata(&target) {
            Ok(meta) => Some(meta.file_type()),
            Err(e) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => return Err(format!("cannot write {shown}: {e}")),
        };
        let special = kind.is_some_and(|k| k.is_char_device() || k.is_fifo());
        let format = match (path.extension(), special) {
            (None, true) => FileFormat::Png,
            (None, false) => {
                return Err(format!(
                    "the output {shown} has no extension; name the format: .png, .ppm, .bmp, .pfm or .exr"
                ))
            }
            (Some(_), _) => {
                FileFormat::from_path(path).map_err(|e| format!("output {shown}: {e}"))?
            }
        };
        let how = match kind {
            _ if special => How::Direct { target },
            Some(k) if k.is_dir() => return Err(format!("the output {shown} is a directory")),
            Some(k) if !k.is_file() => {
                return Err(format!(
                    "the output {shown} is a special file (a socket or a block device); prism writes only regular files, character devices and FIFOs"
                ))
            }
            _ => {
                let folder = parent_dir(&target);
                match fs::metadata(&folder) {
                    Ok(m) if m.is_dir() => {}
                    Ok(_) => return Err(format!("cannot write {shown}: {} is not a folder", folder.display())),
                    Err(e) => {
                        return Err(format!(
                            "cannot write {shown}: the folder {} {}",
                            folder.display(),
                            if e.kind() == io::ErrorKind::NotFound {
                                "does not exist".to_string()
                            } else {
                                format!("cannot be used: {e}")
                            }
                        ))
                    }
                }
                let (temp, file) = signals::create_temp(&target)
                    .map_err(|e| format!("cannot write {shown}: {e}"))?;
                How::Replace {
                    target,
                    temp,
                    file: Some(file),
                }
            }
        };
        Ok(Output {
            path: path.to_path_buf(),
            format,
            how,
        })
    }

    /// The path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the rendered image.
    pub fn write_image(self, film: &Film) -> io::Result<()> {
        let bytes = output::encode(film, self.format)?;
        self.write(&bytes)
    }

    /// Writes an auxiliary image (raw values to `.pfm`/`.exr`, displayable
    /// ones to 8-bit formats).
    pub fn write_aov(self, film: &Film, aov: Aov) -> io::Result<()> {
        let bytes = output::encode_aov(film, aov, self.format)?;
        self.write(&bytes)
    }

    fn write(mut self, bytes: &[u8]) -> io::Result<()> {
        match &mut self.how {
            How::Direct { target } => fs::OpenOptions::new()
                .write(true)
                .open(target)
                .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush())),
            How::Replace { target, temp, file } => {
                let mut f = file.take().expect("an output is written once");
                f.write_all(bytes)?;
                f.sync_all()?;
                drop(f);
                // On failure `Drop` removes the temporary file.
                signals::commit_temp(temp, target)
            }
        }
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let How::Replace { temp, .. } = &self.how {
            signals::remove_temp(temp);
        }
    }
}

/// `path` with symbolic links followed until it names something that is
/// not a link, or nothing (a dangling link's target is where the file is
/// created).
fn follow_links(path: &Path) -> Result<PathBuf, String> {
    let mut at = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&at)
                    .map_err(|e| format!("cannot follow the link {}: {e}", at.display()))?;
                at = parent_dir(&at).join(to);
            }
            _ => return Ok(at),
        }
    }
    Err(format!(
        "the output {} is a loop of symbolic links (more than {MAX_LINKS})",
        path.display()
    ))
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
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

    fn names(dir: &Path) -> Vec<std::ffi::OsString> {
        let mut v: Vec<_> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn bad_outputs_are_refused_before_anything_is_written() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let target = dir.join("out.png");
        fs::create_dir(&target).unwrap();
        assert!(Output::open(&target)
            .err()
            .unwrap()
            .contains("is a directory"));
        let missing = dir.join("no/such/dir/out.png");
        assert!(Output::open(&missing)
            .err()
            .unwrap()
            .contains("does not exist"));
        assert!(Output::open(&dir.join("a.jpg"))
            .err()
            .unwrap()
            .contains("`.jpg`"));
        assert!(Output::open(&dir.join("noext"))
            .err()
            .unwrap()
            .contains("no extension"));
        assert_eq!(names(dir), vec![std::ffi::OsString::from("out.png")]);
    }

    #[test]
    fn an_unwritten_output_leaves_no_file_and_a_written_one_replaces() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let kept = dir.join("kept.pfm");
        fs::write(&kept, b"old").unwrap();
        drop(Output::open(&kept).unwrap());
        assert_eq!(fs::read(&kept).unwrap(), b"old");
        assert_eq!(names(dir), vec![std::ffi::OsString::from("kept.pfm")]);
        Output::open(&kept).unwrap().write_image(&film()).unwrap();
        assert_eq!(
            output::decode_pfm(&fs::read(&kept).unwrap()).unwrap(),
            film()
        );
        assert_eq!(names(dir), vec![std::ffi::OsString::from("kept.pfm")]);
    }

    #[test]
    fn links_are_followed_and_devices_written_in_place() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let real = dir.join("real.pfm");
        fs::write(&real, b"old").unwrap();
        let link = dir.join("link.pfm");
        std::os::unix::fs::symlink("real.pfm", &link).unwrap();
        Output::open(&link).unwrap().write_image(&film()).unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(
            output::decode_pfm(&fs::read(&real).unwrap()).unwrap(),
            film()
        );
        // A dangling link: the file is created where it points.
        let dangling = dir.join("dangling.pfm");
        std::os::unix::fs::symlink("made.pfm", &dangling).unwrap();
        Output::open(&dangling)
            .unwrap()
            .write_image(&film())
            .unwrap();
        assert!(dir.join("made.pfm").is_file());
        // A loop.
        std::os::unix::fs::symlink("loop2.png", dir.join("loop1.png")).unwrap();
        std::os::unix::fs::symlink("loop1.png", dir.join("loop2.png")).unwrap();
        assert!(Output::open(&dir.join("loop1.png"))
            .err()
            .unwrap()
            .contains("loop"));
        // /dev/null stays a device.
        Output::open(Path::new("/dev/null"))
            .unwrap()
            .write_image(&film())
            .unwrap();
        assert!(fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
    }
}
