//! No secondary ray meets the triangle it leaves (SPEC 2): large tilted
//! triangles from 1e-3 to 1e6 units, their corners listed in every order,
//! hit near each corner, on the edges and inside, some placed so that the
//! hit lies near the world's origin while the corners are far from it (the
//! mirror of the course's `7.reflect.ray`). Shadow, mirror and straight-through
//! rays spawned from every hit record are traced on every path: the SIMD and
//! portable single-ray kernels, closest hit and any hit, and the packets.
//! The world holds that one triangle, so any hit at all is a self-hit.

use super::*;
use crate::geometry::world_tests::{scene_with, triangles, Rng};
use crate::scene::Node;
use glam::DVec3;

/// Corners of a triangle about `size` across, tilted at random: three
/// points on a circle at angles at least 40° apart (no slivers, whose
/// tests lose their accuracy for other reasons), shifted so that the
/// barycentric point `anchor` lands at `at`.
fn random_triangle(rng: &mut Rng, size: f64, anchor: [f64; 3], at: DVec3) -> [DVec3; 3] {
    let normal = rng.unit();
    let (u, v) = normal.any_orthonormal_pair();
    let mut angles = [0.0; 3];
    loop {
        for a in &mut angles {
            *a = rng.range(0.0, std::f64::consts::TAU);
        }
        let apart = |a: f64, b: f64| {
            let d = (a - b).rem_euclid(std::f64::consts::TAU);
            d.min(std::f64::consts::TAU - d) > 40f64.to_radians()
        };
        if apart(angles[0], angles[1]) && apart(angles[1], angles[2]) && apart(angles[0], angles[2])
        {
            break;
        }
    }
    let corners = angles.map(|a| 0.5 * size * (a.cos() * u + a.sin() * v));
    let point = anchor[0] * corners[0] + anchor[1] * corners[1] + anchor[2] * corners[2];
    corners.map(|c| c - point + at)
}

/// Barycentric points: near each corner, near each edge's middle, the
/// centre.
fn targets() -> Vec<[f64; 3]> {
    let near = |k: usize| {
        let mut w = [0.002; 3];
        w[k] = 0.996;
        w
    };
    vec![
        near(0),
        near(1),
        near(2),
        [0.499, 0.499, 0.002],
        [0.002, 0.499, 0.499],
        [0.499, 0.002, 0.499],
        [1.0 / 3.0; 3],
    ]
}

const ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// A unit direction making an angle of at least `asin(min_cos)` with the
/// plane of normal `n`, on the side `side` (+1 or -1) of it.
fn leaving(rng: &mut Rng, n: DVec3, side: f64, min_cos: f64) -> DVec3 {
    let (u, v) = n.any_orthonormal_pair();
    let cos = rng.range(min_cos, 1.0);
    let phi = rng.range(0.0, std::f64::consts::TAU);
    let sin = (1.0 - cos * cos).sqrt();
    (side * cos * n + sin * (phi.cos() * u + phi.sin() * v)).normalize()
}

