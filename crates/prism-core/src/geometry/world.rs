//! The scene flattened for rendering: every shape in world space (or with
//! its object-to-world matrix), behind one acceleration structure.

use super::csg::{first_after_zero, Event};
use super::error::{next_up, offset_origin};
use super::flatten::{flatten, Analytic, Body};
use super::solid::{Crossing, WorldSurface};
use super::triangle::{PackedTriangles, TriHit};
use super::{Aabb, Ray};
use crate::accel::simd::{Kernel, TriLanes, LANES};
use crate::accel::{Bvh, LeafCost, Visitor, MAX_PRIMITIVES};
use crate::diagnostics::Diagnostic;
use crate::scene::{Color, Scene};
use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;

#[path = "world_packet.rs"]
mod packet;

/// What the renderer needs to know about the closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Ray distance.
    pub t: f32,
    pub p: Vec3,
    /// Unit geometric normal as the shape defines it (outward for closed
    /// shapes, `(v2-v1)×(v3-v1)` for triangles), in world space, not flipped.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normals), world space, not
    /// flipped toward the ray.
    pub ns: Vec3,
    /// Texture coordinate (triangles: interpolated; spheres: spherical map).
    pub uv: Vec2,
    pub material: u32,
    /// Index of the object in file order (for `--aov id`).
    pub object: u32,
    /// Closed shapes refract with Snell's law; thin ones pass rays straight.
    pub closed: bool,
    /// Bound on the floating-point error of `p`, for offsetting secondary rays.
    pub p_error: f32,
}

impl SurfaceHit {
    /// Origin for a ray leaving this hit in direction `dir`: `p` pushed along
    /// `ng` to the side `dir` goes, by the error bound of `p`, then rounded
    /// away from the surface (SPEC 2, pbrt-v4 style).
    pub fn spawn_origin(&self, dir: Vec3) -> Vec3 {
        offset_origin(self.p, self.ng, self.p_error, dir)
    }
}

/// The closest hit found so far during one query.
#[derive(Clone, Copy)]
struct Closest {
    t: f32,
    found: Found,
}

#[derive(Clone, Copy)]
enum Found {
    Nothing,
    Triangle(u32, TriHit),
    Solid(u32, Crossing),
    Polygon(u32, f64),
    Csg(u32, Event),
}

impl Closest {
    fn none(t_max: f32) -> Closest {
        Closest {
            t: t_max,
            found: Found::Nothing,
        }
    }

    /// Hits are accepted up to and including the current best distance, so
    /// that exact ties can go to the earlier object (SPEC 2).
    fn limit(&self, t_max: f32) -> f32 {
        match self.found {
            Found::Nothing => t_max,
            _ => next_up(self.t),
        }
    }

    /// Objects are looked up for exact ties only (a triangle's object
    /// index is a memory access the common case does without).
    fn offer(&mut self, t: f32, found: Found, world: &World) {
        let better = match self.found {
            Found::Nothing => true,
            _ => t < self.t || (t == self.t && found.object(world) < self.found.object(world)),
        };
        if better {
            *self = Closest { t, found };
        }
    }
}

impl Found {
    fn object(&self, world: &World) -> u32 {
        match *self {
            Found::Nothing => u32::MAX,
            Found::Triangle(tri, _) => world.tris.objects[tri as usize],
            Found::Solid(i, _) | Found::Polygon(i, _) | Found::Csg(i, _) => {
                world.shapes[i as usize].object
            }
        }
    }
}

/// A ray prepared for one query: its f64 copy for the analytic shapes, and
/// the distance its origin was moved forward by (see `World::prepare`).
struct Query {
    o: Vec3,
    d: Vec3,
    o64: DVec3,
    d64: DVec3,
    t_shift: f32,
    t_max: f32,
}

/// Triangles are tested eight at a time (one SIMD test per leaf).
const TRIANGLE_LEAVES: LeafCost = LeafCost {
    block: 8,
    block_cost: 2.0,
};

/// Analytic shapes one at a time, each dearer than a node visit.
const SHAPE_LEAVES: LeafCost = LeafCost {
    block: 1,
    block_cost: 1.0,
};

