//! `World::intersect_packet`: closest hits of many rays, sixteen at a time
//! through the BVH's packet traversal (`crate::accel::Packet`), with answers
//! bit-identical to `World::intersect` ray by ray.
//!
//! A child module of `world`, so it shares the query machinery (`Query`,
//! `Closest`, `finish`) without widening its visibility.
//!
//! Why the answers are the single ray's: each ray is shown (at least) every
//! leaf the single-ray traversal shows it and tested with the same triangle
//! arithmetic and the same `Closest::limit`/`offer`, so it ends with the
//! closest (distance, object) hit. The one order-dependent case is an exact
//! distance tie (two triangles of one object sharing an edge the ray goes
//! through): the ray that meets one is traced again by `intersect`. Rays the
//! packet cannot take (moved to the world's bounds by `prepare`, mixed
//! direction signs, zero direction components) are traced one by one. The
//! analytic shapes are searched after the triangles by a second packet
//! traversal, of the shape BVH, in which each ray keeps its own single-ray
//! search (see `OnShapePacket`).

use super::{Closest, Found, Hit, OnShapes, Query, Search, World};
#[cfg(target_arch = "x86_64")]
use crate::accel::ray_lanes512::Avx512;
use crate::accel::{Packet, PacketKernel, PacketVisitor, Visitor, PACKET};
use crate::geometry::{Ray, SurfaceHit};
#[cfg(target_arch = "x86_64")]
use crate::kernels::cpu::{has_avx2, has_avx512};
#[cfg(target_arch = "x86_64")]
use crate::kernels::simd::Avx2;
use crate::kernels::simd::{
    BestHits16, Portable, RayHits16, RayLanesKernel, Rays16, TriLanes, LANES, RAYS,
};
use crate::kernels::TriHit;
use glam::Vec3;

/// What a packet query answers per ray: the renderer's hit record
/// (`World::intersect`'s) or the lean hit (`World::closest_hit`'s).
trait PacketAnswer: Sized {
    /// The single-ray query, for rays the packet hands back.
    fn single(world: &World, ray: &Ray, t_max: f32) -> Option<Self>;

    /// Whether the answer is the hit record (whose material and object ids
    /// the shape search prefetches, see `Search::record`).
    const RECORD: bool;

    /// The answer for unmoved query `q` whose closest hit, triangles and
    /// shapes searched, is `best`.
    fn from_closest(world: &World, q: &Query, best: &Closest) -> Option<Self>;

    /// `from_closest` of a world without shapes whose best is triangle `tri`'s
    /// `hit` (built straight from the lanes: going through a `Closest` made
    /// the compiler copy it on the stack in pieces, and reading it back
    /// stalled on store forwarding).
    fn of_triangle(world: &World, tri: u32, hit: TriHit) -> Self;
}

impl PacketAnswer for SurfaceHit {
    #[inline(always)]
    fn single(world: &World, ray: &Ray, t_max: f32) -> Option<Self> {
        world.intersect(ray, t_max)
    }

    const RECORD: bool = true;

    #[inline(always)]
    fn from_closest(world: &World, q: &Query, best: &Closest) -> Option<Self> {
        world.finish(q, best)
    }

    #[inline(always)]
    fn of_triangle(world: &World, tri: u32, hit: TriHit) -> Self {
        world.tris.surface(tri as usize, hit)
    }
}

impl PacketAnswer for Hit {
    #[inline(always)]
    fn single(world: &World, ray: &Ray, t_max: f32) -> Option<Self> {
        world.closest_hit(ray, t_max)
    }

    const RECORD: bool = false;

    #[inline(always)]
    fn from_closest(_: &World, _: &Query, best: &Closest) -> Option<Self> {
        Hit::of(best, 0.0)
    }

    /// `Hit::of` the triangle's best with no shift (`t + 0.0` is `t` for
    /// the positive distances of hits).
    #[inline(always)]
    fn of_triangle(_: &World, tri: u32, hit: TriHit) -> Self {
        Hit {
            t: hit.t,
            found: Found::Triangle(tri, hit),
            shifted: false,
        }
    }
}

/// The widest SIMD a packet query may use when the CPU has a choice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PacketSimd {
    /// AVX-512 where the CPU has it: the fastest for packets traced on
    /// their own (`prism-raycast`'s packet rows: 1.06-1.4× the AVX2 kernels
    /// on the peer meshes).
    #[default]
    Widest,
    /// AVX2 at most. In whole renders, where camera packets are a small
    /// part of the work between single rays and shading, the AVX-512
    /// kernels measured slower: the SPD scenes' wall at 512² 0.94-0.96× with
    /// these (median of pairs), the meshes unchanged within the noise
    /// (BENCHMARKS.md, "AVX-512 and the renderer's camera packets"). On that machine, an Intel Xeon (model
    /// 167), 512-bit instructions slow the scalar code between them by
    /// about 4-7 % (`bench/avx512_clock.c`); a CPU where they do not may
    /// render faster with `Widest`.
    Avx2,
}

