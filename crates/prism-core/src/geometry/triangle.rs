//! Triangles in world space, stored compactly (SPEC 2): f32 positions
//! shared by the triangles of one mesh placement, `u32` index triples, and
//! per-triangle material and object index; `PackedTriangles` is the
//! query-time layout (corner arrays in BVH order). Intersected in f32 with the
//! Möller–Trumbore test (`crate::kernels::triangle`), which accepts exactly
//! the barycentric set `α ≥ 0, β ≥ 0, α + β ≤ 1` of the SPEC (up to rounding).

use super::error::{gamma, PlaneClearance, UNIT_ROUNDOFF};
use super::{Aabb, SurfaceHit, NO_SHAPE};
use crate::kernels::pages::huge_page_vec;
use crate::kernels::simd::{Triangles8, LANES};
use crate::kernels::TriHit;
#[cfg(test)]
use crate::kernels::{intersect_edges, triangle::intersect};
use glam::{Vec2, Vec3, Vec3A};
use rayon::prelude::*;
use std::ops::Add;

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
    materials: IdRuns<0>,
    objects: IdRuns<1>,
}

impl TriangleSet {
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Appends a triangle: its corners' indices into `positions`.
    pub fn push(&mut self, corners: [u32; 3], material: u32, object: u32) {
        self.materials.push(self.indices.len(), material);
        self.objects.push(self.indices.len(), object);
        self.indices.push(corners);
    }

    /// Appends triangles: their corners (in parallel) and their (material,
    /// object) ids, one pair per triangle.
    pub fn extend(
        &mut self,
        corners: impl IndexedParallelIterator<Item = [u32; 3]>,
        ids: impl Iterator<Item = (u32, u32)>,
    ) {
        let first = self.indices.len();
        for (k, (material, object)) in ids.enumerate() {
            self.materials.push(first + k, material);
            self.objects.push(first + k, object);
        }
        self.indices.par_extend(corners);
    }

    #[cfg(test)]
    pub fn material(&self, tri: usize) -> u32 {
        self.materials.get(tri)
    }

    #[cfg(test)]
    pub fn object(&self, tri: usize) -> u32 {
        self.objects.get(tri)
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

/// Per-triangle ids as runs `(first triangle, its id)`: within a run each
/// triangle's id is the one before plus `STEP` (0 for materials, which
/// change rarely; 1 for objects, numbered in file order). A million-triangle
/// mesh is one run of each instead of 10 MB of ids, which the flattening
/// would write and the packing read once.
#[derive(Clone, Debug, Default)]
struct IdRuns<const STEP: u32> {
    runs: Vec<(u32, u32)>,
}

impl<const STEP: u32> IdRuns<STEP> {
    /// Gives triangle `tri`, the next one, its id.
    fn push(&mut self, tri: usize, id: u32) {
        let tri = tri as u32;
        match self.runs.last() {
            Some(&(first, base)) if Self::id(base, tri - first) == id => {}
            _ => self.runs.push((tri, id)),
        }
    }

    fn get(&self, tri: usize) -> u32 {
        let run = self
            .runs
            .partition_point(|&(first, _)| first as usize <= tri)
            - 1;
        let (first, base) = self.runs[run];
        Self::id(base, tri as u32 - first)
    }

    /// The id `k` triangles into a run that starts at `base`.
    fn id(base: u32, k: u32) -> u32 {
        base.wrapping_add(STEP.wrapping_mul(k))
    }

    /// The ids of triangles `0..len` for lookups in any order: the runs
    /// themselves when they are few (a binary search over a few cache
    /// lines), else spelled out one per triangle (a scene that interleaves
    /// triangles with other shapes starts an object run at every triangle,
    /// and a search per lookup would cost a million-triangle world a
    /// twenty-step search per slot).
    fn lookup(&self, len: usize) -> IdLookup<'_, STEP> {
        if self.runs.len() <= FEW_RUNS {
            return IdLookup::Runs(self);
        }
        let mut ids = Vec::with_capacity(len);
        for (i, &(first, base)) in self.runs.iter().enumerate() {
            let end = self.runs.get(i + 1).map_or(len as u32, |r| r.0);
            ids.extend((0..end - first).map(|k| Self::id(base, k)));
        }
        IdLookup::Spelled(ids)
    }
}

/// Beyond this many runs, `IdRuns::lookup` spells the ids out.
const FEW_RUNS: usize = 64;

enum IdLookup<'a, const STEP: u32> {
    Runs(&'a IdRuns<STEP>),
    Spelled(Vec<u32>),
}

impl<const STEP: u32> IdLookup<'_, STEP> {
    fn get(&self, tri: usize) -> u32 {
        match self {
            IdLookup::Runs(runs) => runs.get(tri),
            IdLookup::Spelled(ids) => ids[tri],
        }
    }
}

