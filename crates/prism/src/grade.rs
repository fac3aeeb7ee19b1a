//! `prism grade MANIFEST SUBMISSIONS [-o OUTDIR] [--threads N]`

use crate::cli::GradeArgs;
use crate::Failure;
use prism_diff::grade::{self, FlipCells, GradeError, GradeOptions, Outcome};
use prism_diff::html;
use std::time::Instant;

pub fn run(args: &GradeArgs) -> Result<(), Failure> {
    let started = Instant::now();
    let out = &args.output;
    std::fs::create_dir_all(out)
        .map_err(|e| Failure::Internal(format!("cannot make {}: {e}", out.display())))?;
    let options = GradeOptions {
        threads: args.threads,
        cache_dir: out.join("cache"),
        flip: match args.flip {
            crate::cli::FlipArg::Failing => FlipCells::Failing,
            crate::cli::FlipArg::All => FlipCells::All,
        },
    };
    let grades =
        grade::grade(&args.manifest, &args.submissions, &options).map_err(|e| match e {
            GradeError::Scenes(diagnostics) => {
                for d in diagnostics {
                    crate::stdio::err!("{d}");
                }
                crate::stdio::errln!(
                    "prism: error: no image was graded: fix the scenes above first"
                );
                Failure::BadInput
            }
            GradeError::Manifest(_) | GradeError::Submissions(..) => {
                crate::stdio::errln!("prism: error: {e}");
                Failure::BadInput
            }
            GradeError::Internal(m) => Failure::Internal(m),
        })?;
    for r in &grades.references {
        for w in &r.warnings {
            crate::stdio::err!("{w}");
        }
    }
    let files = [
        ("grades.csv", grade::csv(&grades)),
        ("totals.csv", grade::totals_csv(&grades)),
        ("report.html", html::report(&grades)),
    ];
    for (name, text) in &files {
        let path = out.join(name);
        grade::write_atomically(&path, text.as_bytes())
            .map_err(|e| Failure::Internal(format!("cannot write {}: {e}", path.display())))?;
    }
    let passed = grades
        .cells
        .iter()
        .filter(|c| c.outcome == Outcome::Pass)
        .count();
    let rendered = grades.references.iter().filter(|r| !r.from_cache).count();
    let suspects = |from_cache| {
        (grades.references.iter())
            .filter(|r| r.suspects_from_cache == Some(from_cache))
            .count()
    };
    crate::stdio::errln!(
        "{}: {} students × {} scenes, {} of {} images pass; {} references rendered, {} from the cache; attribution renders of {} scenes made, {} from the cache; {:.2} s",
        out.display(),
        grades.students.len(),
        grades.references.len(),
        passed,
        grades.cells.len(),
        rendered,
        grades.references.len() - rendered,
        suspects(false),
        suspects(true),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
