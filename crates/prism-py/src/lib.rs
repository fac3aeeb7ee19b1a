//! `prism._prism`, the native half of the Python package `prism`: loads and
//! renders through `prism_core::pipeline` (the one entry point every front
//! end uses, so the pixels are those of `prism render`), hands the images
//! to numpy without copying the film, releases the GIL while it works, and
//! turns Ctrl-C into a cancelled render. `python/prism/__init__.py` is the
//! public face; it decides whether a string is a path or scene text.

// PyO3 0.22's `#[pymethods]` expansion converts each `PyResult` into itself.
#![allow(clippy::useless_conversion)]

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use prism_core::geometry::World;
use prism_core::pipeline::{CameraChoice, Prepared, RenderSettings, SceneInput};
use prism_core::reader::{DiskFiles, FileSource, LoadOptions, MemoryFiles};
use prism_core::render::output::{self, FileFormat};
use prism_core::render::{Aov, CancelToken, Control, Execution, Film, RayStats, Region};
use prism_core::scene::{
    Attenuation, Camera, Color, FileRole, Light, LightKind, Scene as CoreScene, Summary,
};
use prism_core::{Diagnostic as CoreDiagnostic, Error, SourceMap};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

create_exception!(
    _prism,
    SceneError,
    PyException,
    "A scene that cannot be loaded or rendered: `str()` is the same \
     `file:line:col` text as `prism render`, `.diagnostics` holds every one."
);

/// How often the waiting thread wakes to report progress and look for
/// Ctrl-C while a render runs.
const POLL: Duration = Duration::from_millis(50);

/// Where a scene comes from, as `__init__.py` passes it: a path, or text
/// named `name`; `files` (name -> bytes) replaces the disk for everything
/// the scene names.
fn scene_input(
    path: Option<PathBuf>,
    text: Option<Vec<u8>>,
    name: String,
    files: Option<HashMap<String, Vec<u8>>>,
) -> SceneInput {
    let files: Arc<dyn FileSource> = match files {
        Some(map) => {
            let mut memory = MemoryFiles::new();
            for (n, bytes) in map {
                memory.insert(n, bytes);
            }
            Arc::new(memory)
        }
        None => Arc::new(DiskFiles),
    };
    match (path, text) {
        (Some(path), _) => SceneInput::File { path, files },
        (None, Some(text)) => SceneInput::Text {
            name: name.into(),
            text: text.into(),
            files,
        },
        (None, None) => SceneInput::Builtin,
    }
}

/// One problem found in a scene file.
#[pyclass(module = "prism._prism", frozen, get_all)]
struct Diagnostic {
    /// `"error"` or `"warning"`.
    severity: &'static str,
    message: String,
    /// The file it is about, if any.
    path: Option<String>,
    /// 1-based line and column, when it points into a file.
    line: Option<usize>,
    column: Option<usize>,
    /// The text of that line.
    source_line: Option<String>,
    notes: Vec<String>,
    /// The compiler-style text `prism render` prints for it.
    text: String,
}

#[pymethods]
impl Diagnostic {
    fn __str__(&self) -> String {
        self.text.clone()
    }

    fn __repr__(&self) -> String {
        let at = match (&self.path, self.line, self.column) {
            (Some(p), Some(l), Some(c)) => format!("{p}:{l}:{c}"),
            (Some(p), _, _) => p.clone(),
            _ => "prism".into(),
        };
        format!("<Diagnostic {} at {at}: {}>", self.severity, self.message)
    }
}

fn diagnostic(d: &CoreDiagnostic, sources: &SourceMap) -> Diagnostic {
    let at = sources.locate(d);
    Diagnostic {
        severity: d.severity.label(),
        message: d.message.clone(),
        path: at.path.map(|p| p.display().to_string()),
        line: at.line,
        column: at.column,
        source_line: at.source_line,
        notes: d.notes.clone(),
        text: sources.render(d),
    }
}

