//! The one way in. Every front end (the `prism` command, the tests that
//! render, the benchmarks, the Python and browser packages) renders through
//! here, so a scene gives the same pixels from all of them:
//!
//! 1. read the scene from a [`SceneInput`] (a file on disk, or text with
//!    its includes, textures, MTL and key files from any [`FileSource`]);
//! 2. give a bare mesh the automatic light of SPEC 6 and apply the
//!    caller's camera and lights;
//! 3. build the world at the render time, report shapes with no extent;
//! 4. render (the Whitted renderer of [`crate::render`]), on a pool or the
//!    caller's thread, with progress and cancellation ([`Control`]).
//!
//! ```no_run
//! use prism_core::pipeline::{render_scene, RenderSettings, SceneInput};
//! use prism_core::render::{output, Control};
//!
//! let out = render_scene(
//!     &SceneInput::path("scene.ray"),
//!     &RenderSettings::default(),
//!     &Control::default(),
//! )?;
//! let png = output::encode(&out.image, output::FileFormat::Png)?;
//! # Ok::<(), prism_core::Error>(())
//! ```
//!
//! [`Prepared`] keeps steps 1-3 apart from step 4, for callers that render
//! one world several times or query it themselves (the benchmarks).

use crate::clock::Instant;
use crate::diagnostics::{Diagnostic, Severity, SourceMap};
use crate::error::Error;
use crate::geometry::{ObjectOrigin, World};
use crate::reader::{load_from, DiskFiles, FileSource, LoadOptions, Loaded, MemoryFiles};
use crate::render::{
    self, default_scene, mesh_view, Aov, Control, Execution, Film, RayStats, Region, RenderOptions,
    TermChange,
};
use crate::scene::{Camera, Light, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// Where a scene comes from.
#[derive(Clone)]
pub enum SceneInput {
    /// The scene file `path` of `files`, which also holds everything it
    /// names.
    File {
        /// The scene file; its folder is where its names resolve first.
        path: PathBuf,
        /// Where it and its includes, textures, MTL and key files are read.
        files: Arc<dyn FileSource>,
    },
    /// Scene text that is not (or need not be) a file itself, named
    /// `name` in diagnostics and resolving its names as the file `name`
    /// would.
    Text {
        /// The name the text goes by.
        name: PathBuf,
        /// The scene, in any format prism reads.
        text: Arc<[u8]>,
        /// Where the files it names are read.
        files: Arc<dyn FileSource>,
    },
    /// The built-in Cornell-style scene (`prism render` without a file).
    Builtin,
}

impl SceneInput {
    /// A scene file on disk.
    pub fn path(path: impl Into<PathBuf>) -> SceneInput {
        SceneInput::File {
            path: path.into(),
            files: Arc::new(DiskFiles),
        }
    }

    /// Scene text named `name`, the files it names held in memory.
    pub fn text(name: impl Into<PathBuf>, text: impl Into<Arc<[u8]>>, files: MemoryFiles) -> Self {
        SceneInput::Text {
            name: name.into(),
            text: text.into(),
            files: Arc::new(files),
        }
    }

    /// The name diagnostics give the scene: its path, or `<built-in>`.
    pub fn name(&self) -> &Path {
        match self {
            SceneInput::File { path, .. } => path,
            SceneInput::Text { name, .. } => name,
            SceneInput::Builtin => Path::new("<built-in>"),
        }
    }

    /// Reads the scene and everything it refers to, with every diagnostic
    /// found (what `prism check` and `prism info` report).
    pub fn load(&self, options: &LoadOptions) -> Loaded {
        match self {
            SceneInput::File { path, files } => load_from(path, None, files.clone(), options),
            SceneInput::Text { name, text, files } => {
                load_from(name, Some(text.clone()), files.clone(), options)
            }
            SceneInput::Builtin => Loaded {
                result: Ok(default_scene::default_scene()),
                diagnostics: Vec::new(),
                sources: SourceMap::default(),
            },
        }
    }
}

/// Which camera renders the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CameraChoice {
    /// The scene's own, or the automatic one of SPEC 6 when it has none.
    #[default]
    Scene,
    /// The automatic camera of SPEC 6 framing the world, whatever the
    /// scene says.
    Automatic,
    /// This one (`--camera`).
    Given(Camera),
}

