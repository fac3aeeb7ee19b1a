//! The library's one entry point (`prism_core::pipeline`): scenes read
//! from memory give the bytes they give from disk, renders run on the
//! caller's thread without a large stack, cancellation returns an error
//! and no image, and input errors keep their file, line and column.

use prism_core::pipeline::{render_scene, Prepared, RenderSettings, SceneInput};
use prism_core::reader::{DiskFiles, MemoryFiles};
use prism_core::render::output::{encode, FileFormat};
use prism_core::render::{CancelToken, Control, Execution, Film, Region};
use prism_core::scene::Color;
use prism_core::{Error, Severity};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// A dialect c scene that includes a textured floor from a sub-folder and
/// an OBJ box whose material comes from its MTL library.
const MAIN: &str = "
#camera 0 3 6  0 -0.447214 -0.894427  0 0.894427 -0.447214  0.8
#light_dir 0.3 0.3 0.3  1 1 1  1 1 1  -0.5 -1 -0.5
#ray_file parts/floor.ray
#ray_file models/box.obj
#ray_file_instance 0
#ray_file_instance 1
";

const FLOOR: &str = "
#camera 0 0 0  0 0 0  0 0 0  0
#texture checker.png
#material 0 0 0  0.3 0.3 0.3  0.9 0.9 0.9  0 0 0 1  0 0 0  1  0  !floor!
#vertex -3 0 3  0 1 0  0 1
#vertex 3 0 3  0 1 0  1 1
#vertex 3 0 -3  0 1 0  1 0
#vertex -3 0 -3  0 1 0  0 0
#shape_triangles 0
  #shape_list_begin
    #shape_triangle 0 1 2
    #shape_triangle 0 2 3
  #shape_list_end
";

const BOX_OBJ: &str = "mtllib box.mtl
usemtl red
v -0.5 0 -0.5
v 0.5 0 -0.5
v 0.5 1 -0.5
v -0.5 1 -0.5
v -0.5 0 0.5
v 0.5 0 0.5
v 0.5 1 0.5
v -0.5 1 0.5
f 5 6 7 8
f 2 1 4 3
f 4 8 7 3
f 1 2 6 5
f 2 3 7 6
f 1 5 8 4
";

const BOX_MTL: &str = "newmtl red
Ka 0.2 0.05 0.05
Kd 0.8 0.1 0.1
Ks 0.3 0.3 0.3
Ns 20
";

/// A 4×4 checker of blue and yellow texels, as PNG bytes.
fn checker_png() -> Vec<u8> {
    let pixels = (0..16)
        .map(|i| {
            if (i % 4 + i / 4) % 2 == 0 {
                Color::new(0.1, 0.2, 0.9)
            } else {
                Color::new(0.9, 0.8, 0.1)
            }
        })
        .collect();
    let film = Film {
        width: 4,
        height: 4,
        pixels,
    };
    encode(&film, FileFormat::Png).unwrap()
}

fn scene_files() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("parts/floor.ray", FLOOR.as_bytes().to_vec()),
        ("parts/checker.png", checker_png()),
        ("models/box.obj", BOX_OBJ.as_bytes().to_vec()),
        ("models/box.mtl", BOX_MTL.as_bytes().to_vec()),
    ]
}

fn small(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    }
}

