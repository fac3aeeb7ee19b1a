//! The two inner loops of every query, eight lanes at a time: the slab test
//! of a node's eight child boxes and the Möller–Trumbore test of a leaf's
//! (up to) eight triangles, stored as a corner and two edges. `Portable` is
//! plain Rust; `Avx2` uses `std::arch` and is chosen at run time. Both
//! perform the same IEEE operations in the same order (no fused
//! multiply-add), so they return bit-identical results, and the triangle
//! test is bit-identical to the scalar `triangle::intersect_edges`.
//! `RayLanesKernel` adds the packets' leaf test: one triangle against
//! sixteen rays in the lanes, with the same arithmetic per (ray, triangle).

use super::triangle::intersect_edges;
use glam::Vec3;

pub const LANES: usize = 8;

/// Eight boxes, structure of arrays: `b[2 * axis]` holds the minima on
/// `axis`, `b[2 * axis + 1]` the maxima.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Boxes8 {
    pub b: [[f32; LANES]; 6],
}

/// A ray prepared for box tests: per axis, which of the two planes it
/// meets first (by the sign of its direction).
#[derive(Clone, Copy)]
pub struct RayBoxes {
    origin: [f32; 3],
    inv_dir: [f32; 3],
    near: [usize; 3],
    far: [usize; 3],
}

impl RayBoxes {
    pub fn new(origin: Vec3, dir: Vec3) -> RayBoxes {
        let inv_dir = dir.recip().to_array();
        let near = [0, 1, 2].map(|a| 2 * a + inv_dir[a].is_sign_negative() as usize);
        RayBoxes {
            origin: origin.to_array(),
            inv_dir,
            near,
            far: near.map(|n| n ^ 1),
        }
    }
}

/// Widens the far slab distance by 2γ(3) (pbrt-v4 6.8.2) so rounding never
/// culls a box the ray touches.
pub const FAR_SCALE: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Eight triangles `[v1, e1, e2]` (first corner, `e1 = v2 - v1`,
/// `e2 = v3 - v1`: the test's own first subtractions, done once when the
/// blocks are packed), structure of arrays: `rows[3 * k + axis][lane]` is
/// `axis` of vector `k` (288 bytes, one leaf's worth).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub struct Triangles8 {
    pub rows: [[f32; LANES]; 9],
}

impl Triangles8 {
    /// Lane `i`'s `[v1, e1, e2]`, as `Vec3` or as `Vec3A` (gathered straight
    /// from the rows: a `Vec3A` made from a `Vec3` just written to the
    /// stack would be one wide read of three narrow writes, which the CPU
    /// cannot forward).
    #[inline(always)]
    pub fn lane<V: From<[f32; 3]>>(&self, i: usize) -> [V; 3] {
        // Written out: `[0, 1, 2].map(…)` was left out of line in the
        // packets' hit records (0.77× there).
        let r = &self.rows;
        [
            V::from([r[0][i], r[1][i], r[2][i]]),
            V::from([r[3][i], r[4][i], r[5][i]]),
            V::from([r[6][i], r[7][i], r[8][i]]),
        ]
    }
}

/// The lanes of a triangle test: distance and barycentric weights of the
/// second and third corners.
#[derive(Default)]
pub struct TriLanes {
    pub t: [f32; LANES],
    pub alpha: [f32; LANES],
    pub beta: [f32; LANES],
}

pub trait Kernel {
    /// The ray as this kernel's box test wants it (SIMD splats).
    type Ray: Copy;

    fn ray(r: &RayBoxes) -> Self::Ray;

    /// Bit `i` set when the ray meets box `i` on `[0, t_max]`; `near[i]`
    /// is where it enters (only meaningful for set bits). An axis whose
    /// distances are NaN (the ray runs in a box face) does not cull.
    fn boxes(boxes: &Boxes8, ray: &Self::Ray, t_max: f32, near: &mut [f32; LANES]) -> u32;

    /// Bit `i` set when the ray `o + t·d` hits triangle `i` at
    /// `0 < t < t_max` (edges included); the hit's values are in `out`.
    fn triangles(tris: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32;
}

/// `max` that ignores a NaN candidate (as `_mm256_max_ps(c, acc)` does).
#[inline(always)]
fn max_keep(candidate: f32, acc: f32) -> f32 {
    if candidate > acc {
        candidate
    } else {
        acc
    }
}

#[inline(always)]
fn min_keep(candidate: f32, acc: f32) -> f32 {
    if candidate < acc {
        candidate
    } else {
        acc
    }
}

pub struct Portable;

impl Kernel for Portable {
    type Ray = RayBoxes;

