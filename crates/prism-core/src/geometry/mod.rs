//! Rays, bounding boxes, the shapes' intersection routines, and the
//! flattened world the renderer queries (SPEC section 2).

mod aabb;
mod boxes;
mod cone;
mod csg;
mod error;
mod flatten;
mod polygon;
mod ray;
mod solid;
mod sphere;
mod torus;
mod triangle;
mod world;
#[cfg(test)]
pub(crate) mod world_tests;

pub use aabb::Aabb;
pub use ray::Ray;
pub use world::{SurfaceHit, World};
