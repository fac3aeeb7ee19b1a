//! The `prism` command as a user runs it: exit codes, diagnostics on
//! standard error, output files.

mod common;

use common::{prism, stderr, temp_dir};
use std::path::Path;

const SPHERE: &str = "#camera 0 0 5 0 0 -1 0 1 0 0.5\n#light_num 1\n#light_dir 1 1 1 0 0 -1\n\
#material_num 1\n#material 0 0 0 .1 .1 .1 .5 .5 .5 0 0 0 1 0 0 0 1 -1 !m!\n#shape_sphere 0 0 0 0 1\n";

#[test]
fn render_without_a_scene_writes_the_built_in_scene() {
    let dir = temp_dir("default");
    let o = prism(
        &[
            "render", "-o", "out.png", "--width", "64", "--height", "48", "-q",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = std::fs::read(dir.path().join("out.png")).unwrap();
    assert_eq!(&img[1..4], b"PNG");
}

#[test]
fn render_prints_a_closing_line_with_ray_counts() {
    let dir = temp_dir("closing");
    std::fs::write(dir.path().join("s.ray"), SPHERE).unwrap();
    let o = prism(
        &["render", "s.ray", "--width", "32", "--height", "24"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("768 camera"), "{e}");
    assert!(e.contains("Mrays/s"), "{e}");
    assert!(dir.path().join("s.png").exists());
}

#[test]
fn bad_input_exits_2_with_a_located_diagnostic() {
    let dir = temp_dir("bad");
    std::fs::write(
        dir.path().join("bad.ray"),
        SPHERE.replace("#shape_sphere 0 0 0 0 1", "#shape_sphere 0 0 0 zero 1"),
    )
    .unwrap();
    let o = prism(&["check", "bad.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.starts_with("bad.ray:6:21: error: "), "{e}");
    assert!(e.contains(" 6 | #shape_sphere 0 0 0 zero 1\n"), "{e}");
    assert!(e.contains("|                     ^^^^\n"), "{e}");
    let o = prism(&["render", "bad.ray", "-o", "bad.png"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        !dir.path().join("bad.png").exists(),
        "no output file for a refused scene"
    );
}

#[test]
fn strict_turns_warnings_into_errors() {
    let dir = temp_dir("strict");
    // A vertex count larger than the vertices given is only a warning.
    let text = SPHERE.replace(
        "#shape_sphere",
        "#vertex_num 2\n#vertex 0 0 0 0 0 0 0 0\n#shape_sphere",
    );
    std::fs::write(dir.path().join("w.ray"), text).unwrap();
    let o = prism(&["check", "w.ray"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: `#vertex_num 2`"));
    let o = prism(&["check", "--strict", "w.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("error: `#vertex_num 2`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn garbage_and_absurd_counts_are_refused() {
    let dir = temp_dir("garbage");
    // 10 MB of pseudo-random bytes.
    let mut x: u64 = 0x9E3779B97F4A7C15;
    let bytes: Vec<u8> = (0..10 << 20)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    std::fs::write(dir.path().join("garbage.ray"), bytes).unwrap();
    let o = prism(&["check", "garbage.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // A count of four billion vertices in a tiny file: refused at the count,
    // before anything is allocated for it.
    std::fs::write(
        dir.path().join("count.ray"),
        "#vertex_num 4000000000\n#vertex 0 0 0 0 0 0 0 0\n",
    )
    .unwrap();
    let o = prism(&["check", "count.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("count.ray:1:13: error: `#vertex_num 4000000000` cannot be right"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn info_describes_the_scene() {
    let dir = temp_dir("info");
    std::fs::write(dir.path().join("s.ray"), SPHERE).unwrap();
    let o = prism(&["info", "s.ray"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(".ray dialect a2"), "{out}");
    assert!(out.contains("lights:     1 (1 directional)"), "{out}");
    assert!(out.contains("shapes:     1 (1 sphere)"), "{out}");
    assert!(out.contains("memory:"), "{out}");
    assert!(out.contains("rendering:  "), "{out}");
}

#[test]
fn sbt_files_are_refused_by_name() {
    let dir = temp_dir("sbt");
    std::fs::write(
        dir.path().join("s.ray"),
        "SBT-raytracer 1.0\ncamera { position = (0,0,0); }\n",
    )
    .unwrap();
    let o = prism(&["check", "s.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("SBT ray tracer scene"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_missing_output_folder_exits_2_and_leaves_nothing() {
    let dir = temp_dir("unwritable");
    let o = prism(
        &[
            "render",
            "-o",
            "missing/dir/out.png",
            "--width",
            "8",
            "--height",
            "8",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(!dir.path().join("missing").exists());
}

#[test]
fn bad_options_exit_2() {
    let dir = temp_dir("options");
    let o = prism(&["render", "--camera", "1,2,3", "-o", "x.png"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--camera expects 10 numbers"),
        "{}",
        stderr(&o)
    );
    let o = prism(
        &[
            "render", "--width", "100000", "--height", "100000", "-o", "x.png",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("GiB"), "{}", stderr(&o));
}

#[test]
fn shapes_without_extent_are_reported() {
    let dir = temp_dir("degenerate");
    let text = SPHERE.replace(
        "#shape_sphere 0 0 0 0 1",
        "#shape_sphere 0 0 0 0 0\n#shape_sphere 0 0 0 0 1",
    );
    std::fs::write(dir.path().join("d.ray"), text).unwrap();
    let o = prism(
        &["render", "d.ray", "--width", "8", "--height", "8", "-q"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("warning: 1 shape with no extent"),
        "{}",
        stderr(&o)
    );
    let o = prism(
        &[
            "render", "d.ray", "--width", "8", "--height", "8", "-q", "--strict", "-o", "s.png",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("s.png").exists());
}

#[test]
fn negative_sizes_get_a_range_error_not_a_hint_to_use_dashes() {
    let dir = temp_dir("negative");
    for flag in ["--width", "--height"] {
        let o = prism(&["render", flag, "-5", "-o", "x.png"], dir.path());
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(e.contains("-5 is not in 1.."), "{e}");
        assert!(!e.contains("'-- -5'"), "{e}");
    }
}

#[test]
fn help_says_where_the_output_goes_and_what_the_camera_takes() {
    let o = prism(&["render", "--help"], Path::new("."));
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("SCENE-STEM.png in the working directory"),
        "{help}"
    );
    assert!(help.contains("the point it looks at"), "{help}");
    assert!(help.contains("--max-input-size"), "{help}");
}

#[test]
fn info_counts_the_automatic_light_and_no_bytes_per_triangle_for_analytic_shapes() {
    let dir = temp_dir("info");
    std::fs::write(
        dir.path().join("m.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let o = prism(&["info", "m.obj"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("lights:     1 (the automatic"), "{out}");
    assert!(out.contains("bytes per triangle"), "{out}");
    let text = SPHERE.replace(
        "#shape_sphere 0 0 0 0 1",
        "#shape_sphere 0 0 0 0 1\n#shape_triangle 0 0 0 0 1 0 0 0 1 0",
    );
    std::fs::write(dir.path().join("s.ray"), text).unwrap();
    let o = prism(&["info", "s.ray"], dir.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("lights:     1 (1 directional)"), "{out}");
    assert!(!out.contains("bytes per triangle"), "{out}");
}

#[test]
fn a_missing_include_names_each_folder_once() {
    let dir = temp_dir("include");
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::fs::write(
        dir.path().join("sub/top.ray"),
        "// top\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#ray_file nowhere.ray\n#ray_file_instance 0\n",
    )
    .unwrap();
    let o = prism(&["check", "sub/top.ray"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("= note: looked in sub and the working directory\n"),
        "{e}"
    );
}
