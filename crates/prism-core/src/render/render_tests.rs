//! End-to-end checks of the renderer on tiny scenes built in code, each
//! value computed by hand in its comment.

use super::integrator::Whitted;
use super::*;
use crate::geometry::{Ray, World};
use crate::scene::{
    Attenuation, Camera, Format, Light, LightKind, Material, Mesh, Node, Shape, Tri,
};
use glam::{DVec3, Vec3};

fn material(ka: f32, kd: Color, ks: f32, shininess: f32) -> Material {
    Material {
        name: String::new(),
        emissive: Color::ZERO,
        ambient: Color::splat(ka),
        diffuse: kd,
        specular: Color::splat(ks),
        shininess,
        transmission: Color::ZERO,
        ior: 1.0,
        texture: None,
    }
}

/// A material that only glows with `color` (no light interaction).
fn glow(color: Color) -> Material {
    Material {
        emissive: color,
        ..material(0.0, Color::ZERO, 0.0, 1.0)
    }
}

fn glass(ior: f32) -> Material {
    Material {
        transmission: Color::ONE,
        ior,
        ..material(0.0, Color::ZERO, 0.0, 1.0)
    }
}

fn camera(position: DVec3, direction: DVec3, half_angle_deg: f64) -> Camera {
    Camera {
        position,
        direction,
        up: if direction.cross(DVec3::Y).length() > 0.1 {
            DVec3::Y
        } else {
            DVec3::Z
        },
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

/// A square of side `2·half` centred at `c`, spanned by unit axes `a`, `b`
/// (normal `a × b`), as two triangles in mesh `mesh` of `scene`.
fn square(scene: &mut Scene, c: Vec3, a: Vec3, b: Vec3, half: f32, material: u32) -> Node {
    let mesh = scene.add_mesh(Mesh {
        positions: vec![
            c - half * a - half * b,
            c + half * a - half * b,
            c + half * a + half * b,
            c - half * a + half * b,
        ],
        ..Mesh::default()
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

fn options(width: u32, height: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        execution: Execution::Pool { threads: Some(1) },
        ..Default::default()
    }
}

/// Renders, and checks that the 8-bit image made tile by tile is the
/// film's `to_rgb8`.
fn run(scene: &Scene, o: &RenderOptions) -> Rendered {
    let world = World::build(scene, 0.0).expect("world");
    let out = render(scene, &world, o, &Control::default()).expect("render");
    assert_eq!(out.rgb8, out.image.to_rgb8());
    out
}

fn close(a: Color, b: Color) -> bool {
    (a - b).abs().max_element() < 1e-5
}

#[test]
fn head_on_lit_sphere_pixel() {
    // Unit sphere at the origin seen by a 1×1 camera at (0,0,5): the centre
    // ray hits (0,0,1) with n = w = +z. A point light at the eye is 4 away
    // with attenuation 1/(1 + 0.25·4) = 1/2; n·l = 1 and v·R = 1.
    // I = Ia·Ka + A·(Kd + Ks) = 0.5·0.2 + 0.5·((0.5, 0.25, 0) + 0.3)
    //   = (0.5, 0.375, 0.25). The mirror ray goes back to +z and misses
    // (black background), adding nothing.
    let mut s = Scene::new(Format::RayA2);
    s.camera = Some(camera(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 30.0));
    s.ambient = Color::splat(0.5);
    s.lights.push(Light::single(
        LightKind::Point {
            position: DVec3::new(0.0, 0.0, 5.0),
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.25,
                quadratic: 0.0,
            },
        },
        Color::ONE,
    ));
    let m = s.add_material(material(0.2, Color::new(0.5, 0.25, 0.0), 0.3, 10.0));
    s.root = Node::group(vec![sphere(DVec3::ZERO, 1.0, m)]);
    let out = run(&s, &options(1, 1));
    assert!(
        close(out.image.get(0, 0), Color::new(0.5, 0.375, 0.25)),
        "{}",
        out.image.get(0, 0)
    );
    // Its terms: ambient 0.5·0.2 = 0.1, diffuse A·Kd = (0.25, 0.125, 0),
    // specular A·Ks·1 = 0.15, nothing emitted, reflected or transmitted,
    // nothing shadowed.
    let term = |t: Term| {
        let o = RenderOptions {
            aov: Some(Aov::Term(t)),
            ..options(1, 1)
        };
        run(&s, &o).aov.expect("aov").get(0, 0)
    };
    assert!(close(term(Term::Ambient), Color::splat(0.1)));
    assert!(close(term(Term::Diffuse), Color::new(0.25, 0.125, 0.0)));
    assert!(close(term(Term::Specular), Color::splat(0.15)));
    for t in [
        Term::Emissive,
        Term::Reflected,
        Term::Transmitted,
        Term::Shadowed,
    ] {
        assert_eq!(term(t), Color::ZERO, "{t:?}");
    }
    // 8 bits: 127.5+0.5 = 128, 95.625+0.5 -> 96, 63.75+0.5 -> 64.
    assert_eq!(out.image.to_rgb8(), vec![128, 96, 64]);
    // One camera ray, one shadow ray, one reflected ray (Ks = 0.3), nothing transmitted.
    assert_eq!(
        out.stats,
        RayStats {
            camera: 1,
            shadow: 1,
            reflected: 1,
            transmitted: 0
        }
    );
}

/// A mirror square at z = 0 facing the camera at (0,0,5); behind the camera
/// a wall at z = 10 glowing `wall`.
fn mirror_scene(ks: f32) -> Scene {
    let mut s = Scene::new(Format::RayA2);
    s.camera = Some(camera(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 10.0));
    let mirror = s.add_material(material(0.0, Color::ZERO, ks, 1.0));
    let wall = s.add_material(glow(Color::new(0.25, 0.5, 1.0)));
    let m = square(&mut s, Vec3::ZERO, Vec3::X, Vec3::Y, 5.0, mirror);
    let w = square(
        &mut s,
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::Y,
        Vec3::X,
        50.0,
        wall,
    );
    s.root = Node::group(vec![m, w]);
    s
}

#[test]
fn mirror_shows_the_wall_behind_the_camera() {
    // The centre ray meets the mirror at the origin, reflects straight back
    // (r = 2(n·w)n - w = +z), passes the eye and hits the glowing wall:
    // I = Ks·Ke = 0.8·(0.25, 0.5, 1) = (0.2, 0.4, 0.8).
    let s = mirror_scene(0.8);
    let out = run(&s, &options(1, 1));
    assert!(
        close(out.image.get(0, 0), Color::new(0.2, 0.4, 0.8)),
        "{}",
        out.image.get(0, 0)
    );
    // Depth 0: no recursive terms, the mirror is black.
    let out = run(
        &s,
        &RenderOptions {
            depth: 0,
            ..options(1, 1)
        },
    );
    assert_eq!(out.image.get(0, 0), Color::ZERO);
    // A weight below the cut-off is not traced: Ks = 1e-5 < 1e-4.
    let out = run(&mirror_scene(1e-5), &options(1, 1));
    assert_eq!(out.stats.reflected, 0);
    assert_eq!(out.image.get(0, 0), Color::ZERO);
}

#[test]
fn refraction_through_a_sphere_by_hand() {
    // Glass unit sphere (ior 1.5), ray from (0, 0.5, 5) along -z.
    // Entry P1 = (0, 0.5, √0.75) = (0, 0.5, 0.8660254), n = P1, cos θi = 0.8660254 (30°),
    // η = 1/1.5: sin θr = 1/3, cos θr = 0.9428090,
    // d' = (η cos θi - cos θr)·n - η·w = -0.3654587·P1 - (0, 0, 0.6666667)
    //    = (0, -0.1827294, -0.9831633).
    // Chord inside a unit sphere: t = -2·P1·d' = 2·cos θr = 1.8856181, exit
    // P2 = P1 + t·d' = (0, 0.1554421, -0.9878441).
    // Leaving (η = 1.5), facing normal -P2, cos θi = 0.9428090, sin θr = 0.5:
    // d'' = (1.5·0.9428090 - 0.8660254)·(-P2) + 1.5·d' = (0, -0.3593055, -0.9332205),
    // a total bend of atan(0.3593/0.9332) = 21.06° = 2·(30° - 19.47°).
    let mut s = Scene::new(Format::RayA2);
    let g = s.add_material(glass(1.5));
    // Target: a small glowing square on the plane z = -5 where d'' lands:
    // from P2, t = (−5 + 0.9878441)/(−0.9332205) = 4.2992595,
    // y = 0.1554421 − 0.3593055·4.2992595 = −1.3893, x = 0.
    let t = s.add_material(glow(Color::new(1.0, 0.5, 0.25)));
    let target = square(
        &mut s,
        Vec3::new(0.0, -1.3893, -5.0),
        Vec3::X,
        Vec3::Y,
        0.01,
        t,
    );
    s.root = Node::group(vec![sphere(DVec3::ZERO, 1.0, g), target]);
    s.camera = Some(camera(DVec3::new(0.0, 0.5, 5.0), DVec3::NEG_Z, 10.0));
    let world = World::build(&s, 0.0).unwrap();

    let ray = Ray::new(Vec3::new(0.0, 0.5, 5.0), Vec3::NEG_Z);
    let h1 = world.intersect(&ray, f32::INFINITY).unwrap();
    assert!((h1.p - Vec3::new(0.0, 0.5, 0.866_025_4)).length() < 1e-5);
    let tracer = Whitted::new(&s, &world, &options(1, 1));
    let d1 = tracer.transmitted_direction(&ray, &h1).unwrap();
    assert!(
        (d1 - Vec3::new(0.0, -0.182_729_4, -0.983_163_3)).length() < 1e-5,
        "{d1}"
    );
    let inner = Ray::new(h1.spawn_origin(d1), d1);
    let h2 = world.intersect(&inner, f32::INFINITY).unwrap();
    assert!(
        (h2.p - Vec3::new(0.0, 0.155_442_1, -0.987_844_1)).length() < 1e-5,
        "{}",
        h2.p
    );
    let d2 = tracer.transmitted_direction(&inner, &h2).unwrap();
    assert!(
        (d2 - Vec3::new(0.0, -0.359_305_5, -0.933_220_5)).length() < 1e-5,
        "{d2}"
    );

    // The whole recursion: Kt·Kt·Ke of the target = (1, 0.5, 0.25); an
    // undeflected ray would pass at y = 0.5 and see black.
    let out = run(&s, &options(1, 1));
    assert!(
        close(out.image.get(0, 0), Color::new(1.0, 0.5, 0.25)),
        "{}",
        out.image.get(0, 0)
    );
    assert_eq!(out.stats.transmitted, 2);
}

#[test]
fn total_internal_reflection_drops_the_transmitted_ray() {
    // Glass cube [-1,1]³ seen along (1,-1,0)/√2, entering the top face at
    // (0.5, 1, 0) at 45°. Inside, sin θr = 0.7071/ior; the ray then meets
    // the side x = 1, whose normal makes 90° - θr with it:
    // ior 1.5: θr = 28.13°, side incidence 61.87° > critical 41.81°: TIR,
    //          the transmitted share is lost, the pixel is black (Ks = 0).
    // ior 1.2: θr = 36.10°, incidence 53.90° < critical 56.44°: it leaves
    //          and reaches the glowing wall at x = 5.
    // ior 1.0: straight through to the wall.
    let shoot = |ior: f32| {
        let mut s = Scene::new(Format::RayA2);
        let g = s.add_material(glass(ior));
        let w = s.add_material(glow(Color::new(0.5, 1.0, 0.5)));
        let wall = square(&mut s, Vec3::new(5.0, 0.0, 0.0), Vec3::Z, Vec3::Y, 50.0, w);
        let cube = Node::Shape {
            origin: None,
            shape: Shape::Box {
                center: DVec3::ZERO,
                size: DVec3::splat(2.0),
            },
            material: g,
        };
        s.root = Node::group(vec![cube, wall]);
        s.camera = Some(camera(
            DVec3::new(-2.5, 4.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            10.0,
        ));
        run(&s, &options(1, 1))
    };
    let green = Color::new(0.5, 1.0, 0.5);
    assert!(close(shoot(1.0).image.get(0, 0), green));
    assert!(close(shoot(1.2).image.get(0, 0), green));
    let tir = shoot(1.5);
    assert_eq!(tir.image.get(0, 0), Color::ZERO);
    // Only the entering ray was transmitted.
    assert_eq!(tir.stats.transmitted, 1);
}

#[test]
fn red_object_at_the_top_of_the_view_is_in_row_0() {
    // 1×4 image, θ = 30°: row 0 is j = 3 from the bottom, its centre at
    // height (3.5/4·2 - 1)·tan 30° = 0.4330 on the plane at distance 1, so
    // at z = -10 it looks at y = 4.330, where the red sphere is. Row 1
    // looks at y = 1.443, below the sphere's bottom 3.33.
    let mut s = Scene::new(Format::RayA2);
    let red = s.add_material(glow(Color::new(1.0, 0.0, 0.0)));
    s.root = Node::group(vec![sphere(DVec3::new(0.0, 4.33, -10.0), 1.0, red)]);
    s.camera = Some(camera(DVec3::ZERO, DVec3::NEG_Z, 30.0));
    let out = run(&s, &options(1, 4));
    assert_eq!(
        out.image.to_rgb8(),
        vec![255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    );
}

#[test]
fn same_bytes_for_any_thread_count() {
    let s = default_scene::default_scene();
    let o = RenderOptions {
        samples: 4,
        ..options(40, 30)
    };
    let one = run(&s, &o);
    let two = run(
        &s,
        &RenderOptions {
            execution: Execution::Pool { threads: Some(2) },
            ..o.clone()
        },
    );
    assert_eq!(one.image.to_rgb8(), two.image.to_rgb8());
    assert_eq!(one.image, two.image, "even the linear values");
    assert_eq!(one.stats, two.stats);
    assert_eq!(one.stats.camera, 40 * 30 * 4);
}

#[test]
fn one_sample_is_the_pixel_centre() {
    let s = default_scene::default_scene();
    let world = World::build(&s, 0.0).unwrap();
    let o = options(8, 6);
    let out = render(&s, &world, &o, &Control::default()).unwrap();
    let rays = CameraRays::new(s.camera.as_ref().unwrap(), 8, 6).unwrap();
    let tracer = Whitted::new(&s, &world, &o);
    for (x, y) in [(0, 0), (3, 2), (7, 5)] {
        let mut rng = sampler::Rng::for_pixel(x, y);
        let mut stats = RayStats::default();
        let mut st = integrator::PixelState {
            rng: &mut rng,
            stats: &mut stats,
            occluders: &mut Default::default(),
        };
        let centre = rays.ray(x, y, glam::Vec2::splat(0.5));
        assert_eq!(
            out.image.get(x, y),
            tracer.trace(&centre, o.depth, Color::ONE, &mut st)
        );
    }
}

#[test]
fn shadows_dim_and_no_shadows_does_not() {
    // A floor at y = 0 facing up, a light 2 above, an opaque blocker at
    // y = 1 between them: the floor point under the light is dark with
    // shadows (only Ia·Ka = 0.5·0.2 = 0.1) and lit without: 0.1 + Kd·1 = 0.9.
    let mut s = Scene::new(Format::RayA2);
    s.ambient = Color::splat(0.5);
    s.lights.push(Light::single(
        LightKind::Point {
            position: DVec3::new(0.0, 2.0, 0.0),
            attenuation: Attenuation::NONE,
        },
        Color::ONE,
    ));
    let floor_m = s.add_material(material(0.2, Color::splat(0.8), 0.0, 1.0));
    let block_m = s.add_material(material(0.0, Color::ZERO, 0.0, 1.0));
    let floor = square(&mut s, Vec3::ZERO, Vec3::Z, Vec3::X, 5.0, floor_m);
    // Off-centre, so the shadow ray crosses one triangle's inside and not
    // the diagonal both triangles share.
    let blocker = square(
        &mut s,
        Vec3::new(0.03, 1.0, 0.01),
        Vec3::Z,
        Vec3::X,
        0.1,
        block_m,
    );
    s.root = Node::group(vec![floor, blocker]);
    // Looking at the origin from the side, under the blocker.
    s.camera = Some(camera(
        DVec3::new(0.0, 0.5, 4.0),
        DVec3::new(0.0, -0.5, -4.0),
        5.0,
    ));
    let lit = run(
        &s,
        &RenderOptions {
            shadows: false,
            ..options(1, 1)
        },
    );
    assert!(
        close(lit.image.get(0, 0), Color::splat(0.9)),
        "{}",
        lit.image.get(0, 0)
    );
    assert_eq!(lit.stats.shadow, 0);
    let dark = run(&s, &options(1, 1));
    assert!(
        close(dark.image.get(0, 0), Color::splat(0.1)),
        "{}",
        dark.image.get(0, 0)
    );
    // A blocker with Kt = (0.5, 0.25, 0) lets that much through (one crossing):
    // 0.1 + 0.8·(0.5, 0.25, 0) = (0.5, 0.3, 0.1).
    s.materials[block_m as usize].transmission = Color::new(0.5, 0.25, 0.0);
    let tinted = run(
        &s,
        &RenderOptions {
            depth: 0,
            ..options(1, 1)
        },
    );
    assert!(
        close(tinted.image.get(0, 0), Color::new(0.5, 0.3, 0.1)),
        "{}",
        tinted.image.get(0, 0)
    );
}

#[test]
fn aov_images_hold_raw_first_hit_values() {
    // The head-on sphere again, 3×1 with a narrow view: the centre pixel
    // hits at distance 4 with normal +z, the sides miss.
    let mut s = Scene::new(Format::RayA2);
    let m = s.add_material(material(0.2, Color::ONE, 0.0, 1.0));
    s.root = Node::group(vec![sphere(DVec3::ZERO, 1.0, m)]);
    s.camera = Some(camera(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 20.0));
    for (kind, centre, side) in [
        (Aov::Depth, Color::splat(4.0), Color::splat(f32::INFINITY)),
        (Aov::Normal, Vec3::Z, Color::ZERO),
        (Aov::Id, Color::ZERO, Color::splat(-1.0)),
    ] {
        let out = run(
            &s,
            &RenderOptions {
                aov: Some(kind),
                ..options(3, 1)
            },
        );
        let a = out.aov.unwrap();
        assert!(close(a.get(1, 0), centre), "{kind:?} {}", a.get(1, 0));
        assert_eq!(a.get(0, 0), side, "{kind:?}");
        assert_eq!(a.get(2, 0), side, "{kind:?}");
    }
}

#[test]
fn progress_reaches_the_pixel_count() {
    let s = default_scene::default_scene();
    let world = World::build(&s, 0.0).unwrap();
    let last = std::sync::atomic::AtomicU64::new(0);
    let o = RenderOptions {
        depth: 0,
        execution: Execution::Pool { threads: Some(2) },
        ..options(40, 20)
    };
    let progress = |done, total| {
        assert_eq!(total, 800);
        last.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
    };
    let control = Control {
        progress: &progress,
        cancel: None,
    };
    render(&s, &world, &o, &control).unwrap();
    assert_eq!(last.into_inner(), 800);
}

/// A thread that stalls (a costly tile, a vCPU the host takes away) must
/// not keep tiles from the others: every tile is a job of its own that an
/// idle thread can steal. Here the first thread to finish a tile waits, in
/// the progress callback, until the others have rendered every other tile.
/// With rayon's default splitting the rest of its range would stay with it
/// and the wait would run out.
#[test]
fn a_stalled_thread_keeps_no_tiles_from_the_others() {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::time::{Duration, Instant};
    let s = default_scene::default_scene();
    let world = World::build(&s, 0.0).unwrap();
    let o = RenderOptions {
        depth: 0,
        execution: Execution::Pool { threads: Some(2) },
        ..options(256, 256)
    };
    let tile = (TILE * TILE) as u64;
    let (done, stalled, others_finished) = (
        AtomicU64::new(0),
        AtomicBool::new(false),
        AtomicBool::new(false),
    );
    let progress = |now, total| {
        done.fetch_max(now, Ordering::SeqCst);
        if stalled.swap(true, Ordering::SeqCst) {
            return;
        }
        // Only the first call waits; the limit keeps a failure from hanging.
        let start = Instant::now();
        while done.load(Ordering::SeqCst) < total - tile
            && start.elapsed() < Duration::from_secs(20)
        {
            std::thread::sleep(Duration::from_millis(1));
        }
        others_finished.store(
            done.load(Ordering::SeqCst) >= total - tile,
            Ordering::SeqCst,
        );
    };
    let control = Control {
        progress: &progress,
        cancel: None,
    };
    render(&s, &world, &o, &control).unwrap();
    assert!(
        others_finished.into_inner(),
        "the other thread ran out of tiles it could take"
    );
}

#[test]
fn scene_without_camera_gets_the_automatic_one() {
    // A sphere of radius 1 at (0, 0, -3): the automatic camera frames it
    // from +z, so the centre pixel sees it (Ka·Ia = 1·1 = 1 for a glowing
    // check), the corner pixels do not.
    let mut s = Scene::new(Format::Obj);
    s.ambient = Color::ONE;
    let m = s.add_material(material(1.0, Color::ZERO, 0.0, 1.0));
    s.root = Node::group(vec![sphere(DVec3::new(0.0, 0.0, -3.0), 1.0, m)]);
    let out = run(&s, &options(9, 9));
    assert_eq!(out.image.get(4, 4), Color::ONE);
    assert_eq!(out.image.get(0, 0), Color::ZERO);
}

#[test]
fn deepest_recursion_between_parallel_mirrors() {
    // Two perfect mirrors (Ks = 1, weight never drops) at z = -1 and z = +1
    // facing each other, each glowing Ke = 0.001; the eye between them looks
    // down -z. The camera ray (depth D) and its D reflections make D + 1
    // hits, each adding Ke: at D = MAX_DEPTH = 256, 257·0.001 = 0.257. This
    // also checks that the deepest allowed recursion fits the worker stack.
    let mut s = Scene::new(Format::RayA2);
    let m = s.add_material(Material {
        emissive: Color::splat(0.001),
        ..material(0.0, Color::ZERO, 1.0, 1.0)
    });
    let back = square(&mut s, Vec3::new(0.0, 0.0, -1.0), Vec3::X, Vec3::Y, 10.0, m);
    let front = square(&mut s, Vec3::new(0.0, 0.0, 1.0), Vec3::Y, Vec3::X, 10.0, m);
    s.root = Node::group(vec![back, front]);
    s.camera = Some(camera(DVec3::ZERO, DVec3::NEG_Z, 10.0));
    let o = RenderOptions {
        depth: options::MAX_DEPTH,
        ..options(1, 1)
    };
    let out = run(&s, &o);
    assert!(
        (out.image.get(0, 0).x - 0.257).abs() < 1e-5,
        "{}",
        out.image.get(0, 0)
    );
    assert_eq!(out.stats.reflected, 256);
}

#[test]
fn releasing_the_geometry_after_the_build_changes_no_pixel() {
    let mut s = default_scene::default_scene();
    let o = options(40, 30);
    let world = World::build(&s, 0.0).expect("world");
    let before = render(&s, &world, &o, &Control::default()).expect("render");
    let held = s.memory_bytes();
    s.release_geometry();
    assert!(s.meshes.is_empty() && s.memory_bytes() < held);
    let after = render(&s, &world, &o, &Control::default()).expect("render");
    assert_eq!(before.image, after.image);
    assert_eq!(before.stats, after.stats);
}

#[test]
fn packets_of_camera_rays_give_the_pixels_of_single_rays() {
    // 37×23 cuts both the 16×16 tiles and the 4×4 packet blocks short;
    // four jittered samples and a sphere light make every pixel draw from
    // its generator between its camera rays, so the order of draws matters.
    let mut s = default_scene::default_scene();
    s.lights.push(Light::single(
        LightKind::Sphere {
            position: DVec3::new(2.0, 4.0, 3.0),
            radius: 0.7,
            attenuation: Attenuation::NONE,
        },
        Color::splat(0.5),
    ));
    let world = World::build(&s, 0.0).unwrap();
    let o = RenderOptions {
        samples: 4,
        light_samples: 3,
        ..options(37, 23)
    };
    let out = render(&s, &world, &o, &Control::default()).unwrap();
    let rays = CameraRays::new(s.camera.as_ref().unwrap(), 37, 23).unwrap();
    let tracer = Whitted::new(&s, &world, &o);
    let mut stats = RayStats::default();
    for y in 0..23 {
        for x in 0..37 {
            let mut rng = sampler::Rng::for_pixel(x, y);
            let mut sum = Color::ZERO;
            for k in 0..o.samples {
                let ray = rays.ray(x, y, sampler::stratified(k, o.samples, &mut rng));
                let mut st = integrator::PixelState {
                    rng: &mut rng,
                    stats: &mut stats,
                    occluders: &mut Default::default(),
                };
                sum += tracer.trace(&ray, o.depth, Color::ONE, &mut st);
            }
            assert_eq!(out.image.get(x, y), sum / o.samples as f32, "pixel {x},{y}");
        }
    }
    assert_eq!(out.stats.shadow, stats.shadow);
}

#[test]
fn the_terms_add_up_to_the_colour_and_shadowed_is_what_shadows_took() {
    // The built-in room: a mirror and a glass ball, one light, shadows; every
    // pixel's six terms sum to its colour, with 4 samples per pixel.
    let s = default_scene::default_scene();
    let o = RenderOptions {
        samples: 4,
        ..options(48, 36)
    };
    let image = run(&s, &o).image;
    let term = |t: Term| {
        let o = RenderOptions {
            aov: Some(Aov::Term(t)),
            ..o.clone()
        };
        run(&s, &o).aov.expect("aov")
    };
    let parts = [
        Term::Emissive,
        Term::Ambient,
        Term::Diffuse,
        Term::Specular,
        Term::Reflected,
        Term::Transmitted,
    ]
    .map(term);
    let shadowed = term(Term::Shadowed);
    let mut some_shadow = 0;
    for (i, c) in image.pixels.iter().enumerate() {
        let sum: Color = parts.iter().map(|f| f.pixels[i]).sum();
        assert!(
            (sum - *c).abs().max_element() < 1e-5,
            "pixel {i}: {sum} vs {c}"
        );
        let lost = shadowed.pixels[i];
        assert!(lost.min_element() >= 0.0, "pixel {i}: {lost}");
        some_shadow += (lost.max_element() > 0.01) as usize;
    }
    // The balls shadow the floor.
    assert!(some_shadow > 20, "{some_shadow} shadowed pixels");
}
