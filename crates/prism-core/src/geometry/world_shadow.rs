//! The world's shadow queries (SPEC 4): the product of the `Kt` of every
//! surface between a point and a light, the occluder hint that shadow rays
//! of one light from nearby points share, and the bound on transparent
//! crossings that lets a hinted opaque occluder answer alone.

use super::*;

impl World {
    /// See `World::least_transmittance`: every transparent primitive
    /// crossed as often as a line can cross it (a triangle or polygon once,
    /// a torus four times, other solids twice), each `Kt` channel capped at
    /// one. It is 0 (no bound) with CSG beside transparent materials, with
    /// a non-finite `Kt`, or past 10,000 such crossings.
    pub(super) fn least_transmittance(&self) -> f64 {
        if self.transmission.iter().all(|kt| *kt == Color::ZERO) {
            return 1.0;
        }
        let triangles = self.tris.materials.iter().map(|&m| Some((m, 1)));
        let shapes = self.shapes.iter().map(|s| match &s.body {
            Body::Solid(solid) => {
                let torus = matches!(solid.kind, SolidKind::Torus(_));
                Some((solid.material, if torus { 4 } else { 2 }))
            }
            Body::Polygon(p) => Some((p.material, 1)),
            Body::Csg(_) => None,
        });
        let mut transparent: Vec<(Color, i32)> = Vec::new();
        let mut total = 0;
        for primitive in triangles.chain(shapes) {
            let Some((material, count)) = primitive else {
                return 0.0;
            };
            let kt = self.kt(material);
            if kt == Color::ZERO {
                continue;
            }
            total += count;
            if total > 10_000 || !kt.is_finite() {
                return 0.0;
            }
            transparent.push((kt, count));
        }
        let channel = |c: usize| {
            (transparent.iter()).fold(1.0f64, |p, (kt, count)| {
                p * (kt[c].clamp(0.0, 1.0) as f64).powi(*count)
            })
        };
        channel(0).max(channel(1)).max(channel(2))
    }

    /// Product of the transmission `Kt` of every surface crossing on
    /// `(0, t_max)` (SPEC 4); stops early once all channels are below
    /// `cutoff` (returning the product so far) or an opaque surface is hit.
    pub fn transmittance(&self, ray: &Ray, t_max: f32, cutoff: f32) -> Color {
        let mut no_hint = u32::MAX;
        self.transmittance_of(&self.prepare(ray, t_max), cutoff, &mut no_hint)
    }

    /// `transmittance` of a shadow ray leaving the hit `from` (spawned by
    /// `from.spawn_origin`), passing over the shape it leaves when that
    /// cannot be crossed again (`left_behind`), and trying the primitive
    /// `*occluder` first (an occluder from an earlier call; any value is
    /// safe): shadow rays of one light from nearby points are often blocked
    /// by the same one. `*occluder` becomes what blocked the ray when the
    /// traversal found it, and no hint (`u32::MAX`) when nothing did.
    pub fn shadow_transmittance(
        &self,
        from: &SurfaceHit,
        ray: &Ray,
        t_max: f32,
        cutoff: f32,
        occluder: &mut u32,
    ) -> Color {
        self.transmittance_of(&self.prepare_leaving(from, ray, t_max), cutoff, occluder)
    }

    /// `transmittance` trying `*occluder` first, as `shadow_transmittance`
    /// does, for a ray from no hit.
    #[cfg(test)]
    pub(crate) fn transmittance_hinted(
        &self,
        ray: &Ray,
        t_max: f32,
        cutoff: f32,
        occluder: &mut u32,
    ) -> Color {
        self.transmittance_of(&self.prepare(ray, t_max), cutoff, occluder)
    }