fn diagnostics(py: Python<'_>, all: &[CoreDiagnostic], sources: &SourceMap) -> PyResult<PyObject> {
    let list = PyList::empty_bound(py);
    for d in all {
        list.append(Py::new(py, diagnostic(d, sources))?)?;
    }
    Ok(list.into_any().unbind())
}

/// `prism_core::Error` as the Python exception a user expects.
fn py_error(py: Python<'_>, e: Error) -> PyErr {
    match &e {
        Error::Scene {
            diagnostics: all,
            sources,
        } => {
            let err = SceneError::new_err(e.to_string().trim_end().to_owned());
            if let Ok(list) = diagnostics(py, all, sources) {
                let _ = err.value_bound(py).setattr("diagnostics", list);
            }
            err
        }
        // Options out of range, an unusable camera: the arguments' fault.
        Error::Render { message, notes } => {
            let mut text = message.clone();
            for n in notes {
                text.push_str(&format!("\n  = note: {n}"));
            }
            PyValueError::new_err(text)
        }
        Error::Cancelled => PyException::new_err("the render was cancelled"),
        Error::Io(io) => PyOSError::new_err(io.to_string()),
    }
}

/// A rendered image: `rgb8` (H×W×3 uint8, row 0 at the top, as stored in
/// 8-bit files), `rgb` (H×W×3 float32, linear and unclamped), the AOV as an
/// array, ray counts and timings.
#[pyclass(module = "prism._prism", frozen)]
struct Image {
    rgb8: PyObject,
    rgb: PyObject,
    aov: PyObject,
    aov_kind: Option<Aov>,
    stats: PyObject,
    diagnostics: PyObject,
    width: u32,
    height: u32,
}

#[pymethods]
impl Image {
    #[getter]
    fn rgb8(&self, py: Python<'_>) -> PyObject {
        self.rgb8.clone_ref(py)
    }

    #[getter]
    fn rgb(&self, py: Python<'_>) -> PyObject {
        self.rgb.clone_ref(py)
    }

    /// `{"depth" | "normal" | "id": H×W×3 float32}`: raw values (depth `inf`
    /// and id `-1` on a miss).
    #[getter]
    fn aov(&self, py: Python<'_>) -> PyObject {
        self.aov.clone_ref(py)
    }

    #[getter]
    fn stats(&self, py: Python<'_>) -> PyObject {
        self.stats.clone_ref(py)
    }

    #[getter]
    fn diagnostics(&self, py: Python<'_>) -> PyObject {
        self.diagnostics.clone_ref(py)
    }

    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// The file bytes of the image in `format` (`png`, `ppm`, `bmp`, `pfm`,
    /// `exr`); `aov` names the auxiliary image instead.
    #[pyo3(signature = (format, aov=None))]
    fn encode(&self, py: Python<'_>, format: &str, aov: Option<&str>) -> PyResult<Py<PyBytes>> {
        let format = FileFormat::from_path(Path::new(&format!("x.{format}")))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let bytes = match aov {
            None => output::encode(&self.film(py, &self.rgb)?, format)?,
            Some(name) => {
                let kind = Aov::parse(name).map_err(PyValueError::new_err)?;
                if self.aov_kind != Some(kind) {
                    return Err(PyValueError::new_err(format!(
                        "this image has no `{name}` AOV; render with aov=\"{name}\""
                    )));
                }
                let array = self.aov.bind(py).get_item(name)?.unbind();
                output::encode_aov(&self.film(py, &array)?, kind, format)?
            }
        };
        Ok(PyBytes::new_bound(py, &bytes).unbind())
    }

    /// The image as PNG, so a notebook cell shows it.
    fn _repr_png_(&self, py: Python<'_>) -> PyResult<Py<PyBytes>> {
        self.encode(py, "png", None)
    }

    fn __repr__(&self) -> String {
        format!("<prism.Image {}×{}>", self.width, self.height)
    }
}

