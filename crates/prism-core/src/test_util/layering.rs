//! The crate's top-level modules form layers: each may name (as
//! `crate::module…`) only itself and the modules below it, so their
//! dependencies are acyclic. The order is written once, in [`LAYERS`]; a new
//! top-level module of `lib.rs` fails the test until it is given its place.
//!
//! Only `crate::` paths are seen (comments left out); a submodule's `super`
//! paths stay inside its own top-level module.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The top-level modules, lowest first: a module may use the ones before it.
const LAYERS: &[&str] = &[
    "test_util",   // helpers for the unit tests, uses nothing
    "clock",       // the pipeline's stopwatch (none on wasm32-unknown-unknown), uses nothing
    "diagnostics", // source positions and messages
    "error",       // the library's error, over diagnostics
    "scene",       // the scene model
    "kernels",     // Ray, Aabb, Möller–Trumbore, SIMD kernels, CPU detection, huge pages
    "accel",       // the BVH and its traversals, over kernels
    "geometry",    // shapes and the world, over kernels and accel
    "reader",      // the scene-file readers
    "render",      // the renderer
    "pipeline",    // load, build, render: the one way in
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The modules `lib.rs` declares (`mod x;` with any visibility).
fn declared_modules(lib: &str) -> Vec<String> {
    lib.lines()
        .map(|l| strip_comment(l).trim())
        .map(|l| l.strip_prefix("#[cfg(test)]").unwrap_or(l).trim())
        .filter_map(|l| {
            let l = if let Some(rest) = l.strip_prefix("pub") {
                let rest = rest.trim_start();
                match rest.strip_prefix('(') {
                    Some(r) => r.split_once(')')?.1.trim_start(),
                    None => rest,
                }
            } else {
                l
            };
            let name = l.strip_prefix("mod ")?.strip_suffix(';')?.trim();
            Some(name.to_string())
        })
        .collect()
}

fn strip_comment(line: &str) -> &str {
    line.find("//").map_or(line, |at| &line[..at])
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The first segments of the `crate::` paths in `text` (comments left
/// out), `crate::{a::x, b}` giving `a` and `b`.
fn crate_paths(text: &str) -> BTreeSet<String> {
    let code: String = text
        .lines()
        .map(strip_comment)
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().next_back();
        let after = &rest[at + "crate::".len()..];
        rest = after;
        if before.is_some_and(is_ident) {
            continue; // e.g. `my_crate::`
        }
        let after = after.trim_start();
        if let Some(group) = after.strip_prefix('{') {
            let (mut depth, mut expecting) = (1, true);
            let mut chars = group.char_indices().peekable();
            while let Some((i, c)) = chars.next() {
                match c {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    ',' if depth == 1 => expecting = true,
                    c if expecting && is_ident(c) => {
                        let end = group[i..]
                            .find(|c| !is_ident(c))
                            .map_or(group.len(), |e| i + e);
                        out.insert(group[i..end].to_string());
                        expecting = false;
                        while chars.peek().is_some_and(|&(j, _)| j < end) {
                            chars.next();
                        }
                    }
                    _ => {}
                }
            }
        } else {
            let end = after.find(|c| !is_ident(c)).unwrap_or(after.len());
            if end > 0 {
                out.insert(after[..end].to_string());
            }
        }
    }
    out
}

/// Every `.rs` file of top-level module `name`: `src/name.rs` and all
/// under `src/name/`.
fn module_files(name: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let file = src().join(format!("{name}.rs"));
    if file.is_file() {
        files.push(file);
    }
    let mut stack = vec![src().join(name)];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for path in entries.map(|e| e.unwrap().path()) {
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|x| x == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn crate_paths_are_found_in_code_and_groups_but_not_in_comments() {
    // Spelt `CRATE` here so that this file's own scan does not see them.
    let text = "use CRATE::{accel::Bvh, kernels::{simd::LANES, Ray}};\n\
                use CRATE::{\n    scene::Node,\n    diagnostics,\n};\n\
                // CRATE::render is only mentioned\n\
                let n = CRATE::reader::load(p); //! CRATE::pipeline\n\
                let m = other_CRATE::geometry::X;"
        .replace("CRATE", "crate");
    let found: Vec<String> = crate_paths(&text).into_iter().collect();
    assert_eq!(
        found,
        ["accel", "diagnostics", "kernels", "reader", "scene"].map(String::from)
    );
}

#[test]
fn top_level_modules_use_only_the_layers_below_them() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).expect("read src/lib.rs");
    let declared = declared_modules(&lib);
    for m in &declared {
        assert!(
            LAYERS.contains(&m.as_str()),
            "module `{m}` of lib.rs has no place in test_util::layering::LAYERS: add it above \
             the modules it uses and below the ones that use it"
        );
    }
    for m in LAYERS {
        assert!(
            declared.iter().any(|d| d == m),
            "LAYERS lists `{m}`, which lib.rs does not declare"
        );
    }
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut violations = Vec::new();
    let mut edges = BTreeSet::new();
    for (level, module) in LAYERS.iter().enumerate() {
        let files = module_files(module);
        assert!(!files.is_empty(), "no sources for module `{module}`");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for used in crate_paths(&text) {
                let Some(used_level) = rank(&used) else {
                    continue; // a root item such as `crate::Scene`
                };
                if used_level == level {
                    continue;
                }
                edges.insert((module.to_string(), used.clone()));
                if used_level > level {
                    violations.push(format!(
                        "{}: `{module}` uses `crate::{used}`, which is above it",
                        file.strip_prefix(src()).unwrap_or(&file).display()
                    ));
                }
            }
        }
    }
    assert!(
        violations.is_empty(),
        "the layers are, lowest first, {LAYERS:?}:\n{}",
        violations.join("\n")
    );
    // The scan sees the edges the layers are about.
    for (from, to) in [
        ("accel", "kernels"),
        ("geometry", "kernels"),
        ("geometry", "accel"),
    ] {
        assert!(
            edges.contains(&(from.to_string(), to.to_string())),
            "expected `{from}` to use `{to}`; edges found: {edges:?}"
        );
    }
}