    #[inline(always)]
    fn ray(r: &RayBoxes) -> RayBoxes {
        *r
    }

    #[inline(always)]
    fn boxes(boxes: &Boxes8, ray: &RayBoxes, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        let mut mask = 0;
        for (i, near) in near.iter_mut().enumerate() {
            let mut t_near = 0.0f32;
            let mut t_far = t_max;
            for a in 0..3 {
                let n = (boxes.b[ray.near[a]][i] - ray.origin[a]) * ray.inv_dir[a];
                let f = (boxes.b[ray.far[a]][i] - ray.origin[a]) * ray.inv_dir[a];
                t_near = max_keep(n, t_near);
                t_far = min_keep(f, t_far);
            }
            *near = t_near;
            mask |= ((t_near <= t_far * FAR_SCALE) as u32) << i;
        }
        mask
    }

    #[inline(always)]
    fn triangles(tris: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
        let mut mask = 0;
        for i in 0..LANES {
            if let Some(hit) = intersect_edges(o, d, tris.lane(i), t_max) {
                out.t[i] = hit.t;
                out.alpha[i] = hit.alpha;
                out.beta[i] = hit.beta;
                mask |= 1 << i;
            }
        }
        mask
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::Avx2;

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[path = "simd128.rs"]
mod simd128;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub use simd128::Simd128;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Boxes8, Kernel, RayBoxes, TriLanes, Triangles8, FAR_SCALE, LANES};
    use glam::Vec3;
    use std::arch::x86_64::*;

    /// Only used inside functions compiled with `avx2,fma` enabled, after
    /// `is_x86_feature_detected!` said so (see `Bvh::closest`).
    pub struct Avx2;

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    unsafe fn load(a: &[f32; LANES]) -> __m256 {
        _mm256_loadu_ps(a.as_ptr())
    }

    /// `a × b` per lane, in `Vec3::cross` order.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(super) unsafe fn cross(a: [__m256; 3], b: [__m256; 3]) -> [__m256; 3] {
        [
            _mm256_sub_ps(_mm256_mul_ps(a[1], b[2]), _mm256_mul_ps(b[1], a[2])),
            _mm256_sub_ps(_mm256_mul_ps(a[2], b[0]), _mm256_mul_ps(b[2], a[0])),
            _mm256_sub_ps(_mm256_mul_ps(a[0], b[1]), _mm256_mul_ps(b[0], a[1])),
        ]
    }

