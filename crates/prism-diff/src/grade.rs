//! `prism grade`: every student's image of every scene of a manifest,
//! compared with prism's reference render.
//!
//! The submissions folder holds one folder per student; a student's image
//! of a scene is `<scene name>.<ext>` with any extension of
//! [`EXTENSIONS`](crate::picture::EXTENSIONS). Each reference is rendered
//! once and kept in a cache folder under a hash of everything that decides
//! its pixels (see [`cache_key`]), so grading the next batch renders
//! nothing. A scene that does not load stops the grading before any image
//! is compared; a student's missing, unreadable or wrong-sized image is a
//! failed cell with its reason and never stops anything.

use crate::attribute::attribute;
use crate::heatmap::{heatmap_thumbnail, thumbnail};
use crate::manifest::{self, GradedScene, ManifestError};
use crate::metrics::{flip_map, flip_mean, measure, Metrics};
use crate::picture::{Picture, ReadErrorKind, EXTENSIONS};
use crate::report::percent;
use crate::suspects::Suspects;
use base64::Engine;
use prism_core::pipeline::{Prepared, SceneInput};
use prism_core::reader::LoadOptions;
use prism_core::render::output::{encode, FileFormat};
use prism_core::render::Control;
use prism_core::{Error, Severity, SourceMap};
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Largest thumbnail in the report, in pixels.
pub const THUMBNAIL: (u32, u32) = (160, 120);

/// How to grade.
#[derive(Clone, Debug)]
pub struct GradeOptions {
    /// Worker threads for the comparisons (and the renders); `None`: one
    /// per core.
    pub threads: Option<usize>,
    /// Where reference renders are kept between runs.
    pub cache_dir: PathBuf,
    /// Which compared images get ꟻLIP and its heatmap.
    pub flip: FlipCells,
}

/// Which compared images `prism grade` computes ꟻLIP (and its heatmap) for.
/// It is the costliest number by far, and it does not decide a grade
/// (`within` does), so by default only the images that fail get it: there
/// the grader wants to see where and how much.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FlipCells {
    /// Only images that differ beyond the tolerance; a passing image's
    /// ꟻLIP is reported as not computed (an image equal to the reference
    /// has ꟻLIP 0, known without computing).
    #[default]
    Failing,
    /// Every compared image.
    All,
}

/// What stopped the grading.
#[derive(Debug)]
pub enum GradeError {
    /// The manifest could not be read or is wrong.
    Manifest(ManifestError),
    /// Scenes that did not load or render: each scene's diagnostics,
    /// formatted as `prism check` prints them.
    Scenes(Vec<String>),
    /// The submissions folder could not be listed.
    Submissions(PathBuf, io::Error),
    /// Something else (the thread pool, the cache folder).
    Internal(String),
}

impl fmt::Display for GradeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GradeError::Manifest(e) => write!(f, "{e}"),
            GradeError::Scenes(d) => write!(f, "{}", d.concat().trim_end()),
            GradeError::Submissions(p, e) => write!(f, "{}: cannot list: {e}", p.display()),
            GradeError::Internal(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for GradeError {}

/// A scene's reference, as graded against.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The scene, as the manifest settles it.
    pub scene: GradedScene,
    /// The reference picture.
    pub picture: Picture,
    /// Whether it came from the cache rather than a render.
    pub from_cache: bool,
    /// The scene's warnings, formatted.
    pub warnings: Vec<String>,
    /// Its thumbnail as a `data:` URI.
    pub thumbnail: String,
    /// The name it is cached under (see [`cache_key`]); the renders that
    /// attribute differences ([`Suspects`]) are cached under it too.
    pub cache_key: String,
    /// Whether the renders that attribute differences came from the cache:
    /// `None` when none were needed (no image of the scene differs) or
    /// they could not be made.
    pub suspects_from_cache: Option<bool>,
}

/// How a cell came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Within the tolerance: full points.
    Pass,
    /// Compared, and too many pixels differ.
    Differs,
    /// No image for the scene.
    Missing,
    /// More than one image for the scene (say `a.png` and `a.ppm`).
    Ambiguous,
    /// An image that could not be read.
    Unreadable,
    /// An image of another size than the scene's.
    WrongSize,
}

