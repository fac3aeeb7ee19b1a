//! Triangles in world space, stored compactly (SPEC 2): f32 positions
//! shared by the triangles of one mesh placement, `u32` index triples, and
//! per-triangle material and object index; `PackedTriangles` is the
//! query-time layout (corner arrays in BVH order). Intersected in f32 with the
//! Möller–Trumbore test, which accepts exactly the barycentric set
//! `α ≥ 0, β ≥ 0, α + β ≤ 1` of the SPEC (up to rounding).

use super::error::gamma;
use super::{Aabb, SurfaceHit};
use crate::accel::simd::{Corners8, LANES};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// All triangles of the world. `normals` and `uvs` are empty, or one per
/// position (a zero normal means "use the face normal").
#[derive(Default)]
pub struct TriangleSet {
    pub positions: Vec<Vec3>,
    /// World-space vertex normals: the inverse transpose applied, divided by
    /// the cube root of its determinant, not normalised (so interpolation
    /// weights are the object-space ones, see `flatten`).
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    pub materials: Vec<u32>,
    pub objects: Vec<u32>,
}

/// Distance and barycentric weights `(α, β)` of `v2`, `v3` of a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    pub t: f32,
    pub alpha: f32,
    pub beta: f32,
}

/// Möller–Trumbore: the hit of the ray `o + t·d` with `v1 v2 v3` for
/// `0 < t < t_max`. Edges and vertices count as inside.
#[inline]
pub fn intersect(o: Vec3, d: Vec3, v1: Vec3, v2: Vec3, v3: Vec3, t_max: f32) -> Option<TriHit> {
    let e1 = v2 - v1;
    let e2 = v3 - v1;
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v1;
    let alpha = s.dot(pv) * inv;
    if !(0.0..=1.0).contains(&alpha) {
        return None;
    }
    let q = s.cross(e1);
    let beta = d.dot(q) * inv;
    if beta < 0.0 || alpha + beta > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0 && t < t_max).then_some(TriHit { t, alpha, beta })
}

impl TriangleSet {
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    pub fn vertices(&self, tri: usize) -> [Vec3; 3] {
        let [a, b, c] = self.indices[tri];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    pub fn bounds(&self, tri: usize) -> Aabb {
        let [a, b, c] = self.vertices(tri);
        Aabb::EMPTY.grow(a).grow(b).grow(c)
    }
}

/// The triangles as the queries use them, in the BVH's leaf order: each
/// corner's coordinates in its own array (`corners[3 * corner + axis]`), so
/// a leaf's triangles are eight consecutive lanes of each array (padded by
/// `LANES - 1` at the end). Vertex indices are kept only when there are
/// vertex normals or uvs to interpolate.
#[derive(Default)]
pub struct PackedTriangles {
    corners: [Vec<f32>; 9],
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<[u32; 3]>,
    pub materials: Vec<u32>,
    pub objects: Vec<u32>,
}

impl PackedTriangles {
    /// `set`'s triangles `order[0]`, `order[1]`, … (a BVH's leaf order).
    pub fn new(set: TriangleSet, order: &[u32]) -> PackedTriangles {
        // One array per (corner, axis), filled in parallel.
        let mut corners: [Vec<f32>; 9] = std::array::from_fn(|_| Vec::new());
        corners.par_iter_mut().enumerate().for_each(|(i, c)| {
            let (k, axis) = (i / 3, i % 3);
            c.reserve_exact(order.len() + LANES - 1);
            c.extend(order.iter().map(|&t| {
                let v = set.indices[t as usize][k];
                set.positions[v as usize][axis]
            }));
            c.resize(order.len() + LANES - 1, 0.0);
        });
        let pick = |v: &[u32]| order.iter().map(|&t| v[t as usize]).collect();
        let attributes = !set.normals.is_empty() || !set.uvs.is_empty();
        PackedTriangles {
            corners,
            indices: if attributes {
                order.iter().map(|&t| set.indices[t as usize]).collect()
            } else {
                Vec::new()
            },
            materials: pick(&set.materials),
            objects: pick(&set.objects),
            normals: set.normals,
            uvs: set.uvs,
        }
    }

    pub fn len(&self) -> usize {
        self.materials.len()
    }

    pub fn vertices(&self, tri: usize) -> [Vec3; 3] {
        let c = |k: usize| {
            Vec3::new(
                self.corners[3 * k][tri],
                self.corners[3 * k + 1][tri],
                self.corners[3 * k + 2][tri],
            )
        };
        [c(0), c(1), c(2)]
    }

    /// The eight lanes starting at triangle `start` (lanes past the last
    /// triangle hold padding or other triangles; callers mask them).
    #[inline(always)]
    pub fn lanes(&self, start: usize) -> Corners8<'_> {
        Corners8 {
            c: std::array::from_fn(|i| {
                self.corners[i][start..start + LANES]
                    .try_into()
                    .expect("padded to whole lanes")
            }),
        }
    }

