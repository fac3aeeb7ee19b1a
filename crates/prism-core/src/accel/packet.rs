//! Closest-hit traversal of the 8-wide BVH for packets of up to sixteen
//! coherent rays (camera rays of a 4×4 pixel tile).
//!
//! The packet walks the tree once, with one shared stack: a node's eight
//! child boxes get one conservative "frustum" test that bounds, by interval
//! arithmetic over the rays' origins and inverse directions, where any ray
//! of the packet could enter and leave each box. That is only valid when
//! every ray's direction has the same signs (the same slab planes come
//! first) and finite inverses; `Packet::new` refuses other rays, and the
//! caller traces them one by one. At a leaf, the rays are tested against the
//! leaf's own box exactly as a single ray is (same arithmetic, each ray's own
//! bound), and only the rays that pass are shown to the visitor.
//!
//! Which leaves a ray is shown is a superset of what the single-ray
//! traversal shows it; the visitor keeps the closest hit, so the answer is
//! the single ray's (the world handles order-dependent exact ties).

use super::bvh::{leaf_of, sort_far_to_near, stack_slots, Bvh, Stack};
#[cfg(target_arch = "x86_64")]
use crate::kernels::simd::Avx2;
use crate::kernels::simd::{Boxes8, Portable, RayLanesKernel, Rays16, FAR_SCALE, LANES};
use crate::kernels::Ray;
use glam::Vec3;
use std::cell::OnceCell;

/// Rays in a packet. The packet queries of
/// [`World`](crate::geometry::World) (`intersect_packet`,
/// `closest_hit_packet`) are fastest on slices cut into runs of this many
/// coherent rays, such as a 4×4 pixel block.
pub const PACKET: usize = 16;

/// Up to sixteen rays prepared for the packet traversal: per-ray origins and
/// inverse directions (structure of arrays, for the per-ray leaf-box test)
/// and their ranges over the packet (for the frustum test).
pub struct Packet {
    /// Bit `i` set when lane `i` holds a ray.
    active: u32,
    /// Origins and directions, in lanes (also the leaf test's input).
    rays: Rays16,
    /// `1 / d` per lane, worked out at the first leaf (most packets of a
    /// camera miss everything and never need it).
    inv_dir: OnceCell<[[f32; PACKET]; 3]>,
    /// Per axis, the index into `Boxes8::b` of the plane every ray meets
    /// first (the far one is `near ^ 1`).
    near: [usize; 3],
    /// Every ray starts at the same point (`o_lo == o_hi`).
    shared: bool,
    o_lo: [f32; 3],
    o_hi: [f32; 3],
    d_lo: [f32; 3],
    d_hi: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
}

/// Smallest and largest component of a packet's lanes, per axis: origins
/// on axes 0-2, directions on 3-5 (as a left-to-right fold would find them,
/// up to the sign of a zero), and whether every origin is finite and no
/// direction component NaN.
pub(super) struct LaneRanges {
    pub lo: [f32; 6],
    pub hi: [f32; 6],
    pub usable: bool,
}

impl Packet {
    /// The rays `ray(i)` (origin, direction) of the lanes set in `active`
    /// (nonzero, below `1 << PACKET`); `None` when their direction signs
    /// differ on some axis or an inverse direction is not finite.
    #[inline(always)]
    pub fn new(active: u32, ray: impl Fn(usize) -> (Vec3, Vec3)) -> Option<Packet> {
        if active == 0 || active >> PACKET != 0 {
            return None;
        }
        let (o0, d0) = ray(active.trailing_zeros() as usize);
        let mut rays = Rays16::default();
        for lane in 0..PACKET {
            // Empty lanes repeat the first ray, so every lane holds numbers
            // the tests can work with (and the ranges below cover them).
            let (o, d) = if active >> lane & 1 == 1 {
                ray(lane)
            } else {
                (o0, d0)
            };
            for a in 0..3 {
                rays.o[a][lane] = o[a];
                rays.d[a][lane] = d[a];
            }
        }
        let mut ranges = LaneRanges {
            lo: [0.0; 6],
            hi: [0.0; 6],
            usable: true,
        };
        for a in 0..3 {
            // No early exits: whole-axis folds vectorise.
            ranges.usable &= (rays.o[a].iter().fold(true, |f, v| f & v.is_finite()))
                & rays.d[a].iter().fold(true, |f, v| f & !v.is_nan());
            (ranges.lo[a], ranges.hi[a]) = range(&rays.o[a]);
            (ranges.lo[3 + a], ranges.hi[3 + a]) = range(&rays.d[a]);
        }
        Packet::from_lanes(active, rays, &ranges)
    }

