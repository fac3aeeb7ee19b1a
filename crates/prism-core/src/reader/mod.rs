//! Scene readers. [`load`] reads a file of any supported kind, detected from
//! its content (SPEC section 6), resolves its includes, key files and
//! textures, and returns the scene with every warning found on the way.
//!
//! One module per format; each exposes `read(ctx, file, role) -> Part`.

mod builder;
mod detect;
mod expansion;
mod files;
mod keyframes;
pub(crate) mod lexer;
mod nff;
mod obj;
mod ply;
mod ray_a;
mod ray_ab;
mod ray_b;
mod ray_c;
mod ray_d;
#[cfg(test)]
mod test_read;
mod texture_file;
mod toolkit;

pub(crate) use detect::{detect_with_hint, Detected};
pub use files::{DiskFiles, FileSource, MemoryFiles};

use crate::diagnostics::{Diagnostic, Diagnostics, FileId, Severity, SourceMap, Span};
use crate::scene::{
    AnimationId, Camera, Color, FileRole, Format, Light, LoadedFile, Node, Scene, Subscene,
    SubsceneId, Texture, TextureId,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Input files larger than this are refused before they are read, unless
/// [`LoadOptions::max_file_bytes`] says otherwise (SPEC 6 limits).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// How a load treats what it finds; `Default` keeps warnings as warnings
/// and refuses files over [`MAX_FILE_BYTES`].
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Warnings become errors.
    pub strict: bool,
    /// The largest input file read, in bytes (scene, include, texture, MTL
    /// and key files alike; a pipe is read up to this much).
    pub max_file_bytes: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            strict: false,
            max_file_bytes: MAX_FILE_BYTES,
        }
    }
}

/// What a reader hands back for one file. Materials, textures, meshes and
/// animations go straight into the shared [`Scene`] arenas; this holds what
/// only the top-level file may contribute, plus the shapes.
#[derive(Debug, Default)]
pub(crate) struct Part {
    pub shapes: Vec<Node>,
    pub camera: Option<Camera>,
    pub lights: Vec<Light>,
    pub background: Option<Color>,
    pub ambient: Option<Color>,
    pub resolution: Option<(u32, u32)>,
}

/// Whether a file is the one the user named or one it includes. Included
/// files keep their own materials, vertices and textures; their cameras and
/// lights are ignored (SPEC section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    TopLevel,
    Include,
}

/// The result of a load: the scene (or the error that stopped it), the
/// warnings, and the sources needed to print both.
pub struct Loaded {
    /// The scene, or the error that stopped the load (under `strict`, the
    /// first warning, as an error).
    pub result: Result<Scene, Diagnostic>,
    /// The warnings, in file order (under `strict`, the rest of them, as
    /// errors); the stopping error is not among them.
    pub diagnostics: Vec<Diagnostic>,
    /// Every file read, to print the diagnostics with
    /// ([`SourceMap::render`]).
    pub sources: SourceMap,
}

impl Loaded {
    /// Every diagnostic, warnings first in file order and the error last.
    pub fn all_diagnostics(&self) -> Vec<&Diagnostic> {
        let mut v: Vec<&Diagnostic> = self.diagnostics.iter().collect();
        if let Err(e) = &self.result {
            v.push(e);
        }
        v
    }
}

/// Loads a scene file from disk and everything it refers to.
pub fn load(path: &Path, options: &LoadOptions) -> Loaded {
    load_from(path, None, Arc::new(DiskFiles), options)
}

/// Loads a scene from text in memory; includes and textures resolve on
/// disk against `path`'s folder as if the text were that file.
pub fn load_source(path: &Path, bytes: Vec<u8>, options: &LoadOptions) -> Loaded {
    load_from(path, Some(Arc::from(bytes)), Arc::new(DiskFiles), options)
}

/// Reads `bytes` as a `format` file named `name` without detecting its
/// format, every file it names read from `files`: how fuzzers and tests
/// aim at one reader.
pub fn load_as(
    format: Format,
    name: &Path,
    bytes: Arc<[u8]>,
    files: Arc<dyn FileSource>,
    options: &LoadOptions,
) -> Loaded {
    let mut ctx = LoadContext::new(name, files, options.max_file_bytes);
    let result = ctx.load_top_format(name, bytes, Some(format));
    ctx.finish(result, options)
}

/// The format prism reads `bytes` (the file `path`) as, if any.
pub fn detect_format(bytes: &[u8], path: &Path) -> Option<Format> {
    match detect_with_hint(bytes, path, None) {
        Detected::Format(f) => Some(f),
        Detected::Refused(_) | Detected::Unknown => None,
    }
}