pub struct World {
    /// Triangles in the leaf order of `tri_bvh`.
    tris: PackedTriangles,
    tri_bvh: Bvh,
    shapes: Vec<Analytic>,
    shape_bvh: Bvh,
    /// `shape_bvh`'s leaf order: indices into `shapes`.
    shape_order: Vec<u32>,
    /// Per material: its transmission `Kt`, for shadow rays.
    transmission: Vec<Color>,
    bounds: Aabb,
    objects: u32,
    degenerate_shapes: usize,
}

impl World {
    /// Flattens `scene` at animation time `time`. Triangles and analytic
    /// shapes get a BVH each: triangle leaves are then runs of the packed
    /// triangle arrays, tested eight at a time.
    pub fn build(scene: &Scene, time: f64) -> Result<World, Diagnostic> {
        let flat = flatten(scene, time)?;
        if flat.tris.len() > MAX_PRIMITIVES || flat.shapes.len() > MAX_PRIMITIVES {
            let path = scene
                .files
                .first()
                .map_or("<scene>".as_ref(), |f| f.path.as_path());
            return Err(Diagnostic::file_error(
                path,
                format!(
                    "the scene has {} triangles and {} other shapes; prism's BVH holds at most {MAX_PRIMITIVES} of each",
                    flat.tris.len(),
                    flat.shapes.len()
                ),
            ));
        }
        let tri_bounds: Vec<Aabb> = (0..flat.tris.len())
            .into_par_iter()
            .map(|t| flat.tris.bounds(t))
            .collect();
        let shape_bounds: Vec<Aabb> = flat.shapes.iter().map(|s| s.body.bounds()).collect();
        let bounds = tri_bounds
            .par_iter()
            .chain(&shape_bounds)
            .copied()
            .reduce(|| Aabb::EMPTY, Aabb::union);
        let (mut tri_bvh, tri_order) = Bvh::build(&tri_bounds, TRIANGLE_LEAVES);
        let leaves = tri_bvh.renumber_leaves();
        drop(tri_bounds);
        let (shape_bvh, shape_order) = Bvh::build(&shape_bounds, SHAPE_LEAVES);
        Ok(World {
            tris: PackedTriangles::new(flat.tris, &tri_order, &leaves),
            tri_bvh,
            shapes: flat.shapes,
            shape_bvh,
            shape_order,
            transmission: scene.materials.iter().map(|m| m.transmission).collect(),
            bounds,
            objects: flat.objects,
            degenerate_shapes: flat.degenerate_shapes,
        })
    }

    /// Shapes left out because they have no extent (zero radius or size,
    /// a singular transform): the caller reports them, nothing is dropped
    /// silently.
    pub fn degenerate_shape_count(&self) -> usize {
        self.degenerate_shapes
    }

    /// Objects in file order (triangles and shapes, counting those left out
    /// as degenerate), the range of `SurfaceHit::object`.
    pub fn object_count(&self) -> u32 {
        self.objects
    }

    /// Triangles that can be hit (non-finite ones are left out).
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Analytic shapes (spheres, boxes, cones, tori, polygons, CSG).
    pub fn shape_count(&self) -> usize {
        self.shapes.len()
    }

    pub fn primitive_count(&self) -> usize {
        self.tris.len() + self.shapes.len()
    }

