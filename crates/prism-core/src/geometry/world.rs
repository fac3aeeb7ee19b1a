//! The scene flattened for rendering: every shape in world space (or with
//! its object-to-world matrix), behind one acceleration structure.

use super::ball_lanes::{BallLanes, BallLine, BALL_LANES};
use super::csg::{first_after_zero, Event};
use super::error::{next_up, offset_origin};
use super::flatten::{flatten, Analytic, Body};
use super::solid::{Axis, Ball, Crossing, SolidKind, WorldSurface, MAX_PIECES};
use super::triangle::PackedTriangles;
use super::{Aabb, Ray};
use crate::accel::{Bvh, LeafCost, Visitor, MAX_PRIMITIVES};
use crate::diagnostics::Diagnostic;
use crate::kernels::simd::{Kernel, TriLanes, LANES};
use crate::kernels::{intersect_edges as intersect_triangle_edges, TriHit};
use crate::scene::{Color, Scene};
use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;

#[path = "world_packet.rs"]
mod packet;
#[path = "world_shadow.rs"]
mod shadow;
pub use packet::PacketSimd;

/// What the renderer needs to know about the closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Ray distance.
    pub t: f32,
    /// The hit point, in world space.
    pub p: Vec3,
    /// Unit geometric normal as the shape defines it (outward for closed
    /// shapes, `(v2-v1)×(v3-v1)` for triangles), in world space, not flipped.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normals), world space, not
    /// flipped toward the ray.
    pub ns: Vec3,
    /// Texture coordinate (triangles: interpolated; spheres: spherical map).
    pub uv: Vec2,
    /// The surface's material, an index into `Scene::materials`; it may be
    /// out of range, and the renderer then shades with the default
    /// material.
    pub material: u32,
    /// Index of the object in file order (for `--aov id`).
    pub object: u32,
    /// Closed shapes refract with Snell's law; thin ones pass rays straight.
    pub closed: bool,
    /// Bound on the floating-point error of `p`, for offsetting secondary rays.
    pub p_error: f32,
    /// The world's index of the analytic shape hit, `NO_SHAPE` for
    /// triangles and CSG (see `World::left_behind`).
    pub(crate) shape: u32,
}

/// `SurfaceHit::shape` of a hit on no single analytic shape.
pub(crate) const NO_SHAPE: u32 = u32::MAX;

/// Which rays leaving a shape cannot cross it again, in exact arithmetic,
/// so that a query may pass it over (`World::left_behind`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Leaving {
    /// Any ray: a polygon (a ray leaving a plane, its origin pushed to the
    /// side it leaves toward, never meets the plane again).
    Always,
    /// Rays leaving outward (`dir · ng > 0`): a convex solid (sphere, box,
    /// cone or cylinder, capped or not), the ray staying in the open
    /// half-space beyond the tangent plane, which holds none of it.
    Outward,
    /// None, or not worth the check: tori and CSG can be met again, and a
    /// round sphere's own ball test already turns such rays away.
    Never,
}

impl Leaving {
    fn of(body: &Body) -> Leaving {
        match body {
            Body::Polygon(_) => Leaving::Always,
            Body::Solid(s) if s.is_convex() && !s.is_round_sphere() => Leaving::Outward,
            _ => Leaving::Never,
        }
    }
}

impl SurfaceHit {
    /// Origin for a ray leaving this hit in direction `dir`: `p` pushed along
    /// `ng` to the side `dir` goes, by the error bound of `p`, then rounded
    /// away from the surface (SPEC 2, pbrt-v4 style).
    pub fn spawn_origin(&self, dir: Vec3) -> Vec3 {
        offset_origin(self.p, self.ng, self.p_error, dir)
    }
}

/// A closest hit as traversal finds it (see `World::closest_hit`).
#[derive(Clone, Copy)]
pub struct Hit {
    /// Ray distance.
    pub t: f32,
    found: Found,
    /// Whether `World::prepare` moved the ray's origin forward.
    shifted: bool,
}

impl Hit {
    /// The hit `best` found for a query whose origin `prepare` moved by
    /// `t_shift`; `None` when it found nothing.
    #[inline(always)]
    fn of(best: &Closest, t_shift: f32) -> Option<Hit> {
        (!matches!(best.found, Found::Nothing)).then_some(Hit {
            t: best.t + t_shift,
            found: best.found,
            shifted: t_shift != 0.0,
        })
    }

