//! Closed and open analytic shapes behind an object-to-world matrix
//! (SPEC 2). Each shape kind is a canonical shape in its own module (unit
//! sphere, cube `[-1,1]³`, frustum along `z ∈ [0,1]`, torus about `z`); the
//! scene's centre, radii and axis go into the matrix, so one f64 object-space
//! path handles rotation, translation and non-uniform scale, and normals
//! come back through the inverse transpose.
//!
//! Shapes report every crossing of the whole line (sorted), so the same
//! answer serves the closest hit, shadow counting and CSG classification.

use super::error::{next_down, next_up, rounded_point_error};
use super::{boxes, cone, sphere, torus, Aabb};
use crate::scene::Shape;
use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};

/// One crossing of a line with a surface: the line parameter and which part
/// of the shape (box face, cone side or cap) it is on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Crossing {
    pub t: f64,
    pub part: u8,
}

/// Up to four crossings (the torus has the most), sorted by `t`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Crossings {
    len: usize,
    items: [Crossing; 4],
}

impl Crossings {
    /// Appends a crossing; a fifth one (only possible by rounding) is
    /// dropped.
    pub fn push(&mut self, t: f64, part: u8) {
        if self.len < self.items.len() {
            self.items[self.len] = Crossing { t, part };
            self.len += 1;
        }
    }

    pub fn as_slice(&self) -> &[Crossing] {
        &self.items[..self.len]
    }

    /// Sorts by `t` in the total order, equal ones kept in push order: what
    /// the standard library's sort does with four items or fewer (an
    /// insertion sort), without its call and its generic loops.
    #[inline(always)]
    fn sort(&mut self) {
        let items = &mut self.items;
        for i in 1..self.len.min(items.len()) {
            let mut j = i;
            while j > 0 && items[j].t.total_cmp(&items[j - 1].t).is_lt() {
                items.swap(j, j - 1);
                j -= 1;
            }
        }
    }

    fn offset(&mut self, dt: f64) {
        for c in &mut self.items[..self.len] {
            c.t += dt;
        }
    }

    /// The two crossings `t0 ≤ t1` of part 0.
    #[inline(always)]
    fn pair(t0: f64, t1: f64) -> Crossings {
        let mut items = [Crossing::default(); 4];
        items[0].t = t0;
        items[1].t = t1;
        Crossings { len: 2, items }
    }
}

/// `object_crossings` of the unit sphere, operation for operation (the
/// same roots bit for bit), written out for similarity spheres, the
/// shapes SPD scenes are made of: `a = d·d` is the `dd` already computed,
/// the two roots come out ordered (the sort of `object_crossings` would
/// only swap them when `t1` precedes `t0` in the total order, which the
/// check below reproduces: `min`/`max` leave that only for zeros of either
/// sign), and the shift is added to each without the generic loops.
#[inline(always)]
fn round_crossings(oc: DVec3, dc: DVec3) -> Crossings {
    let dd = dc.length_squared();
    if dd == 0.0 || !dd.is_finite() {
        return Crossings::default();
    }
    let shift = (DVec3::ZERO - oc).dot(dc) / dd;
    let os = oc + shift * dc;
    let half_b = os.dot(dc);
    let c = os.length_squared() - 1.0;
    let closest = os - (half_b / dd) * dc;
    let disc = dd * (1.0 - closest.length_squared());
    if disc < 0.0 {
        return Crossings::default();
    }
    let q = -(half_b + disc.sqrt().copysign(half_b));
    let (mut t0, mut t1) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        let (r0, r1) = (q / dd, c / q);
        (r0.min(r1), r0.max(r1))
    };
    if t1.total_cmp(&t0).is_lt() {
        std::mem::swap(&mut t0, &mut t1);
    }
    Crossings::pair(t0 + shift, t1 + shift)
}

/// A point on a canonical shape: exact (re-projected) position, outward
/// gradient (any length) and texture coordinate.
pub struct LocalSurface {
    pub p: DVec3,
    pub n: DVec3,
    pub uv: Vec2,
}

/// A point on a solid in world space.
pub struct WorldSurface {
    pub p: Vec3,
    pub ng: Vec3,
    pub uv: Vec2,
    pub p_error: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub enum SolidKind {
    Sphere,
    Box,
    Cone(cone::Frustum),
    Torus(torus::Torus),
}

/// How `crossings` meets a world line, chosen once from the matrix so the
/// common cases skip the full per-ray transform.
#[derive(Clone, Debug)]
enum Placement {
    /// A sphere under a similarity (rotation, reflection, uniform scale and
    /// translation) is still a sphere: the rotation does not matter, so the
    /// line reaches the unit sphere by a shift and one scale. (Solving in
    /// world space instead, on the world radius, measured 50% slower on
    /// SPD shells here, for reasons not pinned down.)
    Round {
        center: DVec3,
        inv_radius: f64,
        /// `1 / inv_radius` (not the matrix's radius: the hit records and
        /// the hull keep what they computed before it was stored).
        radius: f64,
    },
    /// No rotation or shear: object space is a scale and an offset per axis,
    /// which gives bit for bit what the full transform gives (its other
    /// terms are products with exact zeros).
    Aligned { scale: DVec3, offset: DVec3 },
    /// Anything else goes through the full object-space transform.
    General,
}

impl Placement {
    fn of(kind: &SolidKind, to_world: &DMat4, to_object: &DMat4) -> Placement {
        if *kind == SolidKind::Sphere {
            if let Some(radius) = similarity_scale(DMat3::from_mat4(*to_world)) {
                let inv_radius = 1.0 / radius;
                return Placement::Round {
                    center: to_world.w_axis.truncate(),
                    inv_radius,
                    radius: 1.0 / inv_radius,
                };
            }
        }
        let m = DMat3::from_mat4(*to_object);
        let off_diagonal = [
            m.x_axis.y, m.x_axis.z, m.y_axis.x, m.y_axis.z, m.z_axis.x, m.z_axis.y,
        ];
        if off_diagonal.iter().all(|v| *v == 0.0) {
            return Placement::Aligned {
                scale: DVec3::new(m.x_axis.x, m.y_axis.y, m.z_axis.z),
                offset: to_object.w_axis.truncate(),
            };
        }
        Placement::General
    }
}

/// The common length of the columns of `m` when they are orthogonal and of
/// equal length (to rounding), i.e. when `m` is a scaled rotation or
/// reflection.
fn similarity_scale(m: DMat3) -> Option<f64> {
    let gram = m.transpose() * m;
    let scale_sq = m.x_axis.length_squared();
    let tolerance = scale_sq * 1e-12;
    let is_scaled_identity = (0..3).all(|i| {
        (0..3).all(|j| {
            let expected = if i == j { scale_sq } else { 0.0 };
            (gram.col(i)[j] - expected).abs() <= tolerance
        })
    });
    (is_scaled_identity && scale_sq > 0.0).then(|| m.x_axis.length())
}

/// What holds a shape in world space, for rejecting lines cheaply: a ball
/// and, for cones and cylinders, the infinite cylinder about their axis
/// through the ball's centre. The renderer keeps the two parts in separate
/// arrays, so that scenes of spheres walk 32 bytes per shape.
#[derive(Clone, Copy, Debug)]
pub struct Hull {
    pub ball: Ball,
    pub axis: Axis,
}

#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Ball {
    pub center: DVec3,
    pub radius: f64,
}

