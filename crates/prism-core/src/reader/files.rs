//! Where the loader reads files from: the disk ([`DiskFiles`]) or a map of
//! names to bytes held in memory ([`MemoryFiles`]: a browser, a notebook or a
//! grading service that owns its files). Every file a scene names goes
//! through one: includes, textures, MTL libraries, key-frame files.
//!
//! The loader joins a name to each folder of the include search order
//! (SPEC 6: the including file's folder, the top-level file's, the working
//! directory) and asks the source which candidate is a file, so the order
//! is the same for both kinds.

use std::collections::HashMap;
use std::io;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// A file system the loader reads scene files from.
pub trait FileSource: Send + Sync {
    /// Whether `path` names a file (not a folder) that [`FileSource::read`]
    /// can read.
    fn is_file(&self, path: &Path) -> bool;

    /// The size of the file at `path` in bytes, without reading it (the
    /// loader refuses files over its limit before reading them).
    fn size(&self, path: &Path) -> io::Result<u64>;

    /// The bytes of the file at `path`.
    fn read(&self, path: &Path) -> io::Result<Arc<[u8]>>;

    /// The bytes of the file at `path`, or `None` if it holds more than
    /// `limit`; a source whose files can grow while read (a pipe) reads no
    /// more than `limit + 1` bytes.
    fn read_at_most(&self, path: &Path, limit: u64) -> io::Result<Option<Arc<[u8]>>> {
        let bytes = self.read(path)?;
        Ok((bytes.len() as u64 <= limit).then_some(bytes))
    }

    /// One name per file, whatever way it was reached (`a/../b.ray` and
    /// `b.ray`): include cycles and shared textures are found by it. A
    /// path this returns resolves to the same file from any folder.
    fn canonical(&self, path: &Path) -> PathBuf;
}

/// The files on disk, relative names against the process's working
/// directory.
#[derive(Clone, Copy, Debug, Default)]
pub struct DiskFiles;

/// Whether `kind` is a named pipe; only Unix has them (the library also
/// builds for WebAssembly, where nothing is read from disk).
fn is_fifo(kind: &std::fs::FileType) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        kind.is_fifo()
    }
    #[cfg(not(unix))]
    {
        let _ = kind;
        false
    }
}

impl FileSource for DiskFiles {
    fn is_file(&self, path: &Path) -> bool {
        path.is_file()
    }

    /// Regular files and pipes (`<(command)`, a FIFO) have a size; a
    /// device (`/dev/zero`, which never ends) or a socket is refused.
    fn size(&self, path: &Path) -> io::Result<u64> {
        let meta = std::fs::metadata(path)?;
        let kind = meta.file_type();
        if kind.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::IsADirectory,
                "is a directory, not a file",
            ));
        }
        if !(kind.is_file() || is_fifo(&kind)) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "is a device or a socket, not a file",
            ));
        }
        Ok(meta.len())
    }

    fn read(&self, path: &Path) -> io::Result<Arc<[u8]>> {
        std::fs::read(path).map(Arc::from)
    }

    fn read_at_most(&self, path: &Path, limit: u64) -> io::Result<Option<Arc<[u8]>>> {
        use std::io::Read;
        let mut bytes = Vec::new();
        std::fs::File::open(path)?
            .take(limit.saturating_add(1))
            .read_to_end(&mut bytes)?;
        Ok((bytes.len() as u64 <= limit).then(|| Arc::from(bytes)))
    }

    fn canonical(&self, path: &Path) -> PathBuf {
        std::fs::canonicalize(path)
            .or_else(|_| std::path::absolute(path))
            .unwrap_or_else(|_| path.to_path_buf())
    }
}

/// Files held in memory under relative names (`scene.ray`,
/// `textures/wood.bmp`); the working directory is the root of the names.
/// Names are compared after removing `.` and resolving `..` lexically, so
/// `parts/../scene.ray` is `scene.ray`.
#[derive(Clone, Debug, Default)]
pub struct MemoryFiles {
    files: HashMap<PathBuf, Arc<[u8]>>,
}

impl MemoryFiles {
    /// No files.
    pub fn new() -> MemoryFiles {
        MemoryFiles::default()
    }

    /// Adds (or replaces) the file `name`.
    pub fn insert(&mut self, name: impl AsRef<Path>, bytes: impl Into<Arc<[u8]>>) {
        self.files.insert(normalize(name.as_ref()), bytes.into());
    }

    /// `self` with the file `name` added.
    pub fn with(mut self, name: impl AsRef<Path>, bytes: impl Into<Arc<[u8]>>) -> MemoryFiles {
        self.insert(name, bytes);
        self
    }

    /// How many files there are.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    fn get(&self, path: &Path) -> io::Result<&Arc<[u8]>> {
        self.files.get(&normalize(path)).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::NotFound,
                "no such file among the files given",
            )
        })
    }
}

impl FileSource for MemoryFiles {
    fn is_file(&self, path: &Path) -> bool {
        self.files.contains_key(&normalize(path))
    }

    fn size(&self, path: &Path) -> io::Result<u64> {
        self.get(path).map(|b| b.len() as u64)
    }

    fn read(&self, path: &Path) -> io::Result<Arc<[u8]>> {
        self.get(path).cloned()
    }

    fn canonical(&self, path: &Path) -> PathBuf {
        normalize(path)
    }
}

/// `path` without `.` components, `..` applied to what precedes it (kept
/// at the start, where there is nothing to remove), and any root or prefix
/// dropped: names in memory are relative to the root of the map.
fn normalize(path: &Path) -> PathBuf {
    let mut out: Vec<&std::ffi::OsStr> = Vec::new();
    for part in path.components() {
        match part {
            Component::Normal(p) => out.push(p),
            Component::ParentDir => {
                if out.last().is_some_and(|p| *p != "..") {
                    out.pop();
                } else {
                    out.push("..".as_ref());
                }
            }
            Component::CurDir | Component::RootDir | Component::Prefix(_) => {}
        }
    }
    out.iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_names_are_compared_after_dots_are_resolved() {
        let files = MemoryFiles::new()
            .with("scene.ray", b"#camera".to_vec())
            .with("./parts/box.ray", b"#box".to_vec());
        assert!(files.is_file(Path::new("parts/../scene.ray")));
        assert!(files.is_file(Path::new("./scene.ray")));
        assert!(files.is_file(Path::new("parts/box.ray")));
        assert!(!files.is_file(Path::new("parts")));
        assert_eq!(&*files.read(Path::new("parts/box.ray")).unwrap(), b"#box");
        assert_eq!(files.size(Path::new("scene.ray")).unwrap(), 7);
        let missing = files.read(Path::new("nope.ray")).unwrap_err();
        assert_eq!(missing.kind(), io::ErrorKind::NotFound);
        assert_eq!(
            files.canonical(Path::new("./a/b/../../parts/box.ray")),
            PathBuf::from("parts/box.ray")
        );
        assert_eq!(
            normalize(Path::new("../x/../../y")),
            PathBuf::from("../../y")
        );
    }

    #[test]
    fn disk_sizes_refuse_folders() {
        let dir = tempfile::tempdir().unwrap();
        let err = DiskFiles.size(dir.path()).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::IsADirectory);
        let file = dir.path().join("a.ray");
        std::fs::write(&file, "#x").unwrap();
        assert!(DiskFiles.is_file(&file));
        assert_eq!(DiskFiles.size(&file).unwrap(), 2);
    }
}
