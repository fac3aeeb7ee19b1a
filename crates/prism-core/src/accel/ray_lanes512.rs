//! AVX-512 kernels of the packet traversal: the sixteen rays of a packet
//! fill one 512-bit register, so the exact test of the rays against a box
//! and the test of one triangle against the rays take one pass each
//! instead of two of AVX2's eight lanes. Same IEEE operations in the same
//! order as the portable kernels (no fused multiply-add), so the results
//! are bit-identical; the single ray's eight-lane kernels are AVX2's.
//! Chosen at run time (`kernels::cpu::has_avx512`).

use super::packet::{frustum_avx, LaneRanges, Packet, PacketKernel, PACKET};
use crate::kernels::simd::{
    Avx2, BestHits16, Boxes8, Kernel, RayBoxes, RayHits16, RayLanesKernel, Rays16, TriLanes,
    Triangles8, FAR_SCALE, LANES, RAYS,
};
use crate::kernels::Ray;
use glam::Vec3;
use std::arch::x86_64::*;
use std::mem::{offset_of, size_of};

/// Only used inside functions compiled with `avx512f,avx2,fma` enabled,
/// after `has_avx512` said so.
pub struct Avx512;

// A packet's rays are one register's lanes.
const _: () = assert!(PACKET == RAYS && RAYS == 16);

// `Avx512::packet_of` reads sixteen rays as 96 floats: each ray its
// origin's and its direction's x, y, z, nothing between.
const _: () = assert!(
    size_of::<Ray>() == 24
        && offset_of!(Ray, origin) == 0
        && offset_of!(Ray, dir) == 12
        && offset_of!(Vec3, x) == 0
        && offset_of!(Vec3, y) == 4
        && offset_of!(Vec3, z) == 8
);

impl Kernel for Avx512 {
    type Ray = <Avx2 as Kernel>::Ray;

    #[inline(always)]
    fn ray(r: &RayBoxes) -> Self::Ray {
        Avx2::ray(r)
    }

    #[inline(always)]
    fn boxes(boxes: &Boxes8, ray: &Self::Ray, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        Avx2::boxes(boxes, ray, t_max, near)
    }

    #[inline(always)]
    fn triangles(tris: &Triangles8, o: Vec3, d: Vec3, t_max: f32, out: &mut TriLanes) -> u32 {
        Avx2::triangles(tris, o, d, t_max, out)
    }
}

/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn load(v: &[f32; RAYS]) -> __m512 {
    _mm512_loadu_ps(v.as_ptr())
}

/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn load3(v: &[[f32; RAYS]; 3]) -> [__m512; 3] {
    [load(&v[0]), load(&v[1]), load(&v[2])]
}

/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn splat(v: Vec3) -> [__m512; 3] {
    [
        _mm512_set1_ps(v.x),
        _mm512_set1_ps(v.y),
        _mm512_set1_ps(v.z),
    ]
}

/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn sub(a: [__m512; 3], b: [__m512; 3]) -> [__m512; 3] {
    [
        _mm512_sub_ps(a[0], b[0]),
        _mm512_sub_ps(a[1], b[1]),
        _mm512_sub_ps(a[2], b[2]),
    ]
}

/// `a × b` per lane, in `Vec3::cross` order.
///
/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn cross(a: [__m512; 3], b: [__m512; 3]) -> [__m512; 3] {
    [
        _mm512_sub_ps(_mm512_mul_ps(a[1], b[2]), _mm512_mul_ps(b[1], a[2])),
        _mm512_sub_ps(_mm512_mul_ps(a[2], b[0]), _mm512_mul_ps(b[2], a[0])),
        _mm512_sub_ps(_mm512_mul_ps(a[0], b[1]), _mm512_mul_ps(b[0], a[1])),
    ]
}

/// `a · b` per lane, in `Vec3::dot` order.
///
/// # Safety
///
/// The CPU must support AVX-512F (and AVX2 and FMA): call it only from
/// functions compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered after `has_avx512` (`is_x86_feature_detected!`) returned `true`.
#[inline(always)]
unsafe fn dot(a: [__m512; 3], b: [__m512; 3]) -> __m512 {
    _mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(a[0], b[0]), _mm512_mul_ps(a[1], b[1])),
        _mm512_mul_ps(a[2], b[2]),
    )
}

