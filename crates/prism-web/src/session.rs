//! One worker's scene: loaded and built once from the page's text and
//! files, then rendered a region at a time.

use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::reader::MemoryFiles;
use prism_core::render::{aov, Aov, CancelToken, Control, Execution, Film, RayStats, Region};
use prism_core::{Diagnostic, Error, SourceMap};

/// The options the page offers (a subset of `prism render`'s).
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// `None`: the scene's own `resolution`, else 640 × 480.
    pub width: Option<u32>,
    /// `None`: the scene's own `resolution`, else 640 × 480.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub samples: u32,
    /// Recursion depth.
    pub depth: u32,
    /// `false`: `--no-shadows`.
    pub shadows: bool,
    /// The auxiliary image to show instead of the colour (`--aov`).
    pub aov: Option<Aov>,
}

impl Default for Options {
    fn default() -> Self {
        let s = RenderSettings::default();
        Options {
            width: None,
            height: None,
            samples: s.samples,
            depth: s.depth,
            shadows: s.shadows,
            aov: None,
        }
    }
}

impl Options {
    fn settings(&self) -> RenderSettings {
        RenderSettings {
            width: self.width,
            height: self.height,
            samples: self.samples,
            depth: self.depth,
            shadows: self.shadows,
            aov: self.aov,
            execution: Execution::CallerThread,
            ..RenderSettings::default()
        }
    }
}

/// One diagnostic as the page shows it: the CLI's text, and where it points
/// for the editor's marks.
#[derive(Clone, Debug, PartialEq)]
pub struct Note {
    /// `"error"` or `"warning"`.
    pub severity: &'static str,
    /// The message alone.
    pub message: String,
    /// The file it is about, as the page named it.
    pub path: Option<String>,
    /// 1-based line and column, when it points into a file.
    pub line: Option<usize>,
    /// 1-based column (in characters, as the CLI counts).
    pub column: Option<usize>,
    /// The compiler-style text `prism render` prints for it.
    pub text: String,
}

fn note(d: &Diagnostic, sources: &SourceMap) -> Note {
    let at = sources.locate(d);
    Note {
        severity: d.severity.label(),
        message: d.message.clone(),
        path: at.path.map(|p| p.display().to_string()),
        line: at.line,
        column: at.column,
        text: sources.render(d),
    }
}

/// Why a scene cannot be rendered: every diagnostic (for a bad scene) or
/// the one message of a bad option, as the CLI words it.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// What the CLI prints on standard error.
    pub text: String,
    /// The scene's diagnostics, empty for an option's error.
    pub notes: Vec<Note>,
}

impl From<Error> for Failure {
    fn from(e: Error) -> Failure {
        match &e {
            Error::Scene {
                diagnostics,
                sources,
            } => Failure {
                text: diagnostics.iter().map(|d| sources.render(d)).collect(),
                notes: diagnostics.iter().map(|d| note(d, sources)).collect(),
            },
            _ => Failure {
                text: format!("prism: {e}\n"),
                notes: Vec::new(),
            },
        }
    }
}

/// A region's pixels: RGBA8 (alpha 255, for a canvas `ImageData`), row 0
/// at the top, and the raw AOV values (RGB floats) when one was asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Pixels {
    /// `4 × width × height` bytes.
    pub rgba: Vec<u8>,
    /// `3 × width × height` raw AOV values, or empty.
    pub aov: Vec<f32>,
    /// Rays traced for the region.
    pub stats: RayStats,
}

/// A scene loaded and built, ready to render regions of.
pub struct Session {
    prepared: Prepared,
}

impl Session {
    /// Loads the scene `text` named `name` (`None`: the built-in scene),
    /// reading the names it refers to from `files`.
    pub fn open(
        name: Option<&str>,
        text: &[u8],
        files: MemoryFiles,
        options: &Options,
    ) -> Result<Session, Failure> {
        let input = match name {
            Some(name) => SceneInput::text(name, text.to_vec(), files),
            None => SceneInput::Builtin,
        };
        let prepared = Prepared::new(&input, &options.settings())?;
        Ok(Session { prepared })
    }

    /// The image size the render settled on.
    pub fn size(&self) -> (u32, u32) {
        let o = self.prepared.options();
        (o.width, o.height)
    }

    /// The load's warnings.
    pub fn warnings(&self) -> Vec<Note> {
        let sources = self.prepared.sources();
        self.prepared
            .diagnostics()
            .iter()
            .map(|d| note(d, sources))
            .collect()
    }

    /// Renders `region` of the image on this thread. `progress(done,
    /// total)` is called after each of the renderer's tiles; when it
    /// returns `false` the render stops before the next tile
    /// ([`Error::Cancelled`]).
    pub fn render(
        &self,
        region: Region,
        progress: &(dyn Fn(u64, u64) -> bool + Sync),
    ) -> Result<Pixels, Failure> {
        let stop = CancelToken::new();
        let report = |done, total| {
            if !progress(done, total) {
                stop.cancel();
            }
        };
        let control = Control {
            progress: &report,
            cancel: Some(&stop),
        };
        let out = self.prepared.render_region(region, &control)?;
        let rgba = out
            .rgb8
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let aov = out
            .aov
            .map(|(_, film)| film.pixels.iter().flat_map(|c| c.to_array()).collect())
            .unwrap_or_default();
        Ok(Pixels {
            rgba,
            aov,
            stats: out.stats,
        })
    }
}

/// The whole frame's raw AOV values as the 8-bit picture `prism render`
/// writes for it (depth is scaled by the frame's nearest and farthest hit,
/// so this waits for every tile). RGBA8, alpha 255.
pub fn aov_picture(kind: Aov, width: u32, height: u32, raw: &[f32]) -> Option<Vec<u8>> {
    if raw.len() != 3 * width as usize * height as usize {
        return None;
    }
    let mut film = Film::new(width, height);
    for (c, v) in film.pixels.iter_mut().zip(raw.chunks_exact(3)) {
        *c = prism_core::scene::Color::new(v[0], v[1], v[2]);
    }
    let rgb = aov::to_displayable(&film, kind).to_rgb8();
    Some(
        rgb.chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
    )
}