/// Most pieces `Solid::pieces` cuts a frustum into.
pub const MAX_PIECES: usize = 8;
/// What one more BVH reference costs, relative to the boxes' area.
const PIECE_COST: f64 = 0.25;

/// A unit axis and a radius about it; an infinite radius for none.
#[derive(Clone, Copy, Debug)]
pub struct Axis {
    pub dir: DVec3,
    pub radius: f64,
}

/// Both radii are padded by `1e-9` of themselves plus `1e-12` of the
/// distance to the line's origin (`w` is the ball's centre minus that
/// origin): about a thousand times the rounding of these tests and of the
/// crossings themselves (a few ulps of `|t| + size/|d|`), so a rejection
/// holds for the rounded crossings too, not only the exact ones.
#[inline]
fn padded(radius: f64, w: DVec3) -> f64 {
    radius * (1.0 + 1e-9) + 1e-12 * (w.x.abs() + w.y.abs() + w.z.abs())
}

impl Hull {
    /// Holds everything: lines are never rejected.
    pub const EVERYWHERE: Hull = Hull::ball(DVec3::ZERO, f64::INFINITY);

    pub const fn ball(center: DVec3, radius: f64) -> Hull {
        Hull {
            ball: Ball { center, radius },
            axis: Axis::NONE,
        }
    }

    /// `false` only when the line `o + t·d` (`inv_dd = 1 / d·d`) surely has
    /// no crossing with the shape inside with `lo < t < hi` (see `Ball` and
    /// `Axis`); then the shape's `crossings` report nothing in the range
    /// either, so callers may skip them. (The world keeps balls and axes in
    /// arrays of their own and tests the two parts itself, like this.)
    #[inline]
    pub fn may_cross(&self, o: DVec3, d: DVec3, inv_dd: f64, lo: f64, hi: f64) -> bool {
        self.ball.may_cross(o, d, inv_dd, lo, hi) && self.axis.may_cross(self.ball.center - o, d)
    }
}

impl Ball {
    /// `false` when the line `o + t·d` misses the (padded) ball or meets it
    /// only outside `lo < t < hi`.
    #[inline]
    pub fn may_cross(&self, o: DVec3, d: DVec3, inv_dd: f64, lo: f64, hi: f64) -> bool {
        let w = self.center - o;
        let r = padded(self.radius, w);
        let t_center = w.dot(d) * inv_dd;
        let miss_sq = w.cross(d).length_squared() * inv_dd;
        // Half the chord, squared, in units of `t`.
        let half_sq = (r * r - miss_sq) * inv_dd;
        let misses = half_sq < 0.0;
        let beyond = t_center > hi && (t_center - hi) * (t_center - hi) > half_sq;
        let before = t_center < lo && (lo - t_center) * (lo - t_center) > half_sq;
        // Any NaN (an infinite ball, a zero direction) makes all three false.
        !(misses || beyond || before)
    }
}

impl Axis {
    pub const NONE: Axis = Axis {
        dir: DVec3::Z,
        radius: f64::INFINITY,
    };

    /// `false` when the line `o + t·d` passes farther than the (padded)
    /// radius from the axis through `o + w`.
    #[inline]
    pub fn may_cross(&self, w: DVec3, d: DVec3) -> bool {
        if !self.radius.is_finite() {
            return true;
        }
        // Distance between the line and the axis: |w·m| / |m|; parallel
        // lines (m = 0) are never rejected.
        let m = d.cross(self.dir);
        let r = padded(self.radius, w);
        let wm = w.dot(m);
        wm * wm <= r * r * m.length_squared()
    }
}

/// The unit world axis and the common scale of `x` and `y` when `m` maps
/// canonical circles about `z` onto circles about its `z` column (its `x`
/// and `y` columns orthogonal, of equal length, and orthogonal to `z`), to
/// rounding.
fn round_about_z(m: DMat3) -> Option<(DVec3, f64)> {
    let (x, y, z) = (m.x_axis, m.y_axis, m.z_axis);
    let scale_sq = x.length_squared();
    let tolerance = 1e-12;
    let unit_z = z.try_normalize()?;
    let orthogonal = |a: DVec3, b: DVec3| a.dot(b).abs() <= tolerance * a.length() * b.length();
    let round = (y.length_squared() - scale_sq).abs() <= tolerance * scale_sq
        && orthogonal(x, y)
        && orthogonal(x, z)
        && orthogonal(y, z);
    (round && scale_sq > 0.0).then(|| (unit_z, scale_sq.sqrt()))
}

#[derive(Clone, Debug)]
pub struct Solid {
    pub kind: SolidKind,
    pub material: u32,
    placement: Placement,
    to_world: DMat4,
    to_object: DMat4,
    /// World-space diagonal of the bounds, for error bounds near the origin.
    size: f64,
    /// A world hull around the solid, for rejecting lines cheaply before
    /// `crossings`.
    hull: Hull,
}

