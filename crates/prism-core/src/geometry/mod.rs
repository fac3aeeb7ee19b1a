//! The shapes' intersection routines and the flattened world the renderer
//! queries (SPEC section 2), built on `crate::kernels` (`Ray`, `Aabb`, the
//! Möller–Trumbore test, the SIMD kernels; `Ray` and `Aabb` are re-exported
//! here) and `crate::accel` (the BVH).
//!
//! * `flatten`: the node tree to world-space primitives (explicit stack,
//!   instances with cycle and depth checks, key frames at the render time).
//! * `triangle`: compact f32 triangles (the Möller–Trumbore test itself is
//!   `kernels::triangle`).
//! * `solid` with `sphere`, `boxes`, `cone`, `torus`: analytic shapes in f64
//!   canonical object space behind their matrices (ellipsoids included).
//! * `polygon`: NFF polygons (crossing number; mean-value `pp` normals).
//! * `csg`: interval classification on closed operands; thin geometry inside
//!   a CSG node is no operand and renders as ordinary primitives.
//! * `error`: pbrt-v4 style error bounds and offset ray origins.
//! * `ball_lanes`: the shapes' bounding balls, tested four at a time.
//! * `world`: the queries, through `crate::accel::Bvh`; a secondary ray
//!   passes over the shape it leaves when it cannot meet it again
//!   (`World::intersect_leaving`, `World::shadow_transmittance`).

mod ball_lanes;
mod boxes;
mod cone;
mod csg;
mod error;
mod flatten;
mod origin;
mod polygon;
mod solid;
mod sphere;
mod torus;
mod triangle;
mod world;
#[cfg(test)]
pub(crate) mod world_tests;

pub use crate::kernels::{Aabb, Ray};
pub use origin::ObjectOrigin;
pub use world::{Hit, SurfaceHit, World};
pub(crate) use world::{PacketSimd, NO_SHAPE};
