//! Acceleration structures: the bounding volume hierarchy.

mod bvh;

pub use bvh::Bvh;