impl Solid {
    /// `shape` under `matrix`; `None` for polygons and for shapes whose
    /// matrix collapses them (zero radius or size, singular transform):
    /// those cover no area and are left out.
    pub fn from_shape(shape: &Shape, matrix: DMat4, material: u32) -> Option<Solid> {
        let (kind, local) = match shape {
            Shape::Sphere { center, radius } => (
                SolidKind::Sphere,
                DMat4::from_translation(*center) * DMat4::from_scale(DVec3::splat(*radius)),
            ),
            Shape::Box { center, size } => (
                SolidKind::Box,
                DMat4::from_translation(*center) * DMat4::from_scale(*size * 0.5),
            ),
            Shape::Cone {
                base,
                base_radius,
                apex,
                apex_radius,
                capped,
            } => {
                let (frustum, local) =
                    cone::Frustum::placed(*base, *base_radius, *apex, *apex_radius, *capped)?;
                (SolidKind::Cone(frustum), local)
            }
            Shape::Torus {
                center,
                axis,
                ring_radius,
                tube_radius,
            } => {
                let (t, local) = torus::Torus::placed(*center, *axis, *ring_radius, *tube_radius)?;
                (SolidKind::Torus(t), local)
            }
            Shape::Polygon { .. } => return None,
        };
        Solid::new(kind, matrix * local, material)
    }

    pub fn new(kind: SolidKind, to_world: DMat4, material: u32) -> Option<Solid> {
        let det = to_world.determinant();
        let scale = DMat3::from_mat4(to_world)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if !det.is_finite() || det.abs() <= (scale * 1e-12).powi(3) || !to_world.is_finite() {
            return None;
        }
        let to_object = to_world.inverse();
        let mut solid = Solid {
            placement: Placement::of(&kind, &to_world, &to_object),
            kind,
            material,
            to_world,
            to_object,
            size: 0.0,
            hull: Hull::EVERYWHERE,
        };
        let (lo, hi) = solid.world_bounds();
        solid.size = (hi - lo).length();
        solid.hull = solid.world_hull();
        Some(solid)
    }

    /// The sphere itself for similarity spheres; otherwise the ball about
    /// the centre of the canonical bounds through their farthest corner,
    /// and for cones whose cross-sections stay circles the cylinder about
    /// their axis.
    /// Tori keep an infinite ball (no rejection): their quartic's roots are
    /// not held to the few-ulp accuracy `may_cross` relies on.
    fn world_hull(&self) -> Hull {
        if let Placement::Round { center, radius, .. } = self.placement {
            return Hull::ball(center, radius);
        }
        if matches!(self.kind, SolidKind::Torus(_)) {
            return Hull::EVERYWHERE;
        }
        let ball = self.ball_about(self.local_bounds());
        let mut hull = Hull::ball(ball.center, ball.radius);
        if let SolidKind::Cone(f) = &self.kind {
            if let Some((axis, scale)) = round_about_z(DMat3::from_mat4(self.to_world)) {
                hull.axis = Axis {
                    dir: axis,
                    radius: f.r0.max(f.r1) * scale,
                };
            }
        }
        hull
    }

    /// The world hull around the solid, for `Hull::may_cross`.
    pub fn hull(&self) -> Hull {
        self.hull
    }

    /// A sphere under a similarity: its ball is the sphere itself.
    pub fn is_round_sphere(&self) -> bool {
        matches!(self.placement, Placement::Round { .. })
    }

    /// Every kind but the torus bounds a convex volume (an open frustum is
    /// part of the boundary of one).
    pub fn is_convex(&self) -> bool {
        !matches!(self.kind, SolidKind::Torus(_))
    }

    pub fn is_closed(&self) -> bool {
        match &self.kind {
            SolidKind::Cone(f) => f.capped,
            _ => true,
        }
    }

    fn local_bounds(&self) -> (DVec3, DVec3) {
        match &self.kind {
            SolidKind::Sphere | SolidKind::Box => (DVec3::splat(-1.0), DVec3::splat(1.0)),
            SolidKind::Cone(f) => f.bounds(),
            SolidKind::Torus(t) => t.bounds(),
        }
    }

