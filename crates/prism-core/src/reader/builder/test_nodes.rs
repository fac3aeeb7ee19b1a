//! Scene nodes for the builder's unit tests.

use crate::scene::{MaterialId, Node, Shape, Tri};
use glam::DVec3;

/// A sphere at the origin.
pub(super) fn sphere(radius: f64, material: MaterialId) -> Node {
    Node::Shape {
        shape: Shape::Sphere {
            center: DVec3::ZERO,
            radius,
        },
        material,
        origin: None,
    }
}

/// Triangle `i, i + 1, i + 2` of material 0.
pub(super) fn tri(i: u32) -> Tri {
    Tri {
        v: [i, i + 1, i + 2],
        material: 0,
    }
}