    /// Bytes held by the world's geometry (estimate from capacities).
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<World>()
            + self.tris.memory_bytes()
            + self.shapes.capacity() * std::mem::size_of::<Analytic>()
            + self
                .shapes
                .iter()
                .map(|s| s.body.memory_bytes())
                .sum::<usize>()
            + self.shape_order.capacity() * 4
            + self.transmission.capacity() * 12
            + self.tri_bvh.memory_bytes()
            + self.shape_bvh.memory_bytes()
    }

    /// Nodes of the acceleration structures (8-wide), for `prism info`.
    pub fn bvh_node_count(&self) -> usize {
        self.tri_bvh.node_count() + self.shape_bvh.node_count()
    }

    /// Rays from far outside the world (a camera 2.7e5 units away) start
    /// at the world's bounds instead, a little before them: the f32 and
    /// f64 arithmetic then works with numbers of the scene's own size.
    #[inline]
    fn prepare(&self, ray: &Ray, t_max: f32) -> Query {
        let mut q = Query {
            o: ray.origin,
            d: ray.dir,
            o64: ray.origin.as_dvec3(),
            d64: ray.dir.as_dvec3(),
            t_shift: 0.0,
            t_max,
        };
        if self.bounds.is_empty() {
            return q;
        }
        let lo = self.bounds.min.as_dvec3();
        let hi = self.bounds.max.as_dvec3();
        let diag = (hi - lo).length();
        let inv = q.d64.recip();
        let t0 = (lo - q.o64) * inv;
        let t1 = (hi - q.o64) * inv;
        let enter = t0.min(t1).max_element();
        let start = enter - 0.01 * diag;
        if enter.is_finite() && start > diag && (start as f32) < t_max {
            let o = q.o64 + start * q.d64;
            q.o = o.as_vec3();
            q.o64 = q.o.as_dvec3();
            q.t_shift = start as f32;
            q.t_max = t_max - q.t_shift;
        }
        q
    }

    /// Offers the hits of the first `count` triangles of block `block`.
    #[inline(always)]
    fn test_triangles<K: Kernel>(&self, block: u32, count: u32, q: &Query, best: &mut Closest) {
        let limit = best.limit(q.t_max);
        let mut lanes = TriLanes::default();
        let s = block as usize * LANES;
        let tris = self.tris.block(block as usize);
        let mut mask = K::triangles(tris, q.o, q.d, limit, &mut lanes) & ((1 << count) - 1);
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let hit = TriHit {
                t: lanes.t[i],
                alpha: lanes.alpha[i],
                beta: lanes.beta[i],
            };
            let tri = s + i;
            best.offer(hit.t, Found::Triangle(tri as u32, hit), self);
        }
    }

    #[cfg(test)]
    fn test_triangle(&self, tri: usize, q: &Query, best: &mut Closest) {
        if let Some(hit) = self.tris.intersect(tri, q.o, q.d, best.limit(q.t_max)) {
            best.offer(hit.t, Found::Triangle(tri as u32, hit), self);
        }
    }

    fn test_shape(&self, i: u32, q: &Query, best: &mut Closest) {
        let limit = best.limit(q.t_max);
        let shape = &self.shapes[i as usize];
        let (t, found) = match &shape.body {
            Body::Solid(s) => {
                let crossings = s.crossings(q.o64, q.d64);
                let Some(c) = crossings.as_slice().iter().find(|c| c.t > 0.0) else {
                    return;
                };
                (c.t as f32, Found::Solid(i, *c))
            }
            Body::Polygon(p) => match p.crossing(q.o64, q.d64) {
                Some(t) if t > 0.0 => (t as f32, Found::Polygon(i, t)),
                _ => return,
            },
            Body::Csg(c) => match first_after_zero(&c.events(q.o64, q.d64), limit) {
                Some((t, e)) => (t, Found::Csg(i, e)),
                None => return,
            },
        };
        if t > 0.0 && t < limit {
            best.offer(t, found, self);
        }
    }

    #[inline]
    fn finish(&self, q: &Query, best: &Closest) -> Option<SurfaceHit> {
        let solid_hit = |w: WorldSurface, material: u32, object: u32, closed: bool| SurfaceHit {
            t: best.t,
            p: w.p,
            ng: w.ng,
            ns: w.ng,
            uv: w.uv,
            material,
            object,
            closed,
            p_error: w.p_error,
        };
        let object = |i: u32| self.shapes[i as usize].object;
        let mut hit = match best.found {
            Found::Nothing => return None,
            Found::Triangle(tri, th) => self.tris.surface(tri as usize, th),
            Found::Solid(i, c) => {
                let Body::Solid(s) = &self.shapes[i as usize].body else {
                    return None;
                };
                let w = s.surface(q.o64, q.d64, c);
                solid_hit(w, s.material, object(i), s.is_closed())
            }
            Found::Csg(i, e) => {
                let Body::Csg(c) = &self.shapes[i as usize].body else {
                    return None;
                };
                let (w, material) = c.surface(q.o64, q.d64, &e);
                solid_hit(w, material, object(i), true)
            }
            Found::Polygon(i, t) => {
                let Body::Polygon(p) = &self.shapes[i as usize].body else {
                    return None;
                };
                let ph = p.surface(q.o64, q.d64, t);
                SurfaceHit {
                    t: best.t,
                    p: ph.p,
                    ng: ph.ng,
                    ns: ph.ns,
                    uv: Vec2::ZERO,
                    material: p.material,
                    object: object(i),
                    closed: false,
                    p_error: ph.p_error,
                }
            }
        };
        hit.t += q.t_shift;
        Some(hit)
    }

    /// The closest hit with `0 < t < t_max`.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let q = self.prepare(ray, t_max);
        let mut search = Search::new(self, &q, 0.0);
        let shifted = Ray::new(q.o, q.d);
        self.tri_bvh
            .closest(&shifted, q.t_max, &mut OnTriangles(&mut search));
        let bound = search.best.t;
        self.shape_bvh
            .closest(&shifted, bound, &mut OnShapes(&mut search));
        self.finish(&q, &search.best)
    }

    /// `intersect` through the portable kernels (the AVX2 ones must agree).
    #[cfg(test)]
    pub(crate) fn intersect_portable(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let q = self.prepare(ray, t_max);
        let mut search = Search::new(self, &q, 0.0);
        let shifted = Ray::new(q.o, q.d);
        (self.tri_bvh).closest_portable(&shifted, q.t_max, &mut OnTriangles(&mut search));
        let bound = search.best.t;
        (self.shape_bvh).closest_portable(&shifted, bound, &mut OnShapes(&mut search));
        self.finish(&q, &search.best)
    }

    /// `intersect` by testing every primitive, for checking the BVH.
    #[cfg(test)]
    pub(crate) fn intersect_brute_force(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let q = self.prepare(ray, t_max);
        let mut best = Closest::none(q.t_max);
        for tri in 0..self.tris.slots() {
            self.test_triangle(tri, &q, &mut best);
        }
        for i in 0..self.shapes.len() as u32 {
            self.test_shape(i, &q, &mut best);
        }
        self.finish(&q, &best)
    }

    /// Product of the transmission `Kt` of every surface crossing on
    /// `(0, t_max)` (SPEC 4); stops early once all channels are below
    /// `cutoff` (returning the product so far) or an opaque surface is hit.
    pub fn transmittance(&self, ray: &Ray, t_max: f32, cutoff: f32) -> Color {
        let q = self.prepare(ray, t_max);
        let mut search = Search::new(self, &q, cutoff);
        let shifted = Ray::new(q.o, q.d);
        self.tri_bvh
            .any(&shifted, q.t_max, &mut OnTriangles(&mut search));
        if search.done.is_none() {
            self.shape_bvh
                .any(&shifted, q.t_max, &mut OnShapes(&mut search));
        }
        search.done.unwrap_or(search.shade)
    }

    /// `transmittance` through the portable kernels.
    #[cfg(test)]
    pub(crate) fn transmittance_portable(&self, ray: &Ray, t_max: f32, cutoff: f32) -> Color {
        let q = self.prepare(ray, t_max);
        let mut search = Search::new(self, &q, cutoff);
        let shifted = Ray::new(q.o, q.d);
        (self.tri_bvh).any_portable(&shifted, q.t_max, &mut OnTriangles(&mut search));
        if search.done.is_none() {
            (self.shape_bvh).any_portable(&shifted, q.t_max, &mut OnShapes(&mut search));
        }
        search.done.unwrap_or(search.shade)
    }

    /// `transmittance` by testing every primitive, for checking the BVH.
    #[cfg(test)]
    pub(crate) fn transmittance_brute_force(&self, ray: &Ray, t_max: f32, cutoff: f32) -> Color {
        let q = self.prepare(ray, t_max);
        let mut s = Color::ONE;
        for tri in 0..self.tris.slots() {
            if self.tris.intersect(tri, q.o, q.d, q.t_max).is_some() {
                if let Some(done) = self.cross(self.tris.materials[tri], 1, cutoff, &mut s) {
                    return done;
                }
            }
        }
        for i in 0..self.shapes.len() as u32 {
            if let Some(done) = self.attenuate_shape(i, &q, cutoff, &mut s) {
                return done;
            }
        }
        s
    }

    /// Multiplies `s` by the transmission of every crossing of shape `i`
    /// on `(0, t_max)`; `Some` when the query can stop with that answer.
    fn attenuate_shape(&self, i: u32, q: &Query, cutoff: f32, s: &mut Color) -> Option<Color> {
        let t_max = q.t_max as f64;
        let on_segment = |t: f64| t > 0.0 && t < t_max;
        match &self.shapes[i as usize].body {
            Body::Solid(solid) => {
                let c = solid.crossings(q.o64, q.d64);
                let count = c.as_slice().iter().filter(|c| on_segment(c.t)).count();
                self.cross(solid.material, count as u32, cutoff, s)
            }
            Body::Polygon(p) => match p.crossing(q.o64, q.d64) {
                Some(t) if on_segment(t) => self.cross(p.material, 1, cutoff, s),
                _ => None,
            },
            Body::Csg(c) => {
                let events = c.events(q.o64, q.d64);
                for e in events.as_slice().iter().filter(|e| on_segment(e.t)) {
                    if let Some(done) = self.cross(c.material(e), 1, cutoff, s) {
                        return Some(done);
                    }
                }
                None
            }
        }
    }

    /// `count` crossings of a surface of `material`.
    fn cross(&self, material: u32, count: u32, cutoff: f32, s: &mut Color) -> Option<Color> {
        if count == 0 {
            return None;
        }
        let kt = self
            .transmission
            .get(material as usize)
            .copied()
            .unwrap_or(Color::ZERO);
        if kt == Color::ZERO {
            return Some(Color::ZERO);
        }
        for _ in 0..count {
            *s *= kt;
        }
        (s.max_element() < cutoff).then_some(*s)
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

/// The state of one query while the BVHs show it their leaves.
struct Search<'a> {
    world: &'a World,
    q: &'a Query,
    best: Closest,
    /// Transmittance so far, its cutoff and, once known, the answer.
    shade: Color,
    cutoff: f32,
    done: Option<Color>,
}