    fn world_bounds(&self) -> (DVec3, DVec3) {
        let (lo, hi) = self.local_bounds();
        let mut wlo = DVec3::INFINITY;
        let mut whi = DVec3::NEG_INFINITY;
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let w = self.to_world.transform_point3(corner);
            wlo = wlo.min(w);
            whi = whi.max(w);
        }
        (wlo, whi)
    }

    /// World bounds, rounded outward to f32: the box about the canonical
    /// bounds' corners (what the world's bounds, and so `World::prepare`,
    /// are made of).
    pub fn bounds(&self) -> Aabb {
        self.rounded_out(self.world_bounds())
    }

    /// Bounds as tight as the shape allows, for the BVH: an ellipsoid's
    /// and a frustum's own extent (the box of its two end discs) rather
    /// than the box of their transformed canonical corners, which is up to
    /// √2 wider across the axis of a slanted cylinder; other kinds as
    /// `bounds`. Never larger than `bounds`.
    pub fn tight_bounds(&self) -> Aabb {
        let (lo, hi) = self.world_bounds();
        let (tight_lo, tight_hi) = match &self.kind {
            SolidKind::Sphere => self.ellipse_extent(DVec3::ZERO, 1.0, true),
            SolidKind::Cone(f) => return self.slice_bounds(f, 0.0, 1.0),
            SolidKind::Box | SolidKind::Torus(_) => (lo, hi),
        };
        self.rounded_out((tight_lo.max(lo), tight_hi.min(hi)))
    }

    /// The parts the BVH holds this solid as, each a box and a ball that
    /// together hold every point of the solid inside the box. A frustum
    /// whose axis is slanted to the world's axes has a box far larger than
    /// itself (a thin rod at 45° fills a fraction of it); cut across its
    /// axis into `n` equal slices, each slice's box hugs the rod more
    /// closely. `n` (up to `MAX_PIECES`) grows while the slices' summed box
    /// area, the chance a ray meets one, falls by more than the
    /// `PIECE_COST` each extra BVH reference costs. Every other solid is one
    /// part: its `tight_bounds` and its hull's ball.
    pub fn pieces(&self) -> Vec<(Aabb, Ball)> {
        let whole = vec![(self.tight_bounds(), self.hull.ball)];
        let SolidKind::Cone(f) = &self.kind else {
            return whole;
        };
        if !self.hull.ball.radius.is_finite() {
            return whole;
        }
        let slices =
            |n: usize| (0..n).map(move |k| (k as f64 / n as f64, (k + 1) as f64 / n as f64));
        let cost = |n: usize| {
            let area: f64 = slices(n)
                .map(|(z0, z1)| {
                    let (lo, hi) = self.slice_extent(f, z0, z1);
                    let e = hi - lo;
                    e.x * e.y + e.y * e.z + e.z * e.x
                })
                .sum();
            area * (1.0 + PIECE_COST * (n - 1) as f64)
        };
        let (mut n, mut least) = (1, cost(1));
        while n < MAX_PIECES {
            let next = cost(n + 1);
            if next >= least {
                break;
            }
            (n, least) = (n + 1, next);
        }
        if n == 1 {
            return whole;
        }
        let (lo, hi) = self.local_bounds();
        slices(n)
            .map(|(z0, z1)| {
                let slab = (DVec3::new(lo.x, lo.y, z0), DVec3::new(hi.x, hi.y, z1));
                (self.slice_bounds(f, z0, z1), self.ball_about(slab))
            })
            .collect()
    }

    /// The world box of the frustum's slice between canonical heights `z0`
    /// and `z1`, rounded out like `tight_bounds`.
    fn slice_bounds(&self, f: &cone::Frustum, z0: f64, z1: f64) -> Aabb {
        let (lo, hi) = self.world_bounds();
        let (slice_lo, slice_hi) = self.slice_extent(f, z0, z1);
        self.rounded_out((slice_lo.max(lo), slice_hi.min(hi)))
    }

    /// The box of the slice's two end discs, which holds the slice (the
    /// convex hull of those discs).
    fn slice_extent(&self, f: &cone::Frustum, z0: f64, z1: f64) -> (DVec3, DVec3) {
        let disc = |z: f64| self.ellipse_extent(DVec3::new(0.0, 0.0, z), f.radius_at(z), false);
        let ((lo0, hi0), (lo1, hi1)) = (disc(z0), disc(z1));
        (lo0.min(lo1), hi0.max(hi1))
    }

    /// The world ball about the canonical box `lo..hi`: its centre's image,
    /// through the farthest image of a corner (a parallelepiped's farthest
    /// point from its centre is a corner).
    fn ball_about(&self, (lo, hi): (DVec3, DVec3)) -> Ball {
        let center = self.to_world.transform_point3((lo + hi) * 0.5);
        let radius = (0..8)
            .map(|i| {
                let corner = DVec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                (self.to_world.transform_point3(corner) - center).length()
            })
            .fold(0.0, f64::max);
        Ball { center, radius }
    }

    /// The world box of the canonical circle (or, `with_z`, sphere) of
    /// `radius` about the canonical `centre` in the `x, y` plane: each axis
    /// reaches `radius` times the length of its row of the linear part.
    fn ellipse_extent(&self, centre: DVec3, radius: f64, with_z: bool) -> (DVec3, DVec3) {
        let m = DMat3::from_mat4(self.to_world).transpose();
        let z = if with_z { 1.0 } else { 0.0 };
        let reach = |row: DVec3| radius * (row * DVec3::new(1.0, 1.0, z)).length();
        let extent = DVec3::new(reach(m.x_axis), reach(m.y_axis), reach(m.z_axis));
        let c = self.to_world.transform_point3(centre);
        (c - extent, c + extent)
    }

    fn rounded_out(&self, (lo, hi): (DVec3, DVec3)) -> Aabb {
        let pad = self.size * 1e-9;
        let down = |v: f64| next_down((v - pad) as f32);
        let up = |v: f64| next_up((v + pad) as f32);
        Aabb {
            min: Vec3::new(down(lo.x), down(lo.y), down(lo.z)),
            max: Vec3::new(up(hi.x), up(hi.y), up(hi.z)),
        }
    }

    /// Every crossing of the world line `o + t·d`, sorted. The line is first
    /// taken to object space (by the cheapest map `placement` allows) and
    /// its origin moved to the point nearest the shape's centre, so the root
    /// finders work on numbers of the shape's own size however far away the
    /// ray starts. Neither step changes what `t` means.
    #[inline]
    pub fn crossings(&self, o: DVec3, d: DVec3) -> Crossings {
        match self.placement {
            Placement::Round {
                center, inv_radius, ..
            } => round_crossings((o - center) * inv_radius, d * inv_radius),
            Placement::Aligned { scale, offset } => {
                self.object_crossings(o * scale + offset, d * scale)
            }
            Placement::General => self.object_crossings(
                self.to_object.transform_point3(o),
                self.to_object.transform_vector3(d),
            ),
        }
    }

    /// Every crossing of the object-space line `oc + t·dc`, sorted.
    fn object_crossings(&self, oc: DVec3, dc: DVec3) -> Crossings {
        let dd = dc.length_squared();
        let mut out = Crossings::default();
        if dd == 0.0 || !dd.is_finite() {
            return out;
        }
        let shift = (self.local_center() - oc).dot(dc) / dd;
        let os = oc + shift * dc;
        match &self.kind {
            SolidKind::Sphere => sphere::crossings(os, dc, &mut out),
            SolidKind::Box => boxes::crossings(os, dc, &mut out),
            SolidKind::Cone(f) => f.crossings(os, dc, &mut out),
            SolidKind::Torus(t) => t.crossings(os, dc, &mut out),
        }
        out.sort();
        out.offset(shift);
        out
    }

    #[cfg(test)]
    fn general_crossings(&self, o: DVec3, d: DVec3) -> Crossings {
        self.object_crossings(
            self.to_object.transform_point3(o),
            self.to_object.transform_vector3(d),
        )
    }

    fn local_center(&self) -> DVec3 {
        match &self.kind {
            SolidKind::Cone(_) => DVec3::new(0.0, 0.0, 0.5),
            _ => DVec3::ZERO,
        }
    }

    /// The world-space surface point of crossing `c` of the line `o + t·d`;
    /// its texture coordinate only `with_uv` (zero otherwise).
    pub fn surface(&self, o: DVec3, d: DVec3, c: Crossing, with_uv: bool) -> WorldSurface {
        if let (Placement::Round { center, radius, .. }, false) = (&self.placement, with_uv) {
            return self.round_surface(*center, *radius, o + c.t * d);
        }
        let oc = self.to_object.transform_point3(o);
        let dc = self.to_object.transform_vector3(d);
        let approx = oc + c.t * dc;
        let local = match &self.kind {
            SolidKind::Sphere => sphere::surface(approx, with_uv),
            SolidKind::Box => boxes::surface(approx, c.part),
            SolidKind::Cone(f) => f.surface(approx, c.part, with_uv),
            SolidKind::Torus(t) => t.surface(approx, with_uv),
        };
        let p = self.to_world.transform_point3(local.p);
        // The inverse transpose is built per hit rather than stored, to keep
        // `Solid` (walked by every ray) small.
        let normal_to_world = DMat3::from_mat4(self.to_object).transpose();
        let ng = (normal_to_world * local.n).normalize_or(DVec3::Z);
        WorldSurface {
            p: p.as_vec3(),
            ng: ng.as_vec3(),
            uv: local.uv,
            p_error: rounded_point_error(p, self.size),
        }
    }
}