impl Outcome {
    /// The word the CSV and the report show.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Pass => "pass",
            Outcome::Differs => "differs",
            Outcome::Missing => "missing",
            Outcome::Ambiguous => "ambiguous",
            Outcome::Unreadable => "unreadable",
            Outcome::WrongSize => "wrong size",
        }
    }
}

/// The report's small pictures of one cell.
#[derive(Clone, Debug, Default)]
pub struct Thumbnails {
    /// The submission as a `data:` URI; `None` when it is pixel for pixel
    /// the reference (the report shows the reference's) or there is none.
    pub submission: Option<String>,
    /// The ꟻLIP heatmap as a `data:` URI; `None` when there is nothing to
    /// show (identical images, or no image) or ꟻLIP was not computed (the
    /// cell's `metrics.flip` is `None`).
    pub heatmap: Option<String>,
    /// The submission equals the reference exactly.
    pub identical: bool,
}

/// One student's result for one scene.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The student's folder name.
    pub student: String,
    /// The scene's name.
    pub scene: String,
    /// How it came out.
    pub outcome: Outcome,
    /// Points earned.
    pub points: f64,
    /// Points a pass earns.
    pub max_points: f64,
    /// The image graded, when one was found, relative to the submissions
    /// folder (`alice/spheres.png`).
    pub file: Option<PathBuf>,
    /// The numbers, when the image was compared.
    pub metrics: Option<Metrics>,
    /// Why it failed, for anything but a pass.
    pub reason: Option<String>,
    /// The likely cause of a difference (see [`crate::attribute`]).
    pub attribution: Option<String>,
    /// The report's pictures.
    pub thumbnails: Thumbnails,
}

/// A whole class's grades.
#[derive(Clone, Debug)]
pub struct Grades {
    /// The scenes, in manifest order.
    pub references: Vec<Reference>,
    /// The students, sorted by name.
    pub students: Vec<String>,
    /// One per student and scene, student-major, scenes in manifest order.
    pub cells: Vec<Cell>,
}

impl Grades {
    /// A student's points and the most they could have.
    pub fn total(&self, student: &str) -> (f64, f64) {
        self.cells
            .iter()
            .filter(|c| c.student == student)
            .fold((0.0, 0.0), |(p, m), c| (p + c.points, m + c.max_points))
    }
}

/// Grades the folder `submissions` against the manifest at `manifest`.
pub fn grade(
    manifest: &Path,
    submissions: &Path,
    options: &GradeOptions,
) -> Result<Grades, GradeError> {
    let scenes = manifest::read(manifest).map_err(GradeError::Manifest)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads.unwrap_or(0))
        .build()
        .map_err(|e| GradeError::Internal(format!("cannot start the worker threads: {e}")))?;
    // The folder first: a mistyped name should not wait for the renders.
    let students = students(submissions)?;
    let mut references = references(&scenes, options)?;
    let tasks: Vec<(usize, usize)> = (0..students.len())
        .flat_map(|s| (0..references.len()).map(move |r| (s, r)))
        .collect();
    let mut cells: Vec<Cell> = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(s, r)| grade_cell(&students[s], submissions, &references[r], options.flip))
            .collect()
    });
    attribute_by_rendering(
        &mut cells,
        &tasks,
        &mut references,
        submissions,
        options,
        &pool,
    );
    Ok(Grades {
        references,
        students: students.into_iter().map(|s| s.name).collect(),
        cells,
    })
}

