//! The box and triangle kernels of `simd` in WebAssembly SIMD128: the
//! eight lanes as two `v128` halves, every IEEE operation in the order of
//! `Portable` (and so of `triangle::intersect_edges`), so the three kernels
//! agree bit for bit. Compiled only for wasm32 built with `+simd128` (the
//! browser build, `web/build.sh`), where every engine that loads the
//! module has the instructions: no run-time detection.

use super::{Boxes8, Kernel, RayBoxes, TriLanes, Triangles8, FAR_SCALE, LANES};
use core::arch::wasm32::*;
use glam::Vec3;

pub struct Simd128;

/// Lanes `4h..4h + 4` of an eight-lane row.
#[inline(always)]
fn half(a: &[f32; LANES], h: usize) -> v128 {
    f32x4(a[4 * h], a[4 * h + 1], a[4 * h + 2], a[4 * h + 3])
}

#[inline(always)]
fn store(v: v128, out: &mut [f32; LANES], h: usize) {
    out[4 * h] = f32x4_extract_lane::<0>(v);
    out[4 * h + 1] = f32x4_extract_lane::<1>(v);
    out[4 * h + 2] = f32x4_extract_lane::<2>(v);
    out[4 * h + 3] = f32x4_extract_lane::<3>(v);
}

/// `a × b` per lane, in `Vec3::cross` order.
#[inline(always)]
fn cross(a: [v128; 3], b: [v128; 3]) -> [v128; 3] {
    [
        f32x4_sub(f32x4_mul(a[1], b[2]), f32x4_mul(b[1], a[2])),
        f32x4_sub(f32x4_mul(a[2], b[0]), f32x4_mul(b[2], a[0])),
        f32x4_sub(f32x4_mul(a[0], b[1]), f32x4_mul(b[0], a[1])),
    ]
}

/// `a · b` per lane, in `Vec3::dot` order.
#[inline(always)]
fn dot(a: [v128; 3], b: [v128; 3]) -> v128 {
    f32x4_add(
        f32x4_add(f32x4_mul(a[0], b[0]), f32x4_mul(a[1], b[1])),
        f32x4_mul(a[2], b[2]),
    )
}

#[inline(always)]
fn splat(v: Vec3) -> [v128; 3] {
    [f32x4_splat(v.x), f32x4_splat(v.y), f32x4_splat(v.z)]
}

/// `triangle::intersect_edges` for four (ray, triangle) pairs: the lanes
/// hit at `0 < t < limit` (a 4-bit mask), and every lane's `t`, `alpha`,
/// `beta`.
#[inline(always)]
fn moller_trumbore(
    o: [v128; 3],
    d: [v128; 3],
    [v1, e1, e2]: [[v128; 3]; 3],
    limit: v128,
) -> (u32, v128, v128, v128) {
    let zero = f32x4_splat(0.0);
    let one = f32x4_splat(1.0);
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    // det != 0 and finite (a NaN fails the `<` however `ne` answers).
    let mut ok = v128_and(
        f32x4_ne(det, zero),
        f32x4_lt(f32x4_abs(det), f32x4_splat(f32::INFINITY)),
    );
    let inv = f32x4_div(one, det);
    let s = [
        f32x4_sub(o[0], v1[0]),
        f32x4_sub(o[1], v1[1]),
        f32x4_sub(o[2], v1[2]),
    ];
    let alpha = f32x4_mul(dot(s, pv), inv);
    ok = v128_and(ok, v128_and(f32x4_ge(alpha, zero), f32x4_le(alpha, one)));
    let q = cross(s, e1);
    let beta = f32x4_mul(dot(d, q), inv);
    // Rejected when beta < 0 or alpha + beta > 1 (a NaN beta is not
    // rejected here, as in the scalar test).
    let reject = v128_or(f32x4_lt(beta, zero), f32x4_gt(f32x4_add(alpha, beta), one));
    ok = v128_andnot(ok, reject);
    let t = f32x4_mul(dot(e2, q), inv);
    ok = v128_and(ok, v128_and(f32x4_gt(t, zero), f32x4_lt(t, limit)));
    (i32x4_bitmask(ok) as u32, t, alpha, beta)
}

impl Kernel for Simd128 {
    type Ray = RayBoxes;

    #[inline(always)]
    fn ray(r: &RayBoxes) -> RayBoxes {
        *r
    }