impl Image {
    /// The Python object of a render's films: the 8-bit image `rgb8` (made
    /// from `image` as SPEC 5 says), `image` itself and the AOV, all handed
    /// to numpy without a copy.
    fn new(
        py: Python<'_>,
        image: Film,
        rgb8: Vec<u8>,
        aov: Option<(Aov, Film)>,
        stats: PyObject,
        diagnostics: PyObject,
    ) -> PyResult<Image> {
        let aov_dict = PyDict::new_bound(py);
        let aov_kind = aov.as_ref().map(|(k, _)| *k);
        if let Some((kind, film)) = aov {
            aov_dict.set_item(kind.name(), float_array(py, film)?)?;
        }
        let (w, h) = (image.width, image.height);
        Ok(Image {
            rgb8: PyArray1::from_vec_bound(py, rgb8)
                .reshape([h as usize, w as usize, 3])?
                .into_any()
                .unbind(),
            rgb: float_array(py, image)?,
            aov: aov_dict.into_any().unbind(),
            aov_kind,
            stats,
            diagnostics,
            width: w,
            height: h,
        })
    }

    /// A film of the array `array` of this image's (`rgb` or an AOV).
    fn film(&self, py: Python<'_>, array: &PyObject) -> PyResult<Film> {
        film_of(array.bind(py).downcast::<numpy::PyArray3<f32>>()?)
    }
}

/// A film holding the values of an H×W×3 float32 array.
fn film_of(array: &Bound<'_, numpy::PyArray3<f32>>) -> PyResult<Film> {
    let shape = array.shape();
    if shape[2] != 3 {
        return Err(PyValueError::new_err("the array must be H×W×3"));
    }
    let readonly = array.readonly();
    let pixels = match readonly.as_slice() {
        // C-contiguous (what numpy makes and the tiles are assembled into):
        // one pass from numpy's memory into the film, without the GIL.
        Ok(flat) => array.py().allow_threads(|| colors_of(flat)),
        Err(_) => colors_of(&array.to_vec()?),
    };
    Ok(Film {
        width: shape[1] as u32,
        height: shape[0] as u32,
        pixels,
    })
}

/// Flat RGB floats as colours.
fn colors_of(flat: &[f32]) -> Vec<Color> {
    flat.chunks_exact(3)
        .map(|c| Color::new(c[0], c[1], c[2]))
        .collect()
}

/// The film's pixels as one flat f32 vector, without copying them.
fn into_floats(pixels: Vec<Color>) -> Vec<f32> {
    const _: () = assert!(
        std::mem::size_of::<Color>() == 12 && std::mem::align_of::<Color>() == 4,
        "Color is three f32 side by side"
    );
    let mut pixels = std::mem::ManuallyDrop::new(pixels);
    let (ptr, len, cap) = (pixels.as_mut_ptr(), pixels.len(), pixels.capacity());
    // SAFETY: `Color` (glam's `Vec3`) is `#[repr(C)]` with three f32 fields
    // and no padding (checked above), so the allocation of `cap` colours
    // is that of `3 * cap` f32 with the same alignment, and its first
    // `3 * len` are initialised.
    unsafe { Vec::from_raw_parts(ptr.cast::<f32>(), 3 * len, 3 * cap) }
}

/// `film` as an H×W×3 float32 array owning its pixels.
fn float_array(py: Python<'_>, film: Film) -> PyResult<PyObject> {
    let (w, h) = (film.width as usize, film.height as usize);
    let flat = PyArray1::from_vec_bound(py, into_floats(film.pixels));
    Ok(flat.reshape([h, w, 3])?.into_any().unbind())
}

