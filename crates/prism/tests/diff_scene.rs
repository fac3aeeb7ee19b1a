//! `prism diff MINE --scene SCENE`: the reference rendered from the scene,
//! the differing pixels placed on their objects, the mistake named.

mod common;

use common::{prism, stderr, stdout};

/// Two balls over a floor under two lights (NFF), at 96×72.
const SCENE: &str = "v\nfrom 0 1 6\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 96 72\n\
b 0.1 0.1 0.2\nl 4 4 6\nl -4 3 5\n\
f 0.8 0.2 0.2 0.6 0.4 30 0 1\ns -1 0 0 1\n\
f 0.9 0.9 0.9 0.3 0.1 10 0.7 1.5\ns 1.2 0 0.8 0.8\n\
f 0.6 0.6 0.6 0.8 0 1 0 1\np 4 -5 -1 -5 5 -1 -5 5 -1 5 -5 -1 5\n";

#[test]
fn a_render_without_shadows_is_named_and_placed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.nff"), SCENE).unwrap();
    let o = prism(
        &["render", "s.nff", "--no-shadows", "-o", "mine.png", "-q"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = prism(&["diff", "mine.png", "--scene", "s.nff"], dir.path());
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("your image matches the reference without shadows"),
        "{out}"
    );
    // The floor (line 16) takes most of the balls' shadows.
    assert!(out.contains("on `p` at s.nff:16"), "{out}");

    let o = prism(
        &["diff", "mine.png", "--scene", "s.nff", "--json"],
        dir.path(),
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let hint = v["attribution"].as_str().unwrap_or_default();
    assert!(hint.contains("without shadows"), "{v}");

    // Its own render agrees with the scene.
    prism(&["render", "s.nff", "-o", "same.png", "-q"], dir.path());
    let o = prism(&["diff", "same.png", "--scene", "s.nff"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

#[test]
fn scene_with_two_images_or_a_bad_scene_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.nff"), SCENE).unwrap();
    prism(&["render", "s.nff", "-o", "a.png", "-q"], dir.path());
    let o = prism(&["diff", "a.png", "a.png", "--scene", "s.nff"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("one image"), "{}", stderr(&o));
    std::fs::write(dir.path().join("bad.nff"), "v\nfrom 0 0 oops\n").unwrap();
    let o = prism(&["diff", "a.png", "--scene", "bad.nff"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.nff:2:"), "{}", stderr(&o));
}