    /// The packet of `rays` (every lane set in `active` holds a ray, the
    /// others repeat one of them) with their `ranges`; `None` as for `new`.
    #[inline(always)]
    pub(super) fn from_lanes(active: u32, rays: Rays16, ranges: &LaneRanges) -> Option<Packet> {
        let o_lo = [ranges.lo[0], ranges.lo[1], ranges.lo[2]];
        let o_hi = [ranges.hi[0], ranges.hi[1], ranges.hi[2]];
        let d_lo = [ranges.lo[3], ranges.lo[4], ranges.lo[5]];
        let d_hi = [ranges.hi[3], ranges.hi[4], ranges.hi[5]];
        // `x ↦ round(1 / x)` is monotone (decreasing) on each side of zero:
        // when the signs agree, the inverses' range is that of the range's
        // ends, and they are all finite when those two are.
        let inv_lo = d_hi.map(|d| 1.0 / d);
        let inv_hi = d_lo.map(|d| 1.0 / d);
        let mut near = [0; 3];
        let mut usable = ranges.usable;
        for a in 0..3 {
            let mixed = d_lo[a] < 0.0 && d_hi[a] > 0.0;
            usable &= !mixed & inv_lo[a].is_finite() & inv_hi[a].is_finite();
            near[a] = 2 * a + (d_hi[a] < 0.0) as usize;
        }
        usable.then_some(Packet {
            active,
            rays,
            inv_dir: OnceCell::new(),
            near,
            shared: o_lo == o_hi,
            o_lo,
            o_hi,
            d_lo,
            d_hi,
            inv_lo,
            inv_hi,
        })
    }

    #[cfg(any(test, target_arch = "x86_64"))]
    pub fn active(&self) -> u32 {
        self.active
    }

    /// The rays' origins and directions in lanes (an empty lane repeats
    /// the first ray).
    pub fn rays(&self) -> &Rays16 {
        &self.rays
    }

    /// The rays' inverse directions (`1 / d`, per axis and lane) and, per
    /// axis, the index into `Boxes8::b` of the plane they all meet first.
    #[cfg(target_arch = "x86_64")]
    pub(super) fn slabs(&self) -> (&[[f32; PACKET]; 3], [usize; 3]) {
        (self.inv_dir(), self.near)
    }

    /// `1 / d` per axis and lane (`Vec3::recip`'s division, a whole axis
    /// at a time).
    #[inline(always)]
    fn inv_dir(&self) -> &[[f32; PACKET]; 3] {
        (self.inv_dir).get_or_init(|| self.rays.d.map(|axis| axis.map(|d| 1.0 / d)))
    }

    /// Smallest and largest origin coordinate on `axis` over the rays.
    pub fn origin_range(&self, axis: usize) -> (f32, f32) {
        (self.o_lo[axis], self.o_hi[axis])
    }

    /// Smallest and largest direction component on `axis` over the rays
    /// (never NaN nor zero: `new` refuses those).
    pub fn dir_range(&self, axis: usize) -> (f32, f32) {
        (self.d_lo[axis], self.d_hi[axis])
    }

    /// Bit `i` set when some ray of the packet may meet box `i` on
    /// `[0, t_max]`; `near[i]` is a lower bound on where any of them enters.
    /// Conservative: a ray's own slab test (`Kernel::boxes`) computes
    /// `round(round(b - o) · inv)`, which is monotone in `o` and `inv`, so
    /// the corners of the packet's ranges bound every ray's distances.
    #[inline(always)]
    fn frustum_boxes(&self, boxes: &Boxes8, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        if self.shared {
            self.frustum_boxes_from::<true>(boxes, t_max, near)
        } else {
            self.frustum_boxes_from::<false>(boxes, t_max, near)
        }
    }

