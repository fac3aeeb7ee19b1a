//! Floating-point error bounds for hit points, and the offset that keeps a
//! secondary ray from re-hitting the surface it starts on (SPEC 2).
//!
//! Bounds follow pbrt-v4 (Pharr, Jakob, Humphreys, 4th ed., 6.8): every
//! computed point carries a bound on its distance from the true surface, and
//! spawned rays start that far away along the normal, rounded away from the
//! surface. Nothing here is an absolute epsilon: every bound scales with the
//! magnitudes involved, so a scene behaves the same at 1e-3 and 1e6 units.

use glam::{DVec3, Vec3};

/// Unit roundoff of f32 (half an ulp of 1).
pub const UNIT_ROUNDOFF: f32 = f32::EPSILON * 0.5;

/// pbrt's γ(n) = n·u / (1 - n·u): bounds the relative error of `n` f32
/// operations.
pub fn gamma(n: u32) -> f32 {
    let nu = n as f32 * UNIT_ROUNDOFF;
    nu / (1.0 - nu)
}

/// The smallest f32 greater than `x` (`x` itself for +inf and NaN; the
/// smallest positive subnormal for both zeros). The standard library's,
/// which compiles to selects rather than branches.
#[inline]
pub fn next_up(x: f32) -> f32 {
    x.next_up()
}

/// The largest f32 smaller than `x`.
#[inline]
pub fn next_down(x: f32) -> f32 {
    x.next_down()
}

/// Error bound along the normal of a point that was computed in f64 (with
/// error small against `|p|` and `size`) and then rounded to f32: the f32
/// rounding (half an ulp per component) dominates; `size`, the primitive's
/// extent, covers points near the world origin where `|p|` is tiny. A 4×
/// margin over the rounding keeps spawned origins clear of f64 root error.
pub fn rounded_point_error(p: DVec3, size: f64) -> f32 {
    let rounding = (p.x.abs() + p.y.abs() + p.z.abs()) * (f32::EPSILON as f64) * 2.0;
    (rounding + size * 1e-11) as f32
}

/// How far from the plane of the stored triangle `[v1, e1, e2]` a ray origin
/// must lie for the Möller–Trumbore test (`triangle::intersect_edges`, and
/// the SIMD kernels, which perform the same IEEE operations) to see the
/// plane behind a ray that leaves it: `s_abs` bounds `|o - v1|` per axis.
///
/// The test's distance is `t = N / det` with `N = e2 · ((o - v1) × e1)`,
/// exactly `(o - v1) · (e1 × e2)`: `|e1 × e2|` times the origin's signed
/// distance from the plane. Computed in f32 (one subtraction for `o - v1`,
/// two products and a difference per cross component, three products and
/// two sums for the dot), `N` is off by at most `γ(6)·T`, where `T =
/// |s| · (|e1| ⊗ |e2|)` is the triple product of the absolute values
/// (`⊗`: the cross product with both terms added). Once the distance
/// exceeds `γ(6)·T / |e1 × e2|`, `N` has its true sign and a ray leaving
/// the plane gets `t < 0`. The bound grows with `|o - v1|`, not with the hit
/// point's size: a point near the origin on a large triangle whose first
/// corner lies far away needs far more than the point's own rounding error
/// (the speckled floor of the course's `7.reflect.ray`). Evaluated in f64
/// (no overflow or underflow for f32 inputs) with two operations to spare.
pub struct PlaneClearance {
    /// `|e1| ⊗ |e2|`.
    abs_cross: DVec3,
    /// `|e1 × e2|`.
    area: f64,
}

impl PlaneClearance {
    /// The triangle-dependent part, computed once per hit record.
    pub fn of(e1: Vec3, e2: Vec3) -> PlaneClearance {
        let (a, b) = (e1.abs().as_dvec3(), e2.abs().as_dvec3());
        PlaneClearance {
            abs_cross: DVec3::new(
                a.y * b.z + a.z * b.y,
                a.z * b.x + a.x * b.z,
                a.x * b.y + a.y * b.x,
            ),
            area: e1.as_dvec3().cross(e2.as_dvec3()).length(),
        }
    }

    /// The clearance for an origin with `|o - v1| ≤ s_abs` per axis.
    pub fn at(&self, s_abs: Vec3) -> f32 {
        let bound = gamma(8) as f64 * s_abs.as_dvec3().dot(self.abs_cross) / self.area;
        if bound.is_finite() {
            bound as f32
        } else {
            // Zero area in f64: the readers drop such triangles (SPEC 2),
            // and for any left the test's `det` is zero up to rounding.
            0.0
        }
    }
}