    /// `a · b` per lane, in `Vec3::dot` order.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(super) unsafe fn dot(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
        _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
            _mm256_mul_ps(a[2], b[2]),
        )
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(super) unsafe fn sub(a: [__m256; 3], b: [__m256; 3]) -> [__m256; 3] {
        [
            _mm256_sub_ps(a[0], b[0]),
            _mm256_sub_ps(a[1], b[1]),
            _mm256_sub_ps(a[2], b[2]),
        ]
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(super) unsafe fn splat(v: Vec3) -> [__m256; 3] {
        [
            _mm256_set1_ps(v.x),
            _mm256_set1_ps(v.y),
            _mm256_set1_ps(v.z),
        ]
    }

    /// The steps of `triangle::intersect_edges`, eight (ray, triangle)
    /// pairs per instruction: rays `o + t·d` against triangles of corner
    /// `v1` and edges `e1`, `e2`. Returns the lanes hit at `0 < t < limit`
    /// (a bit mask) and every lane's `t`, `alpha`, `beta`.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(super) unsafe fn moller_trumbore(
        o: [__m256; 3],
        d: [__m256; 3],
        v1: [__m256; 3],
        e1: [__m256; 3],
        e2: [__m256; 3],
        limit: __m256,
    ) -> (u32, __m256, __m256, __m256) {
        let pv = cross(d, e2);
        let det = dot(e1, pv);
        let zero = _mm256_setzero_ps();
        let one = _mm256_set1_ps(1.0);
        let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), det);
        // det != 0 and finite (NaN fails both ordered compares).
        let mut ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_NEQ_OQ>(det, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(f32::INFINITY)),
        );
        let inv = _mm256_div_ps(one, det);
        let s = sub(o, v1);
        let alpha = _mm256_mul_ps(dot(s, pv), inv);
        ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_GE_OQ>(alpha, zero));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LE_OQ>(alpha, one));
        let q = cross(s, e1);
        let beta = _mm256_mul_ps(dot(d, q), inv);
        // Rejected when beta < 0 or alpha + beta > 1 (a NaN beta is not
        // rejected here, as in the scalar test).
        let reject = _mm256_or_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(beta, zero),
            _mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_add_ps(alpha, beta), one),
        );
        ok = _mm256_andnot_ps(reject, ok);
        let t = _mm256_mul_ps(dot(e2, q), inv);
        ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_GT_OQ>(t, zero));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LT_OQ>(t, limit));
        (_mm256_movemask_ps(ok) as u32, t, alpha, beta)
    }

    /// The ray's origin and inverse direction splatted across lanes.
    #[derive(Clone, Copy)]
    pub struct AvxRay {
        origin: [__m256; 3],
        inv_dir: [__m256; 3],
        near: [usize; 3],
        far: [usize; 3],
    }

    impl Kernel for Avx2 {
        type Ray = AvxRay;

        #[inline(always)]
        fn ray(r: &RayBoxes) -> AvxRay {
            // SAFETY: as in `boxes`.
            unsafe {
                AvxRay {
                    origin: r.origin.map(|v| _mm256_set1_ps(v)),
                    inv_dir: r.inv_dir.map(|v| _mm256_set1_ps(v)),
                    near: r.near,
                    far: r.far,
                }
            }
        }

        #[inline(always)]
        fn boxes(boxes: &Boxes8, ray: &AvxRay, t_max: f32, near: &mut [f32; LANES]) -> u32 {
            // SAFETY: only reached from `avx2,fma` functions entered after
            // run-time detection; the loads read whole `[f32; 8]` arrays.
            unsafe {
                let mut t_near = _mm256_setzero_ps();
                let mut t_far = _mm256_set1_ps(t_max);
                for a in 0..3 {
                    let o = ray.origin[a];
                    let inv = ray.inv_dir[a];
                    let n = _mm256_mul_ps(_mm256_sub_ps(load(&boxes.b[ray.near[a]]), o), inv);
                    let f = _mm256_mul_ps(_mm256_sub_ps(load(&boxes.b[ray.far[a]]), o), inv);
                    // max_ps/min_ps return the second operand when either
                    // is NaN: a NaN candidate leaves the accumulator.
                    t_near = _mm256_max_ps(n, t_near);
                    t_far = _mm256_min_ps(f, t_far);
                }
                _mm256_storeu_ps(near.as_mut_ptr(), t_near);
                let far = _mm256_mul_ps(t_far, _mm256_set1_ps(FAR_SCALE));
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_near, far)) as u32
            }
        }

        #[inline(always)]
        fn triangles(tris: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
            // SAFETY: as in `boxes`.
            unsafe {
                let row = |k: usize| {
                    [
                        load(&tris.rows[3 * k]),
                        load(&tris.rows[3 * k + 1]),
                        load(&tris.rows[3 * k + 2]),
                    ]
                };
                let (v1, e1, e2) = (row(0), row(1), row(2));
                let limit = _mm256_set1_ps(t_max);
                let (mask, t, alpha, beta) = moller_trumbore(splat(o), splat(d), v1, e1, e2, limit);
                if mask != 0 {
                    _mm256_storeu_ps(out.t.as_mut_ptr(), t);
                    _mm256_storeu_ps(out.alpha.as_mut_ptr(), alpha);
                    _mm256_storeu_ps(out.beta.as_mut_ptr(), beta);
                }
                mask
            }
        }
    }
}

/// Sixteen rays in lanes (structure of arrays) for the packet leaf test:
/// `o[axis][ray]`, `d[axis][ray]`.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct Rays16 {
    pub o: [[f32; RAYS]; 3],
    pub d: [[f32; RAYS]; 3],
}

/// Rays in a `Rays16`.
pub const RAYS: usize = 16;

/// The lanes of one triangle tested against sixteen rays: distance and
/// barycentric weights per ray.
#[derive(Default)]
#[repr(C, align(64))]
pub struct RayHits16 {
    pub t: [f32; RAYS],
    pub alpha: [f32; RAYS],
    pub beta: [f32; RAYS],
}

