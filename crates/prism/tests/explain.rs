//! `prism explain` as a user runs it: the tree names the object by its
//! directive, the JSON's 8-bit value is the rendered pixel's, and bad
//! pixels or options exit 2.

mod common;

use common::{prism, stderr, stdout};

/// A mirror-ish sphere beside a glass box under a directional light: the
/// centre pixel has a shadow ray and a reflected branch, the box's pixels
/// a transmitted one.
const SCENE: &str = "#camera 0 0 5 0 0 -1 0 1 0 0.5\n\
#light_num 1\n#light_dir 1 1 1 0 0 -1\n\
#material_num 2\n\
#material 0 0 0 .1 .1 .1 .5 .5 .5 .3 .3 .3 10 0 0 0 1 -1 !m!\n\
#material 0 0 0 .1 .1 .1 .1 .1 .1 .1 .1 .1 1 .8 .8 .8 1.5 -1 !glass!\n\
#shape_sphere 0 0 0 0 1\n\
#shape_box 1 1.6 0 0 0.6 4 1\n";

/// The pixel `(x, y)` of a binary PPM.
fn ppm_pixel(ppm: &[u8], x: usize, y: usize) -> [u8; 3] {
    // Header: "P6\n<w> <h>\n255\n".
    let mut fields = 0;
    let mut at = 0;
    while fields < 4 {
        while ppm[at].is_ascii_whitespace() {
            at += 1;
        }
        while !ppm[at].is_ascii_whitespace() {
            at += 1;
        }
        fields += 1;
    }
    let header = String::from_utf8_lossy(&ppm[..at]);
    let width: usize = header.split_whitespace().nth(1).unwrap().parse().unwrap();
    let i = at + 1 + 3 * (y * width + x);
    [ppm[i], ppm[i + 1], ppm[i + 2]]
}

#[test]
fn the_tree_names_objects_by_their_directive_and_matches_the_render() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.ray"), SCENE).unwrap();
    let size = ["--width", "40", "--height", "30"];
    let o = prism(
        &[&["render", "s.ray", "-o", "s.ppm", "-q"][..], &size].concat(),
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let ppm = std::fs::read(dir.path().join("s.ppm")).unwrap();

    let o = prism(
        &[&["explain", "s.ray", "--pixel", "20,15"][..], &size].concat(),
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let tree = stdout(&o);
    assert!(tree.contains("hit `#shape_sphere` at s.ray:7"), "{tree}");
    assert!(tree.contains("light 0:"), "{tree}");
    assert!(tree.contains("reflected ray from"), "{tree}");
    assert!(
        tree.contains("transmitted: none, the surface has no Kt"),
        "{tree}"
    );

    for (x, y) in [(20, 15), (0, 0), (39, 29), (31, 10)] {
        let pixel = format!("{x},{y}");
        let o = prism(
            &[
                &["explain", "s.ray", "--json", "--pixel", &pixel][..],
                &size,
            ]
            .concat(),
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        let rgb8: Vec<u8> = (v["rgb8"].as_array().unwrap().iter())
            .map(|c| c.as_u64().unwrap() as u8)
            .collect();
        assert_eq!(rgb8, ppm_pixel(&ppm, x, y), "pixel {pixel}");
        assert_eq!(v["samples"].as_array().unwrap().len(), 1);
    }
}

#[test]
fn a_glass_box_shows_its_transmitted_ray() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.ray"), SCENE).unwrap();
    // Pixel 37,15 looks at the front of the glass box right of the sphere.
    let o = prism(
        &[
            "explain", "s.ray", "--json", "--pixel", "37,15", "--width", "40", "--height", "30",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let hit = &v["samples"][0]["ray"]["hit"];
    assert_eq!(hit["line"], 8, "{hit}");
    assert_eq!(hit["material"]["name"], "glass");
    assert_eq!(hit["transmitted"]["kind"], "transmitted", "{hit}");
}

#[test]
fn samples_are_listed_and_bad_pixels_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.ray"), SCENE).unwrap();
    let o = prism(
        &[
            "explain",
            "s.ray",
            "--pixel",
            "3,4",
            "--samples",
            "4",
            "--width",
            "8",
            "--height",
            "8",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).matches("sample ").count(), 4);

    let o = prism(
        &[
            "explain", "s.ray", "--pixel", "8,0", "--width", "8", "--height", "8",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("outside the 8×8 image"),
        "{}",
        stderr(&o)
    );

    let o = prism(&["explain", "s.ray", "--pixel", "one,two"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("X,Y"));
}
