//! Walks every scene file of the public course corpus and the SPD NFF files
//! (`../shared/scenes/`): no panic, no hang, and each file's outcome
//! (loaded / warned / refused, with its first diagnostic) equal to the
//! expectations in `tests/corpus_expected.tsv`. Prints the table.
//!
//! Regenerate the expectations deliberately with `PRISM_BLESS=1` and review
//! the diff: every refused file must be one whose include or texture is
//! missing, or one PROVENANCE.md lists as defective, refused at its real
//! problem.

mod common;

use common::corpus;

use prism_core::reader::{load, LoadOptions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// A file that takes longer than this to load counts as a hang.
const PER_FILE_LIMIT: Duration = Duration::from_secs(30);

#[derive(Clone, Debug, PartialEq, Eq)]
struct Outcome {
    status: &'static str,
    /// First diagnostic's first line with the path made relative.
    first: String,
}

fn outcome(path: &Path, base: &Path) -> Outcome {
    let (tx, rx) = mpsc::channel();
    let p = path.to_path_buf();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let result = std::panic::catch_unwind(|| {
                let loaded = load(&p, &LoadOptions::default());
                let first = loaded
                    .all_diagnostics()
                    .first()
                    .map(|d| {
                        loaded
                            .sources
                            .render(d)
                            .lines()
                            .next()
                            .unwrap_or("")
                            .to_string()
                    })
                    .unwrap_or_default();
                let status = match (&loaded.result, loaded.diagnostics.is_empty()) {
                    (Err(_), _) => "refused",
                    (Ok(_), true) => "loaded",
                    (Ok(_), false) => "warned",
                };
                (status, first)
            });
            let _ = tx.send(result);
        })
        .expect("spawn loader thread");
    let base_s = format!("{}/", base.display());
    match rx.recv_timeout(PER_FILE_LIMIT) {
        Ok(Ok((status, first))) => Outcome {
            status,
            first: first.replace(&base_s, ""),
        },
        Ok(Err(_)) => Outcome {
            status: "PANIC",
            first: String::new(),
        },
        Err(_) => Outcome {
            status: "HANG",
            first: String::new(),
        },
    }
}

fn expected_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus_expected.tsv")
}

fn read_expected() -> BTreeMap<String, Outcome> {
    let text = std::fs::read_to_string(expected_path()).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .filter_map(|l| {
            let mut f = l.splitn(3, '\t');
            let name = f.next()?.to_string();
            let status = match f.next()? {
                "loaded" => "loaded",
                "warned" => "warned",
                "refused" => "refused",
                _ => return None,
            };
            let first = f.next().unwrap_or("").to_string();
            Some((name, Outcome { status, first }))
        })
        .collect()
}

#[test]
fn corpus_loads_as_expected() {
    let (files, base) = corpus();
    let mut got = BTreeMap::new();
    for f in &files {
        let f = f.canonicalize().unwrap();
        let name = f.strip_prefix(&base).unwrap().display().to_string();
        got.insert(name, outcome(&f, &base));
    }
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for o in got.values() {
        *counts.entry(o.status).or_default() += 1;
    }
    println!("\ncorpus: {} files", got.len());
    println!("{:<10} {:>5}", "outcome", "files");
    for (k, n) in &counts {
        println!("{k:<10} {n:>5}");
    }
    if std::env::var_os("PRISM_BLESS").is_some() {
        let mut text = String::from(
            "# file\toutcome\tfirst diagnostic (regenerate with PRISM_BLESS=1, review the diff)\n",
        );
        for (name, o) in &got {
            text.push_str(&format!("{name}\t{}\t{}\n", o.status, o.first));
        }
        std::fs::write(expected_path(), text).unwrap();
        return;
    }
    let expected = read_expected();
    let mut regressions = Vec::new();
    for (name, o) in &got {
        if o.status == "PANIC" || o.status == "HANG" {
            regressions.push(format!("{name}: {}", o.status));
            continue;
        }
        match expected.get(name) {
            Some(e) if e == o => {}
            Some(e) => regressions.push(format!(
                "{name}: expected {} `{}`, got {} `{}`",
                e.status, e.first, o.status, o.first
            )),
            None => regressions.push(format!(
                "{name}: not in corpus_expected.tsv (got {})",
                o.status
            )),
        }
    }
    assert!(
        regressions.is_empty(),
        "{} files differ from tests/corpus_expected.tsv:\n{}",
        regressions.len(),
        regressions.join("\n")
    );
}