/// One world of one triangle; camera rays to `targets` from the front and
/// the back; every secondary ray of every hit traced on every path.
/// Returns (camera hits, secondary rays traced) and the self-hits found.
fn check_triangle(corners: [DVec3; 3], size: f64, rng: &mut Rng) -> (usize, usize, Vec<String>) {
    let mut scene = scene_with(vec![]);
    let verts: Vec<[f32; 3]> = corners.iter().map(|c| c.as_vec3().to_array()).collect();
    scene.root = Node::group(vec![triangles(&mut scene, &verts, 0)]);
    let w = World::build(&scene, 0.0).unwrap();
    let f: Vec<Vec3> = verts.iter().map(|v| Vec3::from_array(*v)).collect();
    let n = (f[1] - f[0]).cross(f[2] - f[0]).as_dvec3().normalize();
    let mut bad = Vec::new();
    let mut camera = Vec::new();
    for weights in targets() {
        let p = weights[0] * corners[0] + weights[1] * corners[1] + weights[2] * corners[2];
        for side in [1.0, -1.0] {
            let eye = p + leaving(rng, n, side, 0.05) * size * rng.range(0.3, 30.0);
            camera.push(Ray::new(eye.as_vec3(), (p - eye).normalize().as_vec3()));
        }
    }
    let mut packet_hits = vec![None; camera.len()];
    w.intersect_packet(&camera, f32::INFINITY, &mut packet_hits);
    let mut secondary = Vec::new();
    let mut hits = 0;
    for (ray, packet_hit) in camera.iter().zip(&packet_hits) {
        let Some(hit) = w.intersect(ray, f32::INFINITY) else {
            continue;
        };
        hits += 1;
        assert_eq!(w.intersect_portable(ray, f32::INFINITY), Some(hit));
        assert_eq!(*packet_hit, Some(hit));
        let ng = hit.ng.as_dvec3();
        let toward = if ray.dir.as_dvec3().dot(ng) < 0.0 {
            1.0
        } else {
            -1.0
        };
        let d = ray.dir.as_dvec3();
        let mirror = d - 2.0 * d.dot(ng) * ng;
        let dirs = [
            mirror,
            leaving(rng, ng, toward, 0.01),
            leaving(rng, ng, toward, 0.001),
            d,
            leaving(rng, ng, -toward, 0.01),
        ];
        for dir in dirs.map(|d| d.as_vec3()) {
            let spawned = Ray::new(hit.spawn_origin(dir), dir);
            secondary.push(spawned);
            let what = |path: &str, t: f32| {
                format!(
                    "{path}: corners {verts:?}, hit {:?} (error {}), dir {dir}: again at t = {t}",
                    hit.p, hit.p_error
                )
            };
            if let Some(again) = w.intersect(&spawned, f32::INFINITY) {
                bad.push(what("closest (SIMD)", again.t));
            }
            if let Some(again) = w.intersect_portable(&spawned, f32::INFINITY) {
                bad.push(what("closest (portable)", again.t));
            }
            if w.transmittance(&spawned, f32::INFINITY, 0.0) != Color::ONE {
                bad.push(what("any hit (SIMD)", f32::NAN));
            }
            if w.transmittance_portable(&spawned, f32::INFINITY, 0.0) != Color::ONE {
                bad.push(what("any hit (portable)", f32::NAN));
            }
            let mut none = u32::MAX;
            if w.shadow_transmittance(&hit, &spawned, f32::INFINITY, 0.0, &mut none) != Color::ONE {
                bad.push(what("shadow ray", f32::NAN));
            }
        }
    }
    for simd in [PacketSimd::Widest, PacketSimd::Avx2] {
        let mut out = vec![None; secondary.len()];
        w.intersect_packet_with(simd, &secondary, f32::INFINITY, &mut out);
        for (ray, again) in secondary.iter().zip(&out) {
            if let Some(again) = again {
                bad.push(format!(
                    "packet ({simd:?}): {ray:?} again at t = {}",
                    again.t
                ));
            }
        }
    }
    (hits, secondary.len(), bad)
}

#[test]
fn secondary_rays_never_meet_the_triangle_they_leave() {
    let mut rng = Rng::new(23);
    let (mut hits, mut traced, mut bad) = (0, 0, Vec::new());
    for exponent in -3..=6 {
        let size = 10f64.powi(exponent);
        for k in 0..8 {
            // Half of the triangles have a random point of theirs at the
            // origin; the others lie up to 30 sizes away from it.
            let anchor = [rng.next(), rng.next(), rng.next()];
            let sum: f64 = anchor.iter().sum();
            let anchor = anchor.map(|a| a / sum);
            let at = if k % 2 == 0 {
                DVec3::ZERO
            } else {
                rng.vec(-30.0, 30.0) * size
            };
            let corners = random_triangle(&mut rng, size, anchor, at);
            for order in ORDERS {
                let (h, t, b) = check_triangle(order.map(|i| corners[i]), size, &mut rng);
                hits += h;
                traced += t;
                bad.extend(b);
            }
        }
    }
    // Every camera ray aims at a point of its triangle.
    assert!(hits >= 10 * 8 * 6 * 14 * 99 / 100, "{hits} camera hits");
    assert!(
        bad.is_empty(),
        "{} of {traced} secondary rays met the triangle they leave; first: {}",
        bad.len(),
        bad[..bad.len().min(5)].join("\n")
    );
}

/// The mirror triangle of `7.reflect.ray` (HMC CS155), its far corner
/// first: the floor seen near the origin speckled where shadow and mirror
/// rays met it again.
#[test]
fn the_course_mirror_floor_is_left_cleanly() {
    let corners = [
        DVec3::new(-20.0, 2.0, -7.0),
        DVec3::new(0.0, -0.1, 0.0),
        DVec3::new(20.0, 2.0, -7.0),
    ];
    let mut rng = Rng::new(7);
    for order in ORDERS {
        let (hits, traced, bad) = check_triangle(order.map(|i| corners[i]), 40.0, &mut rng);
        assert!(hits > 0 && traced > 0);
        assert!(bad.is_empty(), "{}", bad.join("\n"));
    }
}
