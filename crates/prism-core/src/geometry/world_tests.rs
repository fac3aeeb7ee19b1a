//! World-level tests: flattening, closest hits, shadow counting, offsets.

use super::{Ray, World};
use crate::scene::{
    Animation, Color, Format, Material, Mesh, Node, Scene, Shape, Subscene, Transform, Tri,
};
use glam::{DMat4, DVec3, Vec3};
use std::path::PathBuf;

pub fn scene_with(nodes: Vec<Node>) -> Scene {
    let mut s = Scene::new(Format::RayC);
    let mut opaque = Material::default_material();
    opaque.transmission = Color::ZERO;
    s.add_material(opaque);
    let mut glass = Material::default_material();
    glass.transmission = Color::new(0.5, 0.25, 1.0);
    s.add_material(glass);
    s.root = Node::group(nodes);
    s
}

pub fn sphere(center: DVec3, radius: f64, material: u32) -> Node {
    Node::Shape {
        origin: None,
        shape: Shape::Sphere { center, radius },
        material,
    }
}

pub fn group(m: DMat4, children: Vec<Node>) -> Node {
    Node::Group {
        transform: Transform::Static(m),
        children,
    }
}

/// A mesh with one triangle per vertex triple given.
pub fn triangles(scene: &mut Scene, verts: &[[f32; 3]], material: u32) -> Node {
    let mesh = scene.add_mesh(Mesh {
        positions: verts.iter().map(|v| Vec3::from_array(*v)).collect(),
        ..Mesh::default()
    });
    let tris = (0..verts.len() as u32 / 3)
        .map(|i| Tri {
            v: [3 * i, 3 * i + 1, 3 * i + 2],
            material,
        })
        .collect();
    Node::Triangles {
        origins: Vec::new(),
        mesh,
        tris,
    }
}

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(Vec3::from_array(o), Vec3::from_array(d).normalize())
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).length() <= tol
}

#[test]
fn sphere_hit_point_normal_and_flags() {
    let w = World::build(
        &scene_with(vec![sphere(DVec3::new(0.0, 0.0, -5.0), 1.0, 0)]),
        0.0,
    )
    .unwrap();
    let h = w
        .intersect(&ray([0.0; 3], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.t, 4.0);
    assert_eq!(h.p, Vec3::new(0.0, 0.0, -4.0));
    assert_eq!(h.ng, Vec3::Z);
    assert!(h.closed);
    assert_eq!((h.material, h.object), (0, 0));
    assert!(w.intersect(&ray([0.0; 3], [0.0, 0.0, -1.0]), 4.0).is_none());
    assert!(w
        .intersect(&ray([0.0; 3], [0.0, 0.0, 1.0]), f32::INFINITY)
        .is_none());
}

#[test]
fn ellipsoid_normal_uses_the_inverse_transpose() {
    // Unit sphere scaled by (2, 1, 1): at the surface point (1, ½, √½)
    // the normal is ∝ (x/4, y, z).
    let m = DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0));
    let w = World::build(
        &scene_with(vec![group(m, vec![sphere(DVec3::ZERO, 1.0, 0)])]),
        0.0,
    )
    .unwrap();
    let target = Vec3::new(1.0, 0.5, 0.5f32.sqrt());
    let origin = target + Vec3::new(0.0, 0.0, 5.0);
    let h = w.intersect(&ray(origin.to_array(), [0.0, 0.0, -1.0]), f32::INFINITY);
    let h = h.unwrap();
    assert!(close(h.p, target, 1e-5), "{:?}", h.p);
    let expect = Vec3::new(target.x / 4.0, target.y, target.z).normalize();
    assert!(close(h.ng, expect, 1e-5), "{:?}", h.ng);
}