/// What a render is asked to do: the options of `prism render`.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width; `None`: the scene's `resolution`, else 640.
    pub width: Option<u32>,
    /// Image height; `None`: the scene's `resolution`, else 480.
    pub height: Option<u32>,
    /// Samples per pixel (SPEC 1); 1 is the pixel centre.
    pub samples: u32,
    /// Depth of the ray from the eye (SPEC 4).
    pub depth: u32,
    /// Weight below which a branch is not traced (SPEC 4).
    pub cutoff: f32,
    /// `false`: every shadow factor is 1 (`--no-shadows`).
    pub shadows: bool,
    /// Shadow rays per sphere light and shaded point.
    pub light_samples: u32,
    /// The time key-framed groups are taken at.
    pub time: f64,
    /// The camera.
    pub camera: CameraChoice,
    /// Lights replacing the scene's (`--light`), or `None` for the scene's.
    pub lights: Option<Vec<Light>>,
    /// Also produce this auxiliary image.
    pub aov: Option<Aov>,
    /// Warnings become errors.
    pub strict: bool,
    /// The largest input file read ([`LoadOptions::max_file_bytes`]).
    pub max_input_bytes: u64,
    /// Which threads render.
    pub execution: Execution,
    /// Largest number of bytes the images may take.
    pub memory_limit: u64,
    /// Render only this rectangle of the image (a tile of a frame split
    /// over machines); its pixels are those of the whole image's render.
    pub region: Option<Region>,
    /// One term of the formula scaled at every hit, for comparing a
    /// student's image with the render a mistake makes; `None`: the formula.
    pub term_change: Option<TermChange>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        let o = RenderOptions::default();
        RenderSettings {
            width: None,
            height: None,
            samples: o.samples,
            depth: o.depth,
            cutoff: o.cutoff,
            shadows: o.shadows,
            light_samples: o.light_samples,
            time: 0.0,
            camera: CameraChoice::Scene,
            lights: None,
            aov: o.aov,
            strict: false,
            max_input_bytes: crate::reader::MAX_FILE_BYTES,
            execution: o.execution,
            memory_limit: o.memory_limit,
            region: None,
            term_change: None,
        }
    }
}

/// How long each step took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Reading and parsing every file.
    pub load: Duration,
    /// Building the world and its BVHs.
    pub build: Duration,
    /// Tracing the image.
    pub render: Duration,
}

/// A finished render: the images as buffers, what it cost, and what the
/// load had to say.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Linear, unclamped RGB, row 0 at the top.
    pub image: Film,
    /// The image as 8-bit RGB, row 0 at the top, as SPEC 5 stores it
    /// (`image.to_rgb8()`, made during the render).
    pub rgb8: Vec<u8>,
    /// The auxiliary image asked for, raw values (see [`crate::render::aov`]).
    pub aov: Option<(Aov, Film)>,
    /// Rays traced, by kind.
    pub stats: RayStats,
    /// Time per step.
    pub timings: Timings,
    /// The load's warnings (and the world's), in file order.
    pub diagnostics: Vec<Diagnostic>,
    /// The files read, to print the diagnostics with.
    pub sources: SourceMap,
}

/// A scene loaded and built, ready to render.
pub struct Prepared {
    scene: Scene,
    world: World,
    options: RenderOptions,
    diagnostics: Vec<Diagnostic>,
    sources: SourceMap,
    load: Duration,
    build: Duration,
}

impl Prepared {
    /// Steps 1-3 of the module documentation. Input problems come back as
    /// [`Error::Scene`] with every diagnostic; the options are checked
    /// here too, before anything large is built.
    pub fn new(input: &SceneInput, settings: &RenderSettings) -> Result<Prepared, Error> {
        let started = Instant::now();
        let loaded = input.load(&LoadOptions {
            strict: settings.strict,
            max_file_bytes: settings.max_input_bytes,
        });
        let (mut diagnostics, sources) = (loaded.diagnostics, loaded.sources);
        let scene = match loaded.result {
            Ok(scene) => scene,
            Err(e) => {
                diagnostics.push(e);
                return Err(Error::Scene {
                    diagnostics,
                    sources,
                });
            }
        };
        Prepared::build(scene, settings, diagnostics, sources, started.elapsed())
    }