    /// The triangle hit, as `(slot, alpha, beta)`: its number in the
    /// world's packed triangles and the barycentric weights of its second
    /// and third corners; `None` for analytic shapes.
    pub fn triangle(&self) -> Option<(u32, f32, f32)> {
        match self.found {
            Found::Triangle(tri, h) => Some((tri, h.alpha, h.beta)),
            _ => None,
        }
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
    #[inline(always)]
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
    /// A shape the query passes over (`World::left_behind`), or `NO_SHAPE`.
    skip: u32,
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
            skip: NO_SHAPE,
        }
    }
}

/// The shape BVH's references: the shape each stands for, its box and its
/// ball. An opaque solid may be cut into pieces (`Solid::pieces`), each a
/// reference of its own: a query meeting two pieces tests the shape twice,
/// which finds the same first crossing, and any crossing of an opaque shape
/// ends a shadow query, so none is counted twice. Shapes that let light
/// through stay whole, so transmittance counts each of their crossings once;
/// so do all shapes when the pieces might not fit the BVH's index range.
fn shape_references(shapes: &[Analytic], transmission: &[Color]) -> Vec<(u32, Aabb, Ball)> {
    let may_cut = shapes.len().saturating_mul(MAX_PIECES) <= MAX_PRIMITIVES;
    let opaque = |m: u32| material_kt(transmission, m) == Color::ZERO;
    shapes
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, s)| {
            let parts = match &s.body {
                Body::Solid(solid) if may_cut && opaque(solid.material) => solid.pieces(),
                body => vec![(body.tight_bounds(), body.hull().ball)],
            };
            parts.into_iter().map(move |(b, ball)| (i as u32, b, ball))
        })
        .collect()
}

/// The transmission of `material` in the per-material `transmission`;
/// unknown materials are opaque.
fn material_kt(transmission: &[Color], material: u32) -> Color {
    transmission
        .get(material as usize)
        .copied()
        .unwrap_or(Color::ZERO)
}

/// Triangles are tested eight at a time (one SIMD test per leaf).
const TRIANGLE_LEAVES: LeafCost = LeafCost {
    block: 8,
    block_cost: 2.0,
};

/// Analytic shapes one at a time, each about two node visits' worth (its
/// ball or axis test and crossings are f64 work): against 1.0, SPD gears,
/// lattice and rings measured 9 %, 3 % and 2 % fewer instructions per
/// frame, tree 3 % more.
const SHAPE_LEAVES: LeafCost = LeafCost {
    block: 1,
    block_cost: 2.2,
};

/// Spheres four at a time: their balls, tested four to a pass, are exact,
/// so a leaf of four spheres costs about two node visits before the
/// crossings of the spheres actually met.
const SPHERE_LEAVES: LeafCost = LeafCost {
    block: BALL_LANES,
    block_cost: 2.0,
};

/// `SPHERE_LEAVES` when nearly all shapes are spheres (measured on SPD
/// balls, shells and mount: 4-7 % fewer instructions per frame); leaves of
/// one otherwise, where cylinders' and polygons' looser balls let too
/// many shapes of a shared leaf through (rings, lattice, tree and gears
/// measured 5-11 % slower with leaves of four).
fn shape_leaves(shapes: &[Analytic]) -> LeafCost {
    let spheres = shapes
        .iter()
        .filter(|s| matches!(&s.body, Body::Solid(solid) if solid.is_round_sphere()))
        .count();
    if spheres * 10 >= shapes.len() * 9 {
        SPHERE_LEAVES
    } else {
        SHAPE_LEAVES
    }
}

/// The scene flattened for rendering at one animation time: every
/// triangle and analytic shape in world space behind two 8-wide BVHs, with
/// the queries the renderer makes (closest hit, shadow transmittance,
/// packets of sixteen rays). Immutable once built; queries take `&self`
/// and may run on many threads.
pub struct World {
    /// Triangles in the leaf order of `tri_bvh`.
    tris: PackedTriangles,
    tri_bvh: Bvh,
    shapes: Vec<Analytic>,
    shape_bvh: Bvh,
    /// `shape_bvh`'s leaf order: indices into `shapes`.
    shape_order: Vec<u32>,
    /// The shapes' hulls (see `Hull`) in the same order, packed so that
    /// rejecting a shape touches 32 or 64 bytes instead of the shape, and
    /// the balls of a leaf are tested four at a time.
    shape_balls: BallLanes,
    shape_axes: Vec<Axis>,
    /// Per shape: whether rays leaving it may pass it over (`left_behind`).
    shape_leaving: Vec<Leaving>,
    /// Per material: its transmission `Kt`, for shadow rays.
    transmission: Vec<Color>,
    /// A lower bound on the largest channel of the product of `Kt` over
    /// all transparent crossings any segment can have (1 when every
    /// material is opaque, 0 when unbounded); see `transmittance_hinted`.
    least_transmittance: f64,
    /// Per material: whether it has a texture (hits on other materials
    /// skip their texture coordinate's trigonometry).
    textured: Vec<bool>,
    bounds: Aabb,
    /// The length of `bounds`' diagonal in f32, infinite when the bounds
    /// are empty or not finite (`starts_near` then fails for every ray).
    near_diag: f32,
    objects: u32,
    origins: super::origin::Origins,
    degenerate_shapes: usize,
}