/// The triangles as the queries use them: one block of eight per BVH leaf
/// (`Triangles8`: first corner and two edges, lane by lane), so a leaf test
/// reads 288 contiguous bytes. Triangle `8 * block + lane`; unused lanes
/// hold NaN (never hit). Per-triangle arrays follow the same numbering.
/// Vertex indices are kept only when there are vertex normals or uvs to
/// interpolate.
///
/// The hit record needs the corners themselves, bit for bit: `v1 + e1` in
/// `f32` gives back `v2` for nearly every triangle of a mesh (99.3-99.8 %
/// of the peer meshes), and the few whose subtraction rounded keep their
/// exact `v2`, `v3` aside.
#[derive(Default)]
pub struct PackedTriangles {
    blocks: Vec<Triangles8>,
    /// Per block, the lanes whose corners `v1 + e1`, `v1 + e2` do not give
    /// back: theirs are in `kept_corners`.
    rounded: Vec<u8>,
    /// `(triangle, [v2, v3])` of those lanes, by triangle.
    kept_corners: Vec<(u32, [Vec3; 2])>,
    /// Triangles, not counting the unused lanes.
    count: usize,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<[u32; 3]>,
    pub materials: Vec<u32>,
    pub objects: Vec<u32>,
}

/// Whether `v1 + (v - v1)` in `f32` is `v`, bit for bit.
fn recovers(v1: Vec3, v: Vec3) -> bool {
    let back = v1 + (v - v1);
    (0..3).all(|a| back[a].to_bits() == v[a].to_bits())
}

impl PackedTriangles {
    /// `set`'s triangles in blocks: block `k` holds `order[start..start +
    /// count]` for the `k`-th `(start, count)` of `leaves` (at most eight).
    pub fn new(set: TriangleSet, order: &[u32], leaves: &[(u32, u32)]) -> PackedTriangles {
        let slot = |k: usize, lane: usize| {
            let (start, count) = leaves[k];
            (lane < count as usize).then(|| order[start as usize + lane] as usize)
        };
        // Each block and its mask of corners that do not round-trip, from
        // one read of its triangles' corners.
        let mut blocks = huge_page_vec(leaves.len());
        let mut rounded: Vec<u8> = Vec::with_capacity(leaves.len());
        (0..leaves.len())
            .into_par_iter()
            .map(|k| {
                let mut b = Triangles8 {
                    rows: [[f32::NAN; LANES]; 9],
                };
                let mut mask = 0;
                for lane in 0..LANES {
                    if let Some(tri) = slot(k, lane) {
                        let [v1, v2, v3] = set.vertices(tri);
                        for (row, v) in [v1, v2 - v1, v3 - v1].iter().enumerate() {
                            for axis in 0..3 {
                                b.rows[3 * row + axis][lane] = v[axis];
                            }
                        }
                        if !recovers(v1, v2) || !recovers(v1, v3) {
                            mask |= 1 << lane;
                        }
                    }
                }
                (b, mask)
            })
            .unzip_into_vecs(&mut blocks, &mut rounded);
        let kept_corners = (rounded.iter().enumerate())
            .flat_map(|(k, &mask)| {
                (0..LANES)
                    .filter(move |lane| mask >> lane & 1 == 1)
                    .map(move |lane| (k, lane))
            })
            .filter_map(|(k, lane)| {
                let [_, v2, v3] = set.vertices(slot(k, lane)?);
                Some(((k * LANES + lane) as u32, [v2, v3]))
            })
            .collect();
        let per_slot = |pick: &(dyn Fn(usize) -> u32 + Sync), unused: u32| -> Vec<u32> {
            (0..leaves.len() * LANES)
                .into_par_iter()
                .map(|i| slot(i / LANES, i % LANES).map_or(unused, pick))
                .collect()
        };
        let (materials, objects) = (
            set.materials.lookup(set.len()),
            set.objects.lookup(set.len()),
        );
        let attributes = !set.normals.is_empty() || !set.uvs.is_empty();
        let indices = if attributes {
            (0..leaves.len() * LANES)
                .map(|i| slot(i / LANES, i % LANES).map_or([0; 3], |t| set.indices[t]))
                .collect()
        } else {
            Vec::new()
        };
        PackedTriangles {
            blocks,
            rounded,
            kept_corners,
            count: order.len(),
            indices,
            materials: per_slot(&|t| materials.get(t), 0),
            objects: per_slot(&|t| objects.get(t), u32::MAX),
            normals: set.normals,
            uvs: set.uvs,
        }
    }