/// Attributes every differing cell by the renders ([`Suspects`]): for each
/// scene with a differing submission its suspects are taken from the cache
/// or rendered once (each render on all threads) and cached, then the
/// differing cells are explained in parallel. Done after grading, not on
/// demand inside it, because a render's thread pool waiting on a grading
/// thread would let that thread take up another cell of the same scene.
/// Where the suspects cannot be made, the pictures alone attribute
/// ([`attribute`]: flips, swaps, gamma).
fn attribute_by_rendering(
    cells: &mut [Cell],
    tasks: &[(usize, usize)],
    references: &mut [Reference],
    root: &Path,
    options: &GradeOptions,
    pool: &rayon::ThreadPool,
) {
    let differs = |r: usize| {
        (cells.iter().zip(tasks)).any(|(c, &(_, cr))| cr == r && c.outcome == Outcome::Differs)
    };
    let suspects: Vec<Option<Suspects>> = (0..references.len())
        .map(|r| {
            if !differs(r) {
                return None;
            }
            let reference = &mut references[r];
            let cached = options
                .cache_dir
                .join(format!("{}.suspects", reference.cache_key));
            let size = (reference.picture.width, reference.picture.height);
            if let Some(s) = fs::read(&cached)
                .ok()
                .and_then(|b| Suspects::from_bytes(&b))
                .filter(|s| (s.width, s.height) == size)
            {
                reference.suspects_from_cache = Some(true);
                return Some(s);
            }
            let scene = &reference.scene;
            let mut settings = scene.settings.clone();
            settings.execution = prism_core::render::Execution::Pool {
                threads: options.threads,
            };
            let s = Suspects::new(&SceneInput::path(&scene.path), &settings).ok()?;
            // As for the references: a failed write costs renders next
            // time, not this grading.
            let _ = write_atomically(&cached, &s.to_bytes());
            reference.suspects_from_cache = Some(false);
            Some(s)
        })
        .collect();
    let references = &*references;
    pool.install(|| {
        cells.par_iter_mut().zip(tasks).for_each(|(cell, &(_, r))| {
            if cell.outcome != Outcome::Differs {
                return;
            }
            let Some(file) = &cell.file else {
                return;
            };
            let Ok(picture) = Picture::open(&root.join(file)) else {
                return;
            };
            let tolerance = references[r].scene.tolerance;
            cell.attribution = match &suspects[r] {
                Some(s) => s.attribution(&picture.rgb8, tolerance),
                None => attribute(&references[r].picture, &picture, tolerance),
            };
        })
    });
}

/// Loads every scene (all of them, so that every broken scene is reported
/// at once), then renders the references that are not in the cache.
pub fn references(
    scenes: &[GradedScene],
    options: &GradeOptions,
) -> Result<Vec<Reference>, GradeError> {
    let program = program_fingerprint();
    let mut failures = Vec::new();
    let mut loaded = Vec::new();
    for scene in scenes {
        let input = SceneInput::path(&scene.path);
        let load = input.load(&LoadOptions {
            strict: scene.settings.strict,
            max_file_bytes: scene.settings.max_input_bytes,
        });
        let text = |ds: &[prism_core::Diagnostic], sources: &SourceMap| {
            ds.iter().map(|d| sources.render(d)).collect::<Vec<_>>()
        };
        match &load.result {
            Ok(_) => {
                let warnings = text(&load.diagnostics, &load.sources);
                let key = cache_key(&program, scene, &load.sources);
                loaded.push((scene, input, warnings, key));
            }
            Err(e) => {
                let mut all = text(&load.diagnostics, &load.sources);
                all.extend(text(std::slice::from_ref(e), &load.sources));
                failures.push(all.concat());
            }
        }
    }
    if !failures.is_empty() {
        return Err(GradeError::Scenes(failures));
    }
    fs::create_dir_all(&options.cache_dir).map_err(|e| {
        GradeError::Internal(format!(
            "cannot make the cache folder {}: {e}",
            options.cache_dir.display()
        ))
    })?;
    let mut out = Vec::with_capacity(loaded.len());
    for (scene, input, mut warnings, key) in loaded {
        let cached = options.cache_dir.join(format!("{key}.png"));
        let (picture, from_cache) = match Picture::open(&cached) {
            Ok(p) => (p, true),
            Err(_) => {
                let mut settings = scene.settings.clone();
                settings.execution = prism_core::render::Execution::Pool {
                    threads: options.threads,
                };
                let rendered = Prepared::new(&input, &settings)
                    .and_then(|p| {
                        warnings = p
                            .diagnostics()
                            .iter()
                            .filter(|d| d.severity == Severity::Warning)
                            .map(|d| p.sources().render(d))
                            .collect();
                        p.render(&Control::default())
                    })
                    .map_err(|e| GradeError::Scenes(vec![scene_error(&scene.path, e)]))?;
                let png = encode(&rendered.image, FileFormat::Png)
                    .map_err(|e| GradeError::Internal(format!("cannot encode a reference: {e}")))?;
                // The cache is an optimisation: a failed write costs a
                // render next time, not this grading.
                let _ = write_atomically(&cached, &png);
                let picture =
                    Picture::from_rgb8(rendered.image.width, rendered.image.height, rendered.rgb8)
                        .ok_or_else(|| {
                            GradeError::Internal("a render of the wrong length".into())
                        })?;
                (picture, false)
            }
        };
        let thumbnail = jpeg_uri(&thumbnail(&picture, THUMBNAIL.0, THUMBNAIL.1));
        out.push(Reference {
            scene: scene.clone(),
            picture,
            from_cache,
            warnings,
            thumbnail,
            cache_key: key,
            suspects_from_cache: None,
        });
    }
    Ok(out)
}