#[test]
fn triangle_normal_follows_the_winding_and_objects_count_in_file_order() {
    let mut s = scene_with(vec![]);
    let tri = triangles(
        &mut s,
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        1,
    );
    s.root = Node::group(vec![sphere(DVec3::new(9.0, 9.0, 9.0), 1.0, 0), tri]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([0.2, 0.2, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.ng, Vec3::Z);
    assert_eq!((h.object, h.material, h.closed), (1, 1, false));
    assert_eq!(w.object_count(), 2);
    assert_eq!((w.triangle_count(), w.shape_count()), (1, 1));
}

#[test]
fn meshes_with_and_without_normals_mix_and_normals_follow_transforms() {
    let mut s = scene_with(vec![]);
    let smooth = s.add_mesh(Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: vec![Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::Z],
        uvs: vec![],
    });
    let tri = |mesh| Node::Triangles {
        origins: Vec::new(),
        mesh,
        tris: vec![Tri {
            v: [0, 1, 2],
            material: 0,
        }],
    };
    let flat = triangles(
        &mut s,
        &[[0.0, 0.0, -5.0], [1.0, 0.0, -5.0], [0.0, 1.0, -5.0]],
        0,
    );
    // Scale x by 2: normals go through the inverse transpose.
    let m = DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0));
    s.root = Node::group(vec![group(m, vec![tri(smooth)]), flat]);
    let w = World::build(&s, 0.0).unwrap();
    // World (1, ¼) is object (½, ¼): weights ¼, ½, ¼ give the object normal
    // (½, 0, 1), which the inverse transpose takes to ∝ (¼, 0, 1).
    let h = w
        .intersect(&ray([1.0, 0.25, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert!(
        close(h.ns, Vec3::new(0.25, 0.0, 1.0).normalize(), 1e-6),
        "{:?}",
        h.ns
    );
    // The mesh without normals, placed later, shades with its face normal.
    let h = w
        .intersect(&ray([0.1, 0.1, -4.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.ns, h.object), (Vec3::Z, 1));
}

#[test]
fn exact_ties_go_to_the_earlier_object() {
    let mut s = scene_with(vec![]);
    let verts = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let a = triangles(&mut s, &verts, 0);
    let b = triangles(&mut s, &verts, 1);
    s.root = Node::group(vec![a, b]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.object, 0);
    s.root = match s.root {
        Node::Group { children, .. } => Node::group(children.into_iter().rev().collect()),
        other => other,
    };
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.object, h.material), (0, 1));
}

#[test]
fn nested_groups_compose_outer_times_inner() {
    // Outer translate +x 10, inner scale 2: the unit sphere at the origin
    // becomes radius 2 at x = 10 (scale first, then translate).
    let inner = group(
        DMat4::from_scale(DVec3::splat(2.0)),
        vec![sphere(DVec3::ZERO, 1.0, 0)],
    );
    let outer = group(
        DMat4::from_translation(DVec3::new(10.0, 0.0, 0.0)),
        vec![inner],
    );
    let w = World::build(&scene_with(vec![outer]), 0.0).unwrap();
    let h = w
        .intersect(&ray([10.0, 0.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.t, 8.0);
    let b = w.bounds();
    assert!(b.min.x < 8.0 && b.min.x > 7.99 && b.max.x > 12.0 && b.max.x < 12.01);
}

#[test]
fn instances_expand_their_subscene_under_the_current_matrix() {
    let mut s = scene_with(vec![]);
    s.subscenes.push(Subscene {
        path: PathBuf::from("sub.ray"),
        root: sphere(DVec3::ZERO, 1.0, 0),
    });
    let m = DMat4::from_translation(DVec3::new(0.0, 5.0, 0.0));
    s.root = Node::group(vec![Node::Instance(0), group(m, vec![Node::Instance(0)])]);
    let w = World::build(&s, 0.0).unwrap();
    assert_eq!(w.shape_count(), 2);
    let h = w
        .intersect(&ray([0.0, 5.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.object), (9.0, 1));
}

#[test]
fn instance_cycles_are_errors_not_overflows() {
    let mut s = scene_with(vec![Node::Instance(0)]);
    s.subscenes.push(Subscene {
        path: PathBuf::from("a.ray"),
        root: Node::group(vec![Node::Instance(1)]),
    });
    s.subscenes.push(Subscene {
        path: PathBuf::from("b.ray"),
        root: Node::group(vec![Node::Instance(0)]),
    });
    let err = World::build(&s, 0.0).err().expect("cycle");
    assert!(err.message.contains("includes itself"), "{}", err.message);
    // The same subscene twice side by side is not a cycle.
    s.subscenes[1].root = sphere(DVec3::ZERO, 1.0, 0);
    s.root = Node::group(vec![Node::Instance(0), Node::Instance(0)]);
    assert_eq!(World::build(&s, 0.0).unwrap().shape_count(), 2);
}

#[test]
fn instance_chains_deeper_than_the_limit_are_errors() {
    let mut s = scene_with(vec![Node::Instance(0)]);
    for i in 0..70u32 {
        s.subscenes.push(Subscene {
            path: PathBuf::from(format!("level{i}.ray")),
            root: Node::Instance(i + 1),
        });
    }
    s.subscenes.push(Subscene {
        path: PathBuf::from("leaf.ray"),
        root: sphere(DVec3::ZERO, 1.0, 0),
    });
    let err = World::build(&s, 0.0).err().expect("too deep");
    assert!(err.message.contains("deeper than 64"), "{}", err.message);
    // 60 levels are fine.
    s.subscenes[60].root = Node::Instance(70);
    assert_eq!(World::build(&s, 0.0).unwrap().shape_count(), 1);
}

#[test]
fn csg_nesting_beyond_the_limit_is_an_error() {
    use crate::scene::CsgOp;
    let mut node = sphere(DVec3::ZERO, 1.0, 0);
    for _ in 0..40 {
        node = csg(CsgOp::Union, vec![node, sphere(DVec3::X, 1.0, 0)]);
    }
    let err = World::build(&scene_with(vec![node]), 0.0)
        .err()
        .expect("too deep");
    assert!(err.message.contains("CSG"), "{}", err.message);
}

#[test]
fn two_thousand_nested_groups_flatten_without_recursion() {
    let mut node = sphere(DVec3::ZERO, 1.0, 0);
    for _ in 0..2000 {
        node = group(
            DMat4::from_translation(DVec3::new(0.001, 0.0, 0.0)),
            vec![node],
        );
    }
    let s = scene_with(vec![node]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([2.0, 0.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 9.0).abs() < 1e-4, "{}", h.t);
    // Dropping the deep tree must not overflow either (the scene's job, but
    // the test would fail here first).
    drop(s);
}

#[test]
fn key_framed_groups_take_the_matrix_at_the_render_time() {
    let mut s = scene_with(vec![]);
    s.animations.push(Animation {
        parameters: vec!["move".into()],
        duration: 2.0,
        frames: 2,
        matrices: vec![
            DMat4::IDENTITY,
            DMat4::from_translation(DVec3::new(0.0, 4.0, 0.0)),
        ],
    });
    s.root = Node::Group {
        transform: Transform::KeyFramed {
            animation: 0,
            parameter: 0,
        },
        children: vec![sphere(DVec3::ZERO, 1.0, 0)],
    };
    // At t = 0.5 s: a quarter through the 2-frame loop, half way to frame 1
    // (y = 2); at 1 s exactly frame 1 (y = 4).
    let w = World::build(&s, 0.5).unwrap();
    let h = w
        .intersect(&ray([0.0, 2.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.t, 9.0);
    let w = World::build(&s, 1.0).unwrap();
    let h = w
        .intersect(&ray([0.0, 4.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!(h.t, 9.0);
}

#[test]
fn transmittance_counts_closed_shapes_twice_and_triangles_once() {
    let mut s = scene_with(vec![]);
    let tri = triangles(
        &mut s,
        &[[-1.0, -1.0, 5.0], [1.0, -1.0, 5.0], [0.0, 1.0, 5.0]],
        1,
    );
    s.root = Node::group(vec![sphere(DVec3::new(0.0, 0.0, 10.0), 1.0, 1), tri]);
    let w = World::build(&s, 0.0).unwrap();
    let kt = Color::new(0.5, 0.25, 1.0);
    let r = ray([0.0; 3], [0.0, 0.0, 1.0]);
    assert_eq!(w.transmittance(&r, f32::INFINITY, 0.0), kt * kt * kt);
    assert_eq!(w.transmittance(&r, 10.0, 0.0), kt * kt);
    assert_eq!(w.transmittance(&r, 4.0, 0.0), Color::ONE);
    // Cut-off: after the triangle every channel is ≤ 0.5 < 0.6; the product
    // so far is kept.
    let mut dim = s.clone();
    dim.materials[1].transmission = Color::splat(0.5);
    let w = World::build(&dim, 0.0).unwrap();
    assert_eq!(w.transmittance(&r, f32::INFINITY, 0.6), Color::splat(0.5));
    // An opaque sphere anywhere on the segment: zero.
    dim.materials[1].transmission = Color::ZERO;
    let w = World::build(&dim, 0.0).unwrap();
    assert_eq!(w.transmittance(&r, f32::INFINITY, 0.0), Color::ZERO);
}

fn csg(op: crate::scene::CsgOp, children: Vec<Node>) -> Node {
    Node::Csg { op, children }
}

fn two_spheres(op: crate::scene::CsgOp, material: u32) -> Scene {
    scene_with(vec![csg(
        op,
        vec![
            sphere(DVec3::ZERO, 1.0, material),
            sphere(DVec3::new(1.0, 0.0, 0.0), 1.0, material),
        ],
    )])
}

#[test]
fn csg_intersection_of_two_unit_spheres_along_x() {
    use crate::scene::CsgOp;
    let w = World::build(&two_spheres(CsgOp::Intersection, 1), 0.0).unwrap();
    // The lens spans x in [0, 1]: entered through B's surface at x = 0.
    let h = w
        .intersect(&ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.p, h.ng), (5.0, Vec3::ZERO, Vec3::NEG_X));
    assert!(h.closed);
    // From inside, left through A's surface at x = 1.
    let h = w
        .intersect(&ray([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng), (0.5, Vec3::X));
    // Off the lens (inside A only) a ray toward -x misses it.
    assert!(w
        .intersect(&ray([-0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .is_none());
    // Shadow rays cross it twice, not four times.
    let kt = Color::new(0.5, 0.25, 1.0);
    let r = ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert_eq!(w.transmittance(&r, f32::INFINITY, 0.0), kt * kt);
    assert_eq!(w.object_count(), 1);
}

#[test]
fn csg_difference_flips_the_subtracted_normals() {
    use crate::scene::CsgOp;
    let w = World::build(&two_spheres(CsgOp::Difference, 0), 0.0).unwrap();
    let h = w
        .intersect(&ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng), (4.0, Vec3::NEG_X));
    // Leaving the result where B begins: B's normal there is -x, flipped.
    let h = w
        .intersect(&ray([-0.5, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.p, h.ng), (0.5, Vec3::ZERO, Vec3::X));
    // Inside the removed part nothing more of the result lies ahead.
    assert!(w
        .intersect(&ray([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .is_none());
    // Toward -x from inside the hole: re-enter the result at x = 0, normal
    // (flipped B) facing the ray.
    let h = w
        .intersect(&ray([0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng), (0.5, Vec3::X));
}

#[test]
fn csg_union_hides_inner_surfaces_and_shared_faces() {
    use crate::scene::CsgOp;
    let w = World::build(&two_spheres(CsgOp::Union, 1), 0.0).unwrap();
    let h = w
        .intersect(&ray([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng), (1.5, Vec3::X));
    let kt = Color::new(0.5, 0.25, 1.0);
    let r = ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert_eq!(w.transmittance(&r, f32::INFINITY, 0.0), kt * kt);
    // Two boxes sharing the face x = 0: no surface there.
    let cube = |x: f64| Node::Shape {
        origin: None,
        shape: Shape::Box {
            center: DVec3::new(x, 0.0, 0.0),
            size: DVec3::ONE,
        },
        material: 0,
    };
    let s = scene_with(vec![csg(CsgOp::Union, vec![cube(-0.5), cube(0.5)])]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([-0.75, 0.1, 0.1], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng), (1.75, Vec3::X));
}

#[test]
fn csg_children_keep_their_transforms_and_thin_parts_render_plainly() {
    use crate::scene::CsgOp;
    let mut s = scene_with(vec![]);
    let tri = triangles(
        &mut s,
        &[[-1.0, -1.0, 5.0], [1.0, -1.0, 5.0], [0.0, 1.0, 5.0]],
        0,
    );
    let moved = group(
        DMat4::from_translation(DVec3::new(1.0, 0.0, 0.0)),
        vec![sphere(DVec3::ZERO, 1.0, 0)],
    );
    s.root = Node::group(vec![csg(
        CsgOp::Intersection,
        vec![sphere(DVec3::ZERO, 1.0, 0), moved, tri],
    )]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.object), (5.0, 0));
    let h = w
        .intersect(&ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 5.0).abs() < 1e-6 && !h.closed && h.object == 1);
}

#[test]
fn nff_polygons_are_thin_concave_and_interpolate_pp_normals() {
    let l = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];
    let vertices: Vec<DVec3> = l.iter().map(|v| DVec3::new(v[0], v[1], 0.0)).collect();
    let normals = vec![DVec3::Z; 6];
    let s = scene_with(vec![Node::Shape {
        origin: None,
        shape: Shape::Polygon {
            vertices,
            normals: Some(normals),
        },
        material: 1,
    }]);
    let w = World::build(&s, 0.0).unwrap();
    let h = w
        .intersect(&ray([0.5, 1.5, 3.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert_eq!((h.t, h.ng, h.ns, h.closed), (3.0, Vec3::Z, Vec3::Z, false));
    assert!(w
        .intersect(&ray([1.5, 1.5, 3.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .is_none());
    let kt = Color::new(0.5, 0.25, 1.0);
    assert_eq!(
        w.transmittance(&ray([0.5, 0.5, 3.0], [0.0, 0.0, -1.0]), 10.0, 0.0),
        kt
    );
}

/// Deterministic xorshift for randomized tests.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    pub fn vec(&mut self, lo: f64, hi: f64) -> DVec3 {
        DVec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn random_transform(rng: &mut Rng) -> DMat4 {
    let rot = DMat4::from_axis_angle(rng.unit(), rng.range(0.0, 6.0));
    let scale = DMat4::from_scale(rng.vec(0.5, 2.0));
    DMat4::from_translation(rng.vec(-8.0, 8.0)) * rot * scale
}

fn random_shape(rng: &mut Rng, kind: usize) -> Node {
    use crate::scene::CsgOp;
    let material = (rng.next() * 2.0) as u32;
    let shape = match kind {
        0 => Shape::Sphere {
            center: rng.vec(-1.0, 1.0),
            radius: rng.range(0.3, 1.5),
        },
        1 => Shape::Box {
            center: rng.vec(-1.0, 1.0),
            size: rng.vec(0.2, 2.0),
        },
        2 => Shape::Cone {
            base: rng.vec(-1.0, 1.0),
            base_radius: rng.range(0.0, 1.0),
            apex: rng.vec(-1.0, 1.0),
            apex_radius: rng.range(0.1, 1.0),
            capped: rng.next() < 0.5,
        },
        3 => Shape::Torus {
            center: rng.vec(-1.0, 1.0),
            axis: rng.unit(),
            ring_radius: rng.range(0.5, 1.5),
            tube_radius: rng.range(0.1, 0.5),
        },
        6 => {
            // A thin rod, which the BVH holds in pieces when it is opaque
            // and slanted.
            let base = rng.vec(-1.0, 1.0);
            Shape::Cone {
                base,
                base_radius: rng.range(0.03, 0.15),
                apex: base + rng.unit() * rng.range(2.0, 5.0),
                apex_radius: rng.range(0.03, 0.15),
                capped: rng.next() < 0.5,
            }
        }
        4 => {
            let c = rng.vec(-1.0, 1.0);
            let (u, v) = rng.unit().any_orthonormal_pair();
            let n = 3 + (rng.next() * 6.0) as usize;
            let vertices = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    let r = rng.range(0.3, 1.5);
                    c + r * (a.cos() * u + a.sin() * v)
                })
                .collect();
            Shape::Polygon {
                vertices,
                normals: None,
            }
        }
        5 => {
            let op =
                [CsgOp::Union, CsgOp::Intersection, CsgOp::Difference][(rng.next() * 3.0) as usize];
            let (ka, kb) = ((rng.next() * 2.0) as usize, (rng.next() * 2.0) as usize);
            let a = random_shape(rng, ka);
            let b = random_shape(rng, kb);
            let c = random_shape(rng, 3);
            return csg(op, vec![a, b, c]);
        }
        _ => unreachable!("shape kinds are 0 to 6"),
    };
    Node::Shape {
        origin: None,
        shape,
        material,
    }
}

/// A random scene of every primitive kind, each under a random transform,
/// plus a cloud of random triangles.
pub fn random_scene(seed: u64, per_kind: usize) -> Scene {
    let mut rng = Rng::new(seed);
    let mut s = scene_with(vec![]);
    let mut nodes = Vec::new();
    for kind in 0..7 {
        for _ in 0..per_kind {
            let m = random_transform(&mut rng);
            nodes.push(group(m, vec![random_shape(&mut rng, kind)]));
        }
    }
    let mut verts = Vec::new();
    for _ in 0..per_kind * 10 {
        let c = rng.vec(-10.0, 10.0);
        for _ in 0..3 {
            verts.push((c + rng.vec(-1.5, 1.5)).as_vec3().to_array());
        }
    }
    let tris = triangles(&mut s, &verts, 1);
    nodes.insert(nodes.len() / 2, tris);
    s.root = Node::group(nodes);
    s
}

pub fn random_ray(rng: &mut Rng) -> Ray {
    let o = rng.vec(-14.0, 14.0);
    let target = rng.vec(-8.0, 8.0);
    Ray::new(o.as_vec3(), (target - o).normalize().as_vec3())
}

#[test]
fn bvh_closest_hit_equals_brute_force_on_random_scenes() {
    for seed in 1..=4 {
        let w = World::build(&random_scene(seed, 12), 0.0).unwrap();
        assert!(w.shape_references() > w.shape_count(), "no rod was cut");
        let mut rng = Rng::new(seed * 77);
        let mut hits = 0;
        for _ in 0..3000 {
            let r = random_ray(&mut rng);
            let t_max = if rng.next() < 0.3 {
                rng.range(1.0, 20.0) as f32
            } else {
                f32::INFINITY
            };
            let fast = w.intersect(&r, t_max);
            let slow = w.intersect_brute_force(&r, t_max);
            assert_eq!(fast, slow, "seed {seed} ray {r:?}");
            assert_eq!(w.intersect_portable(&r, t_max), fast, "portable kernels");
            hits += fast.is_some() as usize;
        }
        assert!(hits > 1000, "too few hits to mean anything: {hits}");
    }
}

#[test]
fn bvh_transmittance_equals_brute_force_on_random_scenes() {
    for seed in 5..=7 {
        let w = World::build(&random_scene(seed, 12), 0.0).unwrap();
        assert!(w.shape_references() > w.shape_count(), "no rod was cut");
        let mut rng = Rng::new(seed * 31);
        let mut partial = 0;
        for _ in 0..3000 {
            let r = random_ray(&mut rng);
            let t_max = rng.range(2.0, 40.0) as f32;
            // Without a cut-off the product does not depend on the order.
            let fast = w.transmittance(&r, t_max, 0.0);
            let slow = w.transmittance_brute_force(&r, t_max, 0.0);
            // Both kernels visit the same leaves in the same order.
            assert_eq!(w.transmittance_portable(&r, t_max, 0.0), fast);
            let cut = w.transmittance(&r, t_max, 0.5);
            assert_eq!(w.transmittance_portable(&r, t_max, 0.5), cut);
            let tol = 1e-6 * slow.max_element().max(1e-30);
            assert!((fast - slow).abs().max_element() <= tol, "{fast} vs {slow}");
            partial += (fast != Color::ZERO && fast != Color::ONE) as usize;
        }
        assert!(partial > 50, "too few translucent crossings: {partial}");
    }
}

/// A closed mesh shot through its vertices and edges and along the axes
/// (zero direction components, rays in box faces): the SIMD and portable
/// kernels and brute force all report the same hit, bit for bit.
#[test]
fn mesh_edges_vertices_and_axis_rays_agree_with_brute_force() {
    let mut s = scene_with(vec![]);
    let mut verts = icosphere(DVec3::ZERO, 1.0, 3);
    // An axis-aligned quad: its BVH boxes are flat.
    verts.extend([
        [-2.0, -2.0, 1.5],
        [2.0, -2.0, 1.5],
        [2.0, 2.0, 1.5],
        [-2.0, -2.0, 1.5],
        [2.0, 2.0, 1.5],
        [-2.0, 2.0, 1.5],
    ]);
    s.root = triangles(&mut s, &verts, 0);
    let w = World::build(&s, 0.0).unwrap();
    let mut rng = Rng::new(11);
    let mut rays = Vec::new();
    for v in verts.chunks(3).take(200) {
        let a = Vec3::from(v[0]);
        let b = Vec3::from(v[1]);
        let o = rng.vec(-4.0, 4.0).as_vec3();
        for target in [a, 0.5 * (a + b), b] {
            rays.push(Ray::new(o, (target - o).normalize()));
        }
    }
    for x in -8..=8 {
        for y in -8..=8 {
            let p = Vec3::new(x as f32 * 0.25, y as f32 * 0.25, 0.0);
            for (o, d) in [
                (Vec3::Z, Vec3::NEG_Z),
                (Vec3::X, Vec3::NEG_X),
                (Vec3::Y, Vec3::NEG_Y),
            ] {
                rays.push(Ray::new(p + 5.0 * o, d));
                rays.push(Ray::new(Vec3::new(p.x, p.y, 1.5) + o, d));
            }
        }
    }
    let mut hits = 0;
    for r in &rays {
        let fast = w.intersect(r, f32::INFINITY);
        assert_eq!(fast, w.intersect_brute_force(r, f32::INFINITY), "{r:?}");
        assert_eq!(fast, w.intersect_portable(r, f32::INFINITY), "{r:?}");
        let t = w.transmittance(r, 100.0, 0.0);
        assert_eq!(t, w.transmittance_brute_force(r, 100.0, 0.0), "{r:?}");
        hits += fast.is_some() as usize;
    }
    assert!(hits > rays.len() / 2, "{hits} of {}", rays.len());
}

/// Positions of an icosphere (convex polyhedron) of `radius` about `c`,
/// three per triangle, counter-clockwise seen from outside.
pub fn icosphere(c: DVec3, radius: f64, subdivisions: u32) -> Vec<[f32; 3]> {
    let p = (1.0 + 5f64.sqrt()) / 2.0;
    let v = [
        [-1.0, p, 0.0],
        [1.0, p, 0.0],
        [-1.0, -p, 0.0],
        [1.0, -p, 0.0],
        [0.0, -1.0, p],
        [0.0, 1.0, p],
        [0.0, -1.0, -p],
        [0.0, 1.0, -p],
        [p, 0.0, -1.0],
        [p, 0.0, 1.0],
        [-p, 0.0, -1.0],
        [-p, 0.0, 1.0],
    ]
    .map(|a| DVec3::from_array(a).normalize());
    let faces = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[DVec3; 3]> = faces.iter().map(|f| [v[f[0]], v[f[1]], v[f[2]]]).collect();
    for _ in 0..subdivisions {
        tris = tris
            .iter()
            .flat_map(|[a, b, c]| {
                let (ab, bc, ca) = (
                    (*a + *b).normalize(),
                    (*b + *c).normalize(),
                    (*c + *a).normalize(),
                );
                [[*a, ab, ca], [ab, *b, bc], [ca, bc, *c], [ab, bc, ca]]
            })
            .collect();
    }
    tris.iter()
        .flat_map(|t| t.map(|p| (c + radius * p).as_vec3().to_array()))
        .collect()
}

fn torus_scene(scale: f64, material: u32) -> Scene {
    scene_with(vec![Node::Shape {
        origin: None,
        shape: Shape::Torus {
            center: DVec3::ZERO,
            axis: DVec3::Y,
            ring_radius: 3.0 * scale,
            tube_radius: scale,
        },
        material,
    }])
}

/// Distance of `p` from the surface of the torus about `y` (ring 3s, tube s).
fn torus_distance(p: Vec3, scale: f64) -> f64 {
    let p = p.as_dvec3() / scale;
    let ring = (p.x * p.x + p.z * p.z).sqrt() - 3.0;
    ((ring * ring + p.y * p.y).sqrt() - 1.0).abs() * scale
}

/// Number of surface crossings along a whole ray, from repeated closest
/// hits (each spawned past the previous one).
fn hits_along(w: &World, mut r: Ray, max: usize) -> Vec<Vec3> {
    let mut points = Vec::new();
    while let Some(h) = w.intersect(&r, f32::INFINITY) {
        points.push(h.p);
        if points.len() > max {
            break;
        }
        r = Ray::new(h.spawn_origin(r.dir), r.dir);
    }
    points
}

#[test]
fn torus_grazing_fans_hit_the_surface_without_speckles() {
    for (scale, eye) in [(1.0, 50.0), (1e4, 2.7e5), (1e-3, 0.05)] {
        let w = World::build(&torus_scene(scale, 1), 0.0).unwrap();
        let s = scale as f32;
        // Fan across the outer silhouette x = 4s (and the top of the tube,
        // y = s over x = 3s), tangent to the surface there.
        for i in 0..=2000 {
            let off = (i as f32 - 1000.0) * 1e-5;
            for (x, y) in [(4.0 + off, 0.0), (3.0, 1.0 + off)] {
                let r = Ray::new(Vec3::new(x * s, y * s, -(eye as f32)), Vec3::Z);
                let pts = hits_along(&w, r, 8);
                for p in &pts {
                    assert!(
                        torus_distance(*p, scale) < 2e-5 * scale,
                        "{p} off the torus"
                    );
                }
                // Crossings counted by one shadow query (Kt = 0.5 in red):
                // always even; a tangent touch counts twice.
                let shadow = w.transmittance(&r, f32::INFINITY, 0.0);
                let crossings = (shadow.x.log2().abs()).round() as usize;
                assert!(
                    crossings.is_multiple_of(2),
                    "odd crossings at {x},{y} scale {scale}"
                );
                if off < -2e-5 {
                    assert_eq!(
                        (pts.len(), crossings),
                        (2, 2),
                        "speckle at {x},{y} scale {scale}"
                    );
                }
                if off > 2e-5 {
                    assert_eq!((pts.len(), crossings), (0, 0), "hit outside at {x},{y}");
                }
            }
        }
        // Random rays nearly tangent to random surface points.
        let mut rng = Rng::new(99);
        for _ in 0..3000 {
            let (a, b) = (
                rng.range(0.0, std::f64::consts::TAU),
                rng.range(0.0, std::f64::consts::TAU),
            );
            let radial = DVec3::new(a.cos(), 0.0, a.sin());
            let n = radial * b.cos() + DVec3::Y * b.sin();
            let p = (radial * 3.0 + n) * scale;
            let tangent = n.cross(rng.unit()).normalize();
            let dir = (tangent + n * rng.range(-1e-4, 1e-4)).normalize();
            let o = p - dir * eye;
            let r = Ray::new(o.as_vec3(), dir.as_vec3());
            let pts = hits_along(&w, r, 8);
            let crossings =
                (w.transmittance(&r, f32::INFINITY, 0.0).x.log2().abs()).round() as usize;
            // (Hits found by marching may differ from one query's count by
            // a tangent pair: each spawned origin is a slightly different
            // f32 line, and these rays are tangent to ~1e-7.)
            assert!(
                crossings.is_multiple_of(2) && crossings <= 4,
                "{crossings} crossings"
            );
            for q in &pts {
                assert!(
                    torus_distance(*q, scale) < 2e-5 * scale,
                    "{q} off the torus"
                );
            }
        }
    }
}

#[test]
fn hit_points_lie_on_their_rays_for_every_shape_kind() {
    let w = World::build(&random_scene(11, 15), 0.0).unwrap();
    let mut rng = Rng::new(5);
    for _ in 0..5000 {
        let r = random_ray(&mut rng);
        if let Some(h) = w.intersect(&r, f32::INFINITY) {
            let along = r.at(h.t);
            assert!(
                (h.p - along).length() < 1e-4 * (1.0 + h.t),
                "{:?} vs {along}",
                h.p
            );
            assert!((h.ng.length() - 1.0).abs() < 1e-5 && (h.ns.length() - 1.0).abs() < 1e-5);
        }
    }
}

#[test]
fn spawned_rays_never_rehit_their_own_surface_at_any_scale() {
    // (scene scale, eye distance): 2.7e5 is the course dog.ray camera.
    let cases = [
        (1e-3, 1e-2),
        (1.0, 10.0),
        (1e4, 1e5),
        (2.7e5, 2.7e6),
        (1.0, 2.7e5),
    ];
    for (s, eye) in cases {
        let mut scene = scene_with(vec![]);
        let ico = triangles(
            &mut scene,
            &icosphere(DVec3::new(-2.0 * s, 0.3 * s, 0.0), s, 3),
            0,
        );
        scene.root = Node::group(vec![sphere(DVec3::new(2.0 * s, 0.5 * s, -s), s, 0), ico]);
        let w = World::build(&scene, 0.0).unwrap();
        let own = |object: u32| {
            if object == 0 {
                0..1
            } else {
                1..w.object_count()
            }
        };
        let mut rng = Rng::new(s.to_bits());
        let (mut tested, mut bad) = (0, Vec::new());
        for _ in 0..4000 {
            let target = rng.vec(-3.0 * s, 3.0 * s);
            let o = DVec3::new(0.0, 0.0, eye) + rng.vec(-0.1, 0.1) * eye;
            let r = Ray::new(o.as_vec3(), (target - o).normalize().as_vec3());
            let Some(h) = w.intersect(&r, f32::INFINITY) else {
                continue;
            };
            tested += 1;
            if h.object == 0 {
                // On the sphere to f32 precision, however far the eye.
                let c = DVec3::new(2.0 * s, 0.5 * s, -s);
                let r_err = ((h.p.as_dvec3() - c).length() - s).abs();
                assert!(
                    r_err < 1e-5 * s,
                    "scale {s}, eye {eye}: {r_err} off the sphere"
                );
            }
            let facing = if r.dir.dot(h.ng) < 0.0 { h.ng } else { -h.ng };
            let reflected = r.dir - 2.0 * r.dir.dot(facing) * facing;
            let mut outward = rng.unit().as_vec3();
            if outward.dot(facing) < 0.0 {
                outward = -outward;
            }
            for dir in [reflected, outward] {
                let spawned = Ray::new(h.spawn_origin(dir), dir);
                if let Some(again) = w.intersect(&spawned, f32::INFINITY) {
                    if own(h.object).contains(&again.object) {
                        bad.push((h.p, dir, again.t));
                    }
                }
            }
            // Into the solid: the next hit is the far side, a chord away.
            let inward = (-facing + 0.5 * rng.unit().as_vec3()).normalize();
            if inward.dot(facing) < -0.5 {
                let spawned = Ray::new(h.spawn_origin(inward), inward);
                match w.intersect(&spawned, f32::INFINITY) {
                    Some(far) if far.t > 0.3 * s as f32 => {}
                    other => bad.push((h.p, inward, other.map_or(-1.0, |x| x.t))),
                }
            }
        }
        assert!(tested > 500, "scale {s}: only {tested} hits");
        assert!(
            bad.is_empty(),
            "scale {s}, eye {eye}: {} self-hits, first {:?}",
            bad.len(),
            bad[0]
        );
    }
}

/// Throughput of closest-hit queries on 102400 triangles: a mesh-like
/// scene (icospheres of 81920 and 20480 triangles, camera-style rays) and a
/// cloud of 102400 random small triangles (rays through it mostly miss, the
/// hard case). Run by hand:
/// `cargo test --release -p prism-core --lib closest_hit_throughput -- --ignored --nocapture`
#[test]
#[ignore]
fn closest_hit_throughput() {
    let mut rng = Rng::new(3);
    for cloud in [false, true] {
        let mut s = scene_with(vec![]);
        let verts = if cloud {
            let mut v = Vec::new();
            for _ in 0..102400 {
                let c = rng.vec(-3.0, 3.0);
                for _ in 0..3 {
                    v.push((c + rng.vec(-0.05, 0.05)).as_vec3().to_array());
                }
            }
            v
        } else {
            let mut v = icosphere(DVec3::ZERO, 1.0, 6);
            v.extend(icosphere(DVec3::new(1.5, 0.5, 0.5), 0.6, 5));
            v
        };
        s.root = triangles(&mut s, &verts, 0);
        let start = std::time::Instant::now();
        let w = World::build(&s, 0.0).unwrap();
        let build = start.elapsed();
        let rays: Vec<Ray> = (0..1_000_000)
            .map(|_| {
                let o = rng.vec(-0.1, 0.1) + DVec3::new(0.0, 0.0, 8.0);
                let t = rng.vec(-2.0, 2.0);
                Ray::new(o.as_vec3(), (t - o).normalize().as_vec3())
            })
            .collect();
        let start = std::time::Instant::now();
        let hits = rays
            .iter()
            .filter(|r| w.intersect(r, f32::INFINITY).is_some())
            .count();
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "{}: {} triangles, {} BVH nodes, build {:.1} ms; {} rays ({} hits): {:.2} Mrays/s on one thread",
            if cloud { "random cloud" } else { "icospheres" },
            w.triangle_count(),
            w.bvh_node_count(),
            build.as_secs_f64() * 1e3,
            rays.len(),
            hits,
            rays.len() as f64 / secs / 1e6
        );
    }
}

#[test]
fn shapes_without_extent_are_counted_not_silently_lost() {
    let flat = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
    let scene = scene_with(vec![
        sphere(DVec3::ZERO, 1.0, 0),
        sphere(DVec3::X * 3.0, 0.0, 0),
        group(flat, vec![sphere(DVec3::ZERO, 1.0, 0)]),
    ]);
    let world = World::build(&scene, 0.0).unwrap();
    assert_eq!(world.degenerate_shape_count(), 2);
    assert_eq!(world.object_count(), 3);
}

#[test]
fn the_world_keeps_no_spare_room_for_its_shapes() {
    // Pushed one by one, 1025 shapes left room for 2048 in their vector,
    // which the world held while rendering.
    let nodes = (0..1025)
        .map(|i| sphere(DVec3::new(3.0 * i as f64, 0.0, 0.0), 1.0, 0))
        .collect();
    let world = World::build(&scene_with(nodes), 0.0).unwrap();
    let shapes = 1025 * std::mem::size_of::<crate::geometry::flatten::Analytic>();
    assert!(
        world.memory_bytes() < shapes * 3 / 2,
        "{} bytes for {shapes} bytes of shapes",
        world.memory_bytes()
    );
}