    #[inline(always)]
    fn boxes(boxes: &Boxes8, ray: &RayBoxes, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        let RayBoxes {
            origin,
            inv_dir,
            near: near_plane,
            far: far_plane,
        } = *ray;
        let mut mask = 0;
        for h in 0..2 {
            let mut t_near = f32x4_splat(0.0);
            let mut t_far = f32x4_splat(t_max);
            for a in 0..3 {
                let o = f32x4_splat(origin[a]);
                let inv = f32x4_splat(inv_dir[a]);
                let n = f32x4_mul(f32x4_sub(half(&boxes.b[near_plane[a]], h), o), inv);
                let f = f32x4_mul(f32x4_sub(half(&boxes.b[far_plane[a]], h), o), inv);
                // pmax(acc, c) is `acc < c ? c : acc` and pmin(acc, c)
                // `c < acc ? c : acc`: a NaN candidate leaves the
                // accumulator, as `max_keep`/`min_keep` do.
                t_near = f32x4_pmax(t_near, n);
                t_far = f32x4_pmin(t_far, f);
            }
            store(t_near, near, h);
            let far = f32x4_mul(t_far, f32x4_splat(FAR_SCALE));
            mask |= (i32x4_bitmask(f32x4_le(t_near, far)) as u32) << (4 * h);
        }
        mask
    }

    #[inline(always)]
    fn triangles(tris: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
        let (o, d, limit) = (splat(o), splat(d), f32x4_splat(t_max));
        let mut mask = 0;
        for h in 0..2 {
            let row = |k: usize| {
                [
                    half(&tris.rows[3 * k], h),
                    half(&tris.rows[3 * k + 1], h),
                    half(&tris.rows[3 * k + 2], h),
                ]
            };
            let (m, t, alpha, beta) = moller_trumbore(o, d, [row(0), row(1), row(2)], limit);
            if m != 0 {
                store(t, &mut out.t, h);
                store(alpha, &mut out.alpha, h);
                store(beta, &mut out.beta, h);
            }
            mask |= m << (4 * h);
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::super::Portable;
    use super::*;
    use crate::kernels::test_rng::Rng;

    /// Run by `web/test.sh` (wasm32-wasip1 with `+simd128`, under Node's
    /// WASI): the same random and degenerate inputs as the AVX2 agreement
    /// test, every mask and every hit lane's bits equal to `Portable`'s.
    #[test]
    fn simd128_and_portable_kernels_agree_bit_for_bit() {
        let mut rng = Rng(0x9E3779B97F4A7C15);
        let (mut box_hits, mut tri_hits) = (0, 0);
        for _ in 0..20000 {
            let o = rng.tricky_vec(-3.0, 3.0);
            let d = rng.tricky_vec(-1.0, 1.0);
            let t_max = if rng.f(0.0, 1.0) < 0.5 {
                f32::INFINITY
            } else {
                rng.f(0.0, 5.0)
            };
            let mut boxes = Boxes8 {
                b: [[0.0; LANES]; 6],
            };
            let mut tris = Triangles8 {
                rows: [[0.0; LANES]; 9],
            };
            for lane in 0..LANES {
                let (a, b) = (rng.tricky_vec(-2.0, 2.0), rng.tricky_vec(-2.0, 2.0));
                for axis in 0..3 {
                    boxes.b[2 * axis][lane] = a[axis].min(b[axis]);
                    boxes.b[2 * axis + 1][lane] = a[axis].max(b[axis]);
                }
                for row in &mut tris.rows {
                    row[lane] = rng.tricky(-2.0, 2.0);
                }
            }
            let r = RayBoxes::new(o, d);
            let (mut n1, mut n2) = ([0.0; LANES], [0.0; LANES]);
            let m1 = Portable::boxes(&boxes, &r, t_max, &mut n1);
            let m2 = Simd128::boxes(&boxes, &Simd128::ray(&r), t_max, &mut n2);
            assert_eq!(m1, m2);
            for i in (0..LANES).filter(|i| m1 >> i & 1 == 1) {
                assert_eq!(n1[i].to_bits(), n2[i].to_bits(), "box {i}");
            }
            box_hits += m1.count_ones();
            let bits = |h: &TriLanes, i: usize| [h.t[i], h.alpha[i], h.beta[i]].map(f32::to_bits);
            let (mut h1, mut h2) = (TriLanes::default(), TriLanes::default());
            let m1 = Portable::triangles(&tris, o, d, t_max, &mut h1);
            let m2 = Simd128::triangles(&tris, o, d, t_max, &mut h2);
            assert_eq!(m1, m2);
            for i in (0..LANES).filter(|i| m1 >> i & 1 == 1) {
                assert_eq!(bits(&h1, i), bits(&h2, i), "triangle {i}");
            }
            tri_hits += m1.count_ones();
        }
        assert!(box_hits > 5000 && tri_hits > 1000, "{box_hits} {tri_hits}");
    }
}
