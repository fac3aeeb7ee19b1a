//! Numerical robustness of secondary rays (SPEC 2, last point):
//!
//! * no shadow acne or self-intersection speckle on the course `dog.ray`
//!   (a 3220-triangle dog about 1e5 units across, camera 2.7e5 units away);
//! * scale invariance: a scene scaled by 1e-3 and by 1e4 (geometry, camera
//!   position, light positions and attenuation distances) renders the same
//!   8-bit image as at scale 1, to one level on at least 99.9% of pixels.

mod common;

use common::shared;

use glam::{DMat4, DVec3, Vec2, Vec3};
use prism_core::geometry::{Ray, SurfaceHit, World};
use prism_core::pipeline::{Prepared, RenderSettings};
use prism_core::reader::{load, LoadOptions};
use prism_core::render::{CameraRays, Control, Film};
use prism_core::scene::{
    Attenuation, Camera, Color, Format, Light, LightKind, Material, Mesh, Node, Scene, Shape,
    Transform, Tri,
};

fn load_scene(relative: &str) -> Scene {
    let path = shared().join("scenes").join(relative);
    let loaded = load(&path, &LoadOptions::default());
    match loaded.result {
        Ok(scene) => scene,
        Err(e) => panic!("{}: {}", path.display(), e.message),
    }
}

fn render_film(scene: &Scene, settings: &RenderSettings) -> Film {
    Prepared::from_scene(scene.clone(), settings)
        .and_then(|p| p.render(&Control::default()))
        .expect("render")
        .image
}