/// Decodes a texture image as scene textures are decoded (BMP, PNG, JPEG,
/// PPM, TGA; the format from the content, else from `path`'s extension).
pub fn decode_texture(bytes: &[u8], path: &Path) -> Result<crate::scene::TextureImage, String> {
    texture_file::decode(bytes, path)
}

/// Loads the scene file `path` from `files`, or, when `text` is given, that
/// text as if it were the file `path` (which then need not exist); every
/// file it refers to is read from `files`, resolved against `path`'s
/// folder first (SPEC 6).
pub(crate) fn load_from(
    path: &Path,
    text: Option<Arc<[u8]>>,
    files: Arc<dyn FileSource>,
    options: &LoadOptions,
) -> Loaded {
    let mut ctx = LoadContext::new(path, files, options.max_file_bytes);
    let result = match text {
        Some(bytes) => ctx.load_top_bytes(path, bytes),
        None => ctx.load_top(path),
    };
    ctx.finish(result, options)
}

pub(crate) struct LoadContext {
    /// Where every file is read from.
    files: Arc<dyn FileSource>,
    pub scene: Scene,
    pub sources: SourceMap,
    pub diags: Diagnostics,
    top_dir: PathBuf,
    /// Include chain for cycle detection (canonical paths) and the format of
    /// each file on it.
    stack: Vec<(PathBuf, Format)>,
    textures: HashMap<PathBuf, TextureId>,
    /// [`LoadOptions::max_file_bytes`].
    max_file_bytes: u64,
}

impl LoadContext {
    fn new(path: &Path, files: Arc<dyn FileSource>, max_file_bytes: u64) -> LoadContext {
        LoadContext {
            files,
            max_file_bytes,
            scene: Scene::new(Format::RayA2),
            sources: SourceMap::default(),
            diags: Diagnostics::default(),
            top_dir: parent_dir(path),
            stack: Vec::new(),
            textures: HashMap::new(),
        }
    }

    fn finish(mut self, result: Result<Scene, Diagnostic>, options: &LoadOptions) -> Loaded {
        let mut diagnostics = std::mem::take(&mut self.diags.items);
        let mut result = result;
        if options.strict {
            for d in &mut diagnostics {
                d.severity = Severity::Error;
            }
            if result.is_ok() {
                if let Some(first) = diagnostics.first() {
                    let mut e = first.clone();
                    e.notes.push("--strict turns warnings into errors".into());
                    diagnostics.remove(0);
                    result = Err(e);
                }
            }
        }
        Loaded {
            result,
            diagnostics,
            sources: self.sources,
        }
    }

    fn load_top(&mut self, path: &Path) -> Result<Scene, Diagnostic> {
        let bytes = self.read_file(path)?;
        self.load_top_bytes(path, bytes)
    }

    fn load_top_bytes(&mut self, path: &Path, bytes: Arc<[u8]>) -> Result<Scene, Diagnostic> {
        self.load_top_format(path, bytes, None)
    }

    fn load_top_format(
        &mut self,
        path: &Path,
        bytes: Arc<[u8]>,
        format: Option<Format>,
    ) -> Result<Scene, Diagnostic> {
        let format = match format {
            Some(f) => f,
            None => self.detect_or_refuse(path, &bytes)?,
        };
        self.scene.format = format;
        self.scene.files.push(LoadedFile {
            path: path.to_path_buf(),
            role: FileRole::Scene(format),
            bytes: bytes.len() as u64,
        });
        self.stack.push((self.files.canonical(path), format));
        let file = self.sources.add(path.to_path_buf(), bytes);
        let part = self.read_part(format, file, Role::TopLevel)?;
        self.stack.pop();
        let mut scene = std::mem::replace(&mut self.scene, Scene::new(format));
        scene.camera = part.camera;
        scene.lights = part.lights;
        scene.background = part.background.unwrap_or(Color::ZERO);
        scene.ambient = part.ambient.unwrap_or(Color::ZERO);
        scene.resolution = part.resolution;
        scene.root = Node::group(part.shapes);
        expansion::check(&scene, path)?;
        Ok(scene)
    }

    fn detect_or_refuse(&self, path: &Path, bytes: &[u8]) -> Result<Format, Diagnostic> {
        let hint = self.stack.last().map(|(_, f)| *f);
        match detect_with_hint(bytes, path, hint) {
            Detected::Format(f) => Ok(f),
            Detected::Refused(what) => Err(Diagnostic::file_error(
                path,
                format!("this is {what}, not a scene format prism reads"),
            )
            .with_note("prism reads .ray dialects a1, a2, b, c and d, NFF, OBJ and PLY")),
            Detected::Unknown => Err(Diagnostic::file_error(
                path,
                "cannot tell what kind of scene file this is",
            )
            .with_note(
                "expected a .ray file (a `#` directive), NFF (`v`, `b`, `l`, `f`, `s`, `p`), OBJ or PLY",
            )),
        }
    }