/// Sixteen rays' best triangle hits so far, in lanes (their distances are
/// kept apart, as the packet traversal's bounds): barycentric weights and
/// the triangle's slot.
#[derive(Clone, Copy, Default)]
#[repr(C, align(64))]
pub struct BestHits16 {
    pub alpha: [f32; RAYS],
    pub beta: [f32; RAYS],
    pub tri: [u32; RAYS],
}

/// The packet's leaf test: one triangle against sixteen rays in the
/// lanes. Per (ray, triangle) it performs the IEEE operations of
/// `triangle::intersect_edges` in the same order (no fused
/// multiply-add), so every kernel, and the single-ray ones, agree bit for bit.
pub trait RayLanesKernel: Kernel {
    /// Bit `r` set when ray `r`, one of the bits of `test`, hits the
    /// triangle `tri = [v1, e1, e2]` (as `Triangles8` stores it) at `0 < t <
    /// limit[r]` (edges included); the hit's values are in `out` (for set
    /// bits only).
    fn triangle_rays(
        rays: &Rays16,
        test: u32,
        tri: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32;

    /// The rays set in `hit` are offered their hits `hits` of triangle
    /// `slot`: a ray without a best yet (its bit clear in `found`), or whose
    /// hit is nearer than its best distance `t[r]`, takes it (`t[r]` and
    /// `best`'s lanes). Returns the rays whose hit is exactly at their best
    /// distance, left to the caller (the order of objects decides those).
    #[inline(always)]
    fn take_nearer(
        hits: &RayHits16,
        hit: u32,
        found: u32,
        slot: u32,
        t: &mut [f32; RAYS],
        best: &mut BestHits16,
    ) -> u32 {
        let mut ties = 0;
        for r in (0..RAYS).filter(|r| hit >> r & 1 == 1) {
            let known = found >> r & 1 == 1;
            if known && hits.t[r] == t[r] {
                ties |= 1 << r;
            } else if !known || hits.t[r] < t[r] {
                t[r] = hits.t[r];
                best.alpha[r] = hits.alpha[r];
                best.beta[r] = hits.beta[r];
                best.tri[r] = slot;
            }
        }
        ties
    }
}

impl RayLanesKernel for Portable {
    #[inline(always)]
    fn triangle_rays(
        rays: &Rays16,
        test: u32,
        tri: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        let mut mask = 0;
        for r in (0..RAYS).filter(|r| test >> r & 1 == 1) {
            let o = Vec3::new(rays.o[0][r], rays.o[1][r], rays.o[2][r]);
            let d = Vec3::new(rays.d[0][r], rays.d[1][r], rays.d[2][r]);
            if let Some(hit) = intersect_edges(o, d, tri, limit[r]) {
                out.t[r] = hit.t;
                out.alpha[r] = hit.alpha;
                out.beta[r] = hit.beta;
                mask |= 1 << r;
            }
        }
        mask
    }
}

#[cfg(target_arch = "x86_64")]
mod ray_lanes {
    use super::avx2::{moller_trumbore, splat};
    use super::{Avx2, RayHits16, RayLanesKernel, Rays16, LANES, RAYS};
    use glam::Vec3;
    use std::arch::x86_64::*;

    impl RayLanesKernel for Avx2 {
        #[inline(always)]
        fn triangle_rays(
            rays: &Rays16,
            test: u32,
            [v1, e1, e2]: [Vec3; 3],
            limit: &[f32; RAYS],
            out: &mut RayHits16,
        ) -> u32 {
            let mut mask = 0;
            // Halves without a ray to test are skipped (a 4×4 tile's
            // top or bottom two rows).
            for at in [0, LANES].into_iter().filter(|at| test >> at & 0xFF != 0) {
                // SAFETY: only reached from `avx2,fma` functions entered
                // after run-time detection; every load and store is of
                // eight floats inside a sixteen-float array.
                mask |= unsafe { half_rays(rays, at, v1, e1, e2, limit, out) } << at;
            }
            mask & test
        }
    }