impl World {
    /// `out[i] = self.intersect(&rays[i], t_max)` for every `i` below both
    /// lengths. Fastest when consecutive groups of sixteen rays are
    /// coherent (a 4×4 pixel tile of a pinhole camera).
    pub fn intersect_packet(&self, rays: &[Ray], t_max: f32, out: &mut [Option<SurfaceHit>]) {
        self.packet_query(PacketSimd::Widest, rays, t_max, out)
    }

    /// `intersect_packet` with the kernels `simd` allows (the answers are
    /// the same bit for bit; only the speed differs).
    pub(crate) fn intersect_packet_with(
        &self,
        simd: PacketSimd,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<SurfaceHit>],
    ) {
        self.packet_query(simd, rays, t_max, out)
    }

    /// `out[i] = self.closest_hit(&rays[i], t_max)`, as `intersect_packet`
    /// casts them: the like-for-like query of Embree's `rtcIntersect16`.
    pub fn closest_hit_packet(&self, rays: &[Ray], t_max: f32, out: &mut [Option<Hit>]) {
        self.packet_query(PacketSimd::Widest, rays, t_max, out)
    }

    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
    fn packet_query<A: PacketAnswer>(
        &self,
        simd: PacketSimd,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<A>],
    ) {
        #[cfg(target_arch = "x86_64")]
        if simd == PacketSimd::Widest && has_avx512() {
            // SAFETY: the CPU has AVX-512F, AVX2 and FMA.
            return unsafe { self.packet_query_avx512(rays, t_max, out) };
        }
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.packet_query_avx2(rays, t_max, out) };
        }
        self.packet_query_with::<Portable, A>(rays, t_max, out)
    }

    /// The packet query compiled for AVX2: the packet's setup and hit
    /// records as well as the traversal.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn packet_query_avx2<A: PacketAnswer>(
        &self,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<A>],
    ) {
        self.packet_query_with::<Avx2, A>(rays, t_max, out)
    }

    /// The packet query with the AVX-512 packet kernels.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
    /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn packet_query_avx512<A: PacketAnswer>(
        &self,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<A>],
    ) {
        self.packet_query_with::<Avx512, A>(rays, t_max, out)
    }

    #[inline(always)]
    fn packet_query_with<K: PacketKernel, A: PacketAnswer>(
        &self,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<A>],
    ) {
        for (k, (packet, out)) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)).enumerate() {
            prefetch_rays(rays, (k + PREFETCH_AHEAD) * PACKET);
            self.intersect_sixteen::<K, A>(packet, t_max, out);
        }
    }

    /// At most sixteen rays (and as many answers); returns the rays handed
    /// back to `intersect` for an exact tie.
    #[inline(always)]
    fn intersect_sixteen<K: PacketKernel, A: PacketAnswer>(
        &self,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<A>],
    ) -> u32 {
        let n = rays.len().min(out.len()).min(PACKET);
        if n == 0 {
            return 0;
        }
        let all = (1 << n) - 1;
        let Some(mut packet) = K::packet_of(&rays[..n]) else {
            self.intersect_each(&rays[..n], t_max, out);
            return 0;
        };
        let mut single = 0u32;
        if !self.none_moved(&packet) {
            // Moved rays keep the single-ray path (their origins are far
            // apart); the packet goes on without them. The others' queries
            // are their rays, unshifted.
            single = self.moved_rays(&rays[..n], t_max);
            if single != 0 {
                match Packet::new(all & !single, |i| (rays[i].origin, rays[i].dir)) {
                    Some(p) => packet = p,
                    None => {
                        self.intersect_each(&rays[..n], t_max, out);
                        return 0;
                    }
                }
            }
        }
        let mut leaves = OnTrianglePacket::new(self, t_max, packet.rays());
        let mut bound = [t_max; PACKET];
        self.tri_bvh
            .closest_packet_with::<K>(&packet, &mut bound, &mut leaves);
        single |= leaves.ties;
        // Three loops, so that no answer is built in a temporary that
        // another branch shares (copying it out in pieces stalled on store
        // forwarding): the triangles' answers, or the shapes searched from
        // them, then the rays handed back, over those answers.
        if self.shapes.is_empty() {
            // Rays handed back get their answer below, not twice.
            let answered = leaves.found & !single;
            for (i, out) in out.iter_mut().enumerate().take(n) {
                *out = (answered >> i & 1 == 1).then(|| {
                    let hit = TriHit {
                        t: bound[i],
                        alpha: leaves.best.alpha[i],
                        beta: leaves.best.beta[i],
                    };
                    A::of_triangle(self, leaves.best.tri[i], hit)
                });
            }
        } else {
            let queries: [Query; PACKET] =
                std::array::from_fn(|i| Query::unshifted(&rays[i.min(n - 1)], t_max));
            let mut shapes = OnShapePacket {
                searches: std::array::from_fn(|i| Search {
                    best: leaves.best(i, &bound),
                    record: A::RECORD,
                    ..Search::new(self, &queries[i], 0.0)
                }),
            };
            self.shape_bvh
                .closest_packet_with::<K>(&packet, &mut bound, &mut shapes);
            for (i, out) in out.iter_mut().enumerate().take(n) {
                *out = A::from_closest(self, &queries[i], &shapes.searches[i].best);
            }
        }
        let mut handed_back = single;
        while handed_back != 0 {
            let i = handed_back.trailing_zeros() as usize;
            handed_back &= handed_back - 1;
            out[i] = A::single(self, &rays[i], t_max);
        }
        leaves.ties
    }

    /// Bit `i` set when `prepare` moves `rays[i]`. Cold and out of line:
    /// rarely needed, and inlined, `prepare`'s square root was hoisted to
    /// the start of every packet query.
    #[cold]
    #[inline(never)]
    fn moved_rays(&self, rays: &[Ray], t_max: f32) -> u32 {
        let mut moved = 0;
        for (i, ray) in rays.iter().enumerate().take(PACKET) {
            moved |= ((self.prepare(ray, t_max).t_shift != 0.0) as u32) << i;
        }
        moved
    }

    /// The single-ray query of every ray, one at a time.
    fn intersect_each<A: PacketAnswer>(&self, rays: &[Ray], t_max: f32, out: &mut [Option<A>]) {
        for (ray, out) in rays.iter().zip(out) {
            *out = A::single(self, ray, t_max);
        }
    }

    /// Whether `prepare` leaves every ray of `packet` where it is (no ray
    /// starts far outside the world), decided once for the packet: by the
    /// f32 test `starts_near` over the packet's ranges, else by the f64
    /// bound `none_moved_exactly`.
    #[inline(always)]
    fn none_moved(&self, packet: &Packet) -> bool {
        self.all_start_near(packet) || self.none_moved_exactly(packet)
    }

    /// `starts_near` holds for every ray of `packet`: per axis, the origin
    /// farthest outside the bounds' slab against the smallest direction
    /// component (the signs agree, `Packet::new` checked; the origins are
    /// finite). Each ray's own test computes the same expressions from a
    /// nearer origin and a larger component, and rounding is monotone.
    #[inline(always)]
    fn all_start_near(&self, packet: &Packet) -> bool {
        let (lo, hi, diag) = (self.bounds.min, self.bounds.max, self.near_diag);
        let near = |a: usize| {
            let (o_lo, o_hi) = packet.origin_range(a);
            let (d_lo, d_hi) = packet.dir_range(a);
            let dist = (lo[a] - o_lo).max(o_hi - hi[a]).max(0.0);
            dist <= diag * d_lo.abs().min(d_hi.abs())
        };
        diag < f32::INFINITY && near(0) && near(1) && near(2)
    }

    /// `none_moved` by f64 arithmetic: the rays' direction signs agree
    /// (`Packet::new` checked), so each ray's entry distance
    /// `(plane - o) · (1 / d)` into the bounds is, with `prepare`'s own
    /// operations (rounding is monotone), at most the
    /// largest over the corners of the packet's origin and direction ranges.
    /// Cold and out of line: rarely needed, and inlined, its square root
    /// was hoisted to the start of every packet query.
    #[cold]
    #[inline(never)]
    fn none_moved_exactly(&self, packet: &Packet) -> bool {
        if self.bounds.is_empty() {
            return true;
        }
        let lo = self.bounds.min.as_dvec3();
        let hi = self.bounds.max.as_dvec3();
        let diag = (hi - lo).length();
        let mut enter = f64::NEG_INFINITY;
        for a in 0..3 {
            let (o_lo, o_hi) = packet.origin_range(a);
            let (d_lo, d_hi) = packet.dir_range(a);
            let (o_lo, o_hi, d_lo, d_hi) = (o_lo as f64, o_hi as f64, d_lo as f64, d_hi as f64);
            let plane = if d_lo > 0.0 { lo[a] } else { hi[a] };
            for x in [plane - o_lo, plane - o_hi] {
                for inv in [1.0 / d_lo, 1.0 / d_hi] {
                    enter = enter.max(x * inv);
                }
            }
        }
        let start = enter - 0.01 * diag;
        // `prepare` moves a ray only when its start exceeds `diag` (a NaN
        // here answers "maybe": the rays then go through `prepare`).
        start <= diag
    }
}