    fn read_part(&mut self, format: Format, file: FileId, role: Role) -> Result<Part, Diagnostic> {
        match format {
            Format::RayA1 | Format::RayA2 => ray_a::read(self, file, role, format),
            Format::RayB => ray_b::read(self, file, role),
            Format::RayC => ray_c::read(self, file, role),
            Format::RayD => ray_d::read(self, file, role),
            Format::Nff => nff::read(self, file, role),
            Format::Obj => obj::read(self, file, role),
            Format::Ply => ply::read(self, file, role),
        }
    }

    /// The text of a loaded file. In a file that is not UTF-8 each byte of
    /// an invalid sequence reads as `?`, so every offset into the text is
    /// the same offset into the file's bytes (where diagnostics count lines
    /// and columns).
    pub fn text(&mut self, file: FileId) -> Arc<str> {
        let bytes = self.sources.file(file).bytes.clone();
        match std::str::from_utf8(&bytes) {
            Ok(s) => Arc::from(s),
            Err(_) => Arc::from(same_offsets_lossy(&bytes).as_str()),
        }
    }

    pub fn bytes(&self, file: FileId) -> Arc<[u8]> {
        self.sources.file(file).bytes.clone()
    }

    pub fn path(&self, file: FileId) -> PathBuf {
        self.sources.file(file).path.clone()
    }

    pub fn warn(&mut self, span: Span, message: impl Into<String>) {
        self.diags.warn(span, message);
    }

    /// Resolves a file name written in `including`: against that file's
    /// folder, then the top-level file's folder, then the working directory
    /// (SPEC section 6). Absolute paths are kept.
    pub fn resolve(&self, name: &str, including: FileId) -> Option<PathBuf> {
        let name = Path::new(name);
        if name.is_absolute() {
            return self.files.is_file(name).then(|| name.to_path_buf());
        }
        let here = parent_dir(&self.sources.file(including).path);
        [here, self.top_dir.clone(), PathBuf::from(".")]
            .into_iter()
            .map(|dir| dir.join(name))
            .find(|p| self.files.is_file(p))
    }

    fn resolve_or_error(
        &self,
        name: &str,
        span: Span,
        including: FileId,
        what: &str,
    ) -> Result<PathBuf, Diagnostic> {
        self.resolve(name, including).ok_or_else(|| {
            Diagnostic::error(span, format!("{what} `{name}` not found"))
                .with_note(self.search_note(including))
        })
    }

    /// "looked in A, B and the working directory", each folder once.
    pub(crate) fn search_note(&self, including: FileId) -> String {
        let mut folders = vec![parent_dir(&self.sources.file(including).path)];
        if !folders.contains(&self.top_dir) {
            folders.push(self.top_dir.clone());
        }
        let mut names: Vec<String> = folders
            .iter()
            .filter(|f| f.as_path() != Path::new("."))
            .map(|f| f.display().to_string())
            .collect();
        names.push("the working directory".into());
        let last = names.pop().unwrap_or_default();
        if names.is_empty() {
            format!("looked in {last}")
        } else {
            format!("looked in {} and {last}", names.join(", "))
        }
    }

    /// Loads an included scene file (`#ray_file`, `#rayfile_include`) as a
    /// subscene; its format is detected on its own.
    pub fn include(
        &mut self,
        name: &str,
        span: Span,
        including: FileId,
    ) -> Result<SubsceneId, Diagnostic> {
        let path = self.resolve_or_error(name, span, including, "included file")?;
        let key = self.files.canonical(&path);
        if let Some(at) = self.stack.iter().position(|(p, _)| *p == key) {
            let chain: Vec<String> = self.stack[at..]
                .iter()
                .map(|(p, _)| p)
                .chain(std::iter::once(&key))
                .map(|p| p.display().to_string())
                .collect();
            return Err(Diagnostic::error(span, "include cycle")
                .with_note(format!("chain: {}", chain.join(" -> "))));
        }
        if self.stack.len() > 64 {
            return Err(Diagnostic::error(span, "includes nested more than 64 deep"));
        }
        let bytes = self.read_file(&path).map_err(|mut e| {
            e.span = Some(span);
            e
        })?;
        let format = self.detect_or_refuse(&path, &bytes).map_err(|mut e| {
            e.span = Some(span);
            e.message = format!("included file {}: {}", path.display(), e.message);
            e
        })?;
        self.scene.files.push(LoadedFile {
            path: path.clone(),
            role: FileRole::Include(format),
            bytes: bytes.len() as u64,
        });
        let file = self.sources.add(path.clone(), bytes);
        self.stack.push((key, format));
        let part = self.read_part(format, file, Role::Include);
        self.stack.pop();
        let part = part.map_err(|e| {
            if e.span.is_some_and(|s| s.file != including) {
                let (line, _) = self.sources.line_col(span);
                let here = self.sources.file(including).path.display();
                e.with_note(format!("in the file included at {here}:{line}"))
            } else {
                e
            }
        })?;
        self.scene.subscenes.push(Subscene {
            path,
            root: Node::group(part.shapes),
        });
        Ok((self.scene.subscenes.len() - 1) as SubsceneId)
    }

