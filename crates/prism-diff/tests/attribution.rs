//! `prism diff --scene`'s attribution, tried on images made by renders
//! broken on purpose, each the way a course tracer gets it wrong; each
//! must be named.

use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::reader::{LoadOptions, MemoryFiles};
use prism_core::render::Control;
use prism_core::scene::{Color, Scene};
use prism_diff::suspects::Suspects;

/// Two lights, a red ball with a highlight that also mirrors, a glass ball
/// in front, a floor that takes their shadows.
const SCENE: &str = "v\nfrom 0 1 6\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 96 72\n\
b 0.1 0.1 0.2\n\
l 4 4 6\nl -4 3 5\n\
f 0.8 0.2 0.2 0.6 0.4 30 0 1\ns -1 0 0 1\n\
f 0.9 0.9 0.9 0.3 0.1 10 0.7 1.5\ns 1.2 0 0.8 0.8\n\
f 0.6 0.6 0.6 0.8 0 1 0 1\np 4 -5 -1 -5 5 -1 -5 5 -1 5 -5 -1 5\n";

fn input() -> SceneInput {
    SceneInput::text(
        "scene.nff",
        SCENE.as_bytes().to_vec(),
        MemoryFiles::default(),
    )
}

fn settings() -> RenderSettings {
    RenderSettings::default()
}

fn scene() -> Scene {
    input().load(&LoadOptions::default()).result.expect("scene")
}

fn render(scene: Scene, settings: &RenderSettings) -> Vec<u8> {
    Prepared::from_scene(scene, settings)
        .and_then(|p| p.render(&Control::default()))
        .expect("render")
        .rgb8
}

fn named(suspects: &Suspects, student: &[u8], expected: &str) {
    let line = suspects.attribution(student, 2).expect("the images differ");
    assert!(
        line.contains(expected),
        "expected \"{expected}\" in: {line}"
    );
}

#[test]
fn each_broken_render_is_named() {
    let suspects = Suspects::new(&input(), &settings()).expect("suspects");
    let (w, h) = (suspects.width as usize, suspects.height as usize);
    assert_eq!((w, h), (96, 72));
    let reference = suspects.reference.clone();
    assert!(suspects.attribution(&reference, 2).is_none());

    // Specular off: the lights' highlight colour taken away everywhere
    // (reflections keep their Ks), a different route from the term AOV.
    let mut s = scene();
    for l in &mut s.lights {
        l.specular = Color::ZERO;
    }
    named(
        &suspects,
        &render(s, &settings()),
        "with the specular term removed",
    );

    let no_shadows = RenderSettings {
        shadows: false,
        ..settings()
    };
    named(&suspects, &render(scene(), &no_shadows), "without shadows");

    let mut s = scene();
    for m in s.materials.iter_mut().filter(|m| m.ior != 1.0) {
        m.ior = 1.0 / m.ior;
    }
    named(
        &suspects,
        &render(s, &settings()),
        "refractive index the wrong way up",
    );

    let depth_1 = RenderSettings {
        depth: 1,
        ..settings()
    };
    named(
        &suspects,
        &render(scene(), &depth_1),
        "with recursion depth 1",
    );

    let mut flipped = Vec::with_capacity(reference.len());
    for row in reference.chunks_exact(3 * w).rev() {
        flipped.extend_from_slice(row);
    }
    named(&suspects, &flipped, "flipped upside down");

    // Gamma applied to the float film, before quantising (as a tracer
    // that applies it does), not to the reference's bytes.
    let mut film = Prepared::new(&input(), &settings())
        .and_then(|p| p.render(&Control::default()))
        .expect("render")
        .image;
    for p in &mut film.pixels {
        *p = p.clamp(Color::ZERO, Color::ONE).powf(1.0 / 2.2);
    }
    named(&suspects, &film.to_rgb8(), "with gamma 2.2 applied");
}

#[test]
fn differing_pixels_are_placed_on_their_objects_by_line() {
    let suspects = Suspects::new(&input(), &settings()).expect("suspects");
    // Paint the red ball's pixels (object 0, line 12) white.
    let mut student = suspects.reference.clone();
    for (i, o) in suspects.objects.iter().enumerate() {
        if *o == Some(0) {
            student[3 * i..3 * i + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    let objects = suspects.differing_objects(&student, 2);
    assert_eq!(objects[0].0, "`s` at scene.nff:12", "{objects:?}");
    assert!(objects[0].1 > 0.99, "{objects:?}");
    let line = suspects.attribution(&student, 2).unwrap();
    assert!(
        line.starts_with("100 % of differing pixels lie on `s` at scene.nff:12"),
        "{line}"
    );
    assert!(line.contains("no single change"), "{line}");
}
