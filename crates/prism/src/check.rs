//! `prism check FILE…`

use crate::cli::CheckArgs;
use crate::Failure;
use prism_core::reader::{load, LoadOptions, Loaded};
use prism_core::scene::Summary;
use prism_core::Severity;

pub fn run(args: &CheckArgs) -> Result<(), Failure> {
    let options = LoadOptions {
        strict: args.strict,
    };
    let mut failed = 0;
    for path in &args.files {
        let loaded = load(path, &options);
        print_diagnostics(&loaded);
        let warnings = loaded
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Warning)
            .count();
        match &loaded.result {
            Ok(scene) => {
                let s = Summary::of(scene);
                println!(
                    "{}: ok: {}, {} lights, {} materials, {} shapes ({} triangles){}",
                    path.display(),
                    scene.format.name(),
                    scene.lights.len(),
                    s.materials,
                    s.shape_count(),
                    s.triangles,
                    plural_warnings(warnings)
                );
            }
            Err(_) => {
                failed += 1;
                let errors = loaded.all_diagnostics().len() - warnings;
                println!(
                    "{}: refused: {} error{}{}",
                    path.display(),
                    errors,
                    if errors == 1 { "" } else { "s" },
                    plural_warnings(warnings)
                );
            }
        }
    }
    if failed > 0 {
        Err(Failure::BadInput)
    } else {
        Ok(())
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
        eprint!("{}", loaded.sources.render(d));
    }
}
