//! Acceleration structures: an 8-wide bounding volume hierarchy.
//!
//! * `build`: binned SAH binary tree (parallel with rayon).
//! * `bvh`: the binary tree collapsed into 8-wide nodes, closest-hit and
//!   any-hit traversals.
//! * `packet`: closest-hit traversal for packets of up to 16 coherent rays.
//! * `ray_lanes512`: the packet's AVX-512 kernels (sixteen rays a register,
//!   chosen at run time).
//!
//! Built on `crate::kernels` alone: the 8-lane box and triangle tests
//! (`kernels::simd`), `Ray`, `Aabb`, CPU feature detection and huge pages
//! come from there. The BVH knows primitives only by index and bounds; the
//! world decides what a primitive is and how to intersect it (a `Visitor`).

mod build;
mod bvh;
mod packet;
#[cfg(target_arch = "x86_64")]
pub(crate) mod ray_lanes512;

pub(crate) use bvh::{Bvh, LeafCost, Visitor, MAX_PRIMITIVES};
pub use packet::PACKET;
pub(crate) use packet::{Packet, PacketKernel, PacketVisitor};