fn stats_dict(py: Python<'_>, s: RayStats, timings: [f64; 3]) -> PyResult<PyObject> {
    let d = PyDict::new_bound(py);
    d.set_item("camera_rays", s.camera)?;
    d.set_item("shadow_rays", s.shadow)?;
    d.set_item("reflected_rays", s.reflected)?;
    d.set_item("transmitted_rays", s.transmitted)?;
    d.set_item("load_seconds", timings[0])?;
    d.set_item("build_seconds", timings[1])?;
    d.set_item("render_seconds", timings[2])?;
    Ok(d.into_any().unbind())
}

/// A light of `lights=[...]`: `("point", (x, y, z), (r, g, b))` or
/// `("dir", (dx, dy, dz), (r, g, b))`, the colour white when left out.
type LightSpec = (String, [f64; 3], Option<[f32; 3]>);

fn light(spec: &LightSpec) -> PyResult<Light> {
    let (kind, xyz, color) = spec;
    let xyz = glam::DVec3::from_array(*xyz);
    let color = color.map_or(Color::ONE, Color::from_array);
    let kind = match kind.as_str() {
        "point" => LightKind::Point {
            position: xyz,
            attenuation: Attenuation::NONE,
        },
        "dir" if xyz.length() > 0.0 => LightKind::Directional { direction: xyz },
        "dir" => {
            return Err(PyValueError::new_err(
                "a dir light needs a non-zero direction",
            ))
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown light kind `{other}`; expected \"point\" or \"dir\""
            )))
        }
    };
    Ok(Light::single(kind, color))
}

/// `camera=(ex, ey, ez, lx, ly, lz, ux, uy, uz, half_angle_deg)`: eye,
/// look-at point, up vector, half-height angle in degrees (as `--camera`).
fn camera(v: [f64; 10]) -> Camera {
    let eye = glam::DVec3::new(v[0], v[1], v[2]);
    Camera {
        position: eye,
        direction: glam::DVec3::new(v[3], v[4], v[5]) - eye,
        up: glam::DVec3::new(v[6], v[7], v[8]),
        half_angle: v[9].to_radians(),
    }
}

/// Loads and renders; see `prism.render` in `__init__.py`.
#[pyfunction]
#[pyo3(signature = (
    path=None, text=None, name="scene.ray".to_string(), files=None, *,
    width=None, height=None, samples=1, depth=5, cutoff=1e-4, shadows=true,
    light_samples=1, time=0.0, camera=None, lights=None, threads=None, aov=None,
    strict=false, progress=None, region=None
))]
#[allow(clippy::too_many_arguments)]
fn render(
    py: Python<'_>,
    path: Option<PathBuf>,
    text: Option<Vec<u8>>,
    name: String,
    files: Option<HashMap<String, Vec<u8>>>,
    width: Option<u32>,
    height: Option<u32>,
    samples: u32,
    depth: u32,
    cutoff: f32,
    shadows: bool,
    light_samples: u32,
    time: f64,
    camera: Option<[f64; 10]>,
    lights: Option<Vec<LightSpec>>,
    threads: Option<usize>,
    aov: Option<String>,
    strict: bool,
    progress: Option<PyObject>,
    region: Option<(u32, u32, u32, u32)>,
) -> PyResult<Image> {
    let input = scene_input(path, text, name, files);
    let settings = RenderSettings {
        width,
        height,
        samples,
        depth,
        cutoff,
        shadows,
        light_samples,
        time,
        camera: camera.map_or(CameraChoice::Scene, |c| {
            CameraChoice::Given(self::camera(c))
        }),
        lights: lights
            .map(|l| l.iter().map(light).collect::<PyResult<_>>())
            .transpose()?,
        aov: aov
            .as_deref()
            .map(Aov::parse)
            .transpose()
            .map_err(PyValueError::new_err)?,
        strict,
        execution: Execution::Pool { threads },
        region: region.map(|(x0, y0, x1, y1)| Region { x0, y0, x1, y1 }),
        ..RenderSettings::default()
    };
    let prepared = py
        .allow_threads(|| Prepared::new(&input, &settings))
        .map_err(|e| py_error(py, e))?;
    let total = (prepared.options().region()).pixels();
    let rendered = run_interruptibly(py, &prepared, total, progress.as_ref())?;
    let rendered = rendered.map_err(|e| py_error(py, e))?;
    let t = rendered.timings;
    let stats = stats_dict(
        py,
        rendered.stats,
        [t.load, t.build, t.render].map(|d| d.as_secs_f64()),
    )?;
    let diagnostics = diagnostics(py, &rendered.diagnostics, &rendered.sources)?;
    Image::new(
        py,
        rendered.image,
        rendered.rgb8,
        rendered.aov,
        stats,
        diagnostics,
    )
}

