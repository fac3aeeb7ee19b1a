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
    Node::Triangles { mesh, tris }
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