impl World {
    /// Flattens `scene` at animation time `time`. Triangles and analytic
    /// shapes get a BVH each: triangle leaves are then runs of the packed
    /// triangle arrays, tested eight at a time.
    pub fn build(scene: &Scene, time: f64) -> Result<World, Diagnostic> {
        let mut flat = flatten(scene, time)?;
        // The shapes were pushed one by one: up to half of the vector's
        // room is spare, which the world would hold while rendering.
        flat.shapes.shrink_to_fit();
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
        let tris = flat.tris.len();
        let (mut tri_bvh, tri_order) =
            Bvh::build_by(tris, |t| flat.tris.bounds(t), TRIANGLE_LEAVES);
        let leaves = tri_bvh.renumber_leaves();
        // The tree holds the union of every triangle's box unless it left
        // some out (empty or not finite), which the world's bounds include.
        let tri_union = if tri_order.len() == tris {
            tri_bvh.bounds()
        } else {
            (0..tris)
                .into_par_iter()
                .map(|t| flat.tris.bounds(t))
                .reduce(|| Aabb::EMPTY, Aabb::union)
        };
        let bounds = (flat.shapes.iter()).fold(tri_union, |b, s| b.union(s.body.bounds()));
        // The BVH gets the tighter boxes; the world's bounds (which decide
        // where `prepare` moves far rays) stay as they were.
        let transmission: Vec<Color> = scene.materials.iter().map(|m| m.transmission).collect();
        let refs = shape_references(&flat.shapes, &transmission);
        let shape_bounds: Vec<Aabb> = refs.iter().map(|r| r.1).collect();
        let (shape_bvh, ref_order) = Bvh::build(&shape_bounds, shape_leaves(&flat.shapes));
        let shape_order: Vec<u32> = ref_order.iter().map(|&r| refs[r as usize].0).collect();
        let mut world = World {
            tris: PackedTriangles::new(flat.tris, &tri_order, &leaves),
            tri_bvh,
            shape_balls: BallLanes::new(ref_order.iter().map(|&r| refs[r as usize].2)),
            shape_axes: shape_order
                .iter()
                .map(|&i| flat.shapes[i as usize].body.hull().axis)
                .collect(),
            shape_leaving: flat.shapes.iter().map(|s| Leaving::of(&s.body)).collect(),
            shapes: flat.shapes,
            shape_bvh,
            shape_order,
            transmission,
            least_transmittance: 1.0,
            textured: scene
                .materials
                .iter()
                .map(|m| m.texture.is_some())
                .collect(),
            bounds,
            near_diag: if bounds.is_empty() {
                f32::INFINITY
            } else {
                (bounds.max - bounds.min).length()
            },
            objects: flat.objects,
            origins: flat.origins,
            degenerate_shapes: flat.degenerate_shapes,
        };
        world.least_transmittance = world.least_transmittance();
        Ok(world)
    }

    /// The transmission of `material`; unknown ones are opaque.
    fn kt(&self, material: u32) -> Color {
        material_kt(&self.transmission, material)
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

    /// Triangles and analytic shapes together.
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
            + self.shape_balls.memory_bytes()
            + self.shape_axes.capacity() * std::mem::size_of::<Axis>()
            + self.shape_leaving.capacity() * std::mem::size_of::<Leaving>()
            + self.transmission.capacity() * 12
            + self.textured.capacity()
            + self.tri_bvh.memory_bytes()
            + self.shape_bvh.memory_bytes()
            + self.origins.memory_bytes()
    }