/// Renders `prepared` on a thread of its own while this one, the
/// interpreter's, waits without the GIL, waking every `POLL` to call
/// `progress(done, total)` and to look for Ctrl-C (Python runs signal
/// handlers on its main thread only). A KeyboardInterrupt cancels the
/// render, waits for its tiles under way, and is raised; no image is made.
fn run_interruptibly(
    py: Python<'_>,
    prepared: &Prepared,
    total: u64,
    progress: Option<&PyObject>,
) -> PyResult<Result<prism_core::pipeline::Rendered, Error>> {
    let token = CancelToken::new();
    let done = AtomicU64::new(0);
    // Set, and signalled, when the render is over.
    let over = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let report = |now: u64, _total: u64| {
                done.fetch_max(now, Ordering::Relaxed);
            };
            let control = Control {
                progress: &report,
                cancel: Some(&token),
            };
            let out = prepared.render(&control);
            *over.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
            over.1.notify_all();
            out
        });
        let stop = |e: PyErr| {
            token.cancel();
            e
        };
        loop {
            let finished = py.allow_threads(|| {
                let flag = over.0.lock().unwrap_or_else(|e| e.into_inner());
                let (flag, _) = (over.1)
                    .wait_timeout_while(flag, POLL, |done| !*done)
                    .unwrap_or_else(|e| e.into_inner());
                *flag
            });
            let outcome = py.check_signals().and_then(|_| match progress {
                Some(f) => f.call1(py, (done.load(Ordering::Relaxed), total)).map(drop),
                None => Ok(()),
            });
            if let Err(e) = outcome {
                let e = stop(e);
                let _ = py.allow_threads(|| worker.join());
                return Err(e);
            }
            if finished {
                break;
            }
        }
        py.allow_threads(|| worker.join())
            .map_err(|_| PyException::new_err("prism: the render thread panicked (a bug)"))
    })
}

/// A loaded scene: what `prism info` tells about it, and its diagnostics.
#[pyclass(module = "prism._prism", frozen)]
struct Scene {
    scene: CoreScene,
    diagnostics: PyObject,
}

#[pymethods]
impl Scene {
    #[getter]
    fn diagnostics(&self, py: Python<'_>) -> PyObject {
        self.diagnostics.clone_ref(py)
    }

    /// Every file the load read (the scene, includes, textures, MTL and
    /// key files), as the loader named them.
    #[getter]
    fn files(&self) -> Vec<String> {
        (self.scene.files.iter())
            .map(|f| f.path.display().to_string())
            .collect()
    }

    /// The image size the scene asks for, if it does.
    #[getter]
    fn resolution(&self) -> Option<(u32, u32)> {
        self.scene.resolution
    }

