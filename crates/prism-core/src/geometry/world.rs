//! The scene flattened for rendering: every shape in world space (or with
//! its object-to-world matrix), behind one acceleration structure.

use super::csg::{first_after_zero, Event};
use super::error::{next_up, offset_origin};
use super::flatten::{flatten, Analytic, Body};
use super::solid::{Ball, Crossing, WorldSurface};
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

impl Query {
    fn unshifted(ray: &Ray, t_max: f32) -> Query {
        Query {
            o: ray.origin,
            d: ray.dir,
            o64: ray.origin.as_dvec3(),
            d64: ray.dir.as_dvec3(),
            t_shift: 0.0,
            t_max,
        }
    }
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
    /// The shapes' balls in the same order, packed so that rejecting a
    /// shape touches 32 bytes instead of the shape.
    shape_balls: Vec<Ball>,
    /// Per material: its transmission `Kt`, for shadow rays.
    transmission: Vec<Color>,
    /// Per material: whether it has a texture (hits on other materials
    /// skip their texture coordinate's trigonometry).
    textured: Vec<bool>,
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
            shape_balls: shape_order
                .iter()
                .map(|&i| flat.shapes[i as usize].body.ball())
                .collect(),
            shapes: flat.shapes,
            shape_bvh,
            shape_order,
            transmission: scene.materials.iter().map(|m| m.transmission).collect(),
            textured: scene
                .materials
                .iter()
                .map(|m| m.texture.is_some())
                .collect(),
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
            + self.shape_balls.capacity() * std::mem::size_of::<Ball>()
            + self.transmission.capacity() * 12
            + self.textured.capacity()
            + self.tri_bvh.memory_bytes()
            + self.shape_bvh.memory_bytes()
    }

    /// Nodes of the acceleration structures (8-wide), for `prism info`.
    pub fn bvh_node_count(&self) -> usize {
        self.tri_bvh.node_count() + self.shape_bvh.node_count()
    }

    /// Unknown materials (out of range) count as textured: the renderer
    /// decides what they look like.
    fn textured(&self, material: u32) -> bool {
        self.textured
            .get(material as usize)
            .copied()
            .unwrap_or(true)
    }

    /// Rays from far outside the world (a camera 2.7e5 units away) start
    /// at the world's bounds instead, a little before them: the f32 and
    /// f64 arithmetic then works with numbers of the scene's own size.
    #[inline]
    fn prepare(&self, ray: &Ray, t_max: f32) -> Query {
        if self.starts_near(ray) {
            return Query::unshifted(ray, t_max);
        }
        self.prepare_exact(ray, t_max)
    }

    /// `prepare` without the f32 shortcut: the f64 box math decides.
    fn prepare_exact(&self, ray: &Ray, t_max: f32) -> Query {
        let mut q = Query::unshifted(ray, t_max);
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

    /// A cheap f32 test that `prepare` would not move `ray`'s origin: on
    /// every axis the origin is at most `diag · |d|` outside the bounds'
    /// slab, so the ray reaches each slab by `t ≤ diag`, before the `1.01 ·
    /// diag` a shift needs (the margin swamps the few ulps of relative
    /// rounding here). Most rays (all that start inside the world or near
    /// it) skip the f64 box math. Non-finite origins and bounds, NaN
    /// directions fail the test and take the exact path.
    #[inline(always)]
    fn starts_near(&self, ray: &Ray) -> bool {
        if self.bounds.is_empty() {
            return false;
        }
        let (lo, hi, o) = (self.bounds.min, self.bounds.max, ray.origin);
        let diag = (hi - lo).length();
        let dist = (lo - o).max(o - hi).max(Vec3::ZERO);
        diag < f32::INFINITY && o.is_finite() && dist.cmple(diag * ray.dir.abs()).all()
    }

    /// Offers the hits of the first `count` triangles of block `block`.
    #[inline(always)]
    fn test_triangles<K: Kernel>(&self, block: u32, count: u32, q: &Query, best: &mut Closest) {
        let limit = best.limit(q.t_max);
        let mut lanes = TriLanes::default();
        let s = block as usize * LANES;
        let tris = self.tris.block(block as usize);
        let mut mask = K::triangles(tris, q.o, q.d, limit, &mut lanes) & ((1 << count) - 1);
        if mask != 0 {
            // The hit record will want this block's ids: start their
            // (likely cache-missing) loads while the traversal goes on.
            self.tris.prefetch_ids(block as usize);
        }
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
            Body::Polygon(p) => match p.crossing_within(q.o64, q.d64, 0.0, limit as f64) {
                Some(t) => (t as f32, Found::Polygon(i, t)),
                None => return,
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
                let w = s.surface(q.o64, q.d64, c, self.textured(s.material));
                solid_hit(w, s.material, object(i), s.is_closed())
            }
            Found::Csg(i, e) => {
                let Body::Csg(c) = &self.shapes[i as usize].body else {
                    return None;
                };
                let (w, material) = c.surface(q.o64, q.d64, &e, |m| self.textured(m));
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
            Body::Polygon(p) => match p.crossing_within(q.o64, q.d64, 0.0, t_max) {
                Some(_) => self.cross(p.material, 1, cutoff, s),
                None => None,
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
    /// `1 / d·d` of the f64 direction, for `Ball::may_cross`.
    inv_dd: f64,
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
            inv_dd: 1.0 / q.d64.length_squared(),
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
    /// Whether the line may cross the shape at leaf position `j` on
    /// `(0, limit)`; when not, the shape surely has no crossing there and
    /// is not looked at.
    #[inline]
    fn may_cross(&self, j: usize, limit: f64) -> bool {
        let s = &*self.0;
        let ball = &s.world.shape_balls[j];
        ball.may_cross(s.q.o64, s.q.d64, s.inv_dd, 0.0, limit)
    }
}

impl Visitor for OnShapes<'_, '_> {
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
        let s = &*self.0;
        let mut best = s.best;
        for j in start as usize..(start + count) as usize {
            if self.may_cross(j, best.limit(s.q.t_max) as f64) {
                s.world.test_shape(s.world.shape_order[j], s.q, &mut best);
            }
        }
        self.0.best = best;
        best.t
    }

    fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool {
        let s = &*self.0;
        let mut shade = s.shade;
        for j in start as usize..(start + count) as usize {
            if !self.may_cross(j, s.q.t_max as f64) {
                continue;
            }
            let i = s.world.shape_order[j];
            if let Some(done) = s.world.attenuate_shape(i, s.q, s.cutoff, &mut shade) {
                self.0.done = Some(done);
                return true;
            }
        }
        self.0.shade = shade;
        false
    }
}

#[cfg(test)]
mod prepare_tests {
    use super::*;
    use crate::geometry::world_tests::{scene_with, sphere};

    /// xorshift: deterministic test numbers in `[0, 1)`.
    fn next(state: &mut u64) -> f32 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn the_f32_shortcut_only_skips_rays_the_f64_path_would_not_move() {
        let world = World::build(
            &scene_with(vec![sphere(DVec3::new(3.0, -1.0, 2.0), 1.5, 0)]),
            0.0,
        )
        .unwrap();
        let mut state = 0x2545F4914F6CDD1D;
        let (mut near, mut shifted) = (0, 0);
        for i in 0..200_000 {
            // Origins from inside the world to 1e6 away, directions with
            // tiny, zero and huge components.
            let scale = [1.0, 5.0, 30.0, 1e3, 1e6][i % 5];
            let mut v = |s: f32| (next(&mut state) - 0.5) * 2.0 * s;
            let o = Vec3::new(3.0 + v(scale), -1.0 + v(scale), 2.0 + v(scale));
            let mut d = Vec3::new(v(1.0), v(1.0), v(1.0));
            match i % 7 {
                0 => d.x = 0.0,
                1 => d.y *= 1e-7,
                2 => d *= 1e20,
                _ => {}
            }
            let ray = Ray::new(o, d);
            let exact = world.prepare_exact(&ray, f32::INFINITY);
            shifted += (exact.t_shift != 0.0) as u32;
            if world.starts_near(&ray) {
                near += 1;
                assert_eq!(exact.t_shift, 0.0, "{o} {d}");
                assert_eq!(exact.o, o);
            }
        }
        assert!(near > 50_000 && shifted > 50_000, "{near} {shifted}");
        // Non-finite input takes the exact path.
        for o in [Vec3::NAN, Vec3::splat(f32::INFINITY)] {
            assert!(!world.starts_near(&Ray::new(o, Vec3::X)));
        }
        assert!(!world.starts_near(&Ray::new(Vec3::new(3.0, -1.0, 2.0), Vec3::NAN)));
    }
}