    /// `frustum_boxes`; `SHARED` when every ray starts at the same point
    /// (a pinhole camera): `b - o` is then one number, two products do.
    #[inline(always)]
    fn frustum_boxes_from<const SHARED: bool>(
        &self,
        boxes: &Boxes8,
        t_max: f32,
        near: &mut [f32; LANES],
    ) -> u32 {
        let mut lo = [0.0f32; LANES];
        let mut hi = [t_max; LANES];
        for a in 0..3 {
            let (il, ih) = (self.inv_lo[a], self.inv_hi[a]);
            let (ol, oh) = (self.o_lo[a], self.o_hi[a]);
            let nb = &boxes.b[self.near[a]];
            let fb = &boxes.b[self.near[a] ^ 1];
            for i in 0..LANES {
                let (n, f) = if SHARED {
                    let (n0, f0) = (nb[i] - oh, fb[i] - oh);
                    (min_of(n0 * il, n0 * ih), max_of(f0 * il, f0 * ih))
                } else {
                    let (n0, n1) = (nb[i] - oh, nb[i] - ol);
                    let (f0, f1) = (fb[i] - oh, fb[i] - ol);
                    (
                        min_of(min_of(n0 * il, n0 * ih), min_of(n1 * il, n1 * ih)),
                        max_of(max_of(f0 * il, f0 * ih), max_of(f1 * il, f1 * ih)),
                    )
                };
                lo[i] = max_of(n, lo[i]);
                hi[i] = min_of(f, hi[i]);
            }
        }
        let mut mask = 0;
        for i in 0..LANES {
            near[i] = lo[i];
            mask |= ((lo[i] <= hi[i] * FAR_SCALE) as u32) << i;
        }
        mask
    }

    /// Bit `r` set when ray `r` meets box `lane` of `boxes` before its own
    /// `bound[r]`: the single-ray slab test (`Kernel::boxes`), operation for
    /// operation, with the rays in the lanes.
    #[inline(always)]
    fn rays_in_box(&self, boxes: &Boxes8, lane: usize, bound: &[f32; PACKET]) -> u32 {
        let mut lo = [0.0f32; PACKET];
        let mut hi = *bound;
        for (a, inv) in self.inv_dir().iter().enumerate() {
            let nb = boxes.b[self.near[a]][lane];
            let fb = boxes.b[self.near[a] ^ 1][lane];
            for r in 0..PACKET {
                let n = (nb - self.rays.o[a][r]) * inv[r];
                let f = (fb - self.rays.o[a][r]) * inv[r];
                lo[r] = max_of(n, lo[r]);
                hi[r] = min_of(f, hi[r]);
            }
        }
        let mut mask = 0;
        for r in 0..PACKET {
            mask |= ((lo[r] <= hi[r] * FAR_SCALE) as u32) << r;
        }
        mask & self.active
    }

    /// The largest bound of the packet's rays (NaN bounds ignored, as a
    /// left-to-right `max_of` fold would). Reduced pairwise: over numbers
    /// that are not NaN `max_of` is associative, up to the sign of a zero,
    /// which no comparison against the result can tell apart.
    #[inline(always)]
    fn widest(&self, bound: &[f32; PACKET]) -> f32 {
        let mut w = [f32::NEG_INFINITY; PACKET];
        for r in 0..PACKET {
            let usable = self.active >> r & 1 == 1 && !bound[r].is_nan();
            w[r] = if usable { bound[r] } else { f32::NEG_INFINITY };
        }
        let mut half = PACKET / 2;
        while half > 0 {
            for i in 0..half {
                w[i] = max_of(w[i + half], w[i]);
            }
            half /= 2;
        }
        w[0]
    }
}

