//! The low layer under `accel` and `geometry`: the pieces both use, with no
//! dependency on either (nor on anything else in the crate). `accel` builds
//! on this alone; `geometry` builds on this and `accel` (the layer order is
//! checked by the `layering` test).
//!
//! * `ray`, `aabb`: `Ray` and `Aabb` (re-exported as `geometry::{Ray, Aabb}`).
//! * `triangle`: the scalar Möller–Trumbore test, `intersect_edges`, and its
//!   hit, `TriHit`.
//! * `simd`: the 8-lane box and triangle tests of the BVH's nodes and leaves
//!   (`Boxes8`, `Triangles8`, `LANES`) and the packets' one-triangle,
//!   sixteen-ray leaf test: `Portable`, and `Avx2` chosen at run time, with
//!   bit-identical results; the browser build's BVH queries use the box and
//!   triangle tests of `Simd128` (wasm32 `+simd128`, `simd128.rs`).
//! * `cpu`: run-time detection of AVX2 and AVX-512 (`has_avx2`,
//!   `has_avx512`).
//! * `pages`: the big arrays on transparent huge pages.
//! * `lanes`: a float vector truncated to integers (`truncate_lanes`).

mod aabb;
pub mod cpu;
pub mod lanes;
pub mod pages;
mod ray;
pub mod simd;
#[cfg(test)]
pub mod test_rng;
pub mod triangle;

pub use aabb::Aabb;
pub use ray::Ray;
pub use triangle::{intersect_edges, TriHit};
