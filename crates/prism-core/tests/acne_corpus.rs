//! Shadow and mirror acne over the whole corpus (SPEC 2): every loadable
//! course scene and SPD scene is rendered, and its isolated dark pixels on
//! smooth surfaces are found automatically: a pixel more than `DROP` levels
//! darker than at least seven of its eight neighbours, all of which show the
//! same object as it with nearly the same normal.
//!
//! Such a pixel is acne when a secondary ray of its ray tree (the shadow rays
//! to every light, the mirror ray and the straight-through ray of thin
//! surfaces, to `TREE_DEPTH`) meets the object it leaves right at its
//! origin. Any other
//! is geometry or texture smaller than a pixel (a thin occluder's shadow, a
//! small object's reflection, a dark texel): listed, not failed. The three
//! copies of the course's `7.reflect.ray`, whose floor speckled when mirror
//! and shadow rays met the triangle they leave, have no such detail: there
//! not one isolated dark pixel may be found. Run with `--nocapture` to see
//! the per-file counts.

mod common;

use common::{corpus, shared};

use glam::{Vec2, Vec3};
use prism_core::geometry::{Ray, SurfaceHit};
use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::render::{mesh_view, CameraRays, Control, Film};
use prism_core::scene::LightKind;
use std::path::Path;

/// Levels (of 255, brightest channel) by which a speck is darker than its
/// neighbours.
const DROP: u8 = 24;
/// Mirror and straight-through bounces followed from a flagged pixel.
const TREE_DEPTH: u32 = 3;
/// A secondary ray that meets the object it leaves nearer than this
/// fraction of the world's size (or than a hundredth of the distance the
/// ray before it came) is acne. Rounding puts such hits within about 1e-6
/// of the size; a real chord of one object is longer (a shadow ray grazing
/// through a lattice rod of the SPD `lattice` crosses it in 5e-5 of the
/// size).
const NEAR: f32 = 1e-5;

struct Frame {
    prepared: Prepared,
    film: Film,
    rays: CameraRays,
    width: u32,
    height: u32,
}

/// Renders `path` through the library's entry point (with the automatic
/// camera and light of SPEC 6 where the file's own camera is unusable, as
/// the course's include-only files have); `None` for files that do not
/// load or render (tests/corpus.rs and tests/render_corpus.rs cover those).
fn frame(path: &Path, width: u32, height: u32) -> Option<Frame> {
    let input = SceneInput::path(path);
    let settings = RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    };
    let mut prepared = Prepared::new(&input, &settings).ok()?;
    let film = match prepared.render(&Control::default()) {
        Ok(out) => out.image,
        Err(_) => {
            let automatic = common::automatic_view(&prepared, settings);
            prepared = Prepared::new(&input, &automatic).ok()?;
            prepared.render(&Control::default()).ok()?.image
        }
    };
    let world = prepared.world();
    let camera = (prepared.scene().camera)
        .unwrap_or_else(|| mesh_view::auto_camera(world.bounds(), width as f64 / height as f64));
    let rays = CameraRays::new(&camera, width, height).ok()?;
    Some(Frame {
        prepared,
        film,
        rays,
        width,
        height,
    })
}

/// What one file's check found.
#[derive(Default)]
struct Specks {
    /// Isolated dark pixels on smooth surfaces.
    flagged: Vec<(u32, u32)>,
    /// Those whose ray tree meets a surface at a secondary ray's origin.
    acne: Vec<String>,
}

fn check(f: &Frame) -> Specks {
    let world = f.prepared.world();
    let level: Vec<u8> = (f.film)
        .to_rgb8()
        .chunks_exact(3)
        .map(|p| p[0].max(p[1]).max(p[2]))
        .collect();
    let (w, h) = (f.width as usize, f.height as usize);
    let hits: Vec<(Ray, Option<SurfaceHit>)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let ray = f.rays.ray(x as u32, y as u32, Vec2::splat(0.5));
            (ray, world.intersect(&ray, f32::INFINITY))
        })
        .collect();
    let facing = |i: usize| {
        let (ray, hit) = &hits[i];
        hit.map(|s| face(s.ns, ray.dir))
    };
    let mut out = Specks::default();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            let (Some(centre), Some(n)) = (hits[i].1, facing(i)) else {
                continue;
            };
            let neighbours = (y - 1..=y + 1)
                .flat_map(|v| (x - 1..=x + 1).map(move |u| v * w + u))
                .filter(|&j| j != i);
            let mut brighter = 0;
            let mut smooth = true;
            for j in neighbours {
                let same = hits[j].1.is_some_and(|s| s.object == centre.object)
                    && facing(j).is_some_and(|m| m.dot(n) > 0.95);
                smooth &= same;
                brighter += (level[j].saturating_sub(level[i]) > DROP) as u32;
            }
            if smooth && brighter >= 7 {
                out.flagged.push((x as u32, y as u32));
                let size = (world.bounds().max - world.bounds().min).length();
                let mut found = Vec::new();
                tree(f, &hits[i].0, &centre, TREE_DEPTH, size, &mut found);
                out.acne
                    .extend(found.into_iter().map(|m| format!("pixel ({x}, {y}): {m}")));
            }
        }
    }
    out
}