    #[cfg(test)]
    pub fn intersect(&self, tri: usize, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        let [v1, v2, v3] = self.vertices(tri);
        intersect(o, d, v1, v2, v3, t_max)
    }

    pub fn memory_bytes(&self) -> usize {
        self.corners.iter().map(|c| c.capacity() * 4).sum::<usize>()
            + self.normals.capacity() * 12
            + self.uvs.capacity() * 8
            + self.indices.capacity() * 12
            + self.materials.capacity() * 4
            + self.objects.capacity() * 4
    }

    /// The full hit record. The point is the barycentric combination of the
    /// vertices (not `o + t·d`), so its error bound (pbrt-v4 6.8.4) depends
    /// on the triangle's coordinates only, not on how far the ray came.
    pub fn surface(&self, tri: usize, hit: TriHit) -> SurfaceHit {
        let [v1, v2, v3] = self.vertices(tri);
        let w = [1.0 - hit.alpha - hit.beta, hit.alpha, hit.beta];
        let p = w[0] * v1 + w[1] * v2 + w[2] * v3;
        let abs_sum = (w[0] * v1).abs() + (w[1] * v2).abs() + (w[2] * v3).abs();
        let err = gamma(7) * abs_sum;
        let ng = (v2 - v1).cross(v3 - v1).normalize_or(Vec3::Z);
        let idx = self.indices.get(tri).copied().unwrap_or_default();
        let ns = if self.normals.is_empty() {
            ng
        } else {
            let n = |k: usize| {
                let v = self.normals[idx[k] as usize];
                if v == Vec3::ZERO {
                    ng
                } else {
                    v
                }
            };
            (w[0] * n(0) + w[1] * n(1) + w[2] * n(2)).normalize_or(ng)
        };
        let uv = if self.uvs.is_empty() {
            Vec2::ZERO
        } else {
            let uv = |k: usize| self.uvs[idx[k] as usize];
            w[0] * uv(0) + w[1] * uv(1) + w[2] * uv(2)
        };
        SurfaceHit {
            t: hit.t,
            p,
            ng,
            ns,
            uv,
            material: self.materials[tri],
            object: self.objects[tri],
            closed: false,
            p_error: ng.abs().dot(err),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const V1: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    const V2: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const V3: Vec3 = Vec3::new(0.0, 1.0, 0.0);

    fn shoot(x: f32, y: f32) -> Option<TriHit> {
        intersect(Vec3::new(x, y, 2.0), Vec3::NEG_Z, V1, V2, V3, f32::INFINITY)
    }

    #[test]
    fn barycentrics_weight_v2_and_v3() {
        let h = shoot(0.25, 0.5).unwrap();
        assert_eq!(h.t, 2.0);
        assert_eq!(h.alpha, 0.25);
        assert_eq!(h.beta, 0.5);
    }

    #[test]
    fn edges_and_vertices_are_inside() {
        assert!(shoot(0.0, 0.0).is_some());
        assert!(shoot(0.5, 0.5).is_some());
        assert!(shoot(0.0, 0.75).is_some());
        assert!(shoot(0.6, 0.6).is_none());
        assert!(shoot(-0.01, 0.5).is_none());
    }

    #[test]
    fn hits_behind_or_beyond_t_max_are_rejected() {
        let back = intersect(Vec3::new(0.2, 0.2, 2.0), Vec3::Z, V1, V2, V3, 10.0);
        assert!(back.is_none());
        let far = intersect(Vec3::new(0.2, 0.2, 2.0), Vec3::NEG_Z, V1, V2, V3, 2.0);
        assert!(far.is_none());
        let parallel = intersect(Vec3::new(0.2, 0.2, 0.0), Vec3::X, V1, V2, V3, 10.0);
        assert!(parallel.is_none());
    }

    #[test]
    fn surface_interpolates_normals_uvs_and_replaces_zero_normals() {
        let set = TriangleSet {
            positions: vec![V1, V2, V3],
            normals: vec![Vec3::X, Vec3::ZERO, Vec3::Z],
            uvs: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
            ],
            indices: vec![[0, 1, 2]],
            materials: vec![7],
            objects: vec![3],
        };
        let hit = PackedTriangles::new(set, &[0]).surface(0, shoot(0.5, 0.25).unwrap());
        assert_eq!(hit.ng, Vec3::Z);
        assert_eq!(hit.uv, Vec2::new(0.5, 0.25));
        // 0.25·X + 0.5·ng(=Z) + 0.25·Z
        let expect = Vec3::new(0.25, 0.0, 0.75).normalize();
        assert!((hit.ns - expect).length() < 1e-6);
        assert_eq!((hit.material, hit.object, hit.closed), (7, 3, false));
        assert_eq!(hit.p, Vec3::new(0.5, 0.25, 0.0));
        // All vertices have z = 0, so p.z is exact: no error along ng.
        assert_eq!(hit.p_error, 0.0);
    }
}