fn scene_error(path: &Path, e: Error) -> String {
    match e {
        Error::Scene {
            diagnostics,
            sources,
        } => diagnostics.iter().map(|d| sources.render(d)).collect(),
        other => format!("{}: error: {other}\n", path.display()),
    }
}

/// The name of a scene's cached reference: SHA-256 of the program that
/// renders (a rebuilt prism renders anew), the settings that decide the
/// pixels, and the path and bytes of every file the scene read (the scene
/// and its includes, meshes, textures).
pub fn cache_key(program: &str, scene: &GradedScene, sources: &SourceMap) -> String {
    let s = &scene.settings;
    let mut h = Sha256::new();
    h.update(b"prism grade reference v1\n");
    h.update(program.as_bytes());
    h.update(
        format!(
            "\n{:?} {:?} {} {} {} {} {} {} {}\n",
            s.width,
            s.height,
            s.samples,
            s.depth,
            s.cutoff,
            s.shadows,
            s.light_samples,
            s.time,
            s.strict
        )
        .as_bytes(),
    );
    for i in 0..sources.len() {
        let f = sources.file(i as prism_core::FileId);
        let path = f.path.to_string_lossy();
        h.update((path.len() as u64).to_le_bytes());
        h.update(path.as_bytes());
        h.update((f.bytes.len() as u64).to_le_bytes());
        h.update(&f.bytes);
    }
    hex(&h.finalize())
}