/// Packets ahead of the one traced whose rays are fetched into the cache
/// (a frame's rays are read once, from memory).
const PREFETCH_AHEAD: usize = 4;

/// Starts loading the sixteen rays from `rays[first]` into the cache.
#[inline(always)]
fn prefetch_rays(rays: &[Ray], first: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let start = rays.as_ptr().wrapping_add(first).cast::<i8>();
        for line in (0..PACKET * std::mem::size_of::<Ray>()).step_by(64) {
            // SAFETY: prefetching reads nothing and never faults, even for
            // an address outside the slice.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(line)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (rays, first);
}

/// Leaves of the triangle BVH shown to a packet: the rays passed in test
/// the block ray by ray with the single-ray kernel call, or triangle by
/// triangle with all rays in the lanes (`RayLanesKernel::triangle_rays`,
/// the same arithmetic); either way each ray is offered its hits in the
/// block's order with the limit it had on entering the leaf, exactly as
/// `World::test_triangles` does (`Closest::limit` and `Closest::offer`,
/// spelled out over the packet's lanes).
///
/// Ray `r`'s best so far is `Closest { t: bound[r], found }` with `found`
/// `Found::Triangle(best.tri[r], hit)` when bit `r` of `found` is set, else
/// `Found::Nothing` (and `bound[r]` is still `t_max`): the traversal's
/// bounds are the best distances, and the hits stay in lanes rather than in
/// sixteen `Closest` records, which every packet would have to set up and
/// read back.
struct OnTrianglePacket<'a> {
    world: &'a World,
    /// The rays' common `t_max`.
    t_max: f32,
    /// The packet's origins and directions in lanes: those of the queries
    /// of its rays (`prepare` moved none of them).
    rays: &'a Rays16,
    /// Bit `r` set when ray `r` has hit a triangle.
    found: u32,
    /// Ray `r`'s best triangle and weights (meaningful where `found` says).
    best: BestHits16,
    /// Rays that met a hit at exactly their best distance so far.
    ties: u32,
}