    /// Steps 2 and 3 for a scene made in code rather than read from files.
    pub fn from_scene(scene: Scene, settings: &RenderSettings) -> Result<Prepared, Error> {
        Prepared::build(
            scene,
            settings,
            Vec::new(),
            SourceMap::default(),
            Duration::ZERO,
        )
    }

    fn build(
        mut scene: Scene,
        settings: &RenderSettings,
        mut diagnostics: Vec<Diagnostic>,
        sources: SourceMap,
        load: Duration,
    ) -> Result<Prepared, Error> {
        apply_view(&mut scene, settings);
        let options = render_options(&scene, settings);
        options.validate().map_err(Error::from_render)?;
        if !settings.time.is_finite() {
            return Err(Error::Render {
                message: format!("the time {} is not a finite number", settings.time),
                notes: vec!["--time takes seconds, e.g. --time 1.5".into()],
            });
        }
        let started = Instant::now();
        let world = World::build(&scene, settings.time).map_err(Error::from_render)?;
        if let Some(d) = extentless_shapes(&world, settings.strict) {
            diagnostics.push(d);
            if settings.strict {
                return Err(Error::Scene {
                    diagnostics,
                    sources,
                });
            }
        }
        scene.release_geometry();
        Ok(Prepared {
            scene,
            world,
            options,
            diagnostics,
            sources,
            load,
            build: started.elapsed(),
        })
    }

    /// The checks [`Prepared::render`] makes before it traces a ray (the
    /// options, the camera: a zero view direction or up vector, a half
    /// angle out of range), without rendering: what `prism check` adds to
    /// the load. A scene whose own camera fails them can still be rendered
    /// with [`CameraChoice::Automatic`].
    pub fn validate(&self) -> Result<(), Error> {
        render::validate(&self.scene, &self.world, &self.options)
    }

    /// Step 4: the image.
    pub fn render(&self, control: &Control) -> Result<Rendered, Error> {
        self.render_with(&self.options, control)
    }

    /// Step 4 for the rectangle `region` of the image alone (a tile that
    /// one of several workers renders): its pixels are those of the whole
    /// image's render there.
    pub fn render_region(&self, region: Region, control: &Control) -> Result<Rendered, Error> {
        let options = RenderOptions {
            region: Some(region),
            ..self.options.clone()
        };
        self.render_with(&options, control)
    }

    fn render_with(&self, options: &RenderOptions, control: &Control) -> Result<Rendered, Error> {
        let started = Instant::now();
        let out = render::render(&self.scene, &self.world, options, control)?;
        Ok(Rendered {
            image: out.image,
            rgb8: out.rgb8,
            aov: self.options.aov.zip(out.aov),
            stats: out.stats,
            timings: Timings {
                load: self.load,
                build: self.build,
                render: started.elapsed(),
            },
            diagnostics: self.diagnostics.clone(),
            sources: self.sources.clone(),
        })
    }

    /// Pixel `(x, y)` (row 0 at the top) taken apart: each sample's ray
    /// tree with every term, and the value the render stores there.
    pub fn explain(&self, x: u32, y: u32) -> Result<render::PixelExplanation, Error> {
        render::explain::explain_pixel(&self.scene, &self.world, &self.options, x, y)
    }

    /// Where object `object` (a hit's [`SurfaceHit::object`](crate::geometry::SurfaceHit::object))
    /// came from, for people.
    pub fn object_source(&self, object: u32) -> ObjectSource {
        let mut out = ObjectSource {
            object,
            ..ObjectSource::default()
        };
        match self.world.object_origin(object) {
            ObjectOrigin::Directive(span) if (span.file as usize) < self.sources.len() => {
                let file = self.sources.file(span.file);
                let (line, column) = self.sources.line_col(span);
                let start = (span.start as usize).min(file.bytes.len());
                let word = file.bytes[start..]
                    .split(|b| b.is_ascii_whitespace())
                    .next()
                    .unwrap_or_default();
                out.path = Some(file.path.clone());
                out.line = Some(line);
                out.column = Some(column);
                out.directive = Some(String::from_utf8_lossy(word).into_owned());
            }
            ObjectOrigin::MeshFace(n) => out.face = Some(n),
            _ => {}
        }
        out
    }