impl<'a> Search<'a> {
    fn new(world: &'a World, q: &'a Query, cutoff: f32) -> Search<'a> {
        Search {
            world,
            q,
            best: Closest::none(q.t_max),
            shade: Color::ONE,
            cutoff,
            done: None,
        }
    }
}

/// Leaves of the triangle BVH: blocks of `World::tris`.
struct OnTriangles<'s, 'a>(&'s mut Search<'a>);

impl Visitor for OnTriangles<'_, '_> {
    #[inline(always)]
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
        let s = &mut *self.0;
        s.world.test_triangles::<K>(start, count, s.q, &mut s.best);
        s.best.t
    }

    #[inline(always)]
    fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool {
        let s = &mut *self.0;
        let (w, q) = (s.world, s.q);
        let mut lanes = TriLanes::default();
        let first = start as usize * LANES;
        let tris = w.tris.block(start as usize);
        let mut mask = K::triangles(tris, q.o, q.d, q.t_max, &mut lanes) & ((1 << count) - 1);
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let material = w.tris.materials[first + i];
            if let Some(done) = w.cross(material, 1, s.cutoff, &mut s.shade) {
                s.done = Some(done);
                return true;
            }
        }
        false
    }
}

/// Leaves of the shape BVH: runs of `World::shape_order`.
struct OnShapes<'s, 'a>(&'s mut Search<'a>);

impl OnShapes<'_, '_> {
    fn shapes(&self, start: u32, count: u32) -> &[u32] {
        let s = start as usize;
        &self.0.world.shape_order[s..s + count as usize]
    }
}

impl Visitor for OnShapes<'_, '_> {
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
        let s = &*self.0;
        let mut best = s.best;
        for &i in self.shapes(start, count) {
            s.world.test_shape(i, s.q, &mut best);
        }
        self.0.best = best;
        best.t
    }

    fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool {
        let s = &*self.0;
        let mut shade = s.shade;
        for &i in self.shapes(start, count) {
            if let Some(done) = s.world.attenuate_shape(i, s.q, s.cutoff, &mut shade) {
                self.0.done = Some(done);
                return true;
            }
        }
        self.0.shade = shade;
        false
    }
}