    /// Where object `object` (a hit's [`SurfaceHit::object`]) came from.
    pub fn object_origin(&self, object: u32) -> super::ObjectOrigin {
        self.origins.get(object)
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
        let (lo, hi, o, diag) = (self.bounds.min, self.bounds.max, ray.origin, self.near_diag);
        let dist = (lo - o).max(o - hi).max(Vec3::ZERO);
        diag < f32::INFINITY && o.is_finite() && dist.cmple(diag * ray.dir.abs()).all()
    }

    /// Offers the hits of the first `count` triangles of block `block`;
    /// `record`: whether a hit record will be built (see `Search::record`).
    #[inline(always)]
    fn test_triangles<K: Kernel>(
        &self,
        block: u32,
        count: u32,
        q: &Query,
        best: &mut Closest,
        record: bool,
    ) {
        let limit = best.limit(q.t_max);
        let mut lanes = TriLanes::default();
        let s = block as usize * LANES;
        let tris = self.tris.block(block as usize);
        let mut mask = K::triangles(tris, q.o, q.d, limit, &mut lanes) & ((1 << count) - 1);
        if mask != 0 && record {
            // The hit record will want this block's ids: start their
            // (likely cache-missing) loads while the traversal goes on.
            self.tris.prefetch_ids(block as usize);
        }
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let hit = TriHit::from_lanes(&lanes.t, &lanes.alpha, &lanes.beta, i);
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

    /// Offers shape `i`'s first crossing after the origin (none when the
    /// query passes it over, `Query::skip`). Solids, which
    /// most scenes are made of, are tested here; polygons and CSG, whose
    /// event lists need a large stack frame, out of line.
    fn test_shape(&self, i: u32, q: &Query, best: &mut Closest) {
        if i == q.skip {
            return;
        }
        let Body::Solid(s) = &self.shapes[i as usize].body else {
            return self.test_other_shape(i, q, best);
        };
        let crossings = s.crossings(q.o64, q.d64);
        let Some(c) = crossings.as_slice().iter().find(|c| c.t > 0.0) else {
            return;
        };
        let t = c.t as f32;
        if t > 0.0 && t < best.limit(q.t_max) {
            best.offer(t, Found::Solid(i, *c), self);
        }
    }

    /// `test_shape` of a polygon or a CSG shape.
    #[inline(never)]
    fn test_other_shape(&self, i: u32, q: &Query, best: &mut Closest) {
        let limit = best.limit(q.t_max);
        let (t, found) = match &self.shapes[i as usize].body {
            // Tested by `test_shape` itself.
            Body::Solid(_) => return,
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
        let solid_hit =
            |w: WorldSurface, material: u32, i: u32, closed: bool, shape: u32| SurfaceHit {
                t: best.t,
                p: w.p,
                ng: w.ng,
                ns: w.ng,
                uv: w.uv,
                material,
                object: self.shapes[i as usize].object,
                closed,
                p_error: w.p_error,
                shape,
            };
        let mut hit = match best.found {
            Found::Nothing => return None,
            Found::Triangle(tri, th) => self.tris.surface(tri as usize, th),
            Found::Solid(i, c) => {
                let Body::Solid(s) = &self.shapes[i as usize].body else {
                    return None;
                };
                let w = s.surface(q.o64, q.d64, c, self.textured(s.material));
                solid_hit(w, s.material, i, s.is_closed(), i)
            }
            Found::Csg(i, e) => {
                let Body::Csg(c) = &self.shapes[i as usize].body else {
                    return None;
                };
                let (w, material) = c.surface(q.o64, q.d64, &e, |m| self.textured(m));
                solid_hit(w, material, i, true, NO_SHAPE)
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
                    object: self.shapes[i as usize].object,
                    closed: false,
                    p_error: ph.p_error,
                    shape: i,
                }
            }
        };
        hit.t += q.t_shift;
        Some(hit)
    }

    /// The closest hit with `0 < t < t_max`: `closest_hit` and `surface`
    /// in one (the ray is prepared once).
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let q = self.prepare(ray, t_max);
        self.finish(&q, &self.search_closest(&q, true))
    }

    /// `intersect` for a ray leaving the hit `from` (spawned by
    /// `from.spawn_origin`), passing over the shape it leaves when that
    /// cannot be crossed again (`left_behind`).
    pub fn intersect_leaving(
        &self,
        from: &SurfaceHit,
        ray: &Ray,
        t_max: f32,
    ) -> Option<SurfaceHit> {
        let q = self.prepare_leaving(from, ray, t_max);
        self.finish(&q, &self.search_closest(&q, true))
    }

