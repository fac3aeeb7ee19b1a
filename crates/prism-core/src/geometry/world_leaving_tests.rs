//! Rays leaving a hit pass over the shape they leave when they cannot
//! cross it again (`World::left_behind`): the answers are those of the
//! plain queries, and the shape is never met again even when the origin's
//! offset is not enough.

use super::*;
use crate::geometry::world_tests::{random_ray, random_scene, scene_with, Rng};
use crate::scene::{Node, Shape};

/// Directions leaving `hit`: its mirror direction about `ng` for `ray`, a
/// random one on each side of the surface, and one almost along it.
fn leaving_directions(hit: &SurfaceHit, ray: &Ray, rng: &mut Rng) -> [Vec3; 4] {
    let n = hit.ng;
    let mirror = (ray.dir - 2.0 * ray.dir.dot(n) * n).normalize();
    let random = rng.unit().as_vec3();
    let outward = if random.dot(n) < 0.0 { -random } else { random };
    let (u, _) = n.any_orthonormal_pair();
    let grazing = (u + 1e-3 * n).normalize();
    [mirror, outward, -outward, grazing]
}

#[test]
fn rays_leaving_hits_get_the_plain_answers_bit_for_bit() {
    let bits = |c: Color| c.to_array().map(f32::to_bits);
    for seed in 1..=3 {
        let w = World::build(&random_scene(seed, 12), 0.0).unwrap();
        let mut rng = Rng::new(seed * 101);
        let (mut passed_over, mut leaving) = (0, 0);
        for _ in 0..3000 {
            let Some(hit) = w.intersect(&random_ray(&mut rng), f32::INFINITY) else {
                continue;
            };
            for dir in leaving_directions(&hit, &random_ray(&mut rng), &mut rng) {
                let ray = Ray::new(hit.spawn_origin(dir), dir);
                let t_max = rng.range(1.0, 30.0) as f32;
                leaving += 1;
                passed_over += (w.left_behind(&hit, dir) != NO_SHAPE) as usize;
                assert_eq!(
                    w.intersect_leaving(&hit, &ray, t_max),
                    w.intersect(&ray, t_max),
                    "seed {seed} {ray:?}"
                );
                for cutoff in [0.0, 0.5] {
                    let mut hint = u32::MAX;
                    let got = w.shadow_transmittance(&hit, &ray, t_max, cutoff, &mut hint);
                    assert_eq!(bits(got), bits(w.transmittance(&ray, t_max, cutoff)));
                }
            }
        }
        // Every kind is there, so a good share of the rays pass one over.
        assert!(passed_over * 5 > leaving, "{passed_over} of {leaving}");
    }
}

#[test]
fn only_polygons_and_convex_solids_left_outward_are_passed_over() {
    let w = World::build(&random_scene(4, 6), 0.0).unwrap();
    let mut rng = Rng::new(404);
    let mut seen = [false; 4];
    for _ in 0..4000 {
        let ray = random_ray(&mut rng);
        let Some(hit) = w.intersect(&ray, f32::INFINITY) else {
            continue;
        };
        let dir = rng.unit().as_vec3();
        let skipped = w.left_behind(&hit, dir) != NO_SHAPE;
        let kind = match w.shapes.get(hit.shape as usize).map(|s| &s.body) {
            None => 0,
            Some(Body::Polygon(_)) => 1,
            Some(Body::Solid(s)) if s.is_convex() && !s.is_round_sphere() => 2,
            Some(_) => 3,
        };
        let expected = match kind {
            1 => true,
            2 => dir.dot(hit.ng) > 0.0,
            _ => false,
        };
        assert_eq!(skipped, expected, "kind {kind}");
        seen[kind] = true;
    }
    assert_eq!(
        seen, [true; 4],
        "triangles, polygons, convex solids, the rest"
    );
}

/// A slanted opaque rod (held as pieces): a ray from just inside its
/// surface, heading out, meets the rod itself at once unless it is passed
/// over, as it is when the ray leaves the hit there.
#[test]
fn the_shape_left_is_not_met_again_even_from_inside_it() {
    let rod = Node::Shape {
        origin: None,
        shape: Shape::Cone {
            base: DVec3::new(-3.0, -2.5, 0.5),
            base_radius: 0.1,
            apex: DVec3::new(3.0, 2.5, -0.5),
            apex_radius: 0.1,
            capped: true,
        },
        material: 0,
    };
    let w = World::build(&scene_with(vec![rod]), 0.0).unwrap();
    assert!(w.shape_references() > 1, "the rod is held in pieces");
    let down = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
    let hit = w
        .intersect(&down, f32::INFINITY)
        .expect("the camera ray meets the rod");
    let dir = (hit.ng + Vec3::new(0.3, 0.0, 0.0)).normalize();
    let inside = Ray::new(hit.p - 1e-3 * hit.ng, dir);
    let own = w
        .intersect(&inside, f32::INFINITY)
        .expect("the rod, from inside");
    assert_eq!(own.object, hit.object);
    assert_eq!(w.transmittance(&inside, 10.0, 0.0), Color::ZERO);
    assert_eq!(w.intersect_leaving(&hit, &inside, f32::INFINITY), None);
    let mut hint = hit.shape;
    let lit = w.shadow_transmittance(&hit, &inside, 10.0, 0.0, &mut hint);
    assert_eq!(
        lit,
        Color::ONE,
        "neither the traversal nor the hint blocks it"
    );
}
