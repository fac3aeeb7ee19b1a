//! Property tests: random and mutated scene text fed to every reader gives
//! diagnostics, never a panic or a hang.

mod common;

use common::shared;

use prism_core::reader::{load_source, LoadOptions};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// One real file per reader, as the seed for mutations.
fn seeds() -> Vec<(PathBuf, Vec<u8>)> {
    let s = shared();
    [
        "scenes/public/szhang37__Homework3/test.ray",
        "scenes/public/szhang37__Homework3/ch.ray",
        "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/_lens.ray",
        "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/test.ray",
        "scenes/public/amm4yv__RayTracer/triangle_sphere.ray",
        "scenes/public/xiawang__CS155Project2-Ray-Tracing/Tests2/04.test_reflection.ray",
        "scenes/public/xiawang__CS155Project2-Ray-Tracing/Tests2/06.test_transform_refraction.ray",
        "scenes/spd/nff/gears.nff",
        "scenes/spd/nff/sample.nff",
        "models/cornell/CornellBox-Original.obj",
        "models/bunny/bun_zipper_res4.ply",
    ]
    .iter()
    .filter_map(|p| {
        let path = s.join(p);
        let bytes = std::fs::read(&path).ok()?;
        // Big seeds are cut: the mutations matter, not the length.
        Some((path, bytes.into_iter().take(64 * 1024).collect()))
    })
    .collect()
}

const WORDS: &[&str] = &[
    "#camera",
    "#light_point",
    "#light_spot",
    "#light_dir",
    "#light_sphere",
    "#material",
    "#material_num",
    "#vertex",
    "#vertex_num",
    "#shape_sphere",
    "#shape_triangle",
    "#shape_triangles",
    "#shape_box",
    "#shape_cone",
    "#shape_cylinder",
    "#shape_torus",
    "#group_begin",
    "#group_end",
    "#static_affine",
    "#shape_list_begin",
    "#shape_list_end",
    "#shape_union",
    "#shape_difference",
    "#ray_file",
    "#ray_file_instance",
    "#joint_begin",
    "#key_file",
    "#version",
    "HMCCS155FALL2005",
    "#sphere",
    "#triangle",
    "#rayfile_end",
    "--",
    "-m",
    "-n",
    "-t",
    "//",
    "/*",
    "*/",
    "!x!",
    "v",
    "f",
    "p",
    "pp",
    "c",
    "s",
    "l",
    "b",
    "from",
    "angle",
    "resolution",
    "vn",
    "vt",
    "usemtl",
    "element",
    "property",
    "end_header",
    "0",
    "1",
    "-1",
    "4000000000",
    "1e308",
    "-0",
    "nan",
    "inf",
    "0.5",
    "\n",
    " ",
    "\r\n",
];

/// Loads in a thread so a hang fails the test instead of stalling it.
fn load_bounded(path: &Path, bytes: Vec<u8>) {
    let (tx, rx) = mpsc::channel();
    let p = path.to_path_buf();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let ok = std::panic::catch_unwind(|| {
                let l = load_source(&p, bytes, &LoadOptions::default());
                for d in l.all_diagnostics() {
                    let _ = l.sources.render(d);
                }
            })
            .is_ok();
            let _ = tx.send(ok);
        })
        .unwrap();
    match rx.recv_timeout(Duration::from_secs(20)) {
        Ok(true) => {}
        Ok(false) => panic!("reader panicked on mutated {}", path.display()),
        Err(_) => panic!("reader hung on mutated {}", path.display()),
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, usize),
    Flip(usize, u8),
    Truncate(usize),
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let n = bytes.len().max(1);
        match *e {
            Edit::Delete(at, len) => {
                let at = at % n;
                let end = (at + len % 64).min(bytes.len());
                if at < end {
                    bytes.drain(at..end);
                }
            }
            Edit::Insert(at, word) => {
                let at = (at % n).min(bytes.len());
                let w = WORDS[word % WORDS.len()].as_bytes();
                let mut ins = vec![b' '];
                ins.extend_from_slice(w);
                ins.push(b' ');
                bytes.splice(at..at, ins);
            }
            Edit::Flip(at, b) => {
                if !bytes.is_empty() {
                    let at = at % bytes.len();
                    bytes[at] = b;
                }
            }
            Edit::Truncate(at) => bytes.truncate(at % n),
        }
    }
    bytes
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(a, l)| Edit::Delete(a, l)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, w)| Edit::Insert(a, w)),
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Edit::Flip(a, b)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_real_files_never_panic(seed in any::<usize>(), edits in prop::collection::vec(edit(), 1..8)) {
        let seeds = seeds();
        prop_assume!(!seeds.is_empty());
        let (path, bytes) = &seeds[seed % seeds.len()];
        load_bounded(path, apply(bytes.clone(), &edits));
    }

    #[test]
    fn random_token_soup_never_panics(words in prop::collection::vec(0..WORDS.len(), 0..200), header in 0usize..5) {
        let head = ["", "#version HMCCS155FALL2005\n", "v\nfrom 0 0 1\nat 0 0 0\n", "ply\nformat ascii 1.0\n", "#material_num 1\n"][header];
        let mut text = head.to_string();
        for w in words {
            text.push_str(WORDS[w]);
            text.push(' ');
        }
        let dir = std::env::temp_dir();
        load_bounded(&dir.join("soup.ray"), text.into_bytes());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2048), ext in 0usize..4) {
        let name = ["x.ray", "x.nff", "x.obj", "x.ply"][ext];
        load_bounded(&std::env::temp_dir().join(name), bytes);
    }
}
