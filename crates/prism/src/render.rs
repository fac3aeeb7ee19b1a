//! `prism render [SCENE] [-o OUT] [options]`

use crate::check::print_diagnostics;
use crate::cli::RenderArgs;
use crate::Failure;
use indicatif::{ProgressBar, ProgressStyle};
use prism_core::geometry::World;
use prism_core::reader::{load, LoadOptions};
use prism_core::render::{self, default_scene, mesh_view, output, Aov, RenderOptions};
use prism_core::{Scene, SourceMap};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let started = Instant::now();
    let mut scene = load_scene(args)?;
    apply_overrides(&mut scene, args)?;
    let loaded_at = Instant::now();

    let options = render_options(args, &scene)?;
    let output_path = output_path(args);
    let world = World::build(&scene, args.time).map_err(|e| report(&e))?;
    crate::report_world(&world, args.strict)?;
    scene.release_geometry();
    let built_at = Instant::now();

    let bar = progress_bar(args, options.width as u64 * options.height as u64);
    let progress = |done: u64, _total: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let rendered = render::render(&scene, &world, &options, &progress).map_err(|e| report(&e))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let rendered_at = Instant::now();

    output::write(&output_path, &rendered.image)
        .map_err(|e| Failure::Internal(format!("cannot write {}: {e}", output_path.display())))?;
    if let (Some(aov), Some(film)) = (options.aov, &rendered.aov) {
        let path = aov_path(&output_path, args.aov.as_deref().unwrap_or("aov"));
        output::write_aov(&path, film, aov)
            .map_err(|e| Failure::Internal(format!("cannot write {}: {e}", path.display())))?;
    }
    if !args.quiet {
        let s = rendered.stats;
        let secs = (rendered_at - built_at).as_secs_f64();
        eprintln!(
            "{}: {}×{} in {:.3} s (load {:.3} s, build {:.3} s, render {:.3} s); rays: {} camera, {} shadow, {} reflected, {} transmitted; {:.2} Mrays/s",
            output_path.display(),
            options.width,
            options.height,
            started.elapsed().as_secs_f64(),
            (loaded_at - started).as_secs_f64(),
            (built_at - loaded_at).as_secs_f64(),
            secs,
            s.camera,
            s.shadow,
            s.reflected,
            s.transmitted,
            s.total() as f64 / secs.max(1e-9) / 1e6
        );
    }
    Ok(())
}

fn load_scene(args: &RenderArgs) -> Result<Scene, Failure> {
    let Some(path) = &args.scene else {
        return Ok(default_scene::default_scene());
    };
    let loaded = load(
        path,
        &LoadOptions {
            strict: args.strict,
        },
    );
    print_diagnostics(&loaded);
    let mut scene = loaded.result.map_err(|_| Failure::BadInput)?;
    // A mesh rendered on its own gets the light of SPEC 6 (the camera is
    // made by the renderer from the bounding box when the scene has none).
    if scene.format.is_mesh() && scene.lights.is_empty() {
        scene.lights.push(mesh_view::auto_light());
    }
    Ok(scene)
}

fn apply_overrides(scene: &mut Scene, args: &RenderArgs) -> Result<(), Failure> {
    if let Some(text) = &args.camera {
        scene.camera = Some(mesh_view::parse_camera(text).map_err(bad_option)?);
    }
    if !args.light.is_empty() {
        scene.lights = args
            .light
            .iter()
            .map(|l| mesh_view::parse_light(l))
            .collect::<Result<_, _>>()
            .map_err(bad_option)?;
    }
    Ok(())
}

fn render_options(args: &RenderArgs, scene: &Scene) -> Result<RenderOptions, Failure> {
    let (own_w, own_h) = scene.resolution.unwrap_or((640, 480));
    let aov = args
        .aov
        .as_deref()
        .map(Aov::parse)
        .transpose()
        .map_err(bad_option)?;
    let options = RenderOptions {
        width: args.width.unwrap_or(own_w),
        height: args.height.unwrap_or(own_h),
        samples: args.samples,
        depth: args.depth,
        cutoff: args.cutoff,
        shadows: !args.no_shadows,
        light_samples: args.light_samples,
        threads: args.threads,
        aov,
        ..RenderOptions::default()
    };
    options.validate().map_err(|e| report(&e))?;
    Ok(options)
}

fn output_path(args: &RenderArgs) -> PathBuf {
    match (&args.output, &args.scene) {
        (Some(o), _) => o.clone(),
        (None, Some(scene)) => PathBuf::from(
            scene
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "prism".into()),
        )
        .with_extension("png"),
        (None, None) => PathBuf::from("prism.png"),
    }
}

/// `out.png` + `depth` -> `out.depth.png`.
fn aov_path(output: &Path, aov: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = output
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    output.with_file_name(format!("{stem}.{aov}.{ext}"))
}

fn progress_bar(args: &RenderArgs, pixels: u64) -> Option<ProgressBar> {
    if args.quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(pixels);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed} (eta {eta})")
    {
        bar.set_style(style);
    }
    Some(bar)
}

fn bad_option(message: String) -> Failure {
    eprintln!("prism: error: {message}");
    Failure::BadInput
}

/// Prints a diagnostic that has no source file of its own (render-time
/// errors: camera, options).
fn report(d: &prism_core::Diagnostic) -> Failure {
    eprint!("{}", SourceMap::default().render(d));
    Failure::BadInput
}