    /// The transmittance of query `q`, `*occluder` tried first. When it is
    /// opaque and crosses the segment, the answer is zero without a
    /// traversal, which would find zero too: it stops at the first opaque
    /// crossing it meets, or earlier only once the transparent ones take
    /// the product below `cutoff`, which `least_transmittance` (with a
    /// margin far above the rounding of the products) rules out.
    // Kept out of line: inlined into the renderer's shadow loop, it made
    // that loop too large for the shading around it to be inlined.
    #[inline(never)]
    fn transmittance_of(&self, q: &Query, cutoff: f32, occluder: &mut u32) -> Color {
        if (cutoff as f64) < self.least_transmittance * (1.0 - 1e-3) && self.blocks(*occluder, q) {
            return Color::ZERO;
        }
        let mut search = Search::new(self, q, cutoff);
        let shifted = Ray::new(q.o, q.d);
        self.tri_bvh
            .any(&shifted, q.t_max, &mut OnTriangles(&mut search));
        if search.done.is_none() {
            self.shape_bvh
                .any(&shifted, q.t_max, &mut OnShapes(&mut search));
        }
        // Nothing blocked the ray: the next ones (its neighbours) are
        // likely lit too, and skip the hint's test.
        *occluder = match search.done {
            Some(_) => search.occluder,
            None => u32::MAX,
        };
        search.done.unwrap_or(search.shade)
    }