/// Smallest and largest of sixteen numbers that are not NaN, reduced
/// pairwise (the same numbers as a left-to-right fold, up to the sign of a
/// zero, which the tests using them cannot tell apart).
#[inline(always)]
fn range(v: &[f32; PACKET]) -> (f32, f32) {
    let (mut lo, mut hi) = (*v, *v);
    let mut half = PACKET / 2;
    while half > 0 {
        for i in 0..half {
            lo[i] = min_of(lo[i + half], lo[i]);
            hi[i] = max_of(hi[i + half], hi[i]);
        }
        half /= 2;
    }
    (lo[0], hi[0])
}

/// `max` that keeps the accumulator when the candidate is NaN (one SIMD
/// instruction; the tests' inputs are never NaN, see `Packet::new`).
#[inline(always)]
fn max_of(candidate: f32, acc: f32) -> f32 {
    if candidate > acc {
        candidate
    } else {
        acc
    }
}

#[inline(always)]
fn min_of(candidate: f32, acc: f32) -> f32 {
    if candidate < acc {
        candidate
    } else {
        acc
    }
}

/// What a packet query does with the primitives of a leaf.
pub trait PacketVisitor {
    /// Tests `order[start..start + count]` against the rays set in `rays`
    /// and lowers their `bound`s to their closest hits so far.
    fn leaf<K: PacketKernel>(
        &mut self,
        start: u32,
        count: u32,
        rays: u32,
        bound: &mut [f32; PACKET],
    );
}

/// A child waiting on the stack: its reference, the packet's lower bound on
/// its entry distance, and where its box is (node, lane).
#[derive(Clone, Copy)]
struct Waiting {
    child: u32,
    enter: f32,
    node: u32,
    lane: u32,
}

/// The packet traversal's kernels: the leaf tests of `RayLanesKernel` and
/// the exact test of the packet's rays against one box.
pub trait PacketKernel: RayLanesKernel {
    /// `Packet::rays_in_box`: bit `r` set when ray `r` of the packet meets
    /// box `lane` of `boxes` before `bound[r]`, with the single-ray slab
    /// test's operations.
    #[inline(always)]
    fn rays_in_box(packet: &Packet, boxes: &Boxes8, lane: usize, bound: &[f32; PACKET]) -> u32 {
        packet.rays_in_box(boxes, lane, bound)
    }

    /// `Packet::widest` (the same number, up to the sign of a zero).
    #[inline(always)]
    fn widest(packet: &Packet, bound: &[f32; PACKET]) -> f32 {
        packet.widest(bound)
    }

    /// `Packet::frustum_boxes` (the same operations).
    #[inline(always)]
    fn frustum_boxes(packet: &Packet, boxes: &Boxes8, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        packet.frustum_boxes(boxes, t_max, near)
    }

    /// Passes of `triangle_rays` a triangle takes for the rays set in
    /// `rays`: one per eight-ray half with a ray to test.
    #[inline(always)]
    fn ray_passes(rays: u32) -> u32 {
        (rays & 0xFF != 0) as u32 + (rays >> 8 != 0) as u32
    }

    /// `Packet::new` of the first `rays.len().min(PACKET)` rays (nonzero),
    /// the same packet.
    #[inline(always)]
    fn packet_of(rays: &[Ray]) -> Option<Packet> {
        let n = rays.len().min(PACKET);
        let all = if n == 0 { 0 } else { u32::MAX >> (32 - n) };
        Packet::new(all, |i| (rays[i].origin, rays[i].dir))
    }
}

impl PacketKernel for Portable {}

#[cfg(target_arch = "x86_64")]
impl PacketKernel for Avx2 {
    #[inline(always)]
    fn frustum_boxes(packet: &Packet, boxes: &Boxes8, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        // SAFETY: only reached from `avx2,fma` functions entered after
        // run-time detection.
        unsafe { frustum_avx::boxes(packet, boxes, t_max, near) }
    }
}

/// `Packet::frustum_boxes` in AVX registers, operation for operation (the
/// compiler's version of the portable code builds the bit mask lane by
/// lane).
#[cfg(target_arch = "x86_64")]
pub(super) mod frustum_avx {
    use super::{Boxes8, Packet, FAR_SCALE, LANES};
    use std::arch::x86_64::*;