impl RayLanesKernel for Avx512 {
    /// The steps of `kernels::intersect_edges`, the sixteen rays
    /// per instruction.
    #[inline(always)]
    fn triangle_rays(
        rays: &Rays16,
        test: u32,
        [v1, e1, e2]: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        // SAFETY: only reached from `avx512f` functions entered after
        // run-time detection; every load and store is of a whole
        // sixteen-float array.
        unsafe {
            let (v1, e1, e2) = (splat(v1), splat(e1), splat(e2));
            let (o, d) = (load3(&rays.o), load3(&rays.d));
            let zero = _mm512_setzero_ps();
            let one = _mm512_set1_ps(1.0);
            let pv = cross(d, e2);
            let det = dot(e1, pv);
            // det != 0 and finite (NaN fails both ordered compares).
            let mut ok = _mm512_mask_cmp_ps_mask::<_CMP_NEQ_OQ>(test as u16, det, zero)
                & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(
                    _mm512_abs_ps(det),
                    _mm512_set1_ps(f32::INFINITY),
                );
            let inv = _mm512_div_ps(one, det);
            let s = sub(o, v1);
            let alpha = _mm512_mul_ps(dot(s, pv), inv);
            ok &= _mm512_cmp_ps_mask::<_CMP_GE_OQ>(alpha, zero)
                & _mm512_cmp_ps_mask::<_CMP_LE_OQ>(alpha, one);
            let q = cross(s, e1);
            let beta = _mm512_mul_ps(dot(d, q), inv);
            // Rejected when beta < 0 or alpha + beta > 1 (a NaN beta is
            // not rejected here, as in the scalar test).
            ok &= !(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(beta, zero)
                | _mm512_cmp_ps_mask::<_CMP_GT_OQ>(_mm512_add_ps(alpha, beta), one));
            let t = _mm512_mul_ps(dot(e2, q), inv);
            ok &= _mm512_cmp_ps_mask::<_CMP_GT_OQ>(t, zero)
                & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(t, load(limit));
            if ok != 0 {
                _mm512_storeu_ps(out.t.as_mut_ptr(), t);
                _mm512_storeu_ps(out.alpha.as_mut_ptr(), alpha);
                _mm512_storeu_ps(out.beta.as_mut_ptr(), beta);
            }
            ok as u32
        }
    }

    /// The portable `take_nearer` in masked compares and stores.
    #[inline(always)]
    fn take_nearer(
        hits: &RayHits16,
        hit: u32,
        found: u32,
        slot: u32,
        t: &mut [f32; RAYS],
        best: &mut BestHits16,
    ) -> u32 {
        // SAFETY: as in `triangle_rays`; every load and store is of a whole
        // sixteen-lane array.
        unsafe {
            let (hit, known) = (hit as u16, (hit & found) as u16);
            let (new_t, old_t) = (load(&hits.t), load(t));
            let ties = _mm512_mask_cmp_ps_mask::<_CMP_EQ_OQ>(known, new_t, old_t);
            let nearer = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(known, new_t, old_t);
            let take = (hit & !known) | nearer;
            _mm512_mask_storeu_ps(t.as_mut_ptr(), take, new_t);
            _mm512_mask_storeu_ps(best.alpha.as_mut_ptr(), take, load(&hits.alpha));
            _mm512_mask_storeu_ps(best.beta.as_mut_ptr(), take, load(&hits.beta));
            let slots = _mm512_set1_epi32(slot as i32);
            _mm512_mask_storeu_epi32(best.tri.as_mut_ptr().cast(), take, slots);
            ties as u32
        }
    }
}

impl PacketKernel for Avx512 {
    /// `Packet::rays_in_box` with the sixteen rays in one register.
    #[inline(always)]
    fn rays_in_box(packet: &Packet, boxes: &Boxes8, lane: usize, bound: &[f32; PACKET]) -> u32 {
        let (inv_dir, near) = packet.slabs();
        let rays = packet.rays();
        // SAFETY: as in `triangle_rays`.
        unsafe {
            let mut lo = _mm512_setzero_ps();
            let mut hi = load(bound);
            for a in 0..3 {
                let nb = _mm512_set1_ps(boxes.b[near[a]][lane]);
                let fb = _mm512_set1_ps(boxes.b[near[a] ^ 1][lane]);
                let (o, inv) = (load(&rays.o[a]), load(&inv_dir[a]));
                let n = _mm512_mul_ps(_mm512_sub_ps(nb, o), inv);
                let f = _mm512_mul_ps(_mm512_sub_ps(fb, o), inv);
                // max_ps/min_ps return the second operand when either is
                // NaN, as `max_of`/`min_of` keep the accumulator.
                lo = _mm512_max_ps(n, lo);
                hi = _mm512_min_ps(f, hi);
            }
            let far = _mm512_mul_ps(hi, _mm512_set1_ps(FAR_SCALE));
            _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(packet.active() as u16, lo, far) as u32
        }
    }