fn options(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------
// dog.ray: far camera, no acne.

const DOG: &str = "public/fwtan__cs4810-assignments/Assignment2/dog.ray";
const DOG_SIZE: (u32, u32) = (240, 180);

/// 8-bit luminance-ish value (max channel) of every pixel.
fn levels(film: &Film) -> Vec<u8> {
    film.to_rgb8()
        .chunks_exact(3)
        .map(|p| p[0].max(p[1]).max(p[2]))
        .collect()
}

/// Pixels that are dark in `shadowed` (more than `drop` levels below the
/// unshadowed render) while none of their 8 neighbours is: the speckle
/// that self-intersecting shadow rays make. Only pixels where `mask` is true
/// count (the object, not the background).
fn isolated_dark_pixels(
    shadowed: &[u8],
    unshadowed: &[u8],
    mask: &[bool],
    width: usize,
    drop: u8,
) -> Vec<(usize, usize)> {
    let height = shadowed.len() / width;
    let dark = |x: usize, y: usize| {
        let i = y * width + x;
        mask[i] && unshadowed[i].saturating_sub(shadowed[i]) > drop
    };
    let mut out = Vec::new();
    for y in 1..height - 1 {
        for x in 1..width - 1 {
            if !dark(x, y) {
                continue;
            }
            let lonely = (0..3)
                .flat_map(|j| (0..3).map(move |i| (x + i - 1, y + j - 1)))
                .filter(|&(i, j)| (i, j) != (x, y))
                .all(|(i, j)| !dark(i, j));
            if lonely {
                out.push((x, y));
            }
        }
    }
    out
}

/// The first hit of every pixel's centre ray (row 0 at the top).
fn primary_hits(scene: &Scene, world: &World, width: u32, height: u32) -> Vec<Option<SurfaceHit>> {
    let rays = CameraRays::new(&scene.camera.expect("camera"), width, height).expect("camera");
    (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| world.intersect(&rays.ray(x, y, Vec2::splat(0.5)), f32::INFINITY))
        .collect()
}

/// A hit this close to a secondary ray's origin, relative to the scene's
/// size, can only be the surface the ray starts on (or a touching
/// neighbour): acne.
const ACNE_DISTANCE: f32 = 1e-5;

#[test]
fn dog_far_from_the_camera_has_no_shadow_speckle() {
    let scene = load_scene(DOG);
    let (w, h) = DOG_SIZE;
    // Depth 0: only the direct light, so a pixel darkens only when its own
    // shadow ray is stopped (not through a reflection of a shadow).
    let direct = RenderSettings {
        depth: 0,
        ..options(w, h)
    };
    let shadowed = render_film(&scene, &direct);
    let unshadowed = render_film(
        &scene,
        &RenderSettings {
            shadows: false,
            ..direct
        },
    );
    let world = World::build(&scene, 0.0).unwrap();
    let size = (world.bounds().max - world.bounds().min).length();
    let hits = primary_hits(&scene, &world, w, h);
    let mask: Vec<bool> = hits.iter().map(Option::is_some).collect();
    let dog_pixels = mask.iter().filter(|&&m| m).count();
    assert!(dog_pixels > 5000, "the dog covers {dog_pixels} pixels");

    let (sh, un) = (levels(&shadowed), levels(&unshadowed));
    // The only light shines along the view direction, so nearly every
    // visible point is lit: what shadows remain are creases of the mesh.
    let darkened = (0..sh.len())
        .filter(|&i| mask[i] && un[i].saturating_sub(sh[i]) > 20)
        .count();
    let isolated = isolated_dark_pixels(&sh, &un, &mask, w as usize, 20);
    // Each isolated dark pixel must be a real shadow: its shadow ray is
    // stopped by another part of the mesh, well away from its origin.
    let LightKind::Directional { direction } = scene.lights[0].kind else {
        panic!("dog.ray has one directional light");
    };
    let l = (-direction).normalize().as_vec3();
    let occluders: Vec<f32> = isolated
        .iter()
        .map(|&(x, y)| {
            let hit = hits[y * w as usize + x].expect("a dog pixel");
            let ray = Ray::new(hit.spawn_origin(l), l);
            world
                .intersect(&ray, f32::INFINITY)
                .map_or(f32::INFINITY, |o| o.t / size)
        })
        .collect();
    println!(
        "dog: {dog_pixels} pixels, {darkened} darkened by shadows, {} isolated at {isolated:?}, \
         their occluders at (distance / dog size) {occluders:?}",
        isolated.len()
    );
    assert!(
        darkened * 100 <= dog_pixels,
        "{darkened} of {dog_pixels} dog pixels are darkened by shadows (more than 1%)"
    );
    assert!(
        isolated.len() * 200 <= dog_pixels,
        "{} isolated dark pixels on {dog_pixels} (more than 0.5%): {isolated:?}",
        isolated.len()
    );
    for ((x, y), d) in isolated.iter().zip(&occluders) {
        assert!(
            (ACNE_DISTANCE..f32::INFINITY).contains(d),
            "isolated dark pixel ({x}, {y}): its shadow ray is stopped at {d} × the dog's size \
             (acne if tiny; a shading bug if nothing stops it)"
        );
    }
}

/// For every pixel of the dog whose surface faces the light, the shadow ray
/// and the mirror ray must not hit anything within `ACNE_DISTANCE` × the
/// dog's size of their origin (a self-intersection), for the file's light
/// and for grazing lights from the side, above and behind.
#[test]
fn dog_secondary_rays_never_hit_their_own_surface() {
    let scene = load_scene(DOG);
    let world = World::build(&scene, 0.0).unwrap();
    let size = world.bounds().max - world.bounds().min;
    let near = ACNE_DISTANCE * size.length();
    let (w, h) = (160, 120);
    let hits = primary_hits(&scene, &world, w, h);
    let camera = scene.camera.unwrap();
    let view = camera.direction.normalize().as_vec3();
    let side = view.cross(camera.up.as_vec3()).normalize();
    let lights = [
        -view,
        side,
        (side + 0.2 * view).normalize(),
        camera.up.as_vec3().normalize(),
        view,
    ];
    let mut checked = 0;
    let mut acne = Vec::new();
    for (i, hit) in hits.iter().enumerate() {
        let Some(hit) = hit else { continue };
        let eye = (camera.position.as_vec3() - hit.p).normalize();
        let n = if hit.ng.dot(eye) >= 0.0 {
            hit.ng
        } else {
            -hit.ng
        };
        let mirror = 2.0 * n.dot(eye) * n - eye;
        let outgoing = lights.iter().copied().filter(|l| n.dot(*l) > 0.0);
        for dir in outgoing.chain([mirror]) {
            checked += 1;
            let ray = Ray::new(hit.spawn_origin(dir), dir);
            if let Some(s) = world.intersect(&ray, near) {
                acne.push((i % w as usize, i / w as usize, s.t, s.object == hit.object));
            }
        }
    }
    println!(
        "dog: {checked} secondary rays checked, {} hit within {near} units",
        acne.len()
    );
    assert!(
        acne.is_empty(),
        "{} of {checked} secondary rays hit a surface within {near} units of their origin (x, y, t, same object): {:?}",
        acne.len(),
        &acne[..acne.len().min(20)]
    );
}

// ---------------------------------------------------------------------------
// Scale invariance.

/// `scene` with every position multiplied by `s`: its root wrapped in a
/// group scaling by `s`, the camera and lights moved, sphere lights grown,
/// and attenuation coefficients divided by `s` (linear) and `s²`
/// (quadratic) so `1/(ca + la·d + qa·d²)` is unchanged.
fn scaled(scene: &Scene, s: f64) -> Scene {
    let mut out = scene.clone();
    let root = std::mem::replace(&mut out.root, Node::group(Vec::new()));
    out.root = Node::Group {
        transform: Transform::Static(DMat4::from_scale(DVec3::splat(s))),
        children: vec![root],
    };
    if let Some(c) = &mut out.camera {
        c.position *= s;
    }
    let atten = |a: &mut Attenuation| {
        a.linear /= s;
        a.quadratic /= s * s;
    };
    for l in &mut out.lights {
        match &mut l.kind {
            LightKind::Directional { .. } => {}
            LightKind::Point {
                position,
                attenuation,
            }
            | LightKind::Spot {
                position,
                attenuation,
                ..
            } => {
                *position *= s;
                atten(attenuation);
            }
            LightKind::Sphere {
                position,
                radius,
                attenuation,
            } => {
                *position *= s;
                *radius *= s;
                atten(attenuation);
            }
        }
    }
    out
}

/// Pixels (x, y, worst channel difference) whose 8-bit values differ by
/// more than one level.
fn differing_pixels(a: &Film, b: &Film) -> Vec<(u32, u32, u8)> {
    let (pa, pb) = (a.to_rgb8(), b.to_rgb8());
    pa.chunks_exact(3)
        .zip(pb.chunks_exact(3))
        .enumerate()
        .filter_map(|(i, (x, y))| {
            let d = (0..3).map(|c| x[c].abs_diff(y[c])).max().unwrap_or(0);
            (d > 1).then_some((i as u32 % a.width, i as u32 / a.width, d))
        })
        .collect()
}

/// Renders `scene` at scales 1, 1e-3 and 1e4 (all through the scaling
/// group, so scale 1 takes the same code path) and checks the images agree.
fn assert_scale_invariant(name: &str, scene: &Scene, width: u32, height: u32) {
    let opts = options(width, height);
    let bounds = |s: &Scene| {
        let b = World::build(s, 0.0).expect("world").bounds();
        (b.max - b.min).length() as f64
    };
    let reference = render_film(&scaled(scene, 1.0), &opts);
    let pixels = (width * height) as usize;
    for s in [1e-3, 1e4] {
        let big = scaled(scene, s);
        let ratio = bounds(&big) / bounds(scene);
        assert!(
            (ratio / s - 1.0).abs() < 1e-4,
            "{name} ×{s:e}: the world grew by {ratio}"
        );
        let film = render_film(&big, &opts);
        let off = differing_pixels(&reference, &film);
        println!(
            "{name} ×{s:e}: {} of {pixels} pixels differ by more than one level: {:?}",
            off.len(),
            &off[..off.len().min(12)]
        );
        assert!(
            off.len() * 1000 <= pixels,
            "{name} ×{s:e}: {} of {pixels} pixels differ by more than one level (allowed 0.1%): {:?}",
            off.len(),
            &off[..off.len().min(30)]
        );
    }
}

fn material(kd: Color, ks: f32, kt: f32, ior: f32) -> Material {
    Material {
        name: String::new(),
        emissive: Color::ZERO,
        ambient: kd,
        diffuse: kd,
        specular: Color::splat(ks),
        shininess: 40.0,
        transmission: Color::splat(kt),
        ior,
        texture: None,
    }
}

/// A floor of two triangles, a mirror sphere, a glass sphere, a box, a
/// capped cylinder, a cone and a torus; a point light with attenuation, a
/// spot light and a directional light; shadows, reflection and refraction
/// everywhere. Objects about `k` across: every coordinate is written times
/// `k` (no transform), attenuation coefficients divided by `k` and `k²`.
fn still_life(k: f64) -> Scene {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z) * k;
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * k as f32;
    let mut s = Scene::new(Format::RayA2);
    s.ambient = Color::splat(0.1);
    s.background = Color::new(0.1, 0.15, 0.3);
    let floor = s.add_material(material(Color::new(0.6, 0.6, 0.5), 0.3, 0.0, 1.0));
    let mirror = s.add_material(material(Color::splat(0.1), 0.8, 0.0, 1.0));
    let glass = s.add_material(material(Color::splat(0.05), 0.1, 0.85, 1.5));
    let red = s.add_material(material(Color::new(0.8, 0.2, 0.1), 0.2, 0.0, 1.0));
    let green = s.add_material(material(Color::new(0.2, 0.7, 0.2), 0.2, 0.0, 1.0));
    let mesh = s.add_mesh(Mesh {
        positions: vec![
            v(-4.0, 0.0, -4.0),
            v(4.0, 0.0, -4.0),
            v(4.0, 0.0, 4.0),
            v(-4.0, 0.0, 4.0),
        ],
        normals: Vec::new(),
        uvs: Vec::new(),
    });
    let tri = |v| Tri { v, material: floor };
    let shape = |shape, material| Node::Shape {
        origin: None,
        shape,
        material,
    };
    s.root = Node::group(vec![
        Node::Triangles {
            origins: Vec::new(),
            mesh,
            tris: vec![tri([0, 2, 1]), tri([0, 3, 2])],
        },
        shape(
            Shape::Sphere {
                center: p(-1.2, 0.7, 0.0),
                radius: 0.7 * k,
            },
            mirror,
        ),
        shape(
            Shape::Sphere {
                center: p(0.3, 0.5, 1.2),
                radius: 0.5 * k,
            },
            glass,
        ),
        shape(
            Shape::Box {
                center: p(1.3, 0.4, -0.4),
                size: p(0.8, 0.8, 0.8),
            },
            red,
        ),
        shape(
            Shape::Cone {
                base: p(-0.2, 0.0, -1.5),
                base_radius: 0.35 * k,
                apex: p(-0.2, 1.4, -1.5),
                apex_radius: 0.35 * k,
                capped: true,
            },
            green,
        ),
        shape(
            Shape::Cone {
                base: p(1.9, 0.0, 1.0),
                base_radius: 0.4 * k,
                apex: p(1.9, 1.0, 1.0),
                apex_radius: 0.0,
                capped: true,
            },
            red,
        ),
        shape(
            Shape::Torus {
                center: p(-0.9, 0.15, 1.6),
                axis: DVec3::Y,
                ring_radius: 0.45 * k,
                tube_radius: 0.15 * k,
            },
            green,
        ),
    ]);
    s.camera = Some(Camera {
        position: p(0.5, 2.2, 5.0),
        direction: DVec3::new(-0.1, -0.4, -1.0),
        up: DVec3::Y,
        half_angle: 28f64.to_radians(),
    });
    s.lights = vec![
        Light::single(
            LightKind::Point {
                position: p(2.0, 3.5, 2.0),
                attenuation: Attenuation {
                    constant: 0.3,
                    linear: 0.1 / k,
                    quadratic: 0.05 / (k * k),
                },
            },
            Color::splat(0.9),
        ),
        Light::single(
            LightKind::Spot {
                position: p(-3.0, 3.0, 1.0),
                direction: DVec3::new(1.0, -1.0, -0.3),
                attenuation: Attenuation::NONE,
                cutoff: 0.5,
                dropoff: 4.0,
            },
            Color::new(0.5, 0.5, 0.3),
        ),
        Light::single(
            LightKind::Directional {
                direction: DVec3::new(0.3, -1.0, -0.5),
            },
            Color::splat(0.3),
        ),
    ];
    s
}

