//! Golden images: small renders of scenes built in code, each isolating one
//! feature, compared with `tests/golden/<name>.png` at a tolerance of one
//! 8-bit level per channel. `PRISM_BLESS=1 cargo test --test golden`
//! rewrites the references (look at them before committing). On a mismatch
//! the actual image is written to the system temp folder for inspection.

mod common;

use glam::{DVec3, Vec2, Vec3};
use prism_core::pipeline::{Prepared, RenderSettings, Rendered};
use prism_core::render::{self, Aov, Control, Film};
use prism_core::scene::{
    Attenuation, Camera, Color, Format, Light, LightKind, Material, Mesh, Node, Scene, Shape,
    Texture, TextureImage, Tri,
};
use std::path::PathBuf;
use std::sync::Arc;

fn check(name: &str, film: &Film) {
    common::check_golden("", name, film);
}

/// Renders `scene` and checks that `prism explain` gives every pixel's
/// value.
fn render_scene(scene: &Scene, settings: &RenderSettings) -> Rendered {
    let prepared = Prepared::from_scene(scene.clone(), settings).expect("build");
    let rendered = prepared.render(&Control::default()).expect("render");
    common::assert_explained(&prepared, &rendered.image);
    rendered
}

fn opts(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    }
}

fn material(ka: Color, kd: Color, ks: f32, shininess: f32) -> Material {
    Material {
        name: String::new(),
        emissive: Color::ZERO,
        ambient: ka,
        diffuse: kd,
        specular: Color::splat(ks),
        shininess,
        transmission: Color::ZERO,
        ior: 1.0,
        texture: None,
    }
}

fn glow(c: Color) -> Material {
    Material {
        emissive: c,
        ..material(Color::ZERO, Color::ZERO, 0.0, 1.0)
    }
}

fn look(from: DVec3, at: DVec3, half_angle_deg: f64) -> Camera {
    Camera {
        position: from,
        direction: at - from,
        up: DVec3::Y,
        half_angle: half_angle_deg.to_radians(),
    }
}

fn sphere(center: DVec3, radius: f64, material: u32) -> Node {
    Node::Shape {
        origin: None,
        shape: Shape::Sphere { center, radius },
        material,
    }
}

/// Square of side `2·half` at `c` spanned by unit `a`, `b` (normal `a×b`),
/// texture coordinates 0..`uv_max` along `a` and `b`.
fn square(s: &mut Scene, c: Vec3, a: Vec3, b: Vec3, half: f32, material: u32, uv_max: f32) -> Node {
    let mesh = s.add_mesh(Mesh {
        positions: vec![
            c - half * a - half * b,
            c + half * a - half * b,
            c + half * a + half * b,
            c - half * a + half * b,
        ],
        normals: Vec::new(),
        uvs: vec![
            Vec2::ZERO,
            Vec2::new(uv_max, 0.0),
            Vec2::splat(uv_max),
            Vec2::new(0.0, uv_max),
        ],
    });
    Node::Triangles {
        origins: Vec::new(),
        mesh,
        tris: vec![
            Tri {
                v: [0, 1, 2],
                material,
            },
            Tri {
                v: [0, 2, 3],
                material,
            },
        ],
    }
}

fn point_light(p: DVec3, attenuation: Attenuation) -> Light {
    Light::single(
        LightKind::Point {
            position: p,
            attenuation,
        },
        Color::ONE,
    )
}

/// A grey floor at y = 0, normal +y, side 8.
fn floor(s: &mut Scene) -> Node {
    let m = s.add_material(material(Color::splat(0.6), Color::splat(0.6), 0.0, 1.0));
    square(s, Vec3::ZERO, Vec3::Z, Vec3::X, 4.0, m, 1.0)
}

#[test]
fn diffuse_point_light_with_attenuation_and_shadow() {
    // A matte white sphere (r 0.5, Kd 0.8, Ka 0.2) on a grey floor (Kd = Ka = 0.6),
    // Ia = 0.1, a point light at (1, 2.5, 1) with attenuation 1/(0.5 + 0.1·d + 0.05·d²).
    // Expected picture: the floor brightest right under the light and fading
    // with distance, the sphere lit from the upper right, a hard shadow on the
    // floor to the lower left of the sphere; unlit parts at the ambient level
    // (floor Ia·Ka = 0.06 -> 15, as pixel (30, 40) in the shadow is; sphere
    // 0.02 -> 5); the black band on top is the background past the floor.
    let mut s = Scene::new(Format::RayA2);
    s.ambient = Color::splat(0.1);
    s.lights.push(point_light(
        DVec3::new(1.0, 2.5, 1.0),
        Attenuation {
            constant: 0.5,
            linear: 0.1,
            quadratic: 0.05,
        },
    ));
    let white = s.add_material(material(Color::splat(0.2), Color::splat(0.8), 0.0, 1.0));
    let f = floor(&mut s);
    s.root = Node::group(vec![f, sphere(DVec3::new(0.0, 0.5, 0.0), 0.5, white)]);
    s.camera = Some(look(
        DVec3::new(0.0, 2.0, 4.0),
        DVec3::new(0.0, 0.3, 0.0),
        22.0,
    ));
    check(
        "diffuse_point_light",
        &render_scene(&s, &opts(96, 72)).image,
    );
}