/// `p` moved by `error` along `n` to the side of `dir`, each component then
/// rounded one more ulp away from the surface so the rounding of the sum
/// cannot pull it back (pbrt-v4 `OffsetRayOrigin`).
#[inline]
pub fn offset_origin(p: Vec3, n: Vec3, error: f32, dir: Vec3) -> Vec3 {
    // `-offset` when `dir` leaves on the other side: negation is a flip of
    // the sign bit, done without a branch (which side a secondary ray
    // leaves on changes from ray to ray: mispredicted).
    let side = ((dir.dot(n) < 0.0) as u32) << 31;
    #[cfg(target_arch = "x86_64")]
    {
        offset_lanes(p, n, error, side)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        offset_portable(p, n, error, side)
    }
}

/// `offset_origin` after the side test, one component at a time.
#[cfg(any(test, not(target_arch = "x86_64")))]
fn offset_portable(p: Vec3, n: Vec3, error: f32, side: u32) -> Vec3 {
    let offset = (n * error)
        .to_array()
        .map(|v| f32::from_bits(v.to_bits() ^ side));
    let offset = Vec3::from_array(offset);
    let moved = p + offset;
    Vec3::new(
        step_away(moved.x, offset.x),
        step_away(moved.y, offset.y),
        step_away(moved.z, offset.z),
    )
}

/// `next_up(v)` for a positive `offset`, `next_down(v)` for a negative
/// one, `v` otherwise, on the bits with selects only: the signs of the
/// offsets and of the points change from ray to ray, and branches on them
/// were mispredicted (8 % of a glass scene's render time; the standard
/// library's `next_up` branches on the sign of `v`).
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn step_away(v: f32, offset: f32) -> f32 {
    // `next_down(v)` is `-next_up(-v)`, bit for bit.
    let flip = ((offset < 0.0) as u32) << 31;
    let x = v.to_bits() ^ flip;
    let magnitude = x & 0x7fff_ffff;
    // NaN and +inf stay; zeros of either sign go to the smallest subnormal.
    let stays = magnitude > 0x7f80_0000 || x == 0x7f80_0000;
    let one_ulp = x.wrapping_add(1).wrapping_sub((x >> 31) << 1);
    let stepped = if magnitude == 0 { 1 } else { one_ulp };
    let away = (if stays { x } else { stepped }) ^ flip;
    // Neither zero nor NaN.
    let moves = offset.abs() > 0.0;
    f32::from_bits(if moves { away } else { v.to_bits() })
}