    /// Callers must have AVX enabled.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX: call it only from functions compiled with
    /// `avx2,fma` or `avx512f,avx2,fma`, entered after `has_avx2` or
    /// `has_avx512` (`is_x86_feature_detected!`) returned `true`.
    #[inline(always)]
    pub(in crate::accel) unsafe fn boxes(
        packet: &Packet,
        boxes: &Boxes8,
        t_max: f32,
        near: &mut [f32; LANES],
    ) -> u32 {
        let shared = packet.shared;
        let mut lo = _mm256_setzero_ps();
        let mut hi = _mm256_set1_ps(t_max);
        for a in 0..3 {
            let (il, ih) = (
                _mm256_set1_ps(packet.inv_lo[a]),
                _mm256_set1_ps(packet.inv_hi[a]),
            );
            let (ol, oh) = (
                _mm256_set1_ps(packet.o_lo[a]),
                _mm256_set1_ps(packet.o_hi[a]),
            );
            let nb = _mm256_loadu_ps(boxes.b[packet.near[a]].as_ptr());
            let fb = _mm256_loadu_ps(boxes.b[packet.near[a] ^ 1].as_ptr());
            // `min_of(c, acc)` and `max_of(c, acc)` are `min_ps(c, acc)`
            // and `max_ps(c, acc)`: both keep `acc` on NaN or equality.
            let (n0, f0) = (_mm256_sub_ps(nb, oh), _mm256_sub_ps(fb, oh));
            let mut n = _mm256_min_ps(_mm256_mul_ps(n0, il), _mm256_mul_ps(n0, ih));
            let mut f = _mm256_max_ps(_mm256_mul_ps(f0, il), _mm256_mul_ps(f0, ih));
            if !shared {
                let (n1, f1) = (_mm256_sub_ps(nb, ol), _mm256_sub_ps(fb, ol));
                let n_ol = _mm256_min_ps(_mm256_mul_ps(n1, il), _mm256_mul_ps(n1, ih));
                let f_ol = _mm256_max_ps(_mm256_mul_ps(f1, il), _mm256_mul_ps(f1, ih));
                n = _mm256_min_ps(n, n_ol);
                f = _mm256_max_ps(f, f_ol);
            }
            lo = _mm256_max_ps(n, lo);
            hi = _mm256_min_ps(f, hi);
        }
        _mm256_storeu_ps(near.as_mut_ptr(), lo);
        let far = _mm256_mul_ps(hi, _mm256_set1_ps(FAR_SCALE));
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(lo, far)) as u32
    }
}