    /// Loads a texture image. A missing or unreadable image is a warning
    /// and the texture has no image (materials render untextured).
    pub fn texture(&mut self, name: &str, span: Span, including: FileId) -> TextureId {
        let path = match self.resolve(name, including) {
            Some(p) => p,
            None => {
                self.warn(
                    span,
                    format!("texture `{name}` not found; the material renders untextured"),
                );
                return self.scene.add_texture(Texture {
                    path: PathBuf::from(name),
                    image: None,
                });
            }
        };
        let key = self.files.canonical(&path);
        if let Some(&id) = self.textures.get(&key) {
            return id;
        }
        let decoded = self.read_bytes(&path).and_then(|bytes| {
            texture_file::decode(&bytes, &path).map(|image| (image, bytes.len() as u64))
        });
        let image = match decoded {
            Ok((img, bytes)) => {
                self.scene.files.push(LoadedFile {
                    path: path.clone(),
                    role: FileRole::Texture,
                    bytes,
                });
                Some(Arc::new(img))
            }
            Err(why) => {
                self.warn(
                    span,
                    format!(
                        "texture {} cannot be read ({why}); the material renders untextured",
                        path.display()
                    ),
                );
                None
            }
        };
        let id = self.scene.add_texture(Texture { path, image });
        self.textures.insert(key, id);
        id
    }

    /// Loads a key-frame file (`#key_file`).
    pub fn key_file(
        &mut self,
        name: &str,
        span: Span,
        including: FileId,
    ) -> Result<AnimationId, Diagnostic> {
        let path = self.resolve_or_error(name, span, including, "key-frame file")?;
        let bytes = self.read_file(&path).map_err(|mut e| {
            e.span = Some(span);
            e
        })?;
        self.scene.files.push(LoadedFile {
            path: path.clone(),
            role: FileRole::KeyFrames,
            bytes: bytes.len() as u64,
        });
        let file = self.sources.add(path, bytes);
        let animation = keyframes::read(self, file)?;
        self.scene.animations.push(animation);
        Ok((self.scene.animations.len() - 1) as AnimationId)
    }
}

/// `bytes` as text, each byte of an invalid UTF-8 sequence replaced by
/// `?` (one byte for one byte, where `from_utf8_lossy` puts three).
fn same_offsets_lossy(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len());
    for chunk in bytes.utf8_chunks() {
        out.push_str(chunk.valid());
        out.push_str(&"?".repeat(chunk.invalid().len()));
    }
    out
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

impl LoadContext {
    /// Whether the file source has a file at `path`.
    pub(crate) fn is_file(&self, path: &Path) -> bool {
        self.files.is_file(path)
    }

    /// The file source's one name for `path` (see `FileSource::canonical`).
    pub(crate) fn canonical(&self, path: &Path) -> PathBuf {
        self.files.canonical(path)
    }

    /// The bytes of a resolved file, the size limit checked.
    pub(crate) fn read_raw(&self, path: &Path) -> Result<Arc<[u8]>, String> {
        self.read_bytes(path)
    }

    /// The bytes of a file that was resolved to `path`, the size limit
    /// checked before reading; the error says why.
    fn read_bytes(&self, path: &Path) -> Result<Arc<[u8]>, String> {
        let limit = self.max_file_bytes;
        let too_large = |size: u64| {
            format!(
                "file is {size} bytes or more, over the input size limit of {limit} bytes (raise it with --max-input-size)"
            )
        };
        let size = self.files.size(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::IsADirectory => "is a directory, not a scene file".to_string(),
            _ => format!("cannot read: {e}"),
        })?;
        if size > limit {
            return Err(too_large(size));
        }
        self.files
            .read_at_most(path, limit)
            .map_err(|e| format!("cannot read: {e}"))?
            .ok_or_else(|| too_large(limit.saturating_add(1)))
    }

    /// `read_bytes` of a scene, MTL or key-frame file, as a diagnostic.
    fn read_file(&self, path: &Path) -> Result<Arc<[u8]>, Diagnostic> {
        self.read_bytes(path)
            .map_err(|why| Diagnostic::file_error(path, why))
    }
}