    /// Triangles (without the unused lanes).
    pub fn len(&self) -> usize {
        self.count
    }

    /// Triangle numbers in use or not: `0..slots()`.
    #[cfg(test)]
    pub fn slots(&self) -> usize {
        self.blocks.len() * LANES
    }

    /// Triangle `tri` as the tests take it: `[v1, e1, e2]` (as `Vec3` or
    /// `Vec3A`, see `Triangles8::lane`).
    #[inline(always)]
    pub fn edges<V: From<[f32; 3]>>(&self, tri: usize) -> [V; 3] {
        self.blocks[tri / LANES].lane(tri % LANES)
    }

    /// The corners of `tri`, exactly as they were given.
    #[cfg(test)]
    pub fn vertices(&self, tri: usize) -> [Vec3; 3] {
        let [v1, e1, e2] = self.edges(tri);
        let (v2, v3) = self.far_corners(tri, v1, e1, e2);
        [v1, v2, v3]
    }

    /// `v2`, `v3` of `tri` from its `[v1, e1, e2]`. (Inlined whole, search
    /// included: a call here made the hit records merge the two ways'
    /// corners through the stack, a store-forwarding stall.)
    #[inline(always)]
    fn far_corners<V>(&self, tri: usize, v1: V, e1: V, e2: V) -> (V, V)
    where
        V: Copy + Add<Output = V> + From<Vec3>,
    {
        if self.rounded[tri / LANES] >> (tri % LANES) & 1 == 0 {
            return (v1 + e1, v1 + e2);
        }
        let at = (self.kept_corners).binary_search_by_key(&(tri as u32), |&(t, _)| t);
        let [v2, v3] = at.map_or([Vec3::NAN; 2], |i| self.kept_corners[i].1);
        (v2.into(), v3.into())
    }

    /// Triangles whose corners are kept aside (see `PackedTriangles`).
    #[cfg(test)]
    pub fn kept_corner_count(&self) -> usize {
        self.kept_corners.len()
    }

    /// Block `k`: triangles `8k..8k + 8`.
    #[inline(always)]
    pub fn block(&self, k: usize) -> &Triangles8 {
        &self.blocks[k]
    }