    /// The scene as rendered (lights and camera applied; its meshes'
    /// geometry released into the world).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The world the render queries.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The options the renderer is given (the image size settled).
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The load's and the world's warnings.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// The files read, to print the diagnostics with.
    pub fn sources(&self) -> &SourceMap {
        &self.sources
    }
}

/// Where an object of the scene came from ([`Prepared::object_source`]);
/// its `Display` reads `` `#shape_sphere` at scene.ray:14 ``, `face 12 of
/// the mesh` or `object 3`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ObjectSource {
    /// The object's number (file order).
    pub object: u32,
    /// The file of its directive.
    pub path: Option<PathBuf>,
    /// The directive's line, from 1.
    pub line: Option<usize>,
    /// The directive's column, from 1.
    pub column: Option<usize>,
    /// The directive's first word (`#shape_sphere`, `s`, `p`).
    pub directive: Option<String>,
    /// For a face of a mesh file, its number from 0.
    pub face: Option<u32>,
}

impl std::fmt::Display for ObjectSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.path, self.line, &self.directive, self.face) {
            (Some(path), Some(line), directive, _) => {
                if let Some(d) = directive {
                    write!(f, "`{d}` at ")?;
                }
                write!(f, "{}:{line}", path.display())
            }
            (_, _, _, Some(face)) => write!(f, "face {face} of the mesh"),
            _ => write!(f, "object {}", self.object),
        }
    }
}

/// Loads, builds and renders `input`: [`Prepared::new`] then
/// [`Prepared::render`].
pub fn render_scene(
    input: &SceneInput,
    settings: &RenderSettings,
    control: &Control,
) -> Result<Rendered, Error> {
    Prepared::new(input, settings)?.render(control)
}

/// SPEC 6: a mesh file rendered on its own gets the automatic light (and,
/// having no camera, the automatic camera from the renderer); then the
/// caller's camera and lights replace the scene's.
fn apply_view(scene: &mut Scene, settings: &RenderSettings) {
    if let Some(light) = automatic_light(scene) {
        scene.lights.push(light);
    }
    match settings.camera {
        CameraChoice::Scene => {}
        CameraChoice::Automatic => scene.camera = None,
        CameraChoice::Given(c) => scene.camera = Some(c),
    }
    if let Some(lights) = &settings.lights {
        scene.lights = lights.clone();
    }
}

/// The light SPEC 6 gives `scene` when it is rendered without `--light`: a
/// mesh file with no light of its own gets the automatic light.
pub fn automatic_light(scene: &Scene) -> Option<Light> {
    (scene.format.is_mesh() && scene.lights.is_empty()).then(mesh_view::auto_light)
}

/// The renderer's options: the settings with the image size settled.
fn render_options(scene: &Scene, s: &RenderSettings) -> RenderOptions {
    let (own_w, own_h) = scene.resolution.unwrap_or((640, 480));
    RenderOptions {
        width: s.width.unwrap_or(own_w),
        height: s.height.unwrap_or(own_h),
        samples: s.samples,
        depth: s.depth,
        cutoff: s.cutoff,
        shadows: s.shadows,
        light_samples: s.light_samples,
        execution: s.execution,
        aov: s.aov,
        memory_limit: s.memory_limit,
        region: s.region,
        term_change: s.term_change,
    }
}

/// The report of the shapes the world left out for having no extent (zero
/// radius or size, or a singular transform): a warning, or under `strict`
/// an error; `None` when there are none.
pub fn extentless_shapes(world: &World, strict: bool) -> Option<Diagnostic> {
    let n = world.degenerate_shape_count();
    (n > 0).then(|| Diagnostic {
        severity: if strict {
            Severity::Error
        } else {
            Severity::Warning
        },
        message: format!(
            "{n} shape{} with no extent (zero radius or size, or a singular transform) not rendered",
            if n == 1 { "" } else { "s" }
        ),
        span: None,
        path: None,
        notes: if strict {
            vec!["--strict turns warnings into errors".into()]
        } else {
            Vec::new()
        },
    })
}
