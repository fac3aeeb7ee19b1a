//! The scalar Möller–Trumbore test of one ray against one triangle, in
//! f32. Every SIMD triangle kernel (`simd`, `accel::ray_lanes512`) performs
//! its IEEE operations in the same order, so they all agree with it bit for
//! bit; the world's queries call it for single triangles.

use glam::Vec3;

/// Distance and barycentric weights `(α, β)` of `v2`, `v3` of a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    pub t: f32,
    pub alpha: f32,
    pub beta: f32,
}

impl TriHit {
    /// Lane `i` of a SIMD kernel's output arrays.
    #[inline(always)]
    pub fn from_lanes(t: &[f32], alpha: &[f32], beta: &[f32], i: usize) -> TriHit {
        TriHit {
            t: t[i],
            alpha: alpha[i],
            beta: beta[i],
        }
    }
}

/// Möller–Trumbore: the hit of the ray `o + t·d` with `v1 v2 v3` for
/// `0 < t < t_max`. Edges and vertices count as inside. (The queries
/// store the edges and call `intersect_edges`.)
#[cfg(test)]
pub fn intersect(o: Vec3, d: Vec3, v1: Vec3, v2: Vec3, v3: Vec3, t_max: f32) -> Option<TriHit> {
    intersect_edges(o, d, [v1, v2 - v1, v3 - v1], t_max)
}

/// `intersect` of the triangle `[v1, e1, e2]`: corner `v1` and edges
/// `e1 = v2 - v1`, `e2 = v3 - v1` (as `f32` subtractions), the form the
/// packed blocks store.
#[inline]
pub fn intersect_edges(o: Vec3, d: Vec3, [v1, e1, e2]: [Vec3; 3], t_max: f32) -> Option<TriHit> {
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