    /// Starts loading the material and object ids of block `k` (a hint,
    /// no effect on results).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
    pub fn prefetch_ids(&self, k: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let first = k * LANES;
            for ids in [&self.materials, &self.objects] {
                // SAFETY: prefetching reads nothing and never faults, even
                // for an address outside the array.
                unsafe { _mm_prefetch::<_MM_HINT_T0>(ids.as_ptr().wrapping_add(first).cast()) };
            }
        }
    }

    #[cfg(test)]
    pub fn intersect(&self, tri: usize, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        intersect_edges(o, d, self.edges(tri), t_max)
    }

    pub fn memory_bytes(&self) -> usize {
        self.blocks.capacity() * std::mem::size_of::<Triangles8>()
            + self.rounded.capacity()
            + self.kept_corners.capacity() * std::mem::size_of::<(u32, [Vec3; 2])>()
            + self.normals.capacity() * 12
            + self.uvs.capacity() * 8
            + self.indices.capacity() * 12
            + self.materials.capacity() * 4
            + self.objects.capacity() * 4
    }

    /// How far along `ng` a ray leaving the point `p` (off the true
    /// surface by at most `err` per axis) must start so that no query sees
    /// this triangle again: `p`'s own error (pbrt-v4 6.8.4), the distance
    /// between the corners' plane and the plane of the stored edges (each
    /// edge rounded once), and the clearance the intersection test itself
    /// needs at that distance from the first corner (`PlaneClearance`).
    /// The clearance is taken for the corner farthest from `p`, so the
    /// offset is the same whichever corner a file lists first; it grows
    /// with the ray's own distance from `p` by the last factor.
    #[inline(always)]
    fn spawn_error(
        &self,
        p: Vec3A,
        err: Vec3A,
        [v1, v2, v3]: [Vec3A; 3],
        [e1, e2]: [Vec3A; 2],
        w: [f32; 3],
        ng: Vec3A,
    ) -> f32 {
        let edges = UNIT_ROUNDOFF * (w[1].abs() * e1.abs() + w[2].abs() * e2.abs());
        // The lanes' `max` gives its second operand where either is NaN,
        // the scalar one the other operand: the same here, as a hit's
        // corners and weights are finite, and so are these differences.
        let reach = (p - v1).abs().max((p - v2).abs()).max((p - v3).abs());
        let s_abs = (1.0 + gamma(1)) * reach + err;
        let clearance = PlaneClearance::of(e1.into(), e2.into());
        let base = ng.abs().dot(err + edges) + clearance.at(s_abs.into());
        base * (1.0 + clearance.at(ng.abs().into()))
    }

    /// The full hit record. The point is the barycentric combination of the
    /// vertices (not `o + t·d`), so its error bound (pbrt-v4 6.8.4) depends
    /// on the triangle's coordinates only, not on how far the ray came.
    ///
    /// Computed in the lanes of `Vec3A`: each lane performs the scalar
    /// operation in the scalar order (a dot product adds `x` and `y` first,
    /// then `z`; a cross product takes the same products), so the bits are
    /// those of the per-component form, in fewer instructions.
    #[inline(always)]
    pub fn surface(&self, tri: usize, hit: TriHit) -> SurfaceHit {
        let [v1, e1, e2] = self.edges::<Vec3A>(tri);
        let (v2, v3) = self.far_corners(tri, v1, e1, e2);
        let w = [1.0 - hit.alpha - hit.beta, hit.alpha, hit.beta];
        let p = w[0] * v1 + w[1] * v2 + w[2] * v3;
        let abs_sum = (w[0] * v1).abs() + (w[1] * v2).abs() + (w[2] * v3).abs();
        let err = gamma(7) * abs_sum;
        // `e1`, `e2` are `v2 - v1`, `v3 - v1` as computed in f32.
        let ng = e1.cross(e2).normalize_or(Vec3A::Z);
        let p_error = self.spawn_error(p, err, [v1, v2, v3], [e1, e2], w, ng);
        let (p, ng) = (Vec3::from(p), Vec3::from(ng));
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
            p_error,
            shape: NO_SHAPE,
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
    fn id_runs_give_back_every_pushed_id() {
        let materials = [4, 4, 4, 0, 0, 9, 4, 4];
        let objects = [10, 11, 12, 14, 15, 3, u32::MAX, u32::MAX];
        let mut set = TriangleSet::default();
        for (m, o) in materials.iter().zip(&objects) {
            set.push([0, 0, 0], *m, *o);
        }
        for t in 0..materials.len() {
            assert_eq!((set.material(t), set.object(t)), (materials[t], objects[t]));
        }
        // Runs: materials 4, 0, 9, 4; objects from 10, 14, 3, MAX, MAX.
        assert_eq!(set.materials.runs.len(), 4);
        assert_eq!(set.objects.runs.len(), 5);
    }

    /// Objects interleaved with other shapes: a run per triangle, spelled
    /// out for lookups; a few runs are looked up as they are.
    #[test]
    fn many_runs_are_spelled_out_for_lookups() {
        let mut set = TriangleSet::default();
        let n = 3 * FEW_RUNS;
        for t in 0..n as u32 {
            set.push([0, 0, 0], t / 50, 2 * t + 1);
        }
        let (materials, objects) = (set.materials.lookup(n), set.objects.lookup(n));
        assert!(matches!(materials, IdLookup::Runs(_)));
        assert!(matches!(objects, IdLookup::Spelled(_)));
        for t in 0..n {
            assert_eq!(materials.get(t), (t / 50) as u32);
            assert_eq!(objects.get(t), 2 * t as u32 + 1);
        }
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

    /// Blocks store `v1, v2 - v1, v3 - v1`; every corner comes back bit
    /// for bit, also where `v1 + (v2 - v1)` rounds away from `v2` or turns a
    /// `-0.0` into `0.0`, and the hit record is the one of the corners.
    #[test]
    fn packed_blocks_give_back_every_corner_bit_for_bit() {
        let a = f32::from_bits(0x3f13_aced);
        let b = f32::from_bits(0xbf7c_e4ca);
        assert_ne!((a + (b - a)).to_bits(), b.to_bits());
        let positions = vec![
            Vec3::new(a, 0.0, 0.0),
            Vec3::new(b, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, -0.0, 0.0),
            Vec3::new(0.25, 0.5, 0.75),
        ];
        let mut set = TriangleSet {
            positions,
            ..Default::default()
        };
        for corners in [[0, 1, 2], [2, 3, 4], [3, 2, 4], [4, 0, 2], [0, 2, 4]] {
            set.push(corners, 0, 0);
        }
        let n = set.len();
        let corners: Vec<[Vec3; 3]> = (0..n).map(|t| set.vertices(t)).collect();
        // Blocks of three and two, in a shuffled order.
        let order = [3, 0, 4, 1, 2];
        let packed = PackedTriangles::new(set, &order, &[(0, 3), (3, 2)]);
        // [0, 1, 2] rounds; [2, 3, 4] loses the sign of -0.0 (in [3, 2, 4]
        // it is `v1` itself, kept as it is).
        assert_eq!(packed.kept_corner_count(), 2);
        let bits = |v: [Vec3; 3]| v.map(|c| c.to_array().map(f32::to_bits));
        for (k, lanes) in [(0, 0..3), (1, 0..2)] {
            for lane in lanes {
                let slot = k * LANES + lane;
                let tri = order[k * 3 + lane] as usize;
                assert_eq!(bits(packed.vertices(slot)), bits(corners[tri]));
                let [v1, v2, v3] = corners[tri];
                let centre = (v1 + v2 + v3) / 3.0;
                let n = (v2 - v1).cross(v3 - v1);
                let (o, d) = (centre + n, -n);
                let hit = intersect(o, d, v1, v2, v3, f32::INFINITY).expect("hit");
                let edges = packed.edges(slot);
                assert_eq!(intersect_edges(o, d, edges, f32::INFINITY), Some(hit));
                let w = [1.0 - hit.alpha - hit.beta, hit.alpha, hit.beta];
                let p = w[0] * v1 + w[1] * v2 + w[2] * v3;
                let got = packed.surface(slot, hit);
                assert_eq!(
                    got.p.to_array().map(f32::to_bits),
                    p.to_array().map(f32::to_bits)
                );
                assert_eq!(got.ng, n.normalize());
            }
        }
    }

    /// The hit record computed in vector lanes is, bit for bit, the
    /// per-component form of its formulas (point, geometric normal and
    /// spawn error), on triangles from 1e-3 to 1e6 units, slivers included.
    #[test]
    fn the_lanes_hit_record_is_the_per_component_one() {
        let mut rng = crate::kernels::test_rng::Rng(0x5eed_5afe);
        let mut checked = 0;
        for k in 0..4000 {
            let scale = [1e-3, 1.0, 1e3, 1e6][k % 4];
            let v1 = rng.tricky_vec(-scale, scale);
            let v2 = v1 + rng.vec(-scale, scale) * [1.0, 1e-4][k % 2];
            let v3 = v1 + rng.vec(-scale, scale);
            let mut set = TriangleSet {
                positions: vec![v1, v2, v3],
                ..Default::default()
            };
            set.push([0, 1, 2], 0, 0);
            let packed = PackedTriangles::new(set, &[0], &[(0, 1)]);
            let (a, b) = (rng.f(0.0, 1.0), rng.f(0.0, 1.0));
            let aim = v1 + a.min(1.0 - b) * (v2 - v1) + b * (v3 - v1);
            let n = (v2 - v1).cross(v3 - v1);
            let Some(hit) = intersect(aim + n, -n, v1, v2, v3, f32::INFINITY) else {
                continue;
            };
            let [v1, e1, e2]: [Vec3; 3] = packed.edges(0);
            let [_, v2, v3] = packed.vertices(0);
            let w = [1.0 - hit.alpha - hit.beta, hit.alpha, hit.beta];
            let p = w[0] * v1 + w[1] * v2 + w[2] * v3;
            let abs_sum = (w[0] * v1).abs() + (w[1] * v2).abs() + (w[2] * v3).abs();
            let err = gamma(7) * abs_sum;
            let ng = e1.cross(e2).normalize_or(Vec3::Z);
            let edges = UNIT_ROUNDOFF * (w[1].abs() * e1.abs() + w[2].abs() * e2.abs());
            let reach = (p - v1).abs().max((p - v2).abs()).max((p - v3).abs());
            let s_abs = (1.0 + gamma(1)) * reach + err;
            let clearance = PlaneClearance::of(e1, e2);
            let base = ng.abs().dot(err + edges) + clearance.at(s_abs);
            let p_error = base * (1.0 + clearance.at(ng.abs()));
            let got = packed.surface(0, hit);
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            assert_eq!(bits(got.p), bits(p), "triangle {k}");
            assert_eq!(bits(got.ng), bits(ng), "triangle {k}");
            assert_eq!(got.p_error.to_bits(), p_error.to_bits(), "triangle {k}");
            checked += 1;
        }
        assert!(checked > 3000, "{checked} hits");
    }

    /// An edge that overflows f32 (corners near ±f32::MAX) cannot give its
    /// corner back; it is kept aside like a rounded one.
    #[test]
    fn overflowing_edges_keep_their_corners() {
        let corners = [
            Vec3::new(-3e38, 0.0, 0.0),
            Vec3::new(3e38, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let mut set = TriangleSet {
            positions: corners.to_vec(),
            ..Default::default()
        };
        set.push([0, 1, 2], 0, 0);
        let packed = PackedTriangles::new(set, &[0], &[(0, 1)]);
        assert_eq!(packed.edges::<Vec3>(0)[1].x, f32::INFINITY);
        assert_eq!(packed.kept_corner_count(), 1);
        assert_eq!(packed.vertices(0), corners);
    }

    #[test]
    fn surface_interpolates_normals_uvs_and_replaces_zero_normals() {
        let mut set = TriangleSet {
            positions: vec![V1, V2, V3],
            normals: vec![Vec3::X, Vec3::ZERO, Vec3::Z],
            uvs: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
            ],
            ..Default::default()
        };
        set.push([0, 1, 2], 7, 3);
        let hit = PackedTriangles::new(set, &[0], &[(0, 1)]).surface(0, shoot(0.5, 0.25).unwrap());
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