    /// Dialect, counts, bounding box, camera, files and memory, as a dict.
    fn info(&self, py: Python<'_>) -> PyResult<PyObject> {
        let s = &self.scene;
        let summary = Summary::of(s);
        let d = PyDict::new_bound(py);
        d.set_item("format", s.format.name())?;
        d.set_item("lights", summary.lights.clone().into_py(py))?;
        d.set_item("materials", summary.materials)?;
        d.set_item("textures", summary.textures)?;
        d.set_item("shapes", summary.shapes.clone().into_py(py))?;
        d.set_item("triangles", summary.triangles)?;
        d.set_item("vertices", summary.vertices)?;
        d.set_item("groups", summary.groups)?;
        d.set_item("instances", summary.instances)?;
        d.set_item("csg", summary.csg)?;
        d.set_item("resolution", s.resolution)?;
        let camera = s.camera.map(|c| {
            let cam = PyDict::new_bound(py);
            let _ = cam.set_item("position", c.position.to_array());
            let _ = cam.set_item("direction", c.direction.to_array());
            let _ = cam.set_item("up", c.up.to_array());
            let _ = cam.set_item("half_angle_deg", c.half_angle.to_degrees());
            cam
        });
        d.set_item("camera", camera)?;
        let files = PyList::empty_bound(py);
        for f in &s.files {
            let role = match f.role {
                FileRole::Scene(_) => "scene",
                FileRole::Include(_) => "include",
                FileRole::KeyFrames => "key frames",
                FileRole::Texture => "texture",
                FileRole::MaterialLibrary => "material library",
            };
            let entry = PyDict::new_bound(py);
            entry.set_item("path", f.path.display().to_string())?;
            entry.set_item("role", role)?;
            entry.set_item("bytes", f.bytes)?;
            files.append(entry)?;
        }
        d.set_item("files", files)?;
        let world = py.allow_threads(|| World::build(s, 0.0));
        match world {
            Ok(w) => {
                let b = w.bounds();
                d.set_item("bounds", (b.min.to_array(), b.max.to_array()))?;
                d.set_item("world_bytes", w.memory_bytes())?;
            }
            Err(e) => d.set_item("world_error", e.message)?,
        }
        Ok(d.into_any().unbind())
    }

    fn __repr__(&self) -> String {
        format!("<prism.Scene: {}>", self.scene.format.name())
    }
}

/// Loads a scene; see `prism.load` in `__init__.py`.
#[pyfunction]
#[pyo3(signature = (path=None, text=None, name="scene.ray".to_string(), files=None, *, strict=false))]
fn load(
    py: Python<'_>,
    path: Option<PathBuf>,
    text: Option<Vec<u8>>,
    name: String,
    files: Option<HashMap<String, Vec<u8>>>,
    strict: bool,
) -> PyResult<Scene> {
    let input = scene_input(path, text, name, files);
    let loaded = py.allow_threads(|| {
        input.load(&LoadOptions {
            strict,
            ..LoadOptions::default()
        })
    });
    match loaded.result {
        Ok(scene) => Ok(Scene {
            scene,
            diagnostics: diagnostics(py, &loaded.diagnostics, &loaded.sources)?,
        }),
        Err(e) => {
            let mut all = loaded.diagnostics;
            all.push(e);
            Err(py_error(
                py,
                Error::Scene {
                    diagnostics: all,
                    sources: loaded.sources,
                },
            ))
        }
    }
}

/// An image made of assembled tiles: `rgb` (H×W×3 float32) is the film,
/// `rgb8` made from it as every render makes it (SPEC 5).
#[pyfunction]
#[pyo3(signature = (rgb, stats))]
fn image_from_rgb(
    py: Python<'_>,
    rgb: Bound<'_, numpy::PyArray3<f32>>,
    stats: Bound<'_, PyDict>,
) -> PyResult<Image> {
    let diagnostics = PyList::empty_bound(py).into_any().unbind();
    let film = film_of(&rgb)?;
    let rgb8 = py.allow_threads(|| film.to_rgb8());
    Image::new(py, film, rgb8, None, stats.into_any().unbind(), diagnostics)
}

#[pymodule]
fn _prism(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(image_from_rgb, m)?)?;
    m.add_class::<Image>()?;
    m.add_class::<Scene>()?;
    m.add_class::<Diagnostic>()?;
    m.add("SceneError", m.py().get_type_bound::<SceneError>())?;
    Ok(())
}