    /// `prepare` for a ray leaving the hit `from`.
    #[inline]
    fn prepare_leaving(&self, from: &SurfaceHit, ray: &Ray, t_max: f32) -> Query {
        let mut q = self.prepare(ray, t_max);
        q.skip = self.left_behind(from, ray.dir);
        q
    }

    /// The shape a ray leaving `from` in direction `dir` cannot cross
    /// again, when testing it would cost something (see `Leaving`), or
    /// `NO_SHAPE`. Passing it over is SPEC 4's "the surface at P itself is
    /// not counted" made exact instead of left to the origin's offset, and
    /// saves testing the shape whose bounds the ray surely starts in (all
    /// of a thin rod's pieces).
    #[inline]
    fn left_behind(&self, from: &SurfaceHit, dir: Vec3) -> u32 {
        match self.shape_leaving.get(from.shape as usize) {
            Some(Leaving::Always) => from.shape,
            Some(Leaving::Outward) if dir.dot(from.ng) > 0.0 => from.shape,
            _ => NO_SHAPE,
        }
    }

    /// What traversal alone knows about the closest hit with `0 < t <
    /// t_max` (distance, primitive, where on it), without building the hit
    /// record: the like-for-like query of Embree's `rtcIntersect1`.
    /// `surface` turns it into the `SurfaceHit` `intersect` returns.
    #[inline]
    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let q = self.prepare(ray, t_max);
        let best = self.search_closest(&q, false);
        // `Hit::of` written out: through the call, this loop measured 18 %
        // slower in `prism-raycast` (the inliner's choices, not the work).
        (!matches!(best.found, Found::Nothing)).then_some(Hit {
            t: best.t + q.t_shift,
            found: best.found,
            shifted: q.t_shift != 0.0,
        })
    }

    /// The hit record of `hit`, which `closest_hit(ray, …)` returned: bit
    /// for bit what `intersect` returns for the same query.
    pub fn surface(&self, ray: &Ray, hit: Hit) -> Option<SurfaceHit> {
        // `prepare` moved the origin iff it was far; with no bound on `t`
        // the exact path moves it by the same amount again.
        let q = if hit.shifted {
            self.prepare_exact(ray, f32::INFINITY)
        } else {
            Query::unshifted(ray, f32::INFINITY)
        };
        // `finish` reads the distance only to return it (its own is
        // `t - shift + shift`, which may differ in the last bit).
        let best = Closest {
            t: hit.t - q.t_shift,
            found: hit.found,
        };
        (self.finish(&q, &best)).map(|s| SurfaceHit { t: hit.t, ..s })
    }

    /// Both BVHs' closest-hit traversals for the prepared ray `q`;
    /// `record`: whether the caller builds the hit record.
    #[inline(always)]
    fn search_closest(&self, q: &Query, record: bool) -> Closest {
        let mut search = Search {
            record,
            ..Search::new(self, q, 0.0)
        };
        let shifted = Ray::new(q.o, q.d);
        // The shapes first: the answer does not depend on the order, and
        // the few large shapes of a mixed scene (glass balls over a terrain)
        // often give a close bound that culls most of the triangle tree.
        self.shape_bvh
            .closest(&shifted, q.t_max, &mut OnShapes(&mut search));
        let bound = search.best.t;
        self.tri_bvh
            .closest(&shifted, bound, &mut OnTriangles(&mut search));
        search.best
    }

    /// The shape BVH's references to the shapes (more than `shape_count`
    /// when some are cut into pieces).
    #[cfg(test)]
    pub(crate) fn shape_references(&self) -> usize {
        self.shape_order.len()
    }

    /// `intersect` through the portable kernels (the AVX2 ones must agree).
    #[cfg(test)]
    pub(crate) fn intersect_portable(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let q = self.prepare(ray, t_max);
        let mut search = Search::new(self, &q, 0.0);
        let shifted = Ray::new(q.o, q.d);
        (self.shape_bvh).closest_portable(&shifted, q.t_max, &mut OnShapes(&mut search));
        let bound = search.best.t;
        (self.tri_bvh).closest_portable(&shifted, bound, &mut OnTriangles(&mut search));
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

    /// The world-space box around every primitive (the automatic camera
    /// frames it); empty for a world with nothing in it.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

/// `Search::occluder` of a triangle: its slot with this bit set; shapes
/// are their index (below `MAX_PRIMITIVES`, far below this bit).
const TRIANGLE_OCCLUDER: u32 = 1 << 31;

/// The state of one query while the BVHs show it their leaves.
struct Search<'a> {
    world: &'a World,
    q: &'a Query,
    best: Closest,
    /// Transmittance so far, its cutoff and, once known, the answer.
    shade: Color,
    cutoff: f32,
    done: Option<Color>,
    /// The primitive whose crossing ended a transmittance query (see
    /// `TRIANGLE_OCCLUDER`).
    occluder: u32,
    /// The f64 line, for the shapes' ball tests (unset when there are no
    /// shapes: triangle-only queries skip its division).
    line: BallLine,
    /// Whether the closest hit's record (`World::finish`) will be built,
    /// so that its material and object ids are worth prefetching.
    record: bool,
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
            occluder: u32::MAX,
            line: if world.shapes.is_empty() {
                BallLine::UNSET
            } else {
                BallLine::new(q.o64, q.d64)
            },
            record: true,
        }
    }
}