#[test]
fn a_scene_in_memory_renders_the_bytes_it_renders_from_disk() {
    let mut memory = MemoryFiles::new();
    for (name, bytes) in scene_files() {
        memory.insert(name, bytes);
    }
    let settings = small(96, 72);
    let from_memory = render_scene(
        &SceneInput::text("main.ray", MAIN.as_bytes(), memory),
        &settings,
        &Control::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        from_memory.diagnostics.is_empty(),
        "{:?}",
        from_memory.diagnostics
    );

    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in scene_files() {
        let path = dir.path().join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    std::fs::write(dir.path().join("main.ray"), MAIN).unwrap();
    let from_disk = render_scene(
        &SceneInput::path(dir.path().join("main.ray")),
        &settings,
        &Control::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(from_memory.rgb8, from_disk.rgb8);

    // The texture, the included floor and the OBJ box all show: blue and
    // yellow texels on the floor, the MTL's red on the box.
    let rgb: Vec<u32> = from_memory.rgb8.iter().copied().map(u32::from).collect();
    let has = |f: &dyn Fn(&[u32]) -> bool| rgb.chunks_exact(3).any(f);
    assert!(
        has(&|p| p[2] > 2 * p[0].max(p[1]) && p[2] > 60),
        "blue texels"
    );
    assert!(
        has(&|p| p[0] > 100 && p[1] > 90 && p[2] < p[1] / 2),
        "yellow texels"
    );
    assert!(
        has(&|p| p[0] > 3 * p[1].max(p[2]) && p[0] > 60),
        "the red box"
    );
}

#[test]
fn names_the_memory_files_lack_are_reported_where_they_are_written() {
    let memory = MemoryFiles::new().with("parts/floor.ray", FLOOR.as_bytes().to_vec());
    let Err(err) = render_scene(
        &SceneInput::text("main.ray", MAIN.as_bytes(), memory),
        &small(8, 6),
        &Control::default(),
    ) else {
        panic!("the box is missing, yet the scene rendered");
    };
    let Error::Scene { diagnostics, .. } = &err else {
        panic!("{err}");
    };
    let last = diagnostics.last().unwrap();
    assert_eq!(last.severity, Severity::Error);
    let text = err.to_string();
    assert!(
        text.contains("main.ray:5:11: error: included file `models/box.obj` not found"),
        "{text}"
    );
    // The floor's texture is missing too: a warning, said before the error.
    assert!(text.contains("texture `checker.png` not found"), "{text}");
}

/// Two facing mirrors: every camera ray bounces until the depth runs out.
const MIRRORS: &str = "
#camera 0 0 0  0 0 -1  0 1 0  0.5
#light_point 0.2 0.2 0.2  1 1 1  1 1 1  0 0 0  1 0 0
#material 0 0 0  0.1 0.1 0.1  0.2 0.2 0.2  0.9 0.9 0.9 10  0 0 0  1  -1 !mirror!
#vertex -50 -50 -1  0 0 1  0 0
#vertex 50 -50 -1  0 0 1  0 0
#vertex 50 50 -1  0 0 1  0 0
#vertex -50 50 -1  0 0 1  0 0
#vertex -50 -50 1  0 0 -1  0 0
#vertex 50 -50 1  0 0 -1  0 0
#vertex 50 50 1  0 0 -1  0 0
#vertex -50 50 1  0 0 -1  0 0
#shape_triangles 0
  #shape_list_begin
    #shape_triangle 0 1 2
    #shape_triangle 0 2 3
    #shape_triangle 4 6 5
    #shape_triangle 4 7 6
  #shape_list_end
";

#[test]
fn the_callers_thread_renders_depth_20_on_a_small_stack() {
    let settings = RenderSettings {
        depth: 20,
        cutoff: 0.0,
        execution: Execution::CallerThread,
        ..small(32, 24)
    };
    let input = SceneInput::text("mirrors.ray", MIRRORS.as_bytes(), MemoryFiles::new());
    // A quarter of a browser worker's default stack; the render pool's
    // threads get 16 MiB.
    let on_small_stack = std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn({
            let (input, settings) = (input.clone(), settings.clone());
            move || render_scene(&input, &settings, &Control::default()).map(|r| r.rgb8)
        })
        .unwrap()
        .join()
        .expect("no stack overflow")
        .unwrap_or_else(|e| panic!("{e}"));
    let pooled = RenderSettings {
        execution: Execution::Pool { threads: Some(2) },
        ..settings
    };
    let out = render_scene(&input, &pooled, &Control::default()).unwrap();
    assert_eq!(on_small_stack, out.rgb8);
    // Each camera ray was reflected 20 times.
    assert_eq!(out.stats.reflected, 20 * 32 * 24);
}

#[test]
fn a_cancelled_render_returns_the_error_and_no_image() {
    for execution in [
        Execution::CallerThread,
        Execution::Pool { threads: Some(2) },
    ] {
        let token = CancelToken::new();
        let tiles = AtomicU64::new(0);
        let progress = |_done: u64, _total: u64| {
            // Cancelled once the first tile is in.
            tiles.fetch_add(1, Ordering::Relaxed);
            token.cancel();
        };
        let control = Control {
            progress: &progress,
            cancel: Some(&token),
        };
        let settings = RenderSettings {
            execution,
            ..small(256, 256)
        };
        let result = render_scene(&SceneInput::Builtin, &settings, &control);
        assert!(matches!(result, Err(Error::Cancelled)), "{execution:?}");
        // 256 tiles of 16×16; one per thread at most was under way.
        let rendered = tiles.into_inner();
        assert!(
            (1..=2).contains(&rendered),
            "{execution:?}: {rendered} tiles"
        );
    }
}

#[test]
fn prepared_worlds_render_again_with_the_same_bytes() {
    let input = SceneInput::File {
        path: "unused-name.ray".into(),
        files: Arc::new(DiskFiles),
    };
    // A missing file is a scene error naming it.
    let err = Prepared::new(&input, &small(8, 8)).err().unwrap();
    assert!(err.to_string().contains("unused-name.ray"), "{err}");
    let p = Prepared::new(&SceneInput::Builtin, &small(40, 30)).unwrap();
    let a = p.render(&Control::default()).unwrap();
    let b = p.render(&Control::default()).unwrap();
    assert_eq!(a.rgb8, b.rgb8);
    assert_eq!((p.options().width, p.options().height), (40, 30));
}

#[test]
fn a_region_has_the_pixels_of_the_whole_image_there() {
    let settings = RenderSettings {
        samples: 4,
        ..small(100, 70)
    };
    let whole = render_scene(&SceneInput::Builtin, &settings, &Control::default()).unwrap();
    // Not on the 16-pixel tile grid, nor on the 4-pixel packet grid.
    let region = Region {
        x0: 13,
        y0: 7,
        x1: 61,
        y1: 70,
    };
    let part = render_scene(
        &SceneInput::Builtin,
        &RenderSettings {
            region: Some(region),
            ..settings
        },
        &Control::default(),
    )
    .unwrap();
    assert_eq!((part.image.width, part.image.height), (48, 63));
    for y in 0..63 {
        for x in 0..48 {
            let (a, b) = (part.image.get(x, y), whole.image.get(x + 13, y + 7));
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
    }
    assert_eq!(part.stats.camera, 4 * 48 * 63);
    // The 8-bit image made during the render is the region's.
    assert_eq!(part.rgb8, part.image.to_rgb8());
    assert_eq!(whole.rgb8, whole.image.to_rgb8());
}