/// The shape BVH's leaves shown to a packet: each of its rays keeps its
/// own single-ray search, started from its triangles' best, and meets a
/// leaf's shapes as `OnShapes` shows them to that ray alone. Its answer is
/// the single ray's: it is shown every leaf whose box it meets before its
/// best, and the order does not matter, since every shape is an object of
/// its own (ties go to the lower object, whichever comes first).
struct OnShapePacket<'a> {
    searches: [Search<'a>; PACKET],
}

impl PacketVisitor for OnShapePacket<'_> {
    #[inline(always)]
    fn leaf<K: PacketKernel>(
        &mut self,
        start: u32,
        count: u32,
        mut rays: u32,
        bound: &mut [f32; PACKET],
    ) {
        while rays != 0 {
            let r = rays.trailing_zeros() as usize;
            rays &= rays - 1;
            // The shape tests are scalar f64: no kernel of the packet's.
            bound[r] = OnShapes(&mut self.searches[r])
                .closest::<crate::kernels::simd::Portable>(start, count);
        }
    }
}

// The packet's rays are the kernel's lanes.
const _: () = assert!(PACKET == RAYS);

impl<'a> OnTrianglePacket<'a> {
    fn new(world: &'a World, t_max: f32, rays: &'a Rays16) -> Self {
        OnTrianglePacket {
            world,
            t_max,
            rays,
            found: 0,
            best: BestHits16::default(),
            ties: 0,
        }
    }

    /// Ray `r`'s best so far (see the type's comment).
    #[inline(always)]
    fn best(&self, r: usize, bound: &[f32; PACKET]) -> Closest {
        Closest {
            t: bound[r],
            found: if self.found >> r & 1 == 1 {
                let hit = TriHit {
                    t: bound[r],
                    alpha: self.best.alpha[r],
                    beta: self.best.beta[r],
                };
                Found::Triangle(self.best.tri[r], hit)
            } else {
                Found::Nothing
            },
        }
    }

    /// `Closest::limit` of every ray's best: `next_up` of its distance once
    /// it has a hit (a positive finite distance, so the next float up is
    /// the next bit pattern, as `f32::next_up` makes it), else `t_max`.
    #[inline(always)]
    fn limits(&self, bound: &[f32; PACKET]) -> [f32; PACKET] {
        std::array::from_fn(|r| {
            if self.found >> r & 1 == 1 {
                f32::from_bits(bound[r].to_bits() + 1)
            } else {
                self.t_max
            }
        })
    }

    /// Ray `r` is offered its hit of triangle `tri` (`Closest::offer`, as
    /// `World::test_triangles` does); an exact tie with its best so far is
    /// remembered.
    #[inline(always)]
    fn offer(&mut self, r: usize, tri: usize, hit: TriHit, bound: &mut [f32; PACKET]) {
        let tri = tri as u32;
        let better = if self.found >> r & 1 == 0 {
            true
        } else if hit.t == bound[r] {
            self.ties |= 1 << r;
            let objects = &self.world.tris.objects;
            objects[tri as usize] < objects[self.best.tri[r] as usize]
        } else {
            hit.t < bound[r]
        };
        if better {
            self.found |= 1 << r;
            bound[r] = hit.t;
            self.best.tri[r] = tri;
            self.best.alpha[r] = hit.alpha;
            self.best.beta[r] = hit.beta;
        }
    }

