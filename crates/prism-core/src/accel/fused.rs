//! The single-ray box test with one fused multiply-add per slab plane:
//! `t = b·inv − o·inv` as `fma(b, inv, shift)`, Embree's form, instead of
//! `(b − o)·inv`. Each node test is a dependent step of the traversal
//! (the next node's address waits for its mask), and the fused form is
//! one instruction of four cycles where the exact one is two of eight.
//!
//! `o·inv` is rounded once per ray, which on its own would make `t` wrong
//! by up to half an ulp of `o·inv`: far more than the relative error the
//! exact test's `FAR_SCALE` covers when the origin is far from the plane's
//! origin of coordinates. So each axis's shift is moved outward by
//! `8u·|o·inv|` (u = 2⁻²⁴): near planes get `−o·inv − slack`, far planes
//! `−o·inv + slack`. Then every computed near distance is at most the
//! exact one times `(1 + γ₂)` and every far distance at least the exact
//! one times `(1 − γ₂)`, the same kind of bound the exact test's three
//! roundings give, and the same `FAR_SCALE` keeps the test conservative:
//! a box the ray meets is never culled (proof in `shift`'s comment). The
//! masks may differ from the exact test's only by boxes the ray misses by
//! rounding errors, which cost a visit, never a hit.
//!
//! Rays with a zero (or subnormal) direction component, or whose `o·inv`
//! overflows, get no shifts and take the exact test: there `inv` is
//! infinite and only the exact form's NaN rule treats a ray running in a
//! slab plane right.

use super::simd::{RayBoxes, LANES};

/// Per axis, what is added to `b·inv` for the near planes and for the far
/// planes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shifts {
    pub near: [f32; 3],
    pub far: [f32; 3],
}

impl RayBoxes {
    /// The fused test's shifts, or `None` when it must not be used.
    #[inline(always)]
    pub fn fused_shifts(&self) -> Option<Shifts> {
        let mut s = Shifts {
            near: [0.0; 3],
            far: [0.0; 3],
        };
        for a in 0..3 {
            let inv = self.inv_dir[a];
            let p = self.origin[a] * inv;
            if !inv.is_finite() || !p.is_finite() {
                return None;
            }
            (s.near[a], s.far[a]) = shift(p);
        }
        Some(s)
    }
}

/// `(−p − slack, −p + slack)` with `slack = 8u·|p|` (exact: a power of two
/// times `p`), at least `1e-30` so an underflowing `p` is covered too.
///
/// Why it is enough, for a near plane `b` (far planes mirror it): with `p =
/// fl(o·inv)`, `|p − o·inv| ≤ u(1 + u)|p|`; the shift rounds to within
/// `u(|p| + slack)` of `−p − slack`, so it is at most `−o·inv − 4u|p|`;
/// hence `b·inv + shift ≤ (b − o)·inv` exactly, and the one rounding of
/// the fma keeps `fl(b·inv + shift) ≤ fl((b − o)·inv)`, within `γ₂` of the
/// true distance `(b − o)/d` (`inv` is itself within `u` of `1/d`).
#[inline(always)]
fn shift(p: f32) -> (f32, f32) {
    let slack = (p.abs() * (8.0 * f32::EPSILON * 0.5)).max(1e-30);
    (-p - slack, -p + slack)
}

