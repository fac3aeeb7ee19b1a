//! Where the integration tests find `../shared` (scenes, models): the
//! `PRISM_SHARED` variable, else the first `shared/` with a `scenes/` folder
//! above this crate (the clone's sibling in CI).

#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};

pub fn shared() -> PathBuf {
    if let Some(p) = std::env::var_os("PRISM_SHARED") {
        return PathBuf::from(p);
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("scenes").is_dir())
        .unwrap_or_else(|| manifest.join("../../../shared"))
}

/// The scene files of [`scene_files`] and the canonical `scenes/` folder
/// their names are given relative to; fails when the corpus is missing.
pub fn corpus() -> (Vec<PathBuf>, PathBuf) {
    let files = scene_files();
    assert!(
        files.len() > 300,
        "expected the shared corpus at {} (found {} files)",
        shared().display(),
        files.len()
    );
    (files, shared().join("scenes").canonicalize().unwrap())
}

/// Every `.ray` file under `scenes/public/` and every `.nff` under
/// `scenes/spd/nff/`, sorted.
pub fn scene_files() -> Vec<PathBuf> {
    let root = shared().join("scenes");
    let mut out = Vec::new();
    for (dir, ext) in [(root.join("public"), "ray"), (root.join("spd/nff"), "nff")] {
        let mut stack = vec![dir];
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p
                    .extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| x.eq_ignore_ascii_case(ext))
                {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

/// Compares `film` (8-bit quantised) with the reference image
/// `tests/golden/<folder>/<name>.png` at a tolerance of one level per
/// channel, or stores it when `PRISM_BLESS=1`. On a mismatch the actual
/// image goes to the temp folder.
pub fn check_golden(folder: &str, name: &str, film: &prism_core::render::Film) {
    use prism_core::render::output::{encode, FileFormat};
    let png = || encode(film, FileFormat::Png).expect("encode a PNG");
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(folder)
        .join(format!("{name}.png"));
    if std::env::var("PRISM_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, png()).expect("write golden image");
        return;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with PRISM_BLESS=1 to create it)",
                path.display()
            )
        })
        .to_rgb8();
    assert_eq!(
        (expected.width(), expected.height()),
        (film.width, film.height),
        "{name}: size"
    );
    let actual = film.to_rgb8();
    let mut worst = (0u8, 0usize);
    let mut off = 0;
    for (i, (a, e)) in actual.iter().zip(expected.as_raw()).enumerate() {
        let d = a.abs_diff(*e);
        if d > 1 {
            off += 1;
        }
        if d > worst.0 {
            worst = (d, i);
        }
    }
    if off > 0 {
        let dump = std::env::temp_dir()
            .join(format!("prism-golden-{folder}-{name}.png").replace('/', "-"));
        let _ = std::fs::write(&dump, png());
        let px = worst.1 / 3;
        panic!(
            "{name}: {off} channels differ by more than 1 level; worst {} at pixel ({}, {}); actual image in {}",
            worst.0,
            px % film.width as usize,
            px / film.width as usize,
            dump.display()
        );
    }
}

/// `settings` changed to render `prepared`'s scene with the automatic camera
/// of SPEC 6, and its light when the scene has none: for the course's
/// include-only files, whose camera is the placeholder `0 0 0 ...`.
pub fn automatic_view(
    prepared: &prism_core::pipeline::Prepared,
    settings: prism_core::pipeline::RenderSettings,
) -> prism_core::pipeline::RenderSettings {
    use prism_core::render::mesh_view;
    let no_lights = prepared.scene().lights.is_empty();
    prism_core::pipeline::RenderSettings {
        camera: prism_core::pipeline::CameraChoice::Automatic,
        lights: no_lights.then(|| vec![mesh_view::auto_light()]),
        ..settings
    }
}

/// `prism explain`'s promise: the value it explains for every pixel is the
/// one the render stored there, bit for bit (and so is the 8-bit value).
pub fn assert_explained(
    prepared: &prism_core::pipeline::Prepared,
    film: &prism_core::render::Film,
) {
    let bytes = film.to_rgb8();
    for y in 0..film.height {
        for x in 0..film.width {
            let e = prepared.explain(x, y).expect("explain");
            let rendered = film.get(x, y);
            assert_eq!(
                e.color.to_array().map(f32::to_bits),
                rendered.to_array().map(f32::to_bits),
                "pixel {x},{y}: explained {} but rendered {}",
                e.color,
                rendered
            );
            let i = 3 * (y * film.width + x) as usize;
            assert_eq!(
                e.rgb8,
                [bytes[i], bytes[i + 1], bytes[i + 2]],
                "pixel {x},{y}"
            );
        }
    }
}
