//! `prism check FILE…`: every check `prism render` makes before it renders
//! (the load, the options, the camera, the world build), one summary line
//! per file whatever happened to the others.

use crate::cli::CheckArgs;
use crate::stdio::{err, outln};
use crate::Failure;
use prism_core::pipeline::{Prepared, RenderSettings};
use prism_core::reader::{load, LoadOptions, Loaded};
use prism_core::scene::Summary;
use prism_core::{Error, Severity};
use std::path::Path;

pub fn run(args: &CheckArgs) -> Result<(), Failure> {
    let options = LoadOptions {
        strict: args.strict,
        max_file_bytes: args.max_input_size,
    };
    let settings = RenderSettings {
        strict: args.strict,
        ..RenderSettings::default()
    };
    let mut failed = 0;
    for path in &args.files {
        // A bug met in one file (the panic hook has printed it) is that
        // file's failure; the others are still checked.
        let checked = std::panic::catch_unwind(|| check_one(path, &options, &settings));
        match checked {
            Ok(Ok(true)) => {}
            Ok(Ok(false)) => failed += 1,
            Ok(Err(e)) => return Err(e),
            Err(_) => {
                failed += 1;
                outln!("{}: refused: internal error", path.display())?;
            }
        }
    }
    if failed > 0 {
        Err(Failure::BadInput)
    } else {
        Ok(())
    }
}

/// Checks one file and prints its diagnostics and summary line; whether
/// it passed.
fn check_one(
    path: &Path,
    options: &LoadOptions,
    settings: &RenderSettings,
) -> Result<bool, Failure> {
    let loaded = load(path, options);
    print_diagnostics(&loaded);
    let mut warnings = loaded
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Warning)
        .count();
    let mut errors = loaded.all_diagnostics().len() - warnings;
    let Loaded {
        result, sources, ..
    } = loaded;
    let verdict = match result {
        Ok(scene) => {
            let s = Summary::of(&scene);
            let line = format!(
                "ok: {}, {} lights, {} materials, {} shapes ({} triangles)",
                scene.format.name(),
                scene.lights.len(),
                s.materials,
                s.shape_count(),
                s.triangles,
            );
            let prepared =
                Prepared::from_scene(scene, settings).and_then(|p| p.validate().map(|()| p));
            match prepared {
                Ok(prepared) => {
                    for d in prepared.diagnostics() {
                        err!("{}", sources.render(d));
                        warnings += 1;
                    }
                    Some(line)
                }
                Err(Error::Scene { diagnostics, .. }) => {
                    for d in &diagnostics {
                        err!("{}", sources.render(d));
                    }
                    errors += diagnostics.len();
                    None
                }
                Err(e) => {
                    err!("{}: {e}\n", path.display());
                    errors += 1;
                    None
                }
            }
        }
        Err(_) => None,
    };
    match verdict {
        Some(line) => {
            outln!("{}: {line}{}", path.display(), plural_warnings(warnings))?;
            Ok(true)
        }
        None => {
            outln!(
                "{}: refused: {} error{}{}",
                path.display(),
                errors,
                if errors == 1 { "" } else { "s" },
                plural_warnings(warnings)
            )?;
            Ok(false)
        }
    }
}

fn plural_warnings(n: usize) -> String {
    match n {
        0 => String::new(),
        1 => ", 1 warning".into(),
        n => format!(", {n} warnings"),
    }
}

/// Prints every diagnostic of a load to standard error.
pub fn print_diagnostics(loaded: &Loaded) {
    for d in loaded.all_diagnostics() {
        err!("{}", loaded.sources.render(d));
    }
}