    /// The leaf one ray at a time, all its triangles in one kernel call.
    #[inline(always)]
    fn leaf_per_ray<K: RayLanesKernel>(
        &mut self,
        block: u32,
        count: u32,
        rays: u32,
        bound: &mut [f32; PACKET],
    ) {
        let tris = self.world.tris.block(block as usize);
        let first = block as usize * LANES;
        let in_leaf = (1u32 << count) - 1;
        let limit = self.limits(bound);
        let mut rays = rays;
        while rays != 0 {
            let r = rays.trailing_zeros() as usize;
            rays &= rays - 1;
            let lane = |v: &[[f32; PACKET]; 3]| Vec3::new(v[0][r], v[1][r], v[2][r]);
            let (o, d) = (lane(&self.rays.o), lane(&self.rays.d));
            let mut lanes = TriLanes::default();
            let mut mask = K::triangles(tris, o, d, limit[r], &mut lanes) & in_leaf;
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let hit = TriHit::from_lanes(&lanes.t, &lanes.alpha, &lanes.beta, i);
                self.offer(r, first + i, hit, bound);
            }
        }
    }

    /// The leaf one triangle at a time, all the rays in one kernel call;
    /// each ray keeps the limit it had on entering the leaf, so it is
    /// offered the same hits in the same order as by `leaf_per_ray`.
    #[inline(always)]
    fn leaf_lanes<K: RayLanesKernel>(
        &mut self,
        block: u32,
        count: u32,
        rays: u32,
        bound: &mut [f32; PACKET],
    ) {
        let tris = self.world.tris.block(block as usize);
        let first = block as usize * LANES;
        let limit = self.limits(bound);
        let mut hits = RayHits16::default();
        for i in 0..(count as usize).min(LANES) {
            let hit = K::triangle_rays(self.rays, rays, tris.lane(i), &limit, &mut hits);
            if hit == 0 {
                continue;
            }
            // The rays' offers, all at once but for exact ties.
            let slot = (first + i) as u32;
            let mut ties = K::take_nearer(&hits, hit, self.found, slot, bound, &mut self.best);
            self.found |= hit;
            while ties != 0 {
                let r = ties.trailing_zeros() as usize;
                ties &= ties - 1;
                let hit = TriHit::from_lanes(&hits.t, &hits.alpha, &hits.beta, r);
                self.offer(r, first + i, hit, bound);
            }
        }
    }
}