    /// The bounds in one register, a masked reduction.
    #[inline(always)]
    fn widest(packet: &Packet, bound: &[f32; PACKET]) -> f32 {
        // SAFETY: as in `triangle_rays`.
        unsafe {
            let b = load(bound);
            let usable = _mm512_mask_cmp_ps_mask::<_CMP_ORD_Q>(packet.active() as u16, b, b);
            let none = _mm512_set1_ps(f32::NEG_INFINITY);
            _mm512_reduce_max_ps(_mm512_mask_blend_ps(usable, none, b))
        }
    }

    /// AVX2's version (eight boxes are one 256-bit register).
    #[inline(always)]
    fn frustum_boxes(packet: &Packet, boxes: &Boxes8, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        // SAFETY: as in `triangle_rays` (AVX-512F implies AVX).
        unsafe { frustum_avx::boxes(packet, boxes, t_max, near) }
    }

    /// One pass tests a triangle against all sixteen rays.
    #[inline(always)]
    fn ray_passes(_rays: u32) -> u32 {
        1
    }

    /// `Packet::new` of sixteen rays, set up in registers: the rays' 96
    /// floats are six loads, each component's sixteen lanes three
    /// two-register permutes, its range two reductions (fewer rays take the
    /// portable setup).
    #[inline(always)]
    fn packet_of(rays: &[Ray]) -> Option<Packet> {
        let Some(rays) = rays.first_chunk::<PACKET>() else {
            let n = rays.len().min(PACKET);
            let all = if n == 0 { 0 } else { u32::MAX >> (32 - n) };
            return Packet::new(all, |i| (rays[i].origin, rays[i].dir));
        };
        // SAFETY: as in `triangle_rays`; the six loads read the 384 bytes
        // of `rays`, which are 96 floats (the assertion above).
        unsafe {
            let f = rays.as_ptr() as *const f32;
            let r: [__m512; 6] = std::array::from_fn(|m| _mm512_loadu_ps(f.add(16 * m)));
            // Component `k` of ray `j` is float `6j + k`: in `r[0..2]` below
            // 32, `r[2..4]` below 64, else `r[4..6]` (the permutes read the
            // index's low five bits, its place in the pair).
            let six_j = _mm512_mullo_epi32(
                _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                _mm512_set1_epi32(6),
            );
            let mut lanes = Rays16::default();
            let mut ranges = LaneRanges {
                lo: [0.0; 6],
                hi: [0.0; 6],
                usable: true,
            };
            for k in 0..6 {
                let at = _mm512_add_epi32(six_j, _mm512_set1_epi32(k as i32));
                let in_second = _mm512_cmpge_epi32_mask(at, _mm512_set1_epi32(32));
                let in_third = _mm512_cmpge_epi32_mask(at, _mm512_set1_epi32(64));
                let mut v = _mm512_permutex2var_ps(r[0], at, r[1]);
                v = _mm512_mask_mov_ps(v, in_second, _mm512_permutex2var_ps(r[2], at, r[3]));
                v = _mm512_mask_mov_ps(v, in_third, _mm512_permutex2var_ps(r[4], at, r[5]));
                let (out, fine) = if k < 3 {
                    // Origins finite (NaN fails the ordered compare).
                    let finite = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(
                        _mm512_abs_ps(v),
                        _mm512_set1_ps(f32::INFINITY),
                    );
                    (&mut lanes.o[k], finite)
                } else {
                    (&mut lanes.d[k - 3], _mm512_cmp_ps_mask::<_CMP_ORD_Q>(v, v))
                };
                _mm512_storeu_ps(out.as_mut_ptr(), v);
                ranges.usable &= fine == 0xFFFF;
                ranges.lo[k] = _mm512_reduce_min_ps(v);
                ranges.hi[k] = _mm512_reduce_max_ps(v);
            }
            Packet::from_lanes(0xFFFF, lanes, &ranges)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::cpu::{has_avx2, has_avx512};
    use crate::kernels::intersect_edges;
    use crate::kernels::simd::Portable;
    use crate::kernels::test_rng::Rng;

    /// Says on stderr that the AVX-512 half of a test did not run, and what
    /// was compared instead.
    fn skip_avx512(compared: &str) {
        eprintln!("skipped: CPU lacks AVX-512, compared {compared} only");
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn triangle_rays_avx2(
        rays: &Rays16,
        test: u32,
        tri: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        Avx2::triangle_rays(rays, test, tri, limit, out)
    }

    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn triangle_rays_512(
        rays: &Rays16,
        test: u32,
        tri: [Vec3; 3],
        limit: &[f32; RAYS],
        out: &mut RayHits16,
    ) -> u32 {
        Avx512::triangle_rays(rays, test, tri, limit, out)
    }

    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn rays_in_box_512(p: &Packet, b: &Boxes8, lane: usize, bound: &[f32; PACKET]) -> u32 {
        Avx512::rays_in_box(p, b, lane, bound)
    }

    /// Sixteen rays around one (sometimes unrelated ones), with the
    /// awkward values of `Rng::tricky`.
    fn rays(rng: &mut Rng, round: usize) -> Vec<(Vec3, Vec3)> {
        let (o, d) = (rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0));
        (0..RAYS)
            .map(|_| {
                if round.is_multiple_of(4) {
                    (rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0))
                } else {
                    (o, d + Vec3::new(rng.f(-0.2, 0.2), rng.f(-0.2, 0.2), 0.0))
                }
            })
            .collect()
    }

    fn limits(rng: &mut Rng) -> [f32; RAYS] {
        std::array::from_fn(|_| {
            if rng.f(0.0, 1.0) < 0.3 {
                f32::INFINITY
            } else {
                rng.f(0.0, 5.0)
            }
        })
    }

    /// Whole, half and scattered sets of rays.
    fn subset(rng: &mut Rng, round: usize) -> u32 {
        match round % 3 {
            0 => 0xFFFF,
            1 => 0x00FF << (8 * (round / 3 % 2)),
            _ => (rng.f(0.0, 1.0) * 65536.0) as u32 & 0xFFFF,
        }
    }

    /// The AVX-512 leaf test against the portable one; the portable one
    /// against the scalar test (and AVX2's) on every CPU.
    #[test]
    fn triangle_rays_agree_with_the_portable_kernel_bit_for_bit() {
        let (avx512, avx2) = (has_avx512(), has_avx2());
        if !avx512 {
            skip_avx512(if avx2 {
                "portable, scalar and AVX2"
            } else {
                "portable and scalar"
            });
        }
        let mut rng = Rng(0x853C49E6748FEA9B);
        let mut hits = 0;
        for round in 0..20000 {
            let mut lanes = Rays16::default();
            for (r, (o, d)) in rays(&mut rng, round).into_iter().enumerate() {
                for a in 0..3 {
                    lanes.o[a][r] = o[a];
                    lanes.d[a][r] = d[a];
                }
            }
            let limit = limits(&mut rng);
            let [v1, v2, v3] = [0, 1, 2].map(|_| rng.tricky_vec(-2.0, 2.0));
            let tri = [v1, v2 - v1, v3 - v1];
            let test = subset(&mut rng, round);
            let mut h1 = RayHits16::default();
            let m1 = Portable::triangle_rays(&lanes, test, tri, &limit, &mut h1);
            let bits = |h: &RayHits16, r: usize| [h.t[r], h.alpha[r], h.beta[r]].map(f32::to_bits);
            for (r, &limit) in limit.iter().enumerate() {
                let o = Vec3::new(lanes.o[0][r], lanes.o[1][r], lanes.o[2][r]);
                let d = Vec3::new(lanes.d[0][r], lanes.d[1][r], lanes.d[2][r]);
                let want = intersect_edges(o, d, tri, limit).filter(|_| test >> r & 1 == 1);
                assert_eq!(m1 >> r & 1 == 1, want.is_some(), "round {round} ray {r}");
                if let Some(w) = want {
                    assert_eq!(bits(&h1, r), [w.t, w.alpha, w.beta].map(f32::to_bits));
                }
            }
            let mut others = Vec::new();
            if avx2 {
                let mut h = RayHits16::default();
                // SAFETY: AVX2 and FMA were detected above.
                let m = unsafe { triangle_rays_avx2(&lanes, test, tri, &limit, &mut h) };
                others.push((m, h));
            }
            if avx512 {
                let mut h = RayHits16::default();
                // SAFETY: AVX-512F, AVX2 and FMA were detected above.
                let m = unsafe { triangle_rays_512(&lanes, test, tri, &limit, &mut h) };
                others.push((m, h));
            }
            for (m2, h2) in &others {
                assert_eq!(m1, *m2, "round {round}");
                for r in (0..RAYS).filter(|r| m1 >> r & 1 == 1) {
                    assert_eq!(bits(&h1, r), bits(h2, r), "round {round} ray {r}");
                }
            }
            hits += m1.count_ones();
        }
        assert!(hits > 2000, "{hits}");
    }

    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn take_nearer_512(
        hits: &RayHits16,
        hit: u32,
        found: u32,
        slot: u32,
        t: &mut [f32; RAYS],
        best: &mut BestHits16,
    ) -> u32 {
        Avx512::take_nearer(hits, hit, found, slot, t, best)
    }

    /// `RayLanesKernel::take_nearer` as its documentation states it, ray by
    /// ray: the reference for the portable loop.
    fn offers(
        hits: &RayHits16,
        hit: u32,
        found: u32,
        slot: u32,
        t: &mut [f32; RAYS],
        best: &mut BestHits16,
    ) -> u32 {
        let mut ties = 0;
        for (r, t) in t.iter_mut().enumerate() {
            if hit & 1 << r == 0 {
                continue;
            }
            let has_best = found & 1 << r != 0;
            if has_best && hits.t[r] == *t {
                ties |= 1 << r;
            } else if !has_best || hits.t[r] < *t {
                *t = hits.t[r];
                best.alpha[r] = hits.alpha[r];
                best.beta[r] = hits.beta[r];
                best.tri[r] = slot;
            }
        }
        ties
    }

    /// Offers of hits nearer, farther and at exactly the best distance, to
    /// rays with and without a best: the portable loop does what the
    /// reference does, and the masked stores leave every lane as the
    /// portable loop does.
    #[test]
    fn take_nearer_agrees_with_the_portable_offers() {
        let avx512 = has_avx512();
        if !avx512 {
            skip_avx512("portable and the scalar reference");
        }
        let mut rng = Rng(0x2F3B_4C5D_6E7F_8091);
        let (mut taken, mut tied) = (0, 0);
        for round in 0..20000 {
            let mut hits = RayHits16::default();
            let mut t = [0.0; RAYS];
            let mut best = BestHits16::default();
            for (r, t) in t.iter_mut().enumerate() {
                *t = rng.f(0.5, 2.0);
                best.alpha[r] = rng.f(0.0, 1.0);
                best.beta[r] = rng.f(0.0, 1.0);
                best.tri[r] = rng.f(0.0, 1000.0) as u32;
                hits.t[r] = match rng.f(0.0, 3.0) as u32 {
                    0 => *t,
                    _ => rng.f(0.5, 2.0),
                };
                hits.alpha[r] = rng.f(0.0, 1.0);
                hits.beta[r] = rng.f(0.0, 1.0);
            }
            let hit = subset(&mut rng, round);
            let found = subset(&mut rng, round + 1);
            let slot = round as u32;
            let (before_t, before_best) = (t, best);
            let want = Portable::take_nearer(&hits, hit, found, slot, &mut t, &mut best);
            let same = |got: u32, t2: &[f32; RAYS], best2: &BestHits16| {
                assert_eq!(got, want, "round {round}");
                assert_eq!(t.map(f32::to_bits), t2.map(f32::to_bits), "round {round}");
                assert_eq!(best.alpha.map(f32::to_bits), best2.alpha.map(f32::to_bits));
                assert_eq!(best.beta.map(f32::to_bits), best2.beta.map(f32::to_bits));
                assert_eq!(best.tri, best2.tri, "round {round}");
            };
            let (mut t2, mut best2) = (before_t, before_best);
            let got = offers(&hits, hit, found, slot, &mut t2, &mut best2);
            same(got, &t2, &best2);
            if avx512 {
                let (mut t2, mut best2) = (before_t, before_best);
                // SAFETY: AVX-512F, AVX2 and FMA were detected above.
                let got = unsafe { take_nearer_512(&hits, hit, found, slot, &mut t2, &mut best2) };
                same(got, &t2, &best2);
            }
            taken += best.tri.iter().filter(|&&s| s == slot).count();
            tied += want.count_ones();
        }
        assert!(taken > 10_000 && tied > 10_000, "{taken} {tied}");
    }

    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn widest_512(p: &Packet, bound: &[f32; PACKET]) -> f32 {
        Avx512::widest(p, bound)
    }

    /// The largest usable bound of the packet's rays, as the portable fold
    /// finds it (and as a left-to-right fold over the rays finds it), over
    /// NaN, infinite and equal bounds and partial packets.
    #[test]
    fn widest_agrees_with_the_portable_fold() {
        let avx512 = has_avx512();
        if !avx512 {
            skip_avx512("portable and a left-to-right fold");
        }
        let mut rng = Rng(0x6A09_E667_F3BC_C908);
        let mut nans = 0;
        for round in 0..20000 {
            let rays = rays(&mut rng, round);
            let Some(p) = Packet::new(subset(&mut rng, round), |i| rays[i]) else {
                continue;
            };
            let mut bound = limits(&mut rng);
            for b in bound.iter_mut() {
                match rng.f(0.0, 10.0) as u32 {
                    0 => *b = f32::NAN,
                    1 => *b = 1.0,
                    _ => {}
                }
            }
            nans += bound.iter().filter(|b| b.is_nan()).count();
            let want = <Portable as PacketKernel>::widest(&p, &bound);
            let fold = (0..RAYS)
                .filter(|r| p.active() >> r & 1 == 1 && !bound[*r].is_nan())
                .fold(f32::NEG_INFINITY, |w, r| w.max(bound[r]));
            assert_eq!(want, fold, "round {round}");
            if avx512 {
                // SAFETY: AVX-512F, AVX2 and FMA were detected above.
                let got = unsafe { widest_512(&p, &bound) };
                assert!(
                    got == want || got.is_nan() && want.is_nan(),
                    "round {round}"
                );
            }
        }
        assert!(nans > 1000, "{nans}");
    }

    /// The exact test of the packet's rays against one box: the portable
    /// one is each ray's own slab test, the AVX-512 one the portable one.
    #[test]
    fn rays_in_box_agrees_with_the_portable_test_bit_for_bit() {
        let avx512 = has_avx512();
        if !avx512 {
            skip_avx512("portable and the single-ray slab test");
        }
        let mut rng = Rng(0xDA942042E4DD58B5);
        let (mut packets, mut passed, mut culled) = (0, 0, 0);
        for round in 0..20000 {
            let rays = rays(&mut rng, round);
            let Some(p) = Packet::new(subset(&mut rng, round), |i| rays[i]) else {
                continue;
            };
            packets += 1;
            let mut boxes = Boxes8 {
                b: [[0.0; LANES]; 6],
            };
            for lane in 0..LANES {
                let (a, b) = (rng.tricky_vec(-2.0, 2.0), rng.tricky_vec(-2.0, 2.0));
                for axis in 0..3 {
                    boxes.b[2 * axis][lane] = a[axis].min(b[axis]);
                    boxes.b[2 * axis + 1][lane] = a[axis].max(b[axis]);
                }
            }
            let bound = limits(&mut rng);
            // Each ray's own test of the eight boxes, as bits by box.
            let own: Vec<u32> = (0..RAYS)
                .map(|r| {
                    let l = p.rays();
                    let o = Vec3::new(l.o[0][r], l.o[1][r], l.o[2][r]);
                    let d = Vec3::new(l.d[0][r], l.d[1][r], l.d[2][r]);
                    let mut near = [0.0; LANES];
                    Portable::boxes(&boxes, &RayBoxes::new(o, d), bound[r], &mut near)
                })
                .collect();
            for lane in 0..LANES {
                let want = <Portable as PacketKernel>::rays_in_box(&p, &boxes, lane, &bound);
                let single = (0..RAYS)
                    .filter(|&r| p.active() >> r & 1 == 1 && own[r] >> lane & 1 == 1)
                    .fold(0, |m, r| m | 1 << r);
                assert_eq!(want, single, "round {round} lane {lane}");
                if avx512 {
                    // SAFETY: AVX-512F, AVX2 and FMA were detected above.
                    let got = unsafe { rays_in_box_512(&p, &boxes, lane, &bound) };
                    assert_eq!(got, want, "round {round} lane {lane}");
                }
                passed += want.count_ones();
                culled += (p.active() & !want).count_ones();
            }
        }
        assert!(
            packets > 1000 && passed > 10_000 && culled > 10_000,
            "{packets} {passed} {culled}"
        );
    }
}
