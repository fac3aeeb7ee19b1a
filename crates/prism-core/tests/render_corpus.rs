//! Renders every loadable scene of the public course corpus (`.ray`, at
//! 32×24) and of the SPD NFF set (32×32) with the default depth, on a thread
//! with a time limit: no panic, no hang, and no NaN or infinite value in the
//! linear film. Files that do not load are skipped (tests/corpus.rs checks
//! how they fail); include-only files whose camera is the placeholder
//! `0 0 0 ...` are rendered with the automatic camera instead. Prints one line per file and a summary table; run with
//! `cargo test --test render_corpus -- --nocapture` to see it.

mod common;

use common::corpus;

use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::render::{CameraRays, Control};
use prism_core::Error;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A scene that takes longer than this (load + build + render, debug
/// profile) counts as a hang.
const PER_SCENE_LIMIT: Duration = Duration::from_secs(60);

/// What happened to one file.
#[derive(Clone, Debug, PartialEq)]
enum Outcome {
    /// Rendered; every film value finite.
    Rendered,
    /// The file's own camera is unusable (the course's include-only files
    /// carry `#camera 0 0 0 0 0 0 0 0 0 0`): rendered with the automatic
    /// camera and light of SPEC 6 instead; every film value finite.
    RenderedAutoCamera,
    /// Did not load (tests/corpus.rs covers why).
    Unloadable,
    /// Loaded, but the world or the render refused it with this message.
    Refused(String),
    /// Rendered, but this many film channels are NaN or infinite.
    NonFinite(usize),
    Panic(String),
    Hang,
}

/// The image size for a file: SPD scenes are square.
fn size_for(path: &Path) -> (u32, u32) {
    if path
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("nff"))
    {
        (32, 32)
    } else {
        (32, 24)
    }
}

fn render_file(path: &Path) -> Outcome {
    let input = SceneInput::path(path);
    let (width, height) = size_for(path);
    let settings = RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    };
    let prepared = match Prepared::new(&input, &settings) {
        Ok(p) => p,
        Err(Error::Scene { .. }) => return Outcome::Unloadable,
        Err(e) => return Outcome::Refused(e.to_string()),
    };
    let own_camera_usable =
        (prepared.scene().camera).is_none_or(|c| CameraRays::new(&c, width, height).is_ok());
    let rendered = if own_camera_usable {
        prepared.render(&Control::default())
    } else {
        let automatic = common::automatic_view(&prepared, settings);
        Prepared::new(&input, &automatic).and_then(|p| p.render(&Control::default()))
    };
    match rendered {
        Ok(out) => {
            let bad = out
                .image
                .pixels
                .iter()
                .flat_map(|c| c.to_array())
                .filter(|v| !v.is_finite())
                .count();
            match (bad, own_camera_usable) {
                (0, true) => Outcome::Rendered,
                (0, false) => Outcome::RenderedAutoCamera,
                _ => Outcome::NonFinite(bad),
            }
        }
        Err(e) => Outcome::Refused(e.to_string()),
    }
}

/// `render_file` on its own thread, given up after `PER_SCENE_LIMIT`.
fn outcome(path: &Path) -> (Outcome, Duration) {
    let (tx, rx) = mpsc::channel();
    let p = path.to_path_buf();
    let started = Instant::now();
    std::thread::Builder::new()
        .stack_size(16 << 20)
        .spawn(move || {
            let result = std::panic::catch_unwind(|| render_file(&p));
            let _ = tx.send(result);
        })
        .expect("spawn render thread");
    let o = match rx.recv_timeout(PER_SCENE_LIMIT) {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => Outcome::Panic(
            e.downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default(),
        ),
        Err(_) => Outcome::Hang,
    };
    (o, started.elapsed())
}

fn label(o: &Outcome) -> &'static str {
    match o {
        Outcome::Rendered => "rendered",
        Outcome::RenderedAutoCamera => "rendered-auto-camera",
        Outcome::Unloadable => "skipped-unloadable",
        Outcome::Refused(_) => "refused-at-render",
        Outcome::NonFinite(_) => "NON-FINITE",
        Outcome::Panic(_) => "PANIC",
        Outcome::Hang => "HANG",
    }
}

#[test]
fn every_loadable_scene_renders_finite_pixels() {
    let (files, base) = corpus();
    let total = Instant::now();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    println!("\n{:<20} {:>8}  file", "outcome", "ms");
    for f in &files {
        let f = f.canonicalize().unwrap();
        let name = f.strip_prefix(&base).unwrap().display().to_string();
        let (o, took) = outcome(&f);
        let detail = match &o {
            Outcome::Refused(m) | Outcome::Panic(m) => format!(": {m}"),
            Outcome::NonFinite(n) => format!(": {n} channels"),
            _ => String::new(),
        };
        println!("{:<20} {:>8}  {name}{detail}", label(&o), took.as_millis());
        *counts.entry(label(&o)).or_default() += 1;
        if took > slowest.0 {
            slowest = (took, name.clone());
        }
        match &o {
            Outcome::Rendered | Outcome::RenderedAutoCamera | Outcome::Unloadable => {}
            _ => failures.push(format!("{name}: {}{detail}", label(&o))),
        }
        if o == Outcome::Hang {
            break; // the stuck thread keeps a core busy; stop here
        }
    }
    println!("\n{:<20} {:>5}", "outcome", "files");
    for (k, n) in &counts {
        println!("{k:<20} {n:>5}");
    }
    println!(
        "total {:.1} s, slowest {} ms: {}",
        total.elapsed().as_secs_f64(),
        slowest.0.as_millis(),
        slowest.1
    );
    assert!(
        counts.get("rendered").copied().unwrap_or(0) > 290,
        "too few scenes rendered: {counts:?}"
    );
    assert!(
        failures.is_empty(),
        "{} scenes failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