/// Leaves of the triangle BVH: blocks of `World::tris`.
struct OnTriangles<'s, 'a>(&'s mut Search<'a>);

impl Visitor for OnTriangles<'_, '_> {
    #[inline(always)]
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
        let s = &mut *self.0;
        s.world
            .test_triangles::<K>(start, count, s.q, &mut s.best, s.record);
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
                s.occluder = TRIANGLE_OCCLUDER | (first + i) as u32;
                return true;
            }
        }
        false
    }
}

/// Leaves of the shape BVH: runs of `World::shape_order`.
struct OnShapes<'s, 'a>(&'s mut Search<'a>);

impl OnShapes<'_, '_> {
    /// Bit `k` set when the line may cross the shape at leaf position
    /// `first + k` (`k < n ≤ BALL_LANES`) on `(0, limit)`; the others surely
    /// have no crossing there and are not looked at.
    #[inline(always)]
    fn candidates(&self, first: usize, n: usize, limit: f64) -> u32 {
        let s = &*self.0;
        let mut mask = s.world.shape_balls.may_cross(first, n, &s.line, 0.0, limit);
        let mut left = mask;
        while left != 0 {
            let k = left.trailing_zeros() as usize;
            left &= left - 1;
            if !self.axis_allows(first + k) {
                mask &= !(1 << k);
            }
        }
        mask
    }

    /// `candidates` of a leaf of one shape, without the lanes.
    #[inline(always)]
    fn may_cross(&self, j: usize, limit: f64) -> bool {
        let s = &*self.0;
        // The shape passed over first: a ray leaving a rod meets one of
        // its pieces in most leaves it reaches at the start.
        if s.q.skip != NO_SHAPE && s.world.shape_order[j] == s.q.skip {
            return false;
        }
        let ball = s.world.shape_balls.ball(j);
        ball.may_cross(s.line.o(), s.line.d(), s.line.inv_dd(), 0.0, limit) && self.axis_allows(j)
    }

    /// The axis test of the shape at leaf position `j` (`Axis::may_cross`,
    /// which passes shapes without an axis).
    #[inline(always)]
    fn axis_allows(&self, j: usize) -> bool {
        let s = &*self.0;
        let w = s.world.shape_balls.ball(j).center - s.line.o();
        s.world.shape_axes[j].may_cross(w, s.line.d())
    }

    /// The leaf's positions in runs of up to `BALL_LANES`.
    #[inline(always)]
    fn runs(start: u32, count: u32) -> impl Iterator<Item = (usize, usize)> {
        let (start, end) = (start as usize, (start + count) as usize);
        (start..end)
            .step_by(BALL_LANES)
            .map(move |first| (first, (end - first).min(BALL_LANES)))
    }

    /// Offers the crossings of the leaf's shapes that the ball tests keep.
    #[inline(always)]
    fn closest_in(&self, first: usize, n: usize, best: &mut Closest) {
        let s = &*self.0;
        let mut mask = self.candidates(first, n, best.limit(s.q.t_max) as f64);
        while mask != 0 {
            let j = first + mask.trailing_zeros() as usize;
            mask &= mask - 1;
            s.world.test_shape(s.world.shape_order[j], s.q, best);
        }
    }

    /// Attenuates `shade` by the leaf's shapes the ball tests keep; the
    /// shape that ends the query, with the answer, when one does.
    #[inline(always)]
    fn attenuate_in(&self, first: usize, n: usize, shade: &mut Color) -> Option<(u32, Color)> {
        let s = &*self.0;
        let mut mask = self.candidates(first, n, s.q.t_max as f64);
        while mask != 0 {
            let j = first + mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let i = s.world.shape_order[j];
            if let Some(done) = s.world.attenuate_shape(i, s.q, s.cutoff, shade) {
                return Some((i, done));
            }
        }
        None
    }
}