#[test]
fn phong_highlights_narrow_with_shininess() {
    // Three red spheres (Kd (0.6, 0.1, 0.1), Ks 0.5) with N = 4, 32, 256 left to
    // right, one white directional light travelling (-1, -1, -1): the same
    // diffuse shading, a highlight (toward the upper right) that shrinks and
    // sharpens with N. Depth 0, so no mirror terms; black background.
    let mut s = Scene::new(Format::RayA2);
    s.lights.push(Light::single(
        LightKind::Directional {
            direction: DVec3::new(-1.0, -1.0, -1.0),
        },
        Color::ONE,
    ));
    let mut nodes = Vec::new();
    for (k, n) in [4.0, 32.0, 256.0].into_iter().enumerate() {
        let m = s.add_material(material(Color::ZERO, Color::new(0.6, 0.1, 0.1), 0.5, n));
        nodes.push(sphere(DVec3::new(-2.2 + 2.2 * k as f64, 0.0, 0.0), 1.0, m));
    }
    s.root = Node::group(nodes);
    s.camera = Some(look(DVec3::new(0.0, 0.0, 8.0), DVec3::ZERO, 12.0));
    check(
        "phong_highlights",
        &render_scene(
            &s,
            &RenderSettings {
                depth: 0,
                ..opts(128, 48)
            },
        )
        .image,
    );
}

#[test]
fn spot_light_cone_and_drop_off() {
    // Two spots pointing straight down at a white floor (Kd 1, no ambient),
    // seen from above: left cut-off 20°, drop-off 0 (a disc of uniform
    // cos α^0 = 1 times n·l, sharp edge); right cut-off 35°, drop-off 20
    // (bright centre fading well before the cut-off). Radii on the floor 2
    // below: tan 20°·2 = 0.73 and tan 35°·2 = 1.40, i.e. 10.7 and 20.5 pixels
    // (the view is 8.73 units wide over 128 pixels). Checked values: the left
    // centre (42, 32) is 255, 10 pixels out (52, 32) still 240 (n·l = cos 19°),
    // 12 pixels out 0; the right centre 253, 10 pixels out 71
    // (cos^20 of 18.7° = 0.35 times n·l 0.95 = 0.33 -> 85 at the exact
    // spot; the pixel centre is a bit farther), 14 pixels out 25.
    let mut s = Scene::new(Format::RayA2);
    for (x, cutoff, dropoff) in [(-1.5, 20.0f64, 0.0), (1.5, 35.0, 20.0)] {
        s.lights.push(Light::single(
            LightKind::Spot {
                position: DVec3::new(x, 2.0, 0.0),
                direction: DVec3::NEG_Y,
                attenuation: Attenuation::NONE,
                cutoff: cutoff.to_radians(),
                dropoff,
            },
            Color::ONE,
        ));
    }
    let m = s.add_material(material(Color::ZERO, Color::ONE, 0.0, 1.0));
    let f = square(&mut s, Vec3::ZERO, Vec3::Z, Vec3::X, 4.0, m, 1.0);
    s.root = Node::group(vec![f]);
    s.camera = Some(Camera {
        position: DVec3::new(0.0, 6.0, 0.0),
        direction: DVec3::NEG_Y,
        up: DVec3::NEG_Z,
        half_angle: 20f64.to_radians(),
    });
    check("spot_lights", &render_scene(&s, &opts(128, 64)).image);
}

#[test]
fn default_scene_room_mirror_and_glass() {
    // The built-in scene: red left wall, green right wall, white floor,
    // ceiling and back, lit by one point light near the ceiling; the mirror
    // sphere (back left) reflects the room, the glass sphere (front right)
    // shows the room refracted upside down and casts a lighter shadow
    // (Kt 0.9 twice = 0.81 of the light through it) than the mirror sphere.
    let s = render::default_scene::default_scene();
    check("default_scene", &render_scene(&s, &opts(128, 96)).image);
}