    /// Whether `occluder` names an opaque triangle or solid or polygon
    /// that the segment `(0, t_max)` crosses, by the same tests as the
    /// traversals.
    fn blocks(&self, occluder: u32, q: &Query) -> bool {
        if occluder == q.skip {
            return false;
        }
        let t_max = q.t_max as f64;
        if occluder & TRIANGLE_OCCLUDER != 0 {
            let tri = (occluder & !TRIANGLE_OCCLUDER) as usize;
            // `materials` has one entry per slot of the blocks.
            match self.tris.materials.get(tri) {
                Some(&m) if self.kt(m) == Color::ZERO => {}
                _ => return false,
            }
            return intersect_triangle_edges(q.o, q.d, self.tris.edges(tri), q.t_max).is_some();
        }
        match self.shapes.get(occluder as usize).map(|s| &s.body) {
            Some(Body::Solid(solid)) if self.kt(solid.material) == Color::ZERO => {
                // The traversals' hull test first: it is far cheaper than
                // the crossings, and most hints that fail (the point is
                // lit) miss the hull (SPD rings: about three hints in four
                // fail).
                let inv_dd = 1.0 / q.d64.length_squared();
                if !(solid.hull()).may_cross(q.o64, q.d64, inv_dd, 0.0, t_max) {
                    return false;
                }
                let c = solid.crossings(q.o64, q.d64);
                c.as_slice().iter().any(|c| c.t > 0.0 && c.t < t_max)
            }
            Some(Body::Polygon(p)) if self.kt(p.material) == Color::ZERO => {
                p.crossing_within(q.o64, q.d64, 0.0, t_max).is_some()
            }
            _ => false,
        }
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
    /// on `(0, t_max)` (none when the query passes it over); `Some` when
    /// the query can stop with that answer.
    pub(super) fn attenuate_shape(
        &self,
        i: u32,
        q: &Query,
        cutoff: f32,
        s: &mut Color,
    ) -> Option<Color> {
        if i == q.skip {
            return None;
        }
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
    pub(super) fn cross(
        &self,
        material: u32,
        count: u32,
        cutoff: f32,
        s: &mut Color,
    ) -> Option<Color> {
        if count == 0 {
            return None;
        }
        let kt = self.kt(material);
        if kt == Color::ZERO {
            return Some(Color::ZERO);
        }
        for _ in 0..count {
            *s *= kt;
        }
        (s.max_element() < cutoff).then_some(*s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::world_tests::{group, scene_with, sphere, triangles, Rng};
    use crate::scene::{Material, Node, Shape};
    use glam::DMat4;

    /// Spheres, open and capped cylinders and quads under random
    /// transforms, and a cloud of triangles; `glass` of every ten shapes
    /// (and of every ten triangles) get material 1 (`Kt = (0.5, 0.5, 0.25)`),
    /// the others the opaque material 0.
    fn scene(seed: u64, glass: usize) -> Scene {
        let mut rng = Rng::new(seed);
        let mut s = scene_with(vec![]);
        // Every channel below one, so the cut-off can end a query early.
        s.materials[1].transmission = Color::new(0.5, 0.5, 0.25);
        let mut nodes = Vec::new();
        for i in 0..60 {
            let material = (i % 10 < glass) as u32;
            let c = rng.vec(-6.0, 6.0);
            let shape = match i % 3 {
                0 => Shape::Sphere {
                    center: c,
                    radius: rng.range(0.3, 1.5),
                },
                1 => Shape::Cone {
                    base: c,
                    base_radius: rng.range(0.1, 0.8),
                    apex: c + rng.vec(-3.0, 3.0),
                    apex_radius: rng.range(0.1, 0.8),
                    capped: i % 2 == 0,
                },
                _ => Shape::Polygon {
                    vertices: vec![
                        c,
                        c + DVec3::X * 2.0,
                        c + DVec3::new(2.0, 2.0, 0.5),
                        c + DVec3::Y * 2.0,
                    ],
                    normals: None,
                },
            };
            let m = DMat4::from_axis_angle(rng.unit(), rng.range(0.0, 6.0));
            nodes.push(group(
                m,
                vec![Node::Shape {
                    origin: None,
                    shape,
                    material,
                }],
            ));
        }
        for material in [0, 1] {
            let mut verts = Vec::new();
            let count = if material == 1 {
                glass * 4
            } else {
                40 - glass * 4
            };
            for _ in 0..count {
                let c = rng.vec(-8.0, 8.0);
                for _ in 0..3 {
                    verts.push((c + rng.vec(-1.5, 1.5)).as_vec3().to_array());
                }
            }
            if !verts.is_empty() {
                nodes.push(triangles(&mut s, &verts, material));
            }
        }
        s.root = Node::group(nodes);
        s
    }

    #[test]
    fn any_hint_gives_the_unhinted_answer_bit_for_bit() {
        for (seed, glass) in [(1, 0), (2, 0), (3, 1), (4, 3)] {
            let w = World::build(&scene(seed, glass), 0.0).unwrap();
            assert!(w.least_transmittance > 0.0);
            let mut rng = Rng::new(seed * 17);
            let mut carried = u32::MAX;
            let (mut skipped, mut blocked) = (0, 0);
            for k in 0..6000 {
                // Rays from a few nearby origins toward nearby targets, so
                // that hints are often right.
                let o = DVec3::new(0.0, 0.0, 9.0) + rng.vec(-0.5, 0.5) * (k % 7) as f64;
                let target = rng.vec(-6.0, 6.0);
                let ray = Ray::new(o.as_vec3(), (target - o).normalize().as_vec3());
                let t_max = rng.range(3.0, 30.0) as f32;
                let cutoff = [0.0, 1e-4, 0.2, 0.9][k % 4];
                let expected = w.transmittance(&ray, t_max, cutoff);
                let junk = [
                    carried,
                    u32::MAX,
                    TRIANGLE_OCCLUDER | 1_000_000,
                    (rng.next() * 70.0) as u32,
                    TRIANGLE_OCCLUDER | (rng.next() * 300.0) as u32,
                ];
                let q = w.prepare(&ray, t_max);
                for hint in junk {
                    let mut h = hint;
                    let got = w.transmittance_hinted(&ray, t_max, cutoff, &mut h);
                    assert_eq!(
                        got.to_array().map(f32::to_bits),
                        expected.to_array().map(f32::to_bits)
                    );
                    skipped += w.blocks(hint, &q) as usize;
                    if hint == carried {
                        carried = h;
                    }
                }
                blocked += (expected == Color::ZERO) as usize;
            }
            // Random targets: the hint is right only now and then (and the
            // carried one is cleared by every ray found unblocked).
            assert!(blocked > 1000 && skipped > 50, "{blocked} {skipped}");
        }
    }

    #[test]
    fn least_transmittance_bounds_every_transparent_crossing() {
        let opaque = World::build(&scene(5, 0), 0.0).unwrap();
        assert_eq!(opaque.least_transmittance, 1.0);
        // A sphere (two crossings) and a triangle (one) of Kt = (0.5, 0.5, 0.25).
        let mut s = scene_with(vec![]);
        let mut tinted = Material::default_material();
        tinted.transmission = Color::new(0.5, 0.5, 0.25);
        let m = s.add_material(tinted);
        let tri = triangles(
            &mut s,
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            m,
        );
        s.root = Node::group(vec![
            sphere(DVec3::ZERO, 1.0, m),
            sphere(DVec3::X * 3.0, 1.0, 0),
            tri,
        ]);
        let w = World::build(&s, 0.0).unwrap();
        // The triangle's block pads with material 0 (opaque): 0.5³.
        assert_eq!(w.least_transmittance, 0.125);
    }
}