impl Visitor for OnShapes<'_, '_> {
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
        let mut best = self.0.best;
        // Most leaves hold one shape: no lanes to fill.
        if count == 1 {
            let (s, j) = (&*self.0, start as usize);
            if self.may_cross(j, best.limit(s.q.t_max) as f64) {
                s.world.test_shape(s.world.shape_order[j], s.q, &mut best);
            }
        } else {
            for (first, n) in Self::runs(start, count) {
                self.closest_in(first, n, &mut best);
            }
        }
        self.0.best = best;
        best.t
    }

    fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool {
        let mut shade = self.0.shade;
        let done = if count == 1 {
            let (s, j) = (&*self.0, start as usize);
            if !self.may_cross(j, s.q.t_max as f64) {
                return false;
            }
            let i = s.world.shape_order[j];
            s.world
                .attenuate_shape(i, s.q, s.cutoff, &mut shade)
                .map(|done| (i, done))
        } else {
            Self::runs(start, count).find_map(|(first, n)| self.attenuate_in(first, n, &mut shade))
        };
        match done {
            Some((i, done)) => {
                self.0.done = Some(done);
                self.0.occluder = i;
                true
            }
            None => {
                self.0.shade = shade;
                false
            }
        }
    }
}

#[cfg(test)]
#[path = "world_leaving_tests.rs"]
mod leaving_tests;

#[cfg(test)]
#[path = "world_acne_tests.rs"]
mod acne_tests;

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

#[cfg(test)]
mod sphere_leaf_tests {
    use super::*;
    use crate::geometry::world_tests::{group, scene_with, sphere, Rng};
    use crate::scene::Node;
    use glam::DMat4;

    /// Overlapping spheres under rotations and uniform scales (still
    /// spheres), half of them glass, and one ellipsoid.
    fn sphere_world(seed: u64, count: usize) -> World {
        let mut rng = Rng::new(seed);
        let mut s = scene_with(vec![]);
        s.materials[1].transmission = Color::new(0.5, 0.5, 0.25);
        let mut nodes: Vec<Node> = (0..count)
            .map(|i| {
                let m = DMat4::from_scale_rotation_translation(
                    DVec3::splat(rng.range(0.5, 2.0)),
                    glam::DQuat::from_axis_angle(rng.unit(), rng.range(0.0, 6.0)),
                    rng.vec(-4.0, 4.0),
                );
                let ball = sphere(rng.vec(-1.0, 1.0), rng.range(0.2, 1.2), (i % 2) as u32);
                group(m, vec![ball])
            })
            .collect();
        let squash = DMat4::from_scale(DVec3::new(1.0, 0.3, 2.0));
        nodes.push(group(squash, vec![sphere(DVec3::ZERO, 1.0, 0)]));
        s.root = Node::group(nodes);
        World::build(&s, 0.0).unwrap()
    }

    #[test]
    fn worlds_of_spheres_get_leaves_of_four_and_mixed_worlds_leaves_of_one() {
        let spheres = sphere_world(3, 40);
        assert_eq!(shape_leaves(&spheres.shapes).block, BALL_LANES);
        let leaves = spheres.shape_bvh.clone().renumber_leaves();
        assert!(
            leaves.iter().any(|&(_, n)| n > 1),
            "some leaves share: {leaves:?}"
        );
        // Spheres below nine in ten of the shapes: one per leaf.
        assert_eq!(shape_leaves(&sphere_world(3, 8).shapes).block, 1);
    }