impl Solid {
    /// `surface` of a similarity sphere without its texture coordinate:
    /// the rotation of its matrix does not move any point of it, so the
    /// point is re-projected in world space and the normal is the unit
    /// radius through it (the matrices' dozens of products are skipped).
    fn round_surface(&self, center: DVec3, radius: f64, approx: DVec3) -> WorldSurface {
        let n = (approx - center).normalize_or(DVec3::Y);
        let p = center + radius * n;
        WorldSurface {
            p: p.as_vec3(),
            ng: n.as_vec3(),
            uv: Vec2::ZERO,
            p_error: rounded_point_error(p, self.size),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::world_tests::Rng;

    /// A line from 30 units away through a random point of the solid's box.
    fn line_through_bounds(rng: &mut Rng, solid: &Solid) -> (DVec3, DVec3) {
        let b = solid.bounds();
        let target = b.min.as_dvec3() + (b.max - b.min).as_dvec3() * rng.vec(0.0, 1.0);
        let o = target + rng.unit() * 30.0;
        (o, (target - o).normalize())
    }

    /// Distance-like residual of a canonical point from the canonical shape.
    fn residual(kind: &SolidKind, p: DVec3) -> f64 {
        match kind {
            SolidKind::Sphere => (p.length() - 1.0).abs(),
            SolidKind::Box => (p.abs().max_element() - 1.0).abs(),
            SolidKind::Cone(f) => {
                let r = (p.x * p.x + p.y * p.y).sqrt();
                let side =
                    (r - (f.r0 + (f.r1 - f.r0) * p.z)).abs() + (p.z.clamp(0.0, 1.0) - p.z).abs();
                let cap = |z: f64, rad: f64| (p.z - z).abs() + (r - r.min(rad));
                side.min(cap(0.0, f.r0)).min(cap(1.0, f.r1))
            }
            SolidKind::Torus(t) => {
                let ring = (p.x * p.x + p.y * p.y).sqrt() - t.ring;
                ((ring * ring + p.z * p.z).sqrt() - t.tube).abs()
            }
        }
    }

    fn random_solid(rng: &mut Rng, kind: usize) -> Solid {
        let shape = match kind {
            0 => Shape::Sphere {
                center: rng.vec(-1.0, 1.0),
                radius: rng.range(0.2, 2.0),
            },
            1 => Shape::Box {
                center: rng.vec(-1.0, 1.0),
                size: rng.vec(0.1, 3.0),
            },
            2 | 3 => Shape::Cone {
                base: rng.vec(-1.0, 1.0),
                base_radius: rng.range(0.0, 1.0),
                apex: rng.vec(-1.0, 1.0),
                apex_radius: rng.range(0.05, 1.0),
                capped: kind == 2,
            },
            _ => Shape::Torus {
                center: rng.vec(-1.0, 1.0),
                axis: rng.unit(),
                ring_radius: rng.range(0.5, 2.0),
                tube_radius: rng.range(0.05, 0.6),
            },
        };
        let m = DMat4::from_translation(rng.vec(-5.0, 5.0))
            * DMat4::from_axis_angle(rng.unit(), rng.range(0.0, 6.0))
            * DMat4::from_scale(rng.vec(0.3, 3.0));
        Solid::from_shape(&shape, m, 0).expect("non-degenerate")
    }

    #[test]
    fn every_crossing_lies_on_the_surface_under_random_transforms() {
        let mut rng = Rng::new(2024);
        for kind in 0..5 {
            let mut found = 0;
            for _ in 0..400 {
                let solid = random_solid(&mut rng, kind);
                let (o, d) = line_through_bounds(&mut rng, &solid);
                let crossings = solid.crossings(o, d);
                let c = crossings.as_slice();
                assert!(
                    !solid.is_closed() || c.len().is_multiple_of(2),
                    "odd crossings of a closed shape"
                );
                assert!(c.windows(2).all(|w| w[0].t <= w[1].t));
                for x in c {
                    let on_line = o + x.t * d;
                    let local = solid.to_object.transform_point3(on_line);
                    assert!(residual(&solid.kind, local) < 1e-9, "kind {kind}: {local}");
                    let w = solid.surface(o, d, *x, true);
                    assert!((w.p.as_dvec3() - on_line).length() < 1e-5, "kind {kind}");
                    assert!((w.ng.length() - 1.0).abs() < 1e-6);
                    found += 1;
                }
            }
            assert!(found > 100, "kind {kind}: only {found} crossings");
        }
    }

    #[test]
    fn closed_shapes_have_outward_normals() {
        let mut rng = Rng::new(7);
        for kind in [0, 1, 2, 4] {
            for _ in 0..200 {
                let solid = random_solid(&mut rng, kind);
                let (o, d) = line_through_bounds(&mut rng, &solid);
                let crossings = solid.crossings(o, d);
                for (i, x) in crossings.as_slice().iter().enumerate() {
                    let ng = solid.surface(o, d, *x, false).ng.as_dvec3();
                    // Entries face the ray, exits face away from it.
                    let entering = i % 2 == 0;
                    let facing = ng.dot(d);
                    assert!(
                        facing.abs() < 1e-9 || (facing < 0.0) == entering,
                        "kind {kind}"
                    );
                }
            }
        }
    }

    /// The largest relative difference between two crossing lists, which
    /// must have the same length and parts.
    fn relative_difference(a: &Crossings, b: &Crossings, scale: f64) -> f64 {
        assert_eq!(a.as_slice().len(), b.as_slice().len());
        let pairs = a.as_slice().iter().zip(b.as_slice());
        pairs.fold(0.0, |worst, (x, y)| {
            assert_eq!(x.part, y.part);
            worst.max((x.t - y.t).abs() / (x.t.abs().max(y.t.abs()) + scale))
        })
    }

    #[test]
    fn round_spheres_match_the_general_path() {
        let mut rng = Rng::new(99);
        let mut compared = 0;
        for _ in 0..2000 {
            let radius = rng.range(0.01, 50.0);
            let shape = Shape::Sphere {
                center: rng.vec(-10.0, 10.0),
                radius: rng.range(0.1, 3.0),
            };
            let flip = if rng.range(0.0, 1.0) < 0.2 { -1.0 } else { 1.0 };
            let m = DMat4::from_translation(rng.vec(-100.0, 100.0))
                * DMat4::from_axis_angle(rng.unit(), rng.range(0.0, 6.0))
                * DMat4::from_scale(DVec3::new(flip, 1.0, 1.0) * radius);
            let solid = Solid::from_shape(&shape, m, 0).expect("non-degenerate");
            assert!(matches!(solid.placement, Placement::Round { .. }));
            let b = solid.bounds();
            let target = b.min.as_dvec3() + (b.max - b.min).as_dvec3() * rng.vec(0.0, 1.0);
            let o = target + rng.unit() * rng.range(0.0, 1000.0);
            let d = (target - o).normalize_or(DVec3::X) * rng.range(0.1, 10.0);
            let fast = solid.crossings(o, d);
            let general = solid.general_crossings(o, d);
            // Relative to the line parameter plus the sphere's size in `t`
            // units, so roots near t = 0 are held to the same few ulps.
            let scale = (b.max - b.min).as_dvec3().length() / d.length();
            let diff = relative_difference(&fast, &general, scale);
            assert!(
                diff < 16.0 * f64::EPSILON,
                "{diff:e}: {fast:?} vs {general:?}"
            );
            compared += fast.as_slice().len();
        }
        assert!(compared > 1500, "only {compared} crossings compared");
    }

    /// Crossing lists equal bit for bit (signs of zero and NaNs included).
    fn same_bits(a: &Crossings, b: &Crossings) -> bool {
        let bits = |c: &Crossings| -> Vec<(u64, u8)> {
            c.as_slice()
                .iter()
                .map(|x| (x.t.to_bits(), x.part))
                .collect()
        };
        bits(a) == bits(b)
    }

    #[test]
    fn the_sort_is_the_standard_librarys_with_ties_in_push_order() {
        let mut rng = Rng::new(12);
        let values = [0.0, -0.0, 1.0, -1.0, 2.5, f64::NAN, f64::INFINITY];
        for _ in 0..5000 {
            let mut c = Crossings::default();
            for part in 0..rng.range(0.0, 4.99) as u8 {
                c.push(values[rng.range(0.0, 6.99) as usize], part);
            }
            let mut expected = c.as_slice().to_vec();
            expected.sort_unstable_by(|a, b| a.t.total_cmp(&b.t));
            c.sort();
            let bits = |s: &[Crossing]| -> Vec<(u64, u8)> {
                s.iter().map(|x| (x.t.to_bits(), x.part)).collect()
            };
            assert_eq!(bits(c.as_slice()), bits(&expected));
        }
    }

    #[test]
    fn round_crossings_are_the_generic_sphere_crossings_bit_for_bit() {
        let mut rng = Rng::new(404);
        let mut crossed = 0;
        for i in 0..20000 {
            let solid = similar_solid(&mut rng, 0);
            let Placement::Round {
                center, inv_radius, ..
            } = solid.placement
            else {
                unreachable!("similar_solid makes round spheres");
            };
            let (o, d) = match i % 4 {
                0 => grazing_line(&mut rng, &solid),
                1 => (center + rng.unit() * rng.range(0.0, 1e6), rng.unit()),
                // From the centre itself, and with a zero direction.
                2 => (center, rng.unit() * rng.range(1e-3, 1e3)),
                _ if i % 8 == 3 => (rng.vec(-50.0, 50.0), DVec3::ZERO),
                _ => line_through_bounds(&mut rng, &solid),
            };
            let fast = solid.crossings(o, d);
            let generic = solid.object_crossings((o - center) * inv_radius, d * inv_radius);
            assert!(same_bits(&fast, &generic), "{fast:?} vs {generic:?}");
            crossed += fast.as_slice().len();
        }
        assert!(crossed > 10000, "only {crossed} crossings");
    }

    #[test]
    fn only_similarity_spheres_take_the_round_path() {
        let sphere = Shape::Sphere {
            center: DVec3::ONE,
            radius: 2.0,
        };
        let ellipsoid = DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0));
        let solid = Solid::from_shape(&sphere, ellipsoid, 0).expect("non-degenerate");
        assert!(matches!(solid.placement, Placement::Aligned { .. }));
        let sheared = DMat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ]);
        let solid = Solid::from_shape(&sphere, sheared, 0).expect("non-degenerate");
        assert!(matches!(solid.placement, Placement::General));
        let cube = Shape::Box {
            center: DVec3::ONE,
            size: DVec3::new(1.0, 2.0, 3.0),
        };
        let rotated = DMat4::from_rotation_z(0.3);
        let solid = Solid::from_shape(&cube, rotated, 0).expect("non-degenerate");
        assert!(matches!(solid.placement, Placement::General));
    }

    #[test]
    fn aligned_boxes_match_the_general_path_exactly() {
        let mut rng = Rng::new(5);
        for _ in 0..500 {
            let shape = Shape::Box {
                center: rng.vec(-10.0, 10.0),
                size: rng.vec(0.1, 3.0),
            };
            let m = DMat4::from_translation(rng.vec(-100.0, 100.0))
                * DMat4::from_scale(rng.vec(0.3, 3.0));
            let solid = Solid::from_shape(&shape, m, 0).expect("non-degenerate");
            assert!(matches!(solid.placement, Placement::Aligned { .. }));
            let b = solid.bounds();
            let target = b.min.as_dvec3() + (b.max - b.min).as_dvec3() * rng.vec(0.0, 1.0);
            let o = target + rng.unit() * 30.0;
            let d = (target - o).normalize();
            let fast = solid.crossings(o, d);
            let general = solid.general_crossings(o, d);
            assert_eq!(fast.as_slice(), general.as_slice());
        }
    }

    fn may_cross(solid: &Solid, o: DVec3, d: DVec3, lo: f64, hi: f64) -> bool {
        solid
            .hull()
            .may_cross(o, d, 1.0 / d.length_squared(), lo, hi)
    }

    /// A sphere or cone under a similarity, whose hull is tight: the
    /// sphere itself, the cone's axis cylinder.
    fn similar_solid(rng: &mut Rng, kind: usize) -> Solid {
        let shape = if kind == 0 {
            Shape::Sphere {
                center: rng.vec(-1.0, 1.0),
                radius: rng.range(0.01, 2.0),
            }
        } else {
            Shape::Cone {
                base: rng.vec(-1.0, 1.0),
                base_radius: rng.range(0.0, 0.3),
                apex: rng.vec(-1.0, 1.0),
                apex_radius: rng.range(0.05, 0.3),
                capped: kind == 2,
            }
        };
        let m = DMat4::from_translation(rng.vec(-50.0, 50.0))
            * DMat4::from_axis_angle(rng.unit(), rng.range(0.0, 6.0))
            * DMat4::from_scale(DVec3::splat(rng.range(0.5, 2.0)));
        let solid = Solid::from_shape(&shape, m, 0).expect("non-degenerate");
        assert!(kind != 0 || matches!(solid.placement, Placement::Round { .. }));
        assert!(kind == 0 || solid.hull().axis.radius.is_finite());
        solid
    }

    /// A line tangent to the hull's cylinder (or ball) give or take a
    /// relative `1e-12 .. 1e-4` of its radius, either side.
    fn grazing_line(rng: &mut Rng, solid: &Solid) -> (DVec3, DVec3) {
        let h = solid.hull();
        let (axis, radius) = if h.axis.radius.is_finite() {
            (h.axis.dir, h.axis.radius)
        } else {
            (rng.unit(), h.ball.radius)
        };
        let (u, v) = axis.any_orthonormal_pair();
        let side = if rng.range(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
        let off = 1.0 + side * 10f64.powf(rng.range(-12.0, -4.0));
        let along = axis * rng.range(-0.5, 0.5) * h.ball.radius;
        let touch = h.ball.center + along + u * radius * off;
        let d = (v + axis * rng.range(-0.3, 0.3)).normalize();
        (touch - d * rng.range(1.0, 40.0), d)
    }

    #[test]
    fn rejected_lines_have_no_crossing_in_range() {
        let mut rng = Rng::new(31);
        let mut rejected = 0;
        for i in 0..30000 {
            let kind = i % 5;
            let solid = match i % 2 {
                0 if kind < 4 => similar_solid(&mut rng, kind),
                _ => random_solid(&mut rng, kind),
            };
            let (o, d) = match i % 3 {
                0 => grazing_line(&mut rng, &solid),
                _ => line_through_bounds(&mut rng, &solid),
            };
            let (lo, hi) = (rng.range(-5.0, 40.0), rng.range(0.0, 60.0));
            if !may_cross(&solid, o, d, lo, hi) {
                rejected += 1;
                let c = solid.crossings(o, d);
                assert!(
                    c.as_slice().iter().all(|c| !(c.t > lo && c.t < hi)),
                    "kind {kind}: {c:?} in ({lo}, {hi})"
                );
            }
        }
        assert!(rejected > 8000, "only {rejected} rejected");
    }

    #[test]
    fn tight_bounds_hold_every_crossing_inside_the_corner_bounds() {
        let mut rng = Rng::new(77);
        let mut crossings = 0;
        for i in 0..4000 {
            let solid = random_solid(&mut rng, i % 5);
            let (tight, loose) = (solid.tight_bounds(), solid.bounds());
            assert!(tight.min.cmpge(loose.min).all() && tight.max.cmple(loose.max).all());
            let (o, d) = line_through_bounds(&mut rng, &solid);
            for c in solid.crossings(o, d).as_slice() {
                let p = (o + c.t * d).as_vec3();
                assert!(
                    p.cmpge(tight.min).all() && p.cmple(tight.max).all(),
                    "kind {}: {p} outside {tight:?}",
                    i % 5
                );
                crossings += 1;
            }
        }
        assert!(crossings > 2000, "{crossings}");
    }

    #[test]
    fn a_slanted_cylinder_is_bounded_by_its_end_discs() {
        // Radius 0.1 along (1, 1, 0)/√2, length 2: each disc reaches
        // 0.1/√2 along x and y and 0.1 along z.
        let end = DVec3::new(1.0, 1.0, 0.0) * std::f64::consts::SQRT_2;
        let rod = Shape::Cone {
            base: DVec3::ZERO,
            base_radius: 0.1,
            apex: end,
            apex_radius: 0.1,
            capped: false,
        };
        let solid = Solid::from_shape(&rod, DMat4::IDENTITY, 0).expect("non-degenerate");
        let b = solid.tight_bounds();
        let r = 0.1 / std::f64::consts::SQRT_2;
        let expected_min = DVec3::new(-r, -r, -0.1);
        let expected_max = DVec3::new(end.x + r, end.y + r, 0.1);
        assert!(
            (b.min.as_dvec3() - expected_min).abs().max_element() < 1e-6,
            "{b:?}"
        );
        assert!(
            (b.max.as_dvec3() - expected_max).abs().max_element() < 1e-6,
            "{b:?}"
        );
        // The corner box is wider across the axis.
        let corners = solid.bounds();
        assert!(
            corners.min.z < -0.1 - 1e-3 || (corners.min.x as f64) < -r - 1e-3,
            "{corners:?}"
        );
    }

    /// A thin rod of random length and direction, sometimes along an axis.
    fn random_rod(rng: &mut Rng) -> Solid {
        let dir = match (rng.next() * 4.0) as usize {
            0 => DVec3::Y,
            _ => rng.unit(),
        };
        let base = rng.vec(-3.0, 3.0);
        let rod = Shape::Cone {
            base,
            base_radius: rng.range(0.02, 0.2),
            apex: base + dir * rng.range(1.0, 6.0),
            apex_radius: rng.range(0.02, 0.2),
            capped: rng.next() < 0.5,
        };
        Solid::from_shape(&rod, DMat4::IDENTITY, 0).expect("non-degenerate")
    }

    #[test]
    fn every_crossing_lies_in_the_box_and_ball_of_one_of_its_pieces() {
        let mut rng = Rng::new(91);
        let (mut crossings, mut cut) = (0, 0);
        for i in 0..4000 {
            let solid = if i % 2 == 0 {
                random_rod(&mut rng)
            } else {
                random_solid(&mut rng, i % 5)
            };
            let pieces = solid.pieces();
            assert!((1..=MAX_PIECES).contains(&pieces.len()));
            cut += (pieces.len() > 1) as usize;
            let (o, d) = line_through_bounds(&mut rng, &solid);
            for c in solid.crossings(o, d).as_slice() {
                let p = o + c.t * d;
                let held = pieces.iter().any(|(b, ball)| {
                    let q = p.as_vec3();
                    let in_box = q.cmpge(b.min).all() && q.cmple(b.max).all();
                    in_box && (p - ball.center).length() <= ball.radius * (1.0 + 1e-9)
                });
                assert!(held, "solid {i}: {p} in none of {pieces:?}");
                crossings += 1;
            }
        }
        assert!(
            crossings > 2000 && cut > 500,
            "{crossings} crossings, {cut} cut"
        );
    }

    #[test]
    fn only_slanted_frustums_are_cut_and_their_pieces_have_less_box_area() {
        let area = |b: &Aabb| {
            let e = (b.max - b.min).as_dvec3();
            e.x * e.y + e.y * e.z + e.z * e.x
        };
        let rod = |dir: DVec3| {
            let shape = Shape::Cone {
                base: DVec3::ZERO,
                base_radius: 0.05,
                apex: dir * 4.0,
                apex_radius: 0.05,
                capped: true,
            };
            Solid::from_shape(&shape, DMat4::IDENTITY, 0).expect("non-degenerate")
        };
        // Along an axis the box is the rod's own: nothing to gain.
        assert_eq!(rod(DVec3::Y).pieces().len(), 1);
        // Slanted on all three axes, a 4-long rod of radius 0.05 fills a
        // tiny part of its box.
        let slanted = rod(DVec3::ONE.normalize());
        let pieces = slanted.pieces();
        assert!(pieces.len() >= 4, "{} pieces", pieces.len());
        let summed: f64 = pieces.iter().map(|(b, _)| area(b)).sum();
        assert!(summed < 0.4 * area(&slanted.tight_bounds()), "{summed}");
        // Each piece's ball is about its own slice, far smaller than the
        // rod's.
        for (_, ball) in &pieces {
            assert!(ball.radius < 0.3 * slanted.hull().ball.radius, "{ball:?}");
        }
        // Spheres, boxes and tori are always whole.
        let ball = Shape::Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        let sphere = Solid::from_shape(&ball, DMat4::IDENTITY, 0).expect("non-degenerate");
        assert_eq!(sphere.pieces().len(), 1);
    }

    #[test]
    fn lines_beside_a_cylinder_are_rejected_by_its_axis() {
        let rod = Shape::Cone {
            base: DVec3::ZERO,
            base_radius: 0.1,
            apex: DVec3::new(0.0, 0.0, 4.0),
            apex_radius: 0.1,
            capped: false,
        };
        let solid = Solid::from_shape(&rod, DMat4::IDENTITY, 0).expect("non-degenerate");
        assert_eq!(solid.hull().axis.dir, DVec3::Z);
        assert!((solid.hull().axis.radius - 0.1).abs() < 1e-15);
        // Inside the ball (radius ~2) but 0.15 from the axis.
        assert!(!may_cross(
            &solid,
            DVec3::new(-5.0, 0.15, 1.0),
            DVec3::X,
            0.0,
            1e9
        ));
        assert!(may_cross(
            &solid,
            DVec3::new(-5.0, 0.05, 1.0),
            DVec3::X,
            0.0,
            1e9
        ));
        let stretched = DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0));
        let solid = Solid::from_shape(&rod, stretched, 0).expect("non-degenerate");
        assert!(solid.hull().axis.radius.is_infinite());
    }

    #[test]
    fn tori_and_zero_directions_are_never_rejected() {
        let mut rng = Rng::new(3);
        let torus = random_solid(&mut rng, 4);
        assert!(may_cross(&torus, DVec3::splat(1e3), DVec3::X, 0.0, 1.0));
        let sphere = random_solid(&mut rng, 0);
        assert!(may_cross(&sphere, DVec3::splat(1e3), DVec3::ZERO, 0.0, 1.0));
        assert!(!may_cross(
            &sphere,
            DVec3::splat(1e3),
            DVec3::X,
            0.0,
            f64::INFINITY
        ));
    }

    #[test]
    fn degenerate_shapes_are_left_out() {
        let flat = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
        let s = Shape::Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        assert!(Solid::from_shape(&s, flat, 0).is_none());
        let zero = Shape::Sphere {
            center: DVec3::ZERO,
            radius: 0.0,
        };
        assert!(Solid::from_shape(&zero, DMat4::IDENTITY, 0).is_none());
    }
}
