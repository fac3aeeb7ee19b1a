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