#[test]
fn still_life_renders_the_same_at_every_scale() {
    assert_scale_invariant("still life", &still_life(1.0), 128, 96);
}

/// The same, with the coordinates themselves scaled (world-space shapes,
/// no transform on the way).
#[test]
fn still_life_written_at_other_scales_renders_the_same() {
    let opts = options(128, 96);
    let reference = render_film(&still_life(1.0), &opts);
    for k in [1e-3, 1e4] {
        let off = differing_pixels(&reference, &render_film(&still_life(k), &opts));
        println!(
            "still life written ×{k:e}: {} pixels differ: {off:?}",
            off.len()
        );
        assert!(
            off.len() * 1000 <= (128 * 96),
            "still life written ×{k:e}: {} pixels differ by more than one level: {off:?}",
            off.len()
        );
    }
}

#[test]
fn course_scenes_render_the_same_at_every_scale() {
    for (file, w, h) in [
        // c: textured mirror floor, glass ellipsoid (scaled sphere) under
        // nested #static_affine, directional light.
        ("public/henry-md__ray-tracer/RayFiles/test.ray", 128, 96),
        // c: CSG lens (intersection of spheres and a cylinder, difference
        // of cylinders).
        (
            "public/aarxa__RayForge-CPP-Ray-Tracing-Engine/lens.ray",
            128,
            96,
        ),
        // c: glass torus.
        (
            "public/aarxa__RayForge-CPP-Ray-Tracing-Engine/test.ray",
            128,
            96,
        ),
        // d: point light with attenuation, spheres.
        (
            "public/xiawang__CS155Project2-Ray-Tracing/Tests2/02.test_attenuation.ray",
            96,
            96,
        ),
        // SPD: mirror spheres on a polygon, three point lights.
        ("spd/nff/balls_s1.nff", 96, 96),
    ] {
        assert_scale_invariant(file, &load_scene(file), w, h);
    }
}