/// `offset_portable` with the three components in the lanes of one SSE2
/// register (part of every x86-64 CPU): the same products, sums and bit
/// steps, about a fifth of the instructions, for the 1.5 million
/// secondary rays of a glass scene's frame.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn offset_lanes(p: Vec3, n: Vec3, error: f32, side: u32) -> Vec3 {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of x86-64; the intrinsics only touch registers
    // and the local array.
    unsafe {
        let select = |m: __m128i, a: __m128i, b: __m128i| {
            _mm_or_si128(_mm_and_si128(m, a), _mm_andnot_si128(m, b))
        };
        let zero = _mm_setzero_ps();
        let p4 = _mm_setr_ps(p.x, p.y, p.z, 0.0);
        let n4 = _mm_setr_ps(n.x, n.y, n.z, 0.0);
        let product = _mm_castps_si128(_mm_mul_ps(n4, _mm_set1_ps(error)));
        let offset = _mm_castsi128_ps(_mm_xor_si128(product, _mm_set1_epi32(side as i32)));
        let moved = _mm_castps_si128(_mm_add_ps(p4, offset));
        let negative = _mm_castps_si128(_mm_cmplt_ps(offset, zero));
        let moves = _mm_or_si128(negative, _mm_castps_si128(_mm_cmpgt_ps(offset, zero)));
        // As in `step_away`: `next_down(v)` is `-next_up(-v)`.
        let flip = _mm_and_si128(negative, _mm_set1_epi32(i32::MIN));
        let x = _mm_xor_si128(moved, flip);
        let magnitude = _mm_and_si128(x, _mm_set1_epi32(i32::MAX));
        let inf = _mm_set1_epi32(0x7f80_0000);
        let stays = _mm_or_si128(_mm_cmpgt_epi32(magnitude, inf), _mm_cmpeq_epi32(x, inf));
        // One ulp away from zero for positive `x`, toward it for negative.
        let one_ulp = _mm_add_epi32(x, _mm_or_si128(_mm_srai_epi32(x, 31), _mm_set1_epi32(1)));
        let is_zero = _mm_cmpeq_epi32(magnitude, _mm_setzero_si128());
        let stepped = select(is_zero, _mm_set1_epi32(1), one_ulp);
        let away = _mm_xor_si128(select(stays, x, stepped), flip);
        let out = _mm_castsi128_ps(select(moves, away, moved));
        let mut lanes = [0.0f32; 4];
        _mm_storeu_ps(lanes.as_mut_ptr(), out);
        Vec3::new(lanes[0], lanes[1], lanes[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_and_down_step_one_ulp() {
        assert_eq!(next_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f32::EPSILON / 2.0);
        assert_eq!(next_up(-1.0), -1.0 + f32::EPSILON / 2.0);
        assert!(next_up(0.0) > 0.0);
        assert!(next_down(0.0) < 0.0);
        assert_eq!(next_up(f32::INFINITY), f32::INFINITY);
    }

    /// The stepping by hand: one ulp up by the bits, zeros to the
    /// smallest subnormal, NaN and +inf unchanged.
    fn next_up_by_bits(x: f32) -> f32 {
        if x.is_nan() || x == f32::INFINITY {
            return x;
        }
        if x == 0.0 {
            return f32::from_bits(1);
        }
        let bits = x.to_bits();
        f32::from_bits(if x > 0.0 { bits + 1 } else { bits - 1 })
    }

    fn offset_by_branches(p: Vec3, n: Vec3, error: f32, dir: Vec3) -> Vec3 {
        let mut offset = n * error;
        if dir.dot(n) < 0.0 {
            offset = -offset;
        }
        let moved = p + offset;
        let away = |v: f32, o: f32| {
            if o > 0.0 {
                next_up_by_bits(v)
            } else if o < 0.0 {
                -next_up_by_bits(-v)
            } else {
                v
            }
        };
        Vec3::new(
            away(moved.x, offset.x),
            away(moved.y, offset.y),
            away(moved.z, offset.z),
        )
    }

    #[test]
    fn selects_give_the_branches_answers_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MIN_POSITIVE,
            f32::MAX,
            -f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            3.5e-3,
            -7.25e4,
        ];
        for &x in &specials {
            assert_eq!(next_up(x).to_bits(), next_up_by_bits(x).to_bits(), "{x}");
            assert_eq!(
                next_down(x).to_bits(),
                (-next_up_by_bits(-x)).to_bits(),
                "{x}"
            );
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut pick = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            specials[(state % specials.len() as u64) as usize] * (1.0 + (state >> 40) as f32 / 1e7)
        };
        for _ in 0..20_000 {
            let (p, n, d) = (
                Vec3::new(pick(), pick(), pick()),
                Vec3::new(pick(), pick(), pick()),
                Vec3::new(pick(), pick(), pick()),
            );
            let e = pick().abs();
            let fast = offset_origin(p, n, e, d).to_array().map(f32::to_bits);
            let slow = offset_by_branches(p, n, e, d).to_array().map(f32::to_bits);
            assert_eq!(fast, slow, "{p} {n} {e} {d}");
            let side = ((d.dot(n) < 0.0) as u32) << 31;
            let portable = offset_portable(p, n, e, side).to_array().map(f32::to_bits);
            assert_eq!(portable, slow, "{p} {n} {e} {d}");
        }
    }

    #[test]
    fn points_moved_onto_zero_step_to_the_smallest_subnormal_of_the_offsets_sign() {
        let (p, n) = (Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, -1.0, 1.0));
        let out = offset_origin(p, n, 1.0, n);
        let tiny = f32::from_bits(1);
        assert_eq!(
            out.to_array().map(f32::to_bits),
            [tiny, -tiny, next_up(1.0)].map(f32::to_bits)
        );
        let side = 0;
        assert_eq!(offset_portable(p, n, 1.0, side), out);
    }

    #[test]
    fn gamma_matches_its_definition() {
        let u = f32::EPSILON / 2.0;
        assert_eq!(gamma(3), 3.0 * u / (1.0 - 3.0 * u));
    }

    #[test]
    fn offset_goes_to_the_side_of_the_new_ray() {
        let p = Vec3::new(1e5, 0.0, 0.0);
        let n = Vec3::X;
        let out = offset_origin(p, n, 0.01, Vec3::new(1.0, 1.0, 0.0));
        let inside = offset_origin(p, n, 0.01, Vec3::new(-1.0, 1.0, 0.0));
        assert!(out.x > p.x + 0.009);
        assert!(inside.x < p.x - 0.009);
        assert_eq!(out.y, 0.0);
    }
}