impl Bvh {
    /// Shows every ray of `packet` every leaf whose box it meets before its
    /// `bound` (initially each ray's `t_max`, then what the visitor leaves
    /// there), nearest first as the packet sees it, through the kernels `K`,
    /// inlined into the caller (which has enabled the CPU features `K`
    /// needs).
    #[inline(always)]
    pub(crate) fn closest_packet_with<K: PacketKernel>(
        &self,
        packet: &Packet,
        bound: &mut [f32; PACKET],
        visitor: &mut impl PacketVisitor,
    ) {
        let Some(mut at) = self.root_ref() else {
            return;
        };
        // Where the box of `at` is; `None` for a root leaf (no box to test).
        let mut at_box: Option<(u32, u32)> = None;
        let mut widest = K::widest(packet, bound);
        let mut slots = stack_slots();
        let mut stack = Stack::<Waiting>::new(&mut slots);
        loop {
            if let Some((start, count)) = leaf_of(at) {
                let rays = match at_box {
                    Some((node, lane)) => {
                        let (boxes, _, _) = self.node_parts(node);
                        K::rays_in_box(packet, boxes, lane as usize, bound)
                    }
                    None => packet.active,
                };
                if rays != 0 {
                    visitor.leaf::<K>(start, count, rays, bound);
                    widest = K::widest(packet, bound);
                }
            } else {
                let (boxes, child, valid) = self.node_parts(at);
                let mut near = [0.0; LANES];
                let mut mask = K::frustum_boxes(packet, boxes, widest, &mut near) & valid;
                if mask != 0 {
                    let node = at;
                    let first = mask.trailing_zeros();
                    mask &= mask - 1;
                    // Push the others farthest first, go to the nearest.
                    let mut nearest = first;
                    let mut waiting = [(0u32, 0.0f32); LANES];
                    let mut n = 0;
                    while mask != 0 {
                        let i = mask.trailing_zeros();
                        mask &= mask - 1;
                        let (keep, wait) = if near[i as usize] < near[nearest as usize] {
                            (i, nearest)
                        } else {
                            (nearest, i)
                        };
                        nearest = keep;
                        waiting[n] = (wait, near[wait as usize]);
                        n += 1;
                    }
                    sort_far_to_near(&mut waiting[..n]);
                    for &(lane, enter) in &waiting[..n] {
                        stack.push(Waiting {
                            child: child[lane as usize],
                            enter,
                            node,
                            lane,
                        });
                    }
                    at = child[nearest as usize];
                    at_box = Some((node, nearest));
                    continue;
                }
            }
            loop {
                let Some(w) = stack.pop() else {
                    return;
                };
                // The same slack as the box tests (see `Bvh::closest`).
                if w.enter <= widest * FAR_SCALE {
                    at = w.child;
                    at_box = Some((w.node, w.lane));
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(target_arch = "x86_64")]
    use crate::accel::ray_lanes512::Avx512;
    #[cfg(target_arch = "x86_64")]
    use crate::kernels::cpu::has_avx2;
    #[cfg(target_arch = "x86_64")]
    use crate::kernels::cpu::has_avx512;
    use crate::kernels::simd::{Kernel, RayBoxes};
    use crate::kernels::test_rng::Rng;

    #[test]
    fn packets_refuse_mixed_signs_zero_components_and_empty_masks() {
        let d = Vec3::new(0.3, -0.2, -1.0);
        assert!(Packet::new(0xFFFF, |_| (Vec3::ZERO, d)).is_some());
        assert!(Packet::new(0, |_| (Vec3::ZERO, d)).is_none());
        assert!(Packet::new(1 << PACKET, |_| (Vec3::ZERO, d)).is_none());
        let mixed = |i: usize| {
            (
                Vec3::ZERO,
                if i == 7 {
                    d * Vec3::new(-1.0, 1.0, 1.0)
                } else {
                    d
                },
            )
        };
        assert!(Packet::new(0xFFFF, mixed).is_none());
        // Lane 7 is not in the packet: its sign does not matter.
        assert!(Packet::new(0xFF7F, mixed).is_some());
        let zero = |i: usize| {
            (
                Vec3::ZERO,
                if i == 3 {
                    Vec3::new(0.0, -0.2, -1.0)
                } else {
                    d
                },
            )
        };
        assert!(Packet::new(0xFFFF, zero).is_none());
        let p = Packet::new(0b101, |_| (Vec3::ZERO, d)).unwrap();
        assert_eq!(p.active(), 0b101);
        assert_eq!(p.near, [0, 3, 5]);
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx2_frustum(p: &Packet, b: &Boxes8, t_max: f32, near: &mut [f32; LANES]) -> u32 {
        <Avx2 as PacketKernel>::frustum_boxes(p, b, t_max, near)
    }

    /// `Packet::new` refuses exactly the packets whose inverse directions
    /// (`1 / d`, lane by lane) mix signs on an axis or are not finite, and
    /// its inverse ranges are those of the lanes' inverses; over awkward
    /// components: zeros of both signs, infinities, NaN, numbers whose
    /// inverse overflows.
    #[test]
    fn packets_refuse_and_bound_inverse_directions_as_lane_by_lane() {
        let mut rng = Rng(0x94D049BB133111EB);
        let awkward = [
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            1e-39,
            -1e-39,
        ];
        let (mut kept, mut refused) = (0, 0);
        for round in 0..20000 {
            let base = rng.vec(-1.0, 1.0);
            let dirs: Vec<Vec3> = (0..PACKET)
                .map(|_| {
                    let mut d = base + rng.vec(-0.1, 0.1);
                    if rng.f(0.0, 1.0) < 0.02 {
                        d[(rng.f(0.0, 3.0) as usize).min(2)] =
                            awkward[(rng.f(0.0, 7.0) as usize).min(6)];
                    }
                    d
                })
                .collect();
            let active = if round % 2 == 0 { 0xFFFF } else { 0x0FF0 };
            let lanes: Vec<Vec3> = (0..PACKET)
                .map(|i| {
                    if active >> i & 1 == 1 {
                        dirs[i]
                    } else {
                        dirs[4]
                    }
                })
                .collect();
            let inv: Vec<Vec3> = lanes.iter().map(|d| d.recip()).collect();
            let usable = (0..3).all(|a| {
                let signs = inv.iter().fold(0, |m, v| m | 1 << (v[a].to_bits() >> 31));
                signs != 3 && inv.iter().all(|v| v[a].is_finite())
            });
            let got = Packet::new(active, |i| (Vec3::ZERO, dirs[i]));
            assert_eq!(got.is_some(), usable, "round {round}");
            let Some(p) = got else {
                refused += 1;
                continue;
            };
            kept += 1;
            for a in 0..3 {
                let lo = inv.iter().map(|v| v[a]).fold(f32::INFINITY, f32::min);
                let hi = inv.iter().map(|v| v[a]).fold(f32::NEG_INFINITY, f32::max);
                assert_eq!((p.inv_lo[a], p.inv_hi[a]), (lo, hi), "round {round}");
                let want: Vec<u32> = inv.iter().map(|v| v[a].to_bits()).collect();
                assert_eq!(p.inv_dir()[a].map(f32::to_bits).to_vec(), want);
            }
        }
        assert!(kept > 5000 && refused > 1000, "{kept} {refused}");
    }

    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn avx512_packet_of(rays: &[Ray]) -> Option<Packet> {
        <Avx512 as PacketKernel>::packet_of(rays)
    }

    /// Every field of two packets (lanes bit for bit, ranges as numbers:
    /// the reductions may differ in the sign of a zero).
    fn same_packets(a: &Packet, b: &Packet) -> bool {
        let bits = |r: &Rays16| [r.o, r.d].map(|v| v.map(|l| l.map(f32::to_bits)));
        a.active == b.active
            && bits(&a.rays) == bits(&b.rays)
            && a.near == b.near
            && a.shared == b.shared
            && [a.o_lo, a.o_hi, a.d_lo, a.d_hi, a.inv_lo, a.inv_hi]
                == [b.o_lo, b.o_hi, b.d_lo, b.d_hi, b.inv_lo, b.inv_hi]
    }

    /// Each kernel's `packet_of` is `Packet::new` of the same rays: whole
    /// and short slices, coherent and unrelated rays, awkward components.
    #[test]
    fn every_kernels_packet_setup_is_packet_new() {
        let mut rng = Rng(0x5851F42D4C957F2D);
        let (mut kept, mut refused) = (0, 0);
        for round in 0..20000 {
            let (o, d) = (rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0));
            let shared = round % 3 == 0;
            let rays: Vec<Ray> = (0..PACKET + 1)
                .map(|_| {
                    let jitter = Vec3::new(rng.f(-0.1, 0.1), rng.f(-0.1, 0.1), 0.0);
                    match round % 5 {
                        0 => Ray::new(rng.tricky_vec(-3.0, 3.0), rng.tricky_vec(-1.0, 1.0)),
                        _ if shared => Ray::new(o, d + jitter),
                        _ => Ray::new(o + jitter, d + jitter),
                    }
                })
                .collect();
            let n = if round % 7 == 0 {
                round % PACKET + 1
            } else {
                PACKET + round % 2
            };
            let slice = &rays[..n];
            let m = n.min(PACKET);
            let want = Packet::new(u32::MAX >> (32 - m), |i| (rays[i].origin, rays[i].dir));
            #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
            let mut got = vec![<Portable as PacketKernel>::packet_of(slice)];
            #[cfg(target_arch = "x86_64")]
            if has_avx2() {
                got.push(<Avx2 as PacketKernel>::packet_of(slice));
            }
            #[cfg(target_arch = "x86_64")]
            if has_avx512() {
                // SAFETY: the CPU has AVX-512F, AVX2 and FMA.
                got.push(unsafe { avx512_packet_of(slice) });
            }
            for g in &got {
                match (g, &want) {
                    (Some(g), Some(w)) => assert!(same_packets(g, w), "round {round}"),
                    (None, None) => {}
                    _ => panic!("round {round}: {} vs {}", g.is_some(), want.is_some()),
                }
            }
            match want {
                Some(_) => kept += 1,
                None => refused += 1,
            }
        }
        assert!(kept > 5000 && refused > 1000, "{kept} {refused}");
    }

    /// Every ray's own slab test (the single-ray kernel) passing a box
    /// implies the packet's frustum test passes it, entering no later
    /// (and the AVX version of the frustum test is the portable one, bit for
    /// bit); `rays_in_box` is exactly the single-ray test, ray by ray.
    #[test]
    fn the_frustum_test_bounds_every_rays_own_box_test() {
        let mut rng = Rng(0x2545F4914F6CDD1D);
        let (mut passed, mut culled) = (0, 0);
        for round in 0..3000 {
            let shared = round % 2 == 0;
            let o = rng.vec(-4.0, 4.0);
            let d = rng.vec(-1.0, 1.0);
            let spread = rng.f(0.0, 0.3);
            let rays: Vec<(Vec3, Vec3)> = (0..PACKET)
                .map(|_| {
                    let jo = if shared {
                        Vec3::ZERO
                    } else {
                        rng.vec(-spread, spread)
                    };
                    (o + jo, d + rng.vec(-spread, spread))
                })
                .collect();
            let Some(p) = Packet::new(0xFFFF, |i| rays[i]) else {
                continue;
            };
            let mut boxes = Boxes8 {
                b: [[0.0; LANES]; 6],
            };
            for lane in 0..LANES {
                let (a, b) = (rng.vec(-3.0, 3.0), rng.vec(-3.0, 3.0));
                for axis in 0..3 {
                    boxes.b[2 * axis][lane] = a[axis].min(b[axis]);
                    boxes.b[2 * axis + 1][lane] = a[axis].max(b[axis]);
                }
            }
            let bound: [f32; PACKET] = std::array::from_fn(|_| rng.f(0.5, 12.0));
            let widest = p.widest(&bound);
            let mut frustum_near = [0.0; LANES];
            let frustum = p.frustum_boxes(&boxes, widest, &mut frustum_near);
            #[cfg(target_arch = "x86_64")]
            if has_avx2() {
                let mut avx_near = [0.0; LANES];
                // SAFETY: the CPU has AVX2 and FMA.
                let avx = unsafe { avx2_frustum(&p, &boxes, widest, &mut avx_near) };
                assert_eq!(avx, frustum, "round {round}");
                assert_eq!(avx_near.map(f32::to_bits), frustum_near.map(f32::to_bits));
            }
            for (r, &(o, d)) in rays.iter().enumerate() {
                let mut near = [0.0; LANES];
                let own = Portable::boxes(&boxes, &RayBoxes::new(o, d), bound[r], &mut near);
                assert_eq!(own & !frustum, 0, "round {round} ray {r}");
                for lane in (0..LANES).filter(|l| own >> l & 1 == 1) {
                    assert!(frustum_near[lane] <= near[lane]);
                    assert_eq!(p.rays_in_box(&boxes, lane, &bound) >> r & 1, 1);
                }
                for lane in (0..LANES).filter(|l| own >> l & 1 == 0) {
                    assert_eq!(p.rays_in_box(&boxes, lane, &bound) >> r & 1, 0);
                }
                passed += own.count_ones();
                culled += (!own & 0xFF).count_ones();
            }
        }
        assert!(passed > 10_000 && culled > 10_000, "{passed} {culled}");
    }
}
