//! Rays, bounding boxes, the shapes' intersection routines, and the
//! flattened world the renderer queries (SPEC section 2).

mod aabb;
mod ray;
mod world;

pub use aabb::Aabb;
pub use ray::Ray;
pub use world::{SurfaceHit, World};
