//! `prism render [SCENE] [-o OUT] [options]`

use crate::cli::{RenderArgs, RenderOptionArgs};
use crate::stdio::{err, errln};
use crate::view_args::{parse_camera, parse_light};
use crate::write::Output;
use crate::{signals, Failure};
use indicatif::{ProgressBar, ProgressStyle};
use prism_core::pipeline::{CameraChoice, Prepared, RenderSettings, SceneInput};
use prism_core::render::{Aov, CancelToken, Control, Execution};
use prism_core::{Diagnostic, Error, SourceMap};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let started = Instant::now();
    let aov = args
        .aov
        .as_deref()
        .map(Aov::parse)
        .transpose()
        .map_err(bad_option)?;
    let settings = RenderSettings {
        aov,
        ..settings(&args.options)?
    };
    let cancel = CancelToken::new();
    signals::install(cancel.clone())
        .map_err(|e| Failure::Internal(format!("cannot watch for Ctrl-C: {e}")))?;
    // The outputs are checked (and their temporary files created) before
    // the scene is read, so a bad `-o` costs no render.
    let output_path = output_path(args);
    let output = Output::open(&output_path).map_err(bad_option)?;
    let aov_output = match settings.aov {
        Some(aov) => Some(Output::open(&aov_path(&output_path, aov.name())).map_err(bad_option)?),
        None => None,
    };
    let input = match &args.scene {
        Some(path) => SceneInput::path(path),
        None => SceneInput::Builtin,
    };
    let prepared = Prepared::new(&input, &settings).map_err(report)?;
    print_all(prepared.diagnostics(), prepared.sources());
    let options = prepared.options();

    let bar = progress_bar(args, options.width as u64 * options.height as u64);
    let progress = |done: u64, _total: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let control = Control {
        progress: &progress,
        cancel: Some(&cancel),
    };
    let rendered = prepared.render(&control).map_err(report)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let cannot = |path: &Path, e: std::io::Error| {
        Failure::Internal(format!("cannot write {}: {e}", path.display()))
    };
    if let (Some((aov, film)), Some(out)) = (&rendered.aov, aov_output) {
        let path = out.path().to_path_buf();
        out.write_aov(film, *aov).map_err(|e| cannot(&path, e))?;
    }
    output
        .write_image(&rendered.image)
        .map_err(|e| cannot(&output_path, e))?;
    if !args.quiet {
        let s = rendered.stats;
        let t = rendered.timings;
        let secs = t.render.as_secs_f64();
        errln!(
            "{}: {}×{} in {:.3} s (load {:.3} s, build {:.3} s, render {:.3} s); rays: {} camera, {} shadow, {} reflected, {} transmitted; {:.2} Mrays/s",
            output_path.display(),
            options.width,
            options.height,
            started.elapsed().as_secs_f64(),
            t.load.as_secs_f64(),
            t.build.as_secs_f64(),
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

/// The command line's options as the library's settings; bad `--camera`
/// or `--light` strings are reported here.
pub fn settings(args: &RenderOptionArgs) -> Result<RenderSettings, Failure> {
    let camera = match &args.camera {
        Some(text) => CameraChoice::Given(parse_camera(text).map_err(bad_option)?),
        None => CameraChoice::Scene,
    };
    let lights = if args.light.is_empty() {
        None
    } else {
        Some(
            args.light
                .iter()
                .map(|l| parse_light(l))
                .collect::<Result<_, _>>()
                .map_err(bad_option)?,
        )
    };
    Ok(RenderSettings {
        width: args.width,
        height: args.height,
        samples: args.samples,
        depth: args.depth,
        cutoff: args.cutoff,
        shadows: !args.no_shadows,
        light_samples: args.light_samples,
        time: args.time,
        camera,
        lights,
        strict: args.strict,
        max_input_bytes: args.max_input_size,
        execution: Execution::Pool {
            threads: args.threads,
        },
        ..RenderSettings::default()
    })
}

/// Prints the load's warnings, in file order.
pub fn print_all(diagnostics: &[Diagnostic], sources: &SourceMap) {
    for d in diagnostics {
        err!("{}", sources.render(d));
    }
}

/// Prints a failed load or render as the user should see it; bad input
/// (the scene, an option) exits 2, anything else 1.
pub fn report(e: Error) -> Failure {
    match e {
        Error::Scene {
            diagnostics,
            sources,
        } => {
            print_all(&diagnostics, &sources);
            Failure::BadInput
        }
        Error::Render { .. } => {
            errln!("prism: {e}");
            Failure::BadInput
        }
        Error::Cancelled | Error::Io(_) => Failure::Internal(e.to_string()),
    }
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

pub fn bad_option(message: String) -> Failure {
    errln!("prism: error: {message}");
    Failure::BadInput
}