#[cfg(target_arch = "x86_64")]
pub use avx2::Avx2Fused;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::super::simd::{Avx2, Boxes8, Corners8, Kernel, RayBoxes, TriLanes, FAR_SCALE};
    use super::{Shifts, LANES};
    use glam::Vec3;
    use std::arch::x86_64::*;

    /// The AVX2 kernel with the fused box test; its triangle test is
    /// `Avx2`'s. Only for rays `RayBoxes::fused_shifts` accepts, and only
    /// inside functions compiled with `avx2,fma` after run-time detection.
    pub struct Avx2Fused;

    impl Avx2Fused {
        /// The ray `r` with the shifts `r.fused_shifts()` returned.
        #[inline(always)]
        pub fn with(r: &RayBoxes, s: Shifts) -> FusedRay {
            // SAFETY: only reached from `avx2,fma` functions entered after
            // run-time detection.
            unsafe {
                FusedRay {
                    inv_dir: r.inv_dir.map(|v| _mm256_set1_ps(v)),
                    shift_near: s.near.map(|v| _mm256_set1_ps(v)),
                    shift_far: s.far.map(|v| _mm256_set1_ps(v)),
                    near: r.near,
                    far: r.far,
                }
            }
        }
    }

    #[derive(Clone, Copy)]
    pub struct FusedRay {
        inv_dir: [__m256; 3],
        shift_near: [__m256; 3],
        shift_far: [__m256; 3],
        near: [usize; 3],
        far: [usize; 3],
    }

    impl Kernel for Avx2Fused {
        type Ray = FusedRay;

        /// `with` the ray's shifts; one without them gets shifts that
        /// cull nothing (callers use `with` after `fused_shifts`).
        #[inline(always)]
        fn ray(r: &RayBoxes) -> FusedRay {
            let none = Shifts {
                near: [f32::NEG_INFINITY; 3],
                far: [f32::INFINITY; 3],
            };
            Avx2Fused::with(r, r.fused_shifts().unwrap_or(none))
        }

        #[inline(always)]
        fn boxes(boxes: &Boxes8, ray: &FusedRay, t_max: f32, near: &mut [f32; LANES]) -> u32 {
            // SAFETY: as in `ray`; the loads read whole `[f32; 8]` arrays.
            unsafe {
                let mut t_near = _mm256_setzero_ps();
                let mut t_far = _mm256_set1_ps(t_max);
                for a in 0..3 {
                    let inv = ray.inv_dir[a];
                    let lo = _mm256_loadu_ps(boxes.b[ray.near[a]].as_ptr());
                    let hi = _mm256_loadu_ps(boxes.b[ray.far[a]].as_ptr());
                    let n = _mm256_fmadd_ps(lo, inv, ray.shift_near[a]);
                    let f = _mm256_fmadd_ps(hi, inv, ray.shift_far[a]);
                    t_near = _mm256_max_ps(n, t_near);
                    t_far = _mm256_min_ps(f, t_far);
                }
                _mm256_storeu_ps(near.as_mut_ptr(), t_near);
                let far = _mm256_mul_ps(t_far, _mm256_set1_ps(FAR_SCALE));
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_near, far)) as u32
            }
        }

        #[inline(always)]
        fn triangles(tris: &Corners8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
            Avx2::triangles(tris, o, d, t_max, out)
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::super::simd::{has_avx2, Boxes8, Kernel, FAR_SCALE};
    use super::super::test_rng::Rng;
    use super::*;
    use glam::Vec3;

    #[target_feature(enable = "avx2,fma")]
    unsafe fn fused_boxes(b: &Boxes8, r: &RayBoxes, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        Avx2Fused::boxes(b, &Avx2Fused::ray(r), t_max, near)
    }

    /// Exact (f64) slab test of one box, with the ray's f32 inputs.
    fn exact_meets(b: &Boxes8, lane: usize, o: Vec3, d: Vec3, t_max: f32) -> Option<f64> {
        let (mut lo, mut hi) = (0.0f64, t_max as f64);
        for a in 0..3 {
            let (min, max) = (b.b[2 * a][lane] as f64, b.b[2 * a + 1][lane] as f64);
            let (o, d) = (o[a] as f64, d[a] as f64);
            let (t0, t1) = ((min - o) / d, (max - o) / d);
            lo = lo.max(t0.min(t1));
            hi = hi.min(t0.max(t1));
        }
        (lo <= hi).then_some(lo)
    }

    #[test]
    fn shifts_cover_the_rounding_of_the_origin_product() {
        for p in [0.0f32, 1.0, -3.5, 1e-38, 1e30, -7.25e12] {
            let (n, f) = shift(p);
            assert!((n as f64) < -(p as f64) && (f as f64) > -(p as f64), "{p}");
            let slack = (p.abs() as f64 * 4.0 * f32::EPSILON as f64).max(1e-30);
            assert!((n as f64) <= -(p as f64) - slack * 0.74, "{p}");
        }
        let axis_parallel = RayBoxes::new(Vec3::ONE, Vec3::new(0.0, 1.0, 1.0));
        assert_eq!(axis_parallel.fused_shifts(), None);
        let overflowing = RayBoxes::new(Vec3::splat(1e30), Vec3::splat(1e-20));
        assert_eq!(overflowing.fused_shifts(), None);
        assert!(RayBoxes::new(Vec3::ONE, Vec3::new(1e-7, 1.0, -2.0))
            .fused_shifts()
            .is_some());
    }

    /// The fused test never culls a box the ray meets (checked in f64), and
    /// its entry distances stay within the pop test's slack.
    #[test]
    fn fused_box_test_is_conservative() {
        if !has_avx2() {
            return;
        }
        let mut rng = Rng(0x2545F4914F6CDD1D);
        let (mut hits, mut tested) = (0, 0);
        for round in 0..40000 {
            // Origins far from the boxes' coordinates' zero, and grazing
            // boxes that start right at the origin, are where the rounding
            // of o·inv matters.
            let scale = [1.0, 1e3, 1e5][round % 3];
            let o = rng.tricky_vec(-3.0, 3.0) * scale;
            let mut d = rng.tricky_vec(-1.0, 1.0);
            if round % 7 == 0 {
                d[round % 3] *= 1e-6;
            }
            let t_max = if round % 2 == 0 {
                f32::INFINITY
            } else {
                rng.f(0.0, 5.0) * scale
            };
            let mut boxes = Boxes8 {
                b: [[0.0; LANES]; 6],
            };
            for lane in 0..LANES {
                let near_origin = lane % 2 == 0;
                let a = if near_origin {
                    o
                } else {
                    o + rng.tricky_vec(-2.0, 2.0) * scale
                };
                let b = a + rng.tricky_vec(-2.0, 2.0) * if near_origin { 1e-3 } else { scale };
                for axis in 0..3 {
                    boxes.b[2 * axis][lane] = a[axis].min(b[axis]);
                    boxes.b[2 * axis + 1][lane] = a[axis].max(b[axis]);
                }
            }
            let r = RayBoxes::new(o, d);
            if r.fused_shifts().is_none() {
                continue;
            }
            tested += 1;
            let mut fused_near = [0.0; LANES];
            // SAFETY: AVX2 and FMA were detected above.
            let fused = unsafe { fused_boxes(&boxes, &r, t_max, &mut fused_near) };
            for (lane, near) in fused_near.iter().enumerate() {
                if let Some(enter) = exact_meets(&boxes, lane, o, d, t_max) {
                    hits += 1;
                    assert!(fused >> lane & 1 == 1, "round {round} lane {lane}");
                    let bound = (enter as f32) * FAR_SCALE;
                    assert!(*near <= bound.next_up(), "round {round} lane {lane}");
                }
            }
        }
        assert!(tested > 25000 && hits > 20000, "{tested} {hits}");
    }
}