impl PacketVisitor for OnTrianglePacket<'_> {
    #[inline(always)]
    fn leaf<K: PacketKernel>(
        &mut self,
        block: u32,
        count: u32,
        rays: u32,
        bound: &mut [f32; PACKET],
    ) {
        // A ray per pass (eight triangles a pass) or a triangle per pass
        // (`K::ray_passes` passes of the rays): whichever makes fewer.
        if count * K::ray_passes(rays) > rays.count_ones() {
            self.leaf_per_ray::<K>(block, count, rays, bound)
        } else {
            self.leaf_lanes::<K>(block, count, rays, bound)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::world_tests::{
        icosphere, random_scene, scene_with, sphere, triangles, Rng,
    };
    use glam::{DVec3, Vec3};

    /// Which kernels `sixteen` runs the packet through.
    #[derive(Clone, Copy)]
    enum Kernels {
        Portable,
        Avx2,
        Avx512,
        /// The run-time choice of `intersect_packet`.
        Best,
    }

    /// `World::intersect_sixteen` through `kernels`; its ties, `None` when
    /// the CPU lacks the kernels' features.
    fn sixteen(
        w: &World,
        rays: &[Ray],
        t_max: f32,
        out: &mut [Option<SurfaceHit>],
        kernels: Kernels,
    ) -> Option<u32> {
        /// # Safety
        ///
        /// The CPU must support AVX2 and FMA, the features this function is
        /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
        /// returned `true`.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn avx2(w: &World, rays: &[Ray], t: f32, out: &mut [Option<SurfaceHit>]) -> u32 {
            w.intersect_sixteen::<Avx2, _>(rays, t, out)
        }
        /// # Safety
        ///
        /// The CPU must support AVX-512F, AVX2 and FMA, the features this function
        /// is compiled with: `has_avx512` (`is_x86_feature_detected!`) must have
        /// returned `true`.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx2,fma")]
        unsafe fn avx512(w: &World, rays: &[Ray], t: f32, out: &mut [Option<SurfaceHit>]) -> u32 {
            w.intersect_sixteen::<Avx512, _>(rays, t, out)
        }
        match kernels {
            Kernels::Portable => Some(w.intersect_sixteen::<Portable, _>(rays, t_max, out)),
            #[cfg(target_arch = "x86_64")]
            Kernels::Avx512 | Kernels::Best if has_avx512() => {
                // SAFETY: the CPU has AVX-512F, AVX2 and FMA.
                Some(unsafe { avx512(w, rays, t_max, out) })
            }
            #[cfg(target_arch = "x86_64")]
            Kernels::Avx2 | Kernels::Best if has_avx2() => {
                // SAFETY: the CPU has AVX2 and FMA.
                Some(unsafe { avx2(w, rays, t_max, out) })
            }
            Kernels::Avx2 | Kernels::Avx512 => None,
            Kernels::Best => Some(w.intersect_sixteen::<Portable, _>(rays, t_max, out)),
        }
    }

    /// Both packet queries (and the AVX2-capped one) against their
    /// single-ray twins, bit for bit: the lean hits must also make the same
    /// records. Returns the number of hits.
    fn agree(w: &World, rays: &[Ray], t_max: f32) -> usize {
        let mut out = vec![None; rays.len()];
        w.intersect_packet(rays, t_max, &mut out);
        let mut lean = vec![None; rays.len()];
        w.closest_hit_packet(rays, t_max, &mut lean);
        // The renderer's query, held to AVX2 where the CPU has AVX-512.
        let mut capped = vec![None; rays.len()];
        w.intersect_packet_with(PacketSimd::Avx2, rays, t_max, &mut capped);
        let mut hits = 0;
        for (((r, got), lean), capped) in rays.iter().zip(&out).zip(&lean).zip(&capped) {
            let want = w.intersect(r, t_max);
            assert_eq!(*got, want, "{r:?}");
            assert_eq!(*capped, want, "AVX2 at most: {r:?}");
            assert_eq!(got.map(|h| h.t.to_bits()), want.map(|h| h.t.to_bits()));
            let single = w.closest_hit(r, t_max);
            assert_eq!(
                lean.map(|h| h.t.to_bits()),
                single.map(|h| h.t.to_bits()),
                "{r:?}"
            );
            assert_eq!(lean.map(|h| h.triangle()), single.map(|h| h.triangle()));
            assert_eq!(
                lean.and_then(|h| w.surface(r, h)),
                want,
                "lean record {r:?}"
            );
            hits += got.is_some() as usize;
        }
        hits
    }

    /// Pinhole rays from `eye` toward `look`, in 4×4 pixel tiles (tile by
    /// tile, row-major inside a tile), `half` the tangent of half the view.
    fn camera_tiles(eye: Vec3, look: Vec3, size: usize, half: f32) -> Vec<Ray> {
        let fwd = (look - eye).normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        let up = right.cross(fwd);
        let mut rays = Vec::new();
        for ty in (0..size).step_by(4) {
            for tx in (0..size).step_by(4) {
                for y in ty..(ty + 4).min(size) {
                    for x in tx..(tx + 4).min(size) {
                        let px = (2.0 * (x as f32 + 0.5) / size as f32 - 1.0) * half;
                        let py = (1.0 - 2.0 * (y as f32 + 0.5) / size as f32) * half;
                        rays.push(Ray::new(eye, (fwd + px * right + py * up).normalize()));
                    }
                }
            }
        }
        rays
    }

    /// A sphere mesh, a cloud of random triangles around it and two
    /// analytic spheres.
    fn mesh_world(seed: u64) -> World {
        let mut rng = Rng::new(seed);
        let mut s = scene_with(vec![]);
        let mut verts = icosphere(DVec3::ZERO, 1.0, 3);
        for _ in 0..300 {
            let c = rng.vec(-3.0, 3.0);
            for _ in 0..3 {
                verts.push((c + rng.vec(-0.3, 0.3)).as_vec3().to_array());
            }
        }
        let mesh = triangles(&mut s, &verts, 0);
        s.root = crate::scene::Node::group(vec![
            sphere(DVec3::new(1.5, 0.5, 0.0), 0.4, 1),
            mesh,
            sphere(DVec3::new(-1.0, -1.0, 1.0), 0.3, 0),
        ]);
        World::build(&s, 0.0).unwrap()
    }

    /// Triangles only: the packet answers skip the shape search.
    #[test]
    fn packets_of_a_mesh_without_shapes_match() {
        let mut s = scene_with(vec![]);
        let mesh = triangles(&mut s, &icosphere(DVec3::ZERO, 1.0, 3), 0);
        s.root = mesh;
        let w = World::build(&s, 0.0).unwrap();
        assert!(w.shapes.is_empty());
        let rays = camera_tiles(Vec3::new(0.3, 0.2, 3.0), Vec3::ZERO, 24, 0.5);
        let hits = agree(&w, &rays, f32::INFINITY);
        assert!(
            hits > rays.len() / 4 && hits < rays.len(),
            "{hits} of {}",
            rays.len()
        );
    }

    #[test]
    fn camera_packets_match_single_rays_bit_for_bit() {
        for seed in 1..=3 {
            let w = mesh_world(seed);
            let mut rng = Rng::new(seed * 13);
            for _ in 0..4 {
                let eye = (rng.unit() * rng.range(2.5, 6.0)).as_vec3();
                let look = rng.vec(-0.5, 0.5).as_vec3();
                // 30×30: partial tiles at the right and bottom edges.
                let rays = camera_tiles(eye, look, 30, 0.6);
                let hits = agree(&w, &rays, f32::INFINITY);
                assert!(hits > rays.len() / 4, "{hits} of {}", rays.len());
                agree(&w, &rays, 3.0);
            }
        }
    }

    /// One packet of `chunk` through every kernel the CPU has: the same
    /// answers and ties from each, and each answer the single ray's
    /// (portable kernels); returns the answers.
    fn kernels_agree(w: &World, chunk: &[Ray]) -> [Option<SurfaceHit>; PACKET] {
        let run = |kernels: Kernels| {
            let mut out = [None; PACKET];
            let ties = sixteen(w, chunk, f32::INFINITY, &mut out, kernels)?;
            Some((out, ties))
        };
        let (got, ties) = run(Kernels::Portable).unwrap();
        for kernels in [Kernels::Avx2, Kernels::Avx512, Kernels::Best] {
            if let Some(other) = run(kernels) {
                assert_eq!((got, ties), other);
            }
        }
        for (r, h) in chunk.iter().zip(&got) {
            assert_eq!(*h, w.intersect_portable(r, f32::INFINITY), "{r:?}");
        }
        got
    }

    /// Every analytic shape kind (spheres, boxes, cones and sliced rods,
    /// tori, polygons, CSG) among random triangles, seen by camera packets
    /// through every kernel: the shape BVH's packet traversal gives each
    /// ray the single ray's answer.
    #[test]
    fn camera_packets_through_every_shape_kind_match_single_rays() {
        for seed in 1..=3 {
            let w = World::build(&random_scene(seed, 12), 0.0).unwrap();
            let mut rng = Rng::new(seed * 29);
            let mut shape_hits = 0;
            for _ in 0..3 {
                let eye = (rng.unit() * rng.range(14.0, 20.0)).as_vec3();
                let look = rng.vec(-2.0, 2.0).as_vec3();
                let rays = camera_tiles(eye, look, 32, 0.5);
                let hits = agree(&w, &rays, f32::INFINITY);
                assert!(hits > rays.len() / 4, "{hits} of {}", rays.len());
                agree(&w, &rays, 12.0);
                for chunk in rays.chunks(PACKET) {
                    let got = kernels_agree(&w, chunk);
                    shape_hits += got.iter().filter(|h| h.is_some_and(|h| h.closed)).count();
                }
            }
            assert!(shape_hits > 300, "only {shape_hits} closed-shape hits");
        }
    }

    #[test]
    fn packets_with_scattered_origins_and_mixed_signs_match() {
        let w = mesh_world(7);
        let mut rng = Rng::new(99);
        for _ in 0..200 {
            // Nearby origins, nearby directions: one packet, interval bounds.
            let o = (rng.unit() * 4.0).as_vec3();
            let d = (-o + rng.vec(-1.0, 1.0).as_vec3()).normalize();
            let near: Vec<Ray> = (0..16)
                .map(|_| {
                    let jitter = rng.vec(-0.05, 0.05).as_vec3();
                    Ray::new(o + jitter, (d + 0.5 * jitter).normalize())
                })
                .collect();
            agree(&w, &near, f32::INFINITY);
            // Directions all over the sphere: signs differ, rays go alone.
            let wild: Vec<Ray> = (0..16).map(|_| Ray::new(o, rng.unit().as_vec3())).collect();
            agree(&w, &wild, f32::INFINITY);
        }
    }

    #[test]
    fn partial_packets_misses_and_axis_rays_match() {
        let w = mesh_world(3);
        let mut rays = camera_tiles(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 12, 1.2);
        // Rays away from everything, and along the axes (zero components
        // make the packet refuse them).
        rays.extend((0..7).map(|i| Ray::new(Vec3::new(0.0, 0.0, 5.0 + i as f32), Vec3::Z)));
        rays.extend([Vec3::NEG_X, Vec3::NEG_Y, Vec3::NEG_Z].map(|d| Ray::new(-4.0 * d, d)));
        for len in [1, 5, 16, 17, rays.len()] {
            agree(&w, &rays[..len], f32::INFINITY);
        }
        // Fewer answers than rays: only the answers are written.
        let mut out = vec![None; 3];
        w.intersect_packet(&rays, f32::INFINITY, &mut out);
        assert_eq!(out[2], w.intersect(&rays[2], f32::INFINITY));
    }

    /// Rays from one eye through the vertices, edges and diagonals of a grid
    /// of squares split into triangle pairs, all in dyadic numbers: exact
    /// distance ties between triangles of one object, which the packet
    /// hands back to `intersect`; plus an icosphere shot through its vertices.
    #[test]
    fn rays_through_vertices_and_edges_match() {
        let mut s = scene_with(vec![]);
        let mut verts = Vec::new();
        for x in -4..4 {
            for y in -4..4 {
                let (x, y) = (x as f32, y as f32);
                let [a, b, c, d] = [[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]];
                for t in [[a, b, c], [a, c, d]] {
                    verts.extend(t.map(|[x, y]| [x, y, 0.0]));
                }
            }
        }
        verts.extend(icosphere(DVec3::new(0.0, 0.0, -3.0), 1.0, 2));
        s.root = triangles(&mut s, &verts, 0);
        let w = World::build(&s, 0.0).unwrap();
        // Directions are not normalised: they stay exact.
        let eye = Vec3::new(-5.5, -5.25, 8.0);
        let mut rays = Vec::new();
        for x in -16..16 {
            for y in -16..16 {
                let target = Vec3::new(x as f32 * 0.25, y as f32 * 0.25, 0.0);
                rays.push(Ray::new(eye, target - eye));
            }
        }
        for v in verts.iter().skip(8 * 8 * 6) {
            rays.push(Ray::new(eye, Vec3::from(*v) - eye));
        }
        let hits = agree(&w, &rays, f32::INFINITY);
        assert!(hits > rays.len() * 9 / 10, "{hits} of {}", rays.len());
        let ties: u32 = rays
            .chunks(PACKET)
            .map(|c| {
                let mut out = [None; PACKET];
                sixteen(&w, c, f32::INFINITY, &mut out, Kernels::Best)
                    .unwrap()
                    .count_ones()
            })
            .sum();
        assert!(ties > 10, "only {ties} exact ties: the test lost its point");
    }

    /// Far-away cameras have their rays moved to the world's bounds by
    /// `prepare`: they take the single-ray path and still agree.
    #[test]
    fn rays_from_far_outside_the_world_match() {
        let w = mesh_world(5);
        let rays = camera_tiles(Vec3::new(3.0e5, 1.0, 2.0), Vec3::ZERO, 8, 1e-5);
        let hits = agree(&w, &rays, f32::INFINITY);
        assert!(hits > 0);
    }

    /// The packet-wide shortcut never says "nobody moves" when `prepare`
    /// would move a ray, over eyes from inside the world to far out.
    #[test]
    fn the_packet_shortcut_is_never_wrong_about_moved_rays() {
        let w = mesh_world(4);
        let mut rng = Rng::new(5);
        let (mut kept, mut moved, mut near) = (0, 0, 0);
        for _ in 0..300 {
            let eye = (rng.unit() * rng.range(0.0, 30.0)).as_vec3();
            let rays = camera_tiles(
                eye,
                rng.vec(-3.0, 3.0).as_vec3(),
                4,
                rng.range(0.001, 0.2) as f32,
            );
            let Some(packet) = Packet::new(0xFFFF, |i| (rays[i].origin, rays[i].dir)) else {
                continue;
            };
            let any_moved = rays
                .iter()
                .any(|r| w.prepare(r, f32::INFINITY).t_shift != 0.0);
            if w.none_moved(&packet) {
                assert!(!any_moved, "{eye:?}");
                kept += 1;
            }
            if w.all_start_near(&packet) {
                assert!(rays.iter().all(|r| w.starts_near(r)), "{eye:?}");
                near += 1;
            }
            moved += any_moved as usize;
        }
        assert!(
            kept > 20 && moved > 20 && near > 20,
            "{kept} {moved} {near}"
        );
    }

    #[test]
    fn portable_avx2_and_avx512_packet_traversals_agree() {
        let w = mesh_world(2);
        let rays = camera_tiles(Vec3::new(2.0, 3.0, 4.0), Vec3::ZERO, 32, 0.5);
        let mut hits = 0;
        for chunk in rays.chunks(PACKET) {
            hits += kernels_agree(&w, chunk).iter().flatten().count();
        }
        assert!(hits > 200, "{hits}");
    }

    /// The two leaf tests (a ray per pass, a triangle per pass) leave the
    /// same best hit, bit for bit, and the same ties, on every block of the
    /// world for whole, half and scattered packets.
    #[test]
    fn per_ray_and_per_triangle_leaf_tests_agree() {
        use crate::kernels::simd::Portable;
        let w = mesh_world(6);
        let rays = camera_tiles(Vec3::new(2.0, 3.0, 4.0), Vec3::ZERO, 32, 0.5);
        let (mut hits, mut ties, mut packets) = (0, 0, 0);
        for (k, chunk) in rays.chunks(PACKET).enumerate() {
            let Some(packet) = Packet::new(0xFFFF, |i| (chunk[i].origin, chunk[i].dir)) else {
                continue;
            };
            packets += 1;
            let mut a = OnTrianglePacket::new(&w, 6.0, packet.rays());
            let mut b = OnTrianglePacket::new(&w, 6.0, packet.rays());
            let (mut bound_a, mut bound_b) = ([6.0; PACKET], [6.0; PACKET]);
            let masks = [0xFFFF, 0x00FF, 0xFF00, (0x8421 << (k % 4)) & 0xFFFF];
            for block in 0..(w.tris.slots() / LANES) as u32 {
                let mask = masks[block as usize % masks.len()];
                a.leaf_per_ray::<Portable>(block, LANES as u32, mask, &mut bound_a);
                b.leaf_lanes::<Portable>(block, LANES as u32, mask, &mut bound_b);
                assert_eq!(bound_a.map(f32::to_bits), bound_b.map(f32::to_bits));
            }
            assert_eq!(a.ties, b.ties);
            ties += a.ties.count_ones();
            let key = |c: &Closest| match c.found {
                Found::Triangle(i, h) => Some((i, [c.t, h.t, h.alpha, h.beta].map(f32::to_bits))),
                _ => None,
            };
            for (r, ray) in chunk.iter().enumerate() {
                let (x, y) = (a.best(r, &bound_a), b.best(r, &bound_b));
                assert_eq!(key(&x), key(&y));
                // The single ray's own leaf test over the blocks it was shown.
                let q = Query::unshifted(ray, 6.0);
                let mut want = Closest::none(6.0);
                for block in 0..(w.tris.slots() / LANES) as u32 {
                    if masks[block as usize % masks.len()] >> r & 1 == 1 {
                        w.test_triangles::<Portable>(block, LANES as u32, &q, &mut want, false);
                    }
                }
                assert_eq!(key(&x), key(&want), "packet {k} ray {r}");
                assert_eq!(x.t.to_bits(), want.t.to_bits());
                hits += key(&x).is_some() as usize;
            }
        }
        assert!(hits > 50 && packets > 8, "{hits} {ties} {packets}");
    }
}