    /// Rays `at..at + 8` against one triangle (the steps of
    /// `triangle::intersect`, eight rays per instruction).
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    /// `at + LANES <= RAYS` (`at` is 0 or 8): the loads and stores of lanes
    /// `at..at + 8` are not bounds-checked.
    #[inline(always)]
    unsafe fn half_rays(
        rays: &Rays16,
        at: usize,
        v1: Vec3,
        e1: Vec3,
        e2: Vec3,
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        let d = load3_8(&rays.d, at);
        let o = load3_8(&rays.o, at);
        let limit = _mm256_loadu_ps(limit[at..].as_ptr());
        let (mask, t, alpha, beta) = moller_trumbore(o, d, splat(v1), splat(e1), splat(e2), limit);
        if mask != 0 {
            _mm256_storeu_ps(out.t[at..].as_mut_ptr(), t);
            _mm256_storeu_ps(out.alpha[at..].as_mut_ptr(), alpha);
            _mm256_storeu_ps(out.beta[at..].as_mut_ptr(), beta);
        }
        mask
    }

    /// Lanes `at..at + 8` of three sixteen-float arrays.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA: call it only from functions compiled
    /// with `#[target_feature(enable = "avx2,fma")]`, entered after `has_avx2`
    /// (`is_x86_feature_detected!`) returned `true`.
    /// `at + LANES <= RAYS`: the loads of lanes `at..at + 8` are not
    /// bounds-checked.
    #[inline(always)]
    unsafe fn load3_8(v: &[[f32; RAYS]; 3], at: usize) -> [__m256; 3] {
        [
            _mm256_loadu_ps(v[0][at..].as_ptr()),
            _mm256_loadu_ps(v[1][at..].as_ptr()),
            _mm256_loadu_ps(v[2][at..].as_ptr()),
        ]
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::kernels::cpu::has_avx2;
    use crate::kernels::test_rng::Rng;
    use crate::kernels::triangle::intersect as intersect_triangle;

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx_boxes(b: &Boxes8, r: &RayBoxes, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        Avx2::boxes(b, &Avx2::ray(r), t_max, near)
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx_tris(c: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
        Avx2::triangles(c, o, d, t_max, out)
    }

    /// The slab test of box `lane` written out on its own (planes chosen by
    /// the direction's sign, NaN distances ignored), the reference the
    /// portable kernel is held to when no AVX2 kernel can run.
    fn scalar_box(b: &Boxes8, lane: usize, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        let (mut t_near, mut t_far) = (0.0f32, t_max);
        for axis in 0..3 {
            let inv = 1.0 / d[axis];
            let (lo, hi) = (b.b[2 * axis][lane], b.b[2 * axis + 1][lane]);
            let (first, second) = if inv.is_sign_negative() {
                (hi, lo)
            } else {
                (lo, hi)
            };
            let n = (first - o[axis]) * inv;
            let f = (second - o[axis]) * inv;
            if n > t_near {
                t_near = n;
            }
            if f < t_far {
                t_far = f;
            }
        }
        (t_near <= t_far * FAR_SCALE).then_some(t_near)
    }

    /// The portable kernels against scalar references (the slab test above,
    /// `intersect_edges` lane by lane), and the AVX2 kernels against the
    /// portable ones when the CPU has AVX2 (otherwise said on stderr).
    #[test]
    fn avx2_and_portable_kernels_agree_bit_for_bit() {
        let avx2 = has_avx2();
        if !avx2 {
            eprintln!("skipped: CPU lacks AVX2, compared portable and scalar only");
        }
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
            let mut n1 = [0.0; LANES];
            let m1 = Portable::boxes(&boxes, &r, t_max, &mut n1);
            for (i, n1) in n1.iter().enumerate() {
                let want = scalar_box(&boxes, i, o, d, t_max);
                assert_eq!(m1 >> i & 1 == 1, want.is_some(), "box {i}");
                if let Some(near) = want {
                    assert_eq!(n1.to_bits(), near.to_bits(), "box {i}");
                }
            }
            if avx2 {
                let mut n2 = [0.0; LANES];
                // SAFETY: AVX2 and FMA were detected above.
                let m2 = unsafe { avx_boxes(&boxes, &r, t_max, &mut n2) };
                assert_eq!(m1, m2);
                for i in (0..LANES).filter(|i| m1 >> i & 1 == 1) {
                    assert_eq!(n1[i].to_bits(), n2[i].to_bits());
                }
            }
            box_hits += m1.count_ones();
            let bits = |h: &TriLanes, i: usize| [h.t[i], h.alpha[i], h.beta[i]].map(f32::to_bits);
            let mut h1 = TriLanes::default();
            let m1 = Portable::triangles(&tris, o, d, t_max, &mut h1);
            for i in 0..LANES {
                let row = |k: usize| {
                    let r = &tris.rows;
                    Vec3::new(r[3 * k][i], r[3 * k + 1][i], r[3 * k + 2][i])
                };
                let want = intersect_edges(o, d, [row(0), row(1), row(2)], t_max);
                assert_eq!(m1 >> i & 1 == 1, want.is_some(), "triangle {i}");
                if let Some(w) = want {
                    assert_eq!(bits(&h1, i), [w.t, w.alpha, w.beta].map(f32::to_bits));
                }
            }
            if avx2 {
                let mut h2 = TriLanes::default();
                // SAFETY: as above.
                let m2 = unsafe { avx_tris(&tris, o, d, t_max, &mut h2) };
                assert_eq!(m1, m2);
                for i in (0..LANES).filter(|i| m1 >> i & 1 == 1) {
                    assert_eq!(bits(&h1, i), bits(&h2, i));
                }
            }
            tri_hits += m1.count_ones();
        }
        assert!(box_hits > 5000 && tri_hits > 1000, "{box_hits} {tri_hits}");
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx_triangle_rays(
        rays: &Rays16,
        test: u32,
        tri: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        Avx2::triangle_rays(rays, test, tri, limit, out)
    }

    /// One triangle against sixteen rays in lanes: the portable and AVX2
    /// kernels report exactly the tested rays the scalar test hits, with
    /// its bits.
    #[test]
    fn ray_lanes_kernels_agree_with_the_scalar_test_bit_for_bit() {
        let avx2 = has_avx2();
        if !avx2 {
            eprintln!("skipped: CPU lacks AVX2, compared portable and scalar only");
        }
        let mut rng = Rng(0xD1B54A32D192ED03);
        let mut hits = 0;
        for round in 0..20000 {
            let mut rays = Rays16::default();
            let mut limit = [0.0; RAYS];
            let (o, d) = (rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0));
            for (r, limit) in limit.iter_mut().enumerate() {
                // Coherent packets mostly, unrelated rays sometimes.
                let (o, d) = if round % 4 == 0 {
                    (rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0))
                } else {
                    (o, d + Vec3::new(rng.f(-0.2, 0.2), rng.f(-0.2, 0.2), 0.0))
                };
                for a in 0..3 {
                    rays.o[a][r] = o[a];
                    rays.d[a][r] = d[a];
                }
                *limit = if rng.f(0.0, 1.0) < 0.5 {
                    f32::INFINITY
                } else {
                    rng.f(0.0, 5.0)
                };
            }
            let corners = [0, 1, 2].map(|_| rng.tricky_vec(-2.0, 2.0));
            let tri = [corners[0], corners[1] - corners[0], corners[2] - corners[0]];
            // Both halves, one half, scattered rays.
            let test = match round % 3 {
                0 => 0xFFFF,
                1 => 0x00FF << (8 * (round / 3 % 2)),
                _ => (rng.f(0.0, 1.0) * 65536.0) as u32 & 0xFFFF,
            };
            let (mut h1, mut h2) = (RayHits16::default(), RayHits16::default());
            let m1 = Portable::triangle_rays(&rays, test, tri, &limit, &mut h1);
            if avx2 {
                // SAFETY: AVX2 and FMA were detected.
                let m2 = unsafe { avx_triangle_rays(&rays, test, tri, &limit, &mut h2) };
                assert_eq!(m1, m2, "round {round}");
            }
            for (r, &limit) in limit.iter().enumerate() {
                let o = Vec3::new(rays.o[0][r], rays.o[1][r], rays.o[2][r]);
                let d = Vec3::new(rays.d[0][r], rays.d[1][r], rays.d[2][r]);
                let want = intersect_triangle(o, d, corners[0], corners[1], corners[2], limit)
                    .filter(|_| test >> r & 1 == 1);
                assert_eq!(m1 >> r & 1 == 1, want.is_some(), "round {round} ray {r}");
                if let Some(w) = want {
                    let bits = |h: &RayHits16| [h.t[r], h.alpha[r], h.beta[r]].map(f32::to_bits);
                    let want = [w.t, w.alpha, w.beta].map(f32::to_bits);
                    assert_eq!(bits(&h1), want);
                    if avx2 {
                        assert_eq!(bits(&h2), want);
                    }
                    hits += 1;
                }
            }
        }
        assert!(hits > 2000, "{hits}");
    }
}
