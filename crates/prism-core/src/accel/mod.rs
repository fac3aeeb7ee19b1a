//! Acceleration structures: the bounding volume hierarchy.
//!
//! The BVH knows primitives only by index and bounds; the world decides
//! what a primitive is and how to intersect it, so a different node layout
//! (an 8-wide SIMD BVH) can replace `Bvh` behind its two traversals,
//! `closest` and `any`.

mod bvh;

pub use bvh::Bvh;