    #[test]
    fn leaves_of_four_spheres_give_the_brute_force_answers() {
        let w = sphere_world(11, 60);
        let mut rng = Rng::new(5);
        let (mut hits, mut partial) = (0, 0);
        for _ in 0..4000 {
            let o = rng.vec(-9.0, 9.0);
            let d = (rng.vec(-4.0, 4.0) - o).normalize();
            let r = Ray::new(o.as_vec3(), d.as_vec3());
            let t_max = if rng.next() < 0.3 {
                rng.range(1.0, 12.0) as f32
            } else {
                f32::INFINITY
            };
            let fast = w.intersect(&r, t_max);
            assert_eq!(fast, w.intersect_brute_force(&r, t_max), "ray {r:?}");
            assert_eq!(fast, w.intersect_portable(&r, t_max), "portable ray {r:?}");
            hits += fast.is_some() as usize;
            let seg = rng.range(2.0, 20.0) as f32;
            let shade = w.transmittance(&r, seg, 0.0);
            let slow = w.transmittance_brute_force(&r, seg, 0.0);
            assert!(
                (shade - slow).abs().max_element() <= 1e-6,
                "{shade} vs {slow}"
            );
            assert_eq!(shade, w.transmittance_portable(&r, seg, 0.0));
            partial += (shade != Color::ZERO && shade != Color::ONE) as usize;
        }
        assert!(
            hits > 1000 && partial > 100,
            "hits {hits}, partial {partial}"
        );
    }
}

#[cfg(test)]
mod split_tests {
    use super::*;
    use crate::geometry::world_tests::{group, icosphere, scene_with, sphere, triangles, Rng};
    use crate::scene::{Node, Shape};
    use glam::DMat4;

    /// An icosphere mesh beside a sphere, a capped cylinder, a torus and a
    /// polygon under a rotation: every kind of hit `Found` can hold but CSG
    /// (whose record the same `finish` builds).
    fn scene() -> Scene {
        let mut s = scene_with(vec![]);
        let mesh = triangles(&mut s, &icosphere(DVec3::new(2.0, 0.0, 0.0), 1.5, 2), 0);
        let shapes = vec![
            sphere(DVec3::new(-2.0, 1.0, 0.0), 1.0, 1),
            Node::Shape {
                origin: None,
                shape: Shape::Cone {
                    base: DVec3::new(0.0, -2.0, 0.0),
                    base_radius: 0.5,
                    apex: DVec3::new(0.0, -2.0, 2.0),
                    apex_radius: 0.5,
                    capped: true,
                },
                material: 0,
            },
            Node::Shape {
                origin: None,
                shape: Shape::Torus {
                    center: DVec3::new(0.0, 2.5, 0.0),
                    axis: DVec3::Y,
                    ring_radius: 1.0,
                    tube_radius: 0.3,
                },
                material: 0,
            },
            Node::Shape {
                origin: None,
                shape: Shape::Polygon {
                    vertices: vec![
                        DVec3::new(-3.0, -3.0, -1.0),
                        DVec3::new(3.0, -3.0, -1.0),
                        DVec3::new(3.0, 3.0, -1.5),
                    ],
                    normals: None,
                },
                material: 1,
            },
        ];
        let turn = DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.4);
        s.root = Node::group(vec![mesh, group(turn, shapes)]);
        s
    }

    #[test]
    fn closest_hit_then_surface_is_intersect_bit_for_bit() {
        let w = World::build(&scene(), 0.0).unwrap();
        let mut rng = Rng::new(41);
        let (mut triangle_hits, mut shape_hits, mut shifted) = (0, 0, 0);
        for k in 0..20_000 {
            // Near rays, and rays from 1e6 away that `prepare` moves.
            let far = if k % 4 == 0 { 1e6 } else { 8.0 };
            let o = rng.unit() * far * rng.range(0.5, 1.0);
            let target = rng.vec(-3.0, 3.0);
            let ray = Ray::new(o.as_vec3(), (target - o).normalize().as_vec3());
            let t_max = if k % 3 == 0 {
                (o.length() * rng.range(0.8, 1.2)) as f32
            } else {
                f32::INFINITY
            };
            let full = w.intersect(&ray, t_max);
            let lean = w.closest_hit(&ray, t_max);
            assert_eq!(lean.map(|h| h.t.to_bits()), full.map(|s| s.t.to_bits()));
            let Some(hit) = lean else { continue };
            assert_eq!(w.surface(&ray, hit), full, "ray {ray:?} t_max {t_max}");
            match hit.triangle() {
                Some((tri, alpha, beta)) => {
                    triangle_hits += 1;
                    assert!(alpha >= 0.0 && beta >= 0.0 && alpha + beta <= 1.0);
                    let [v1, v2, v3] = w.tris.vertices(tri as usize);
                    let ng = (v2 - v1).cross(v3 - v1).normalize();
                    assert_eq!(full.unwrap().ng, ng);
                }
                None => shape_hits += 1,
            }
            shifted += hit.shifted as usize;
        }
        assert!(
            triangle_hits > 2000 && shape_hits > 5000 && shifted > 1500,
            "{triangle_hits} {shape_hits} {shifted}"
        );
    }
}