/// A wall of vertical stripes at z = -3: 8 squares alternating blue and yellow.
fn stripes(s: &mut Scene) -> Vec<Node> {
    let blue = s.add_material(glow(Color::new(0.1, 0.2, 0.9)));
    let yellow = s.add_material(glow(Color::new(0.9, 0.8, 0.1)));
    (0..8)
        .flat_map(|k| {
            let x = -3.5 + k as f32;
            let m = if k % 2 == 0 { blue } else { yellow };
            // Each stripe 1 wide and 6 tall: two squares stacked.
            [
                square(s, Vec3::new(x, 1.5, -3.0), Vec3::X, Vec3::Y, 0.5, m, 1.0),
                square(s, Vec3::new(x, 0.5, -3.0), Vec3::X, Vec3::Y, 0.5, m, 1.0),
                square(s, Vec3::new(x, -0.5, -3.0), Vec3::X, Vec3::Y, 0.5, m, 1.0),
                square(s, Vec3::new(x, -1.5, -3.0), Vec3::X, Vec3::Y, 0.5, m, 1.0),
            ]
        })
        .collect()
}

#[test]
fn glass_sphere_refracts_the_stripes() {
    // Glowing stripes (blue (0.1, 0.2, 0.9) -> (26, 51, 230), yellow
    // (0.9, 0.8, 0.1) -> (230, 204, 26)) 3 units behind a clear glass sphere
    // (Kt 1, ior 1.5, no Kd/Ks). A ball lens of radius 1 and index 1.5 has
    // its focus 1.5 from its centre, so the wall stands at twice the focal
    // length: inside the sphere the stripes appear swapped left-right at
    // about their own width (blue on the left of the centre line, where the
    // wall itself is yellow). Near the rim the rays are bent so far that they
    // miss the wall and see the black background, as do the bands above and
    // below the wall (which is 4 tall; the view is 5.8 tall there).
    let mut s = Scene::new(Format::RayA2);
    let g = s.add_material(Material {
        transmission: Color::ONE,
        ior: 1.5,
        ..material(Color::ZERO, Color::ZERO, 0.0, 1.0)
    });
    let mut nodes = stripes(&mut s);
    nodes.push(sphere(DVec3::ZERO, 1.0, g));
    s.root = Node::group(nodes);
    s.camera = Some(look(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 20.0));
    check("glass_sphere", &render_scene(&s, &opts(96, 72)).image);
}

#[test]
fn tinted_shadow_and_back_lighting() {
    // A light at (0, 3, 0) above a translucent sheet at y = 1.5 (Kt (0.8, 0.4, 0.1),
    // Kd 0.5, no ambient) and a white floor (Kd 0.8). The floor's shadow of
    // the sheet is tinted orange: 0.8·(0.8, 0.4, 0.1) of the light. The
    // camera looks up at the sheet's underside from below-front, so the sheet
    // itself shows the slide-28 term Kt·Kd·max(0, -n·l) (lit from the far
    // side): (0.8, 0.4, 0.1)·0.5·cos ≈ (0.40, 0.20, 0.05) -> (101, 50, 13) at
    // pixel (48, 24), plus what it transmits of the background (black).
    // Depth 1. The shadow straight under the light is 0.8·Kt·1 =
    // (0.64, 0.32, 0.08) -> (163, 82, 20); pixel (48, 50), a little off the
    // vertical, is (161, 80, 20). The lit floor outside it is grey.
    let mut s = Scene::new(Format::RayA2);
    s.lights
        .push(point_light(DVec3::new(0.0, 3.0, 0.0), Attenuation::NONE));
    let sheet_m = s.add_material(Material {
        transmission: Color::new(0.8, 0.4, 0.1),
        ..material(Color::ZERO, Color::splat(0.5), 0.0, 1.0)
    });
    let floor_m = s.add_material(material(Color::ZERO, Color::splat(0.8), 0.0, 1.0));
    let sheet = square(
        &mut s,
        Vec3::new(0.0, 1.5, 0.0),
        Vec3::Z,
        Vec3::X,
        0.7,
        sheet_m,
        1.0,
    );
    let fl = square(&mut s, Vec3::ZERO, Vec3::Z, Vec3::X, 4.0, floor_m, 1.0);
    s.root = Node::group(vec![sheet, fl]);
    s.camera = Some(look(
        DVec3::new(0.0, 0.9, 4.0),
        DVec3::new(0.0, 0.8, 0.0),
        30.0,
    ));
    check(
        "tinted_shadow_backlight",
        &render_scene(
            &s,
            &RenderSettings {
                depth: 1,
                ..opts(96, 72)
            },
        )
        .image,
    );
}