/// `n` turned to face against the ray direction `d`.
fn face(n: Vec3, d: Vec3) -> Vec3 {
    if n.dot(d) > 0.0 {
        -n
    } else {
        n
    }
}

/// The secondary rays of the hit `at` of `ray` that meet a surface right at
/// their origin, described; then the same for the mirror and straight-through
/// bounces, `depth` more levels.
fn tree(f: &Frame, ray: &Ray, at: &SurfaceHit, depth: u32, size: f32, found: &mut Vec<String>) {
    let probe = |kind: &str, dir: Vec3, t_max: f32, found: &mut Vec<String>| {
        let spawned = Ray::new(at.spawn_origin(dir), dir);
        let again = f.prepared.world().intersect(&spawned, t_max)?;
        // Another object this near is a contact (spheres of a sphereflake
        // touch their parent), not rounding.
        let near = (NEAR * size).min(0.01 * at.t);
        if again.object == at.object && again.t < near {
            found.push(format!(
                "{kind} ray from {} (object {}) meets object {} at t = {}",
                at.p, at.object, again.object, again.t
            ));
        }
        Some(again)
    };
    let ng = face(at.ng, ray.dir);
    for light in &f.prepared.scene().lights {
        let (dir, dist) = match light.kind {
            LightKind::Directional { direction } => (-direction.as_vec3(), f32::INFINITY),
            LightKind::Point { position, .. }
            | LightKind::Spot { position, .. }
            | LightKind::Sphere { position, .. } => {
                let to = position.as_vec3() - at.p;
                (to, to.length())
            }
        };
        let dir = dir.normalize();
        // Lights behind the surface are not traced (no direct term there).
        if dir.is_finite() && dir.dot(ng) > 0.0 {
            probe("shadow", dir, dist, found);
        }
    }
    if depth == 0 {
        return;
    }
    let n = face(at.ns, ray.dir);
    let w = -ray.dir;
    let mirror = (2.0 * n.dot(w) * n - w).normalize();
    let mut bounces = Vec::new();
    // An interpolated normal can send the mirror ray into the surface; that
    // ray meets its own surface by design, not through rounding.
    if mirror.dot(ng) > 0.0 {
        bounces.push(("mirror", mirror));
    }
    if !at.closed {
        bounces.push(("straight-through", ray.dir));
    }
    for (kind, dir) in bounces {
        if let Some(next) = probe(kind, dir, f32::INFINITY, found) {
            let spawned = Ray::new(at.spawn_origin(dir), dir);
            tree(f, &spawned, &next, depth - 1, size, found);
        }
    }
}

#[test]
fn the_course_mirror_floors_have_no_isolated_dark_pixel() {
    let copies = [
        "xiawang__CS155Project2-Ray-Tracing",
        "angelacantfly__raytrace_zhou_zellner",
        "Oseifert__raytracer",
    ];
    let public = shared().join("scenes/public");
    for copy in copies {
        let path = public.join(copy).join("rayFiles/7.reflect.ray");
        let f = frame(&path, 400, 400).expect("7.reflect.ray loads");
        let specks = check(&f);
        println!(
            "{}: {} isolated dark pixels",
            path.display(),
            specks.flagged.len()
        );
        assert!(
            specks.flagged.is_empty(),
            "{}: {} isolated dark pixels on the floor, e.g. {:?}; acne: {:?}",
            path.display(),
            specks.flagged.len(),
            &specks.flagged[..specks.flagged.len().min(10)],
            &specks.acne[..specks.acne.len().min(5)]
        );
    }
}

#[test]
fn no_corpus_scene_has_acne() {
    let (files, base) = corpus();
    let (mut scenes, mut flagged) = (0, 0);
    let mut failures = Vec::new();
    for path in &files {
        let square = path
            .extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("nff"));
        let (w, h) = if square { (256, 256) } else { (256, 192) };
        let Some(f) = frame(path, w, h) else {
            continue;
        };
        let specks = check(&f);
        let name = path
            .strip_prefix(&base)
            .unwrap_or(path)
            .display()
            .to_string();
        scenes += 1;
        flagged += specks.flagged.len();
        if !specks.flagged.is_empty() {
            println!(
                "{name}: {} isolated dark pixels, {} acne",
                specks.flagged.len(),
                specks.acne.len()
            );
        }
        if !specks.acne.is_empty() {
            failures.push(format!(
                "{name}: {}",
                specks.acne[..specks.acne.len().min(3)].join("; ")
            ));
        }
    }
    println!(
        "{scenes} scenes rendered, {flagged} isolated dark pixels, {} with acne",
        failures.len()
    );
    assert!(scenes > 290, "only {scenes} scenes rendered");
    assert!(failures.is_empty(), "acne:\n{}", failures.join("\n"));
}