/// A hash of the running program's file, or its version where the file
/// cannot be read.
fn program_fingerprint() -> String {
    std::env::current_exe()
        .and_then(fs::read)
        .map(|bytes| hex(&Sha256::digest(&bytes)))
        .unwrap_or_else(|_| format!("prism-diff {}", env!("CARGO_PKG_VERSION")))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A student folder and the image files in it.
struct Student {
    name: String,
    /// Image files by stem.
    images: BTreeMap<String, Vec<PathBuf>>,
}

/// The student folders of `dir`, sorted; files beside them and hidden
/// folders are not students.
fn students(dir: &Path) -> Result<Vec<Student>, GradeError> {
    let err = |e| GradeError::Submissions(dir.to_path_buf(), e);
    let mut out = Vec::new();
    for entry in fs::read_dir(dir).map_err(err)? {
        let entry = entry.map_err(err)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || !entry.path().is_dir() {
            continue;
        }
        let mut images: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
        // An unreadable student folder grades as missing images.
        if let Ok(files) = fs::read_dir(entry.path()) {
            for f in files.flatten() {
                let path = f.path();
                let is_image = path
                    .extension()
                    .map(|e| e.to_string_lossy().to_ascii_lowercase())
                    .is_some_and(|e| EXTENSIONS.contains(&e.as_str()));
                if let (true, Some(stem)) = (is_image, path.file_stem()) {
                    images
                        .entry(stem.to_string_lossy().into_owned())
                        .or_default()
                        .push(path);
                }
            }
        }
        for files in images.values_mut() {
            files.sort();
        }
        out.push(Student { name, images });
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

fn grade_cell(student: &Student, root: &Path, reference: &Reference, flip: FlipCells) -> Cell {
    let scene = &reference.scene;
    let mut cell = Cell {
        student: student.name.clone(),
        scene: scene.name.clone(),
        outcome: Outcome::Missing,
        points: 0.0,
        max_points: scene.points,
        file: None,
        metrics: None,
        reason: None,
        attribution: None,
        thumbnails: Thumbnails::default(),
    };
    let shown = |p: &Path| p.strip_prefix(root).unwrap_or(p).display().to_string();
    let path = match student.images.get(&scene.name).map(Vec::as_slice) {
        None | Some([]) => {
            cell.reason = Some(format!(
                "missing: no {}.png (or .ppm, .bmp, .tga, .jpg, .pfm, .exr)",
                scene.name
            ));
            return cell;
        }
        Some([one]) => one.clone(),
        Some(many) => {
            cell.outcome = Outcome::Ambiguous;
            let names: Vec<String> = many.iter().map(|p| shown(p)).collect();
            cell.reason = Some(format!(
                "ambiguous: {} images for one scene ({}); keep one",
                many.len(),
                names.join(", ")
            ));
            return cell;
        }
    };
    cell.file = Some(path.strip_prefix(root).unwrap_or(&path).to_path_buf());
    let picture = match Picture::open(&path) {
        Ok(p) => p,
        Err(e) => {
            cell.outcome = Outcome::Unreadable;
            cell.reason = Some(match e.kind {
                ReadErrorKind::Missing => "missing: the file vanished while grading".into(),
                ReadErrorKind::Io(io) => format!("unreadable: {io}"),
                ReadErrorKind::UnknownFormat => "unreadable: not an image".into(),
                ReadErrorKind::Corrupt(why) => format!("corrupt: {why}"),
            });
            return cell;
        }
    };
    let r = &reference.picture;
    let mut m = match measure(r, &picture, scene.tolerance) {
        Ok(m) => m,
        Err(_) => {
            cell.outcome = Outcome::WrongSize;
            cell.reason = Some(format!(
                "wrong size: {}×{}, the scene is {}×{}",
                picture.width, picture.height, r.width, r.height
            ));
            return cell;
        }
    };
    let identical = picture.rgb8 == r.rgb8;
    let pass = m.agree(scene.min_within);
    // ꟻLIP of equal pictures is 0 everywhere: every term is a difference.
    let map = (!identical && (!pass || flip == FlipCells::All)).then(|| flip_map(r, &picture));
    m.flip = match &map {
        Some(map) => Some(flip_mean(map)),
        None if identical => Some(0.0),
        None => None,
    };
    cell.thumbnails = Thumbnails {
        submission: (!identical).then(|| jpeg_uri(&thumbnail(&picture, THUMBNAIL.0, THUMBNAIL.1))),
        heatmap: map.and_then(|map| {
            heatmap_thumbnail(&map, r.width, r.height, THUMBNAIL.0, THUMBNAIL.1)
                .map(|p| png_uri(&p))
        }),
        identical,
    };
    if pass {
        cell.outcome = Outcome::Pass;
        cell.points = scene.points;
    } else {
        cell.outcome = Outcome::Differs;
        cell.reason = Some(format!(
            "differs: {} of pixels within {} levels, needs {}",
            percent(m.overall.within),
            scene.tolerance,
            percent(scene.min_within)
        ));
        // The attribution comes after, from renders of the scene
        // (`attribute_by_rendering`).
    }
    cell.metrics = Some(m);
    cell
}

/// Thumbnails of renders as JPEG: a tenth of a PNG's size for shaded
/// images, which keeps a class's report to megabytes.
fn jpeg_uri(p: &Picture) -> String {
    let mut bytes = Vec::new();
    let ok = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)
        .encode(&p.rgb8, p.width, p.height, image::ExtendedColorType::Rgb8)
        .is_ok();
    if ok {
        data_uri("image/jpeg", &bytes)
    } else {
        png_uri(p)
    }
}

/// Heatmaps as PNG: mostly black, they compress well losslessly, and JPEG
/// would smear the single bright pixels that matter.
fn png_uri(p: &Picture) -> String {
    let mut bytes = Vec::new();
    let _ = image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        &p.rgb8,
        p.width,
        p.height,
        image::ExtendedColorType::Rgb8,
    );
    data_uri("image/png", &bytes)
}

fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!(
        "data:{mime};base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// What `grades.csv` holds in the `flip` column of a compared image whose
/// ꟻLIP was not computed (a passing image, without `--flip all`).
pub const NOT_COMPUTED: &str = "not computed";

/// `grades.csv`: one row per student and scene.
pub fn csv(g: &Grades) -> String {
    let mut out = String::from(
        "student,scene,result,points,max_points,within,mean,max,psnr_db,ssim,flip,file,reason,attribution\n",
    );
    for c in &g.cells {
        let numbers = match &c.metrics {
            Some(m) => [
                format!("{:.6}", m.overall.within),
                format!("{:.4}", m.overall.mean),
                m.overall.max.to_string(),
                crate::report::psnr(m.overall.psnr),
                format!("{:.6}", m.overall.ssim),
                m.flip
                    .map_or_else(|| NOT_COMPUTED.to_string(), |f| format!("{f:.6}")),
            ],
            None => Default::default(),
        };
        let fields = [
            c.student.clone(),
            c.scene.clone(),
            c.outcome.label().to_string(),
            number(c.points),
            number(c.max_points),
        ]
        .into_iter()
        .chain(numbers)
        .chain([
            c.file
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            c.reason.clone().unwrap_or_default(),
            c.attribution.clone().unwrap_or_default(),
        ]);
        let row: Vec<String> = fields.map(|f| csv_field(&f)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// `totals.csv`: one row per student, for a grade book.
pub fn totals_csv(g: &Grades) -> String {
    let mut out = String::from("student,points,max_points,passed,scenes\n");
    for s in &g.students {
        let (p, m) = g.total(s);
        let passed = g
            .cells
            .iter()
            .filter(|c| &c.student == s && c.outcome == Outcome::Pass)
            .count();
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            csv_field(s),
            number(p),
            number(m),
            passed,
            g.references.len()
        ));
    }
    out
}

/// Points without a needless `.0`.
pub fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over
/// `path`, so a reader never sees half a file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}` does not name a file", path.display()),
        )
    })?;
    let mut temp = std::ffi::OsString::from(".");
    temp.push(name);
    temp.push(format!(".{}.tmp", std::process::id()));
    let temp = path.with_file_name(temp);
    let result = fs::File::create(&temp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush()))
        .and_then(|_| fs::rename(&temp, path));
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_what_needs_quoting() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(number(10.0), "10");
        assert_eq!(number(2.5), "2.5");
    }

    /// A picture with detail everywhere.
    fn textured(w: u32, h: u32) -> Picture {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let n = x.wrapping_mul(0x9E37_79B9) ^ y.wrapping_mul(0x85EB_CA6B);
                let n = n ^ (n >> 15);
                v.extend([
                    ((x * 3 + y) % 180) as u8 + (n % 60) as u8,
                    ((y * 2) % 200) as u8 + ((n >> 8) % 50) as u8,
                    (((x ^ y) * 5) % 160) as u8 + ((n >> 16) % 90) as u8,
                ]);
            }
        }
        Picture::from_rgb8(w, h, v).unwrap()
    }

    #[test]
    fn flip_is_computed_for_failing_images_only_unless_told_all() {
        use crate::metrics::flip_work;
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (120u32, 90u32);
        let reference = textured(w, h);
        let scene = manifest::parse(
            "width = 120\nheight = 90\n[[scene]]\npath = \"s.ray\"\n",
            dir.path(),
        )
        .unwrap()
        .remove(0);
        let reference = Reference {
            scene,
            picture: reference.clone(),
            from_cache: true,
            warnings: Vec::new(),
            thumbnail: String::new(),
            cache_key: String::new(),
            suspects_from_cache: None,
        };
        let r = &reference.picture;
        // A copy; one level of noise everywhere (passes); a wrong patch
        // (fails, with differences in one place); everything a level and
        // a half off (fails everywhere).
        let mut noisy = r.clone();
        for v in noisy.rgb8.iter_mut().step_by(7) {
            *v = v.saturating_add(1);
        }
        let mut patch = r.clone();
        for y in 40..60 {
            for x in 50..80 {
                patch.rgb8[3 * (y * w as usize + x)] ^= 0x80;
            }
        }
        let mut off = r.clone();
        for v in off.rgb8.iter_mut() {
            *v = v.saturating_add(9);
        }
        let pictures = [
            ("copy", r),
            ("noisy", &noisy),
            ("patch", &patch),
            ("off", &off),
        ];
        for (name, p) in pictures {
            let folder = dir.path().join("subs").join(name);
            fs::create_dir_all(&folder).unwrap();
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &p.rgb8,
                w,
                h,
                image::ExtendedColorType::Rgb8,
            )
            .unwrap();
            fs::write(folder.join("s.png"), png).unwrap();
        }
        let root = dir.path().join("subs");
        let students = students(&root).unwrap();
        let student = |name: &str| students.iter().find(|s| s.name == name).unwrap();
        let pixels = (w * h) as usize;
        for flip in [FlipCells::Failing, FlipCells::All] {
            let run = |name| flip_work(|| grade_cell(student(name), &root, &reference, flip));
            // Identical: ꟻLIP 0, known without nv-flip; no heatmap.
            let (c, work) = run("copy");
            assert_eq!(c.outcome, Outcome::Pass);
            assert_eq!(c.metrics.unwrap().flip, Some(0.0));
            assert!(c.thumbnails.identical && c.thumbnails.heatmap.is_none());
            assert_eq!(work, (0, 0));
            // Passing but not identical: computed only when told all.
            let (c, work) = run("noisy");
            assert_eq!(c.outcome, Outcome::Pass);
            let m = c.metrics.unwrap();
            if flip == FlipCells::All {
                assert_eq!(work, (1, pixels));
                let expected = crate::metrics::compare(r, &noisy, 2).unwrap().metrics.flip;
                assert_eq!(m.flip, expected);
                assert!(m.flip.unwrap() > 0.0);
                assert!(c.thumbnails.heatmap.is_some());
            } else {
                assert_eq!(work, (0, 0));
                assert_eq!(m.flip, None);
                assert!(c.thumbnails.heatmap.is_none() && c.thumbnails.submission.is_some());
            }
            // Failing: always computed, the patch on a crop of the picture,
            // with the whole picture's value.
            let (c, (calls, computed)) = run("patch");
            assert_eq!(c.outcome, Outcome::Differs);
            assert!(
                calls >= 1 && computed < pixels,
                "{calls} calls, {computed} pixels"
            );
            let expected = crate::metrics::compare(r, &patch, 2).unwrap().metrics.flip;
            assert_eq!(c.metrics.unwrap().flip, expected);
            assert!(expected.unwrap() > 0.0 && c.thumbnails.heatmap.is_some());
            let (c, work) = run("off");
            assert_eq!(c.outcome, Outcome::Differs);
            assert_eq!(work, (1, pixels));
            assert!(c.metrics.unwrap().flip.unwrap() > 0.0);
        }
    }

    #[test]
    fn the_cache_key_follows_content_and_options() {
        let scene = manifest::parse("[[scene]]\npath = \"s.ray\"\n", Path::new("."))
            .unwrap()
            .remove(0);
        let mut sources = SourceMap::default();
        sources.add("s.ray".into(), b"#shape_sphere 0 0 0 0 1".to_vec().into());
        let k = cache_key("p", &scene, &sources);
        assert_eq!(k.len(), 64);
        assert_eq!(k, cache_key("p", &scene, &sources));
        assert_ne!(k, cache_key("q", &scene, &sources));
        let mut deeper = scene.clone();
        deeper.settings.depth = 1;
        assert_ne!(k, cache_key("p", &deeper, &sources));
        let mut included = sources.clone();
        included.add("inc.ray".into(), b"#material_num 1".to_vec().into());
        assert_ne!(k, cache_key("p", &scene, &included));
        let mut threads = scene.clone();
        threads.settings.execution = prism_core::render::Execution::CallerThread;
        assert_eq!(
            k,
            cache_key("p", &threads, &sources),
            "threads do not change pixels"
        );
    }
}