#[test]
fn texture_is_bilinear_and_wraps() {
    // A 4×4 checker texture (white and dark red texels, top-left texel white)
    // on a square facing the camera with uv from 0 to 2, so the checker
    // repeats twice each way (wrap-around). Magnified 12×, the bilinear
    // filter makes soft ramps between texel centres instead of hard edges.
    // Ka = Kd = 1 under Ia = 1 and no lights: the pixel is the texel colour.
    let mut s = Scene::new(Format::RayA2);
    s.ambient = Color::ONE;
    let texels = (0..16)
        .map(|k| {
            let (col, row) = (k % 4, k / 4);
            if (col + row) % 2 == 0 {
                [1.0, 1.0, 1.0]
            } else {
                [0.4, 0.05, 0.05]
            }
        })
        .collect();
    let t = s.add_texture(Texture {
        path: PathBuf::from("checker"),
        image: Some(Arc::new(TextureImage {
            width: 4,
            height: 4,
            texels,
        })),
    });
    let m = s.add_material(Material {
        texture: Some(t),
        ..material(Color::ONE, Color::ZERO, 0.0, 1.0)
    });
    let q = square(&mut s, Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, m, 2.0);
    s.root = Node::group(vec![q]);
    s.camera = Some(look(DVec3::new(0.0, 0.0, 2.5), DVec3::ZERO, 22.0));
    check("texture_checker", &render_scene(&s, &opts(96, 96)).image);
}

#[test]
fn sphere_light_soft_shadow() {
    // A sphere light (radius 0.6) above a small sphere on the floor, 16
    // shadow samples: the shadow has a dark core and a soft penumbra,
    // unlike a point light's hard edge (the lit terms treat the light as a
    // point at its centre).
    let mut s = Scene::new(Format::RayA2);
    s.lights.push(Light::single(
        LightKind::Sphere {
            position: DVec3::new(0.5, 2.0, 0.0),
            radius: 0.6,
            attenuation: Attenuation::NONE,
        },
        Color::splat(0.8),
    ));
    let m = s.add_material(material(Color::ZERO, Color::splat(0.8), 0.0, 1.0));
    let f = floor(&mut s);
    s.root = Node::group(vec![f, sphere(DVec3::new(0.0, 0.4, 0.0), 0.4, m)]);
    s.camera = Some(look(
        DVec3::new(0.0, 2.5, 3.0),
        DVec3::new(0.0, 0.2, 0.0),
        25.0,
    ));
    let o = RenderSettings {
        light_samples: 16,
        ..opts(96, 72)
    };
    check("soft_shadow", &render_scene(&s, &o).image);
}

#[test]
fn stratified_samples_smooth_an_edge() {
    // A glowing white triangle on black at 32×24 with 9 samples per pixel:
    // its slanted edges take intermediate greys in multiples of 1/9
    // (28, 57, 85, ... levels) where a pixel is partly covered.
    let mut s = Scene::new(Format::RayA2);
    let m = s.add_material(glow(Color::ONE));
    let mesh = s.add_mesh(Mesh {
        positions: vec![
            Vec3::new(-1.0, -0.8, 0.0),
            Vec3::new(1.2, -0.5, 0.0),
            Vec3::new(0.1, 0.9, 0.0),
        ],
        ..Mesh::default()
    });
    s.root = Node::group(vec![Node::Triangles {
        origins: Vec::new(),
        mesh,
        tris: vec![Tri {
            v: [0, 1, 2],
            material: m,
        }],
    }]);
    s.camera = Some(look(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 20.0));
    check(
        "antialiased_edge",
        &render_scene(
            &s,
            &RenderSettings {
                samples: 9,
                ..opts(32, 24)
            },
        )
        .image,
    );
}

#[test]
fn normal_aov_as_png() {
    // The normal AOV of a sphere and a floor mapped by 0.5·(n + 1): the floor
    // (n = +y) is (128, 255, 128) (pixel (32, 45)), the sphere a smooth
    // normal map (the point facing the camera, n = +z, would be
    // (128, 128, 255); pixel (32, 30), on the sphere's lower half, is
    // (133, 41, 221): n ≈ (0.04, -0.68, 0.73)), misses black.
    let mut s = Scene::new(Format::RayA2);
    let m = s.add_material(material(Color::ZERO, Color::ONE, 0.0, 1.0));
    let f = floor(&mut s);
    s.root = Node::group(vec![f, sphere(DVec3::new(0.0, 0.6, 0.0), 0.6, m)]);
    s.camera = Some(look(
        DVec3::new(0.0, 1.0, 4.0),
        DVec3::new(0.0, 0.5, 0.0),
        20.0,
    ));
    let out = render_scene(
        &s,
        &RenderSettings {
            aov: Some(Aov::Normal),
            ..opts(64, 48)
        },
    );
    let shown = render::aov::to_displayable(&out.aov.unwrap().1, Aov::Normal);
    check("aov_normal", &shown);
}
