//! The scene `prism render` draws when given no file: a small Cornell-like
//! room, built in code.
//!
//! The room spans `x ∈ [-1, 1]`, `y ∈ [0, 2]`, `z ∈ [-1, 1]`, open toward
//! `+z` where the camera stands. Walls are pairs of triangles facing into the
//! room: red on the left (`x = -1`), green on the right, white floor, ceiling
//! and back. A white point light hangs just below the ceiling; a mirror
//! sphere stands back left and a glass sphere (ior 1.5) front right. The
//! scene is tagged as dialect a2 (the course's own format, whose conventions
//! the stored values already follow).

use crate::scene::{
    Attenuation, Camera, Color, Format, Light, LightKind, Material, Mesh, Node, Scene, Shape, Tri,
};
use glam::{DVec3, Vec3};

/// The built-in room described in the module documentation, with its own
/// camera (`prism render` with no file, [`SceneInput::Builtin`](crate::pipeline::SceneInput::Builtin)).
pub fn default_scene() -> Scene {
    let mut scene = Scene::new(Format::RayA2);
    scene.camera = Some(Camera {
        position: DVec3::new(0.0, 1.0, 3.6),
        direction: DVec3::NEG_Z,
        up: DVec3::Y,
        half_angle: 0.40,
    });
    scene.ambient = Color::splat(0.1);
    scene.lights.push(Light::single(
        LightKind::Point {
            position: DVec3::new(0.0, 1.8, 0.2),
            attenuation: Attenuation {
                constant: 0.6,
                linear: 0.2,
                quadratic: 0.1,
            },
        },
        Color::ONE,
    ));
    let white = scene.add_material(matte("white", Color::splat(0.75)));
    let red = scene.add_material(matte("red", Color::new(0.75, 0.12, 0.1)));
    let green = scene.add_material(matte("green", Color::new(0.12, 0.6, 0.15)));
    let mirror = scene.add_material(Material {
        name: "mirror".into(),
        ambient: Color::splat(0.02),
        diffuse: Color::splat(0.05),
        specular: Color::splat(0.9),
        shininess: 200.0,
        ..matte("", Color::ZERO)
    });
    let glass = scene.add_material(Material {
        name: "glass".into(),
        ambient: Color::ZERO,
        diffuse: Color::ZERO,
        specular: Color::splat(0.1),
        shininess: 300.0,
        transmission: Color::splat(0.9),
        ior: 1.5,
        ..matte("", Color::ZERO)
    });

    let corners = [
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::new(-1.0, 2.0, 1.0),
        Vec3::new(1.0, 2.0, 1.0),
        Vec3::new(1.0, 2.0, -1.0),
        Vec3::new(-1.0, 2.0, -1.0),
    ];
    // Quads a b c d, counter-clockwise seen from inside the room, so that
    // (b-a)×(c-a) points inward.
    let quad = |[a, b, c, d]: [u32; 4], material| {
        [
            Tri {
                v: [a, b, c],
                material,
            },
            Tri {
                v: [a, c, d],
                material,
            },
        ]
    };
    let tris: Vec<Tri> = [
        quad([0, 1, 2, 3], white), // floor, normal +y
        quad([4, 7, 6, 5], white), // ceiling, normal -y
        quad([3, 2, 6, 7], white), // back, normal +z
        quad([0, 3, 7, 4], red),   // left, normal +x
        quad([1, 5, 6, 2], green), // right, normal -x
    ]
    .concat();
    let mesh = scene.add_mesh(Mesh {
        positions: corners.to_vec(),
        ..Mesh::default()
    });
    scene.root = Node::group(vec![
        Node::Triangles {
            mesh,
            tris,
            origins: Vec::new(),
        },
        Node::Shape {
            shape: Shape::Sphere {
                center: DVec3::new(-0.45, 0.4, -0.35),
                radius: 0.4,
            },
            material: mirror,
            origin: None,
        },
        Node::Shape {
            shape: Shape::Sphere {
                center: DVec3::new(0.45, 0.35, 0.35),
                radius: 0.35,
            },
            material: glass,
            origin: None,
        },
    ]);
    scene
}

/// A diffuse surface with a faint highlight and no mirror term.
fn matte(name: &str, color: Color) -> Material {
    Material {
        name: name.into(),
        emissive: Color::ZERO,
        ambient: color,
        diffuse: color,
        specular: Color::ZERO,
        shininess: 1.0,
        transmission: Color::ZERO,
        ior: 1.0,
        texture: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walls_face_into_the_room() {
        let s = default_scene();
        let Node::Group { children, .. } = &s.root else {
            panic!("group root");
        };
        let Node::Triangles { mesh, tris, .. } = &children[0] else {
            panic!("walls first");
        };
        let p = &s.meshes[*mesh as usize].positions;
        let centre = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(tris.len(), 10);
        for t in tris {
            let [a, b, c] = t.v.map(|i| p[i as usize]);
            let ng = (b - a).cross(c - a);
            assert!(ng.dot(centre - a) > 0.0, "triangle {:?} faces out", t.v);
        }
        assert_eq!(s.lights.len(), 1);
        assert_eq!(s.materials[4].ior, 1.5);
    }
}
