//! Planar polygons (NFF `p`/`pp`), possibly concave, in world space (f64).
//!
//! * Plane: Newell's normal (robust for concave and slightly non-planar
//!   outlines), counter-clockwise = front, through the vertex centroid.
//! * Inside test: crossing number (even-odd) in an orthonormal frame of the
//!   plane (SPEC 2), not a fan, so concave outlines (SPD `gears`) are right.
//! * `pp` shading normals: mean value coordinates (Floater 2003; Hormann &
//!   Floater 2006), which interpolate the vertex normals smoothly over any
//!   simple polygon, concave ones included, reduce to linear interpolation
//!   on the edges and to barycentric interpolation on triangles.

use super::error::rounded_point_error;
use super::Aabb;
use glam::{DVec2, DVec3, Vec3};

#[derive(Clone, Debug)]
pub struct Polygon {
    /// Vertices in the plane's frame.
    outline: Vec<DVec2>,
    /// For outlines with many edges: which edges can cross each horizontal
    /// band of the frame, so the inside test looks at a few edges only.
    bands: Option<EdgeBands>,
    /// World vertex normals (inverse transpose applied), when given.
    normals: Option<Vec<DVec3>>,
    /// Unit plane normal, its frame `(u, v)` and the frame's origin.
    n: DVec3,
    u: DVec3,
    v: DVec3,
    origin: DVec3,
    pub material: u32,
    bounds: Aabb,
    size: f64,
}

/// A polygon hit: the point (on the plane) and its frame coordinates.
pub struct PolygonHit {
    pub p: Vec3,
    pub ng: Vec3,
    pub ns: Vec3,
    pub p_error: f32,
}

impl Polygon {
    /// `None` for fewer than three vertices or a zero-area outline.
    pub fn new(vertices: &[DVec3], normals: Option<Vec<DVec3>>, material: u32) -> Option<Polygon> {
        if vertices.len() < 3 || vertices.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut newell = DVec3::ZERO;
        for (i, a) in vertices.iter().enumerate() {
            let b = vertices[(i + 1) % vertices.len()];
            newell += DVec3::new(
                (a.y - b.y) * (a.z + b.z),
                (a.z - b.z) * (a.x + b.x),
                (a.x - b.x) * (a.y + b.y),
            );
        }
        let n = newell.try_normalize()?;
        let origin = vertices.iter().sum::<DVec3>() / vertices.len() as f64;
        let (u, v) = n.any_orthonormal_pair();
        let outline: Vec<DVec2> = vertices
            .iter()
            .map(|p| DVec2::new((*p - origin).dot(u), (*p - origin).dot(v)))
            .collect();
        let bands = EdgeBands::new(&outline);
        let (lo, hi) = vertices
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let size = (hi - lo).length();
        let pad = DVec3::splat(size * 1e-9);
        let normals = normals.filter(|ns| ns.len() == vertices.len());
        Some(Polygon {
            outline,
            bands,
            normals,
            n,
            u,
            v,
            origin,
            material,
            bounds: Aabb {
                min: (lo - pad).as_vec3() - (lo - pad).abs().as_vec3() * f32::EPSILON,
                max: (hi + pad).as_vec3() + (hi + pad).abs().as_vec3() * f32::EPSILON,
            },
            size,
        })
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Polygon>()
            + self.outline.capacity() * 16
            + self.bands.as_ref().map_or(0, EdgeBands::memory_bytes)
            + self.normals.as_ref().map_or(0, |n| n.capacity() * 24)
    }

    /// The line parameter where `o + t·d` crosses the polygon, if it does.
    #[cfg(test)]
    pub fn crossing(&self, o: DVec3, d: DVec3) -> Option<f64> {
        self.crossing_within(o, d, f64::NEG_INFINITY, f64::INFINITY)
    }

    /// `crossing`, but `None` early (before the inside test, the dear part)
    /// when the plane is crossed outside `lo < t < hi`.
    pub fn crossing_within(&self, o: DVec3, d: DVec3, lo: f64, hi: f64) -> Option<f64> {
        let denom = self.n.dot(d);
        if denom == 0.0 {
            return None;
        }
        let t = (self.origin - o).dot(self.n) / denom;
        if !(t > lo && t < hi) {
            return None;
        }
        let q = o + t * d - self.origin;
        let x = DVec2::new(q.dot(self.u), q.dot(self.v));
        (t.is_finite() && self.contains(x)).then_some(t)
    }

    /// Even-odd crossing number of a ray from `x` toward `+u`. Only edges
    /// whose `y` range holds `x.y` can flip the answer, and the order of
    /// the flips does not matter, so testing just the edges of `x.y`'s band
    /// gives exactly the answer of testing them all.
    fn contains(&self, x: DVec2) -> bool {
        match &self.bands {
            Some(bands) => bands
                .edges_at(x.y)
                .iter()
                .fold(false, |inside, &i| inside ^ self.edge_flips(i as usize, x)),
            None => (0..self.outline.len()).fold(false, |inside, i| inside ^ self.edge_flips(i, x)),
        }
    }

    /// Whether the ray from `x` toward `+u` crosses the edge from vertex
    /// `i` to the next one.
    #[inline]
    fn edge_flips(&self, i: usize, x: DVec2) -> bool {
        let a = self.outline[i];
        let b = self.outline[if i + 1 == self.outline.len() {
            0
        } else {
            i + 1
        }];
        if (a.y > x.y) != (b.y > x.y) {
            let cross_x = a.x + (x.y - a.y) * (b.x - a.x) / (b.y - a.y);
            return x.x < cross_x;
        }
        false
    }

    pub fn surface(&self, o: DVec3, d: DVec3, t: f64) -> PolygonHit {
        let q = o + t * d - self.origin;
        let x = DVec2::new(q.dot(self.u), q.dot(self.v));
        let p = self.origin + x.x * self.u + x.y * self.v;
        let ng = self.n.as_vec3();
        let ns = match &self.normals {
            Some(normals) => self
                .mean_value_normal(x, normals)
                .normalize_or(self.n)
                .as_vec3(),
            None => ng,
        };
        PolygonHit {
            p: p.as_vec3(),
            ng,
            ns,
            p_error: rounded_point_error(p, self.size),
        }
    }

    /// The vertex normals blended with mean value coordinates at `x`.
    fn mean_value_normal(&self, x: DVec2, normals: &[DVec3]) -> DVec3 {
        let n = self.outline.len();
        let s = |i: usize| self.outline[i % n] - x;
        let half_tan = |i: usize| {
            let (a, b) = (s(i), s(i + 1));
            let area = a.perp_dot(b);
            if area == 0.0 {
                0.0
            } else {
                (a.length() * b.length() - a.dot(b)) / area
            }
        };
        let mut sum = DVec3::ZERO;
        let mut weight = 0.0;
        let mut previous = half_tan(n - 1);
        for i in 0..n {
            let (a, b) = (s(i), s(i + 1));
            let (ra, rb) = (a.length(), b.length());
            if ra == 0.0 {
                return normals[i];
            }
            if a.perp_dot(b) == 0.0 && a.dot(b) < 0.0 {
                return (normals[i] * rb + normals[(i + 1) % n] * ra) / (ra + rb);
            }
            let current = half_tan(i);
            let w = (previous + current) / ra;
            sum += w * normals[i];
            weight += w;
            previous = current;
        }
        if weight == 0.0 {
            self.n
        } else {
            sum / weight
        }
    }
}

/// The polygon's frame cut into horizontal bands of equal height, each
/// with the edges whose `y` range meets it (compressed rows: band `k`'s
/// edges are `edges[starts[k]..starts[k + 1]]`).
#[derive(Clone, Debug)]
struct EdgeBands {
    y0: f64,
    inv_height: f64,
    starts: Vec<u32>,
    edges: Vec<u32>,
}

impl EdgeBands {
    /// Outlines with fewer edges are tested edge by edge.
    const MIN_EDGES: usize = 16;
    const MAX_BANDS: usize = 64;

    fn new(outline: &[DVec2]) -> Option<EdgeBands> {
        let n = outline.len();
        if n < Self::MIN_EDGES {
            return None;
        }
        let (lo, hi) = outline
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        let count = (n / 2).min(Self::MAX_BANDS);
        let inv_height = count as f64 / (hi - lo);
        if !inv_height.is_finite() || inv_height <= 0.0 {
            return None;
        }
        let mut bands = EdgeBands {
            y0: lo,
            inv_height,
            starts: vec![0; count + 1],
            edges: Vec::new(),
        };
        let span = |i: usize| {
            let (a, b) = (outline[i].y, outline[(i + 1) % n].y);
            bands.band(a.min(b))..=bands.band(a.max(b))
        };
        let spans: Vec<_> = (0..n).map(span).collect();
        let mut rows = vec![Vec::new(); count];
        for (i, span) in spans.into_iter().enumerate() {
            for row in &mut rows[span] {
                row.push(i as u32);
            }
        }
        for (k, row) in rows.iter().enumerate() {
            bands.starts[k + 1] = bands.starts[k] + row.len() as u32;
        }
        bands.edges = rows.concat();
        Some(bands)
    }

    /// The band of height `y`. It never decreases as `y` grows (rounding
    /// included: subtraction, scaling by a positive number, `floor` and the
    /// clamps are all monotone), so an edge filed under the bands of its
    /// lowest and highest `y` is found from every `y` in between. NaN goes
    /// to band 0, where no edge flips for it.
    fn band(&self, y: f64) -> usize {
        let last = self.starts.len() - 2;
        (((y - self.y0) * self.inv_height).floor().max(0.0) as usize).min(last)
    }

    fn edges_at(&self, y: f64) -> &[u32] {
        let k = self.band(y);
        &self.edges[self.starts[k] as usize..self.starts[k + 1] as usize]
    }

    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<EdgeBands>() + (self.starts.capacity() + self.edges.capacity()) * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A concave "L": the notch at the top right is outside.
    fn l_shape(normals: Option<Vec<DVec3>>) -> Polygon {
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
        ];
        Polygon::new(&v, normals, 0).unwrap()
    }

    fn down_at(x: f64, y: f64) -> (DVec3, DVec3) {
        (DVec3::new(x, y, 3.0), DVec3::NEG_Z)
    }

    #[test]
    fn concave_outline_uses_crossing_number() {
        let p = l_shape(None);
        assert_eq!(p.n, DVec3::Z);
        let (o, d) = down_at(0.5, 1.5);
        assert_eq!(p.crossing(o, d), Some(3.0));
        let (o, d) = down_at(1.5, 1.5);
        assert_eq!(p.crossing(o, d), None);
        let (o, d) = down_at(1.5, 0.5);
        assert_eq!(p.crossing(o, d), Some(3.0));
        let (o, d) = down_at(2.5, 0.5);
        assert_eq!(p.crossing(o, d), None);
    }

    #[test]
    fn mean_value_normals_match_vertices_and_edges() {
        let normals: Vec<DVec3> = (0..6).map(|i| DVec3::new(i as f64, 0.0, 1.0)).collect();
        let p = l_shape(Some(normals.clone()));
        let (o, d) = down_at(2.0, 0.0);
        let hit = p.surface(o, d, 3.0);
        assert!((hit.ns - normals[1].normalize().as_vec3()).length() < 1e-6);
        // Midpoint of the edge v0-v1: the mean of their normals.
        let (o, d) = down_at(1.0, 0.0);
        let mid = (normals[0] + normals[1]) * 0.5;
        assert!((p.surface(o, d, 3.0).ns - mid.normalize().as_vec3()).length() < 1e-6);
    }

    #[test]
    fn mean_value_on_a_triangle_is_barycentric() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let normals = vec![DVec3::X, DVec3::Y, DVec3::Z];
        let p = Polygon::new(&v, Some(normals), 0).unwrap();
        let x = DVec2::new(
            (DVec3::new(0.25, 0.5, 0.0) - p.origin).dot(p.u),
            (DVec3::new(0.25, 0.5, 0.0) - p.origin).dot(p.v),
        );
        let n = p.mean_value_normal(x, p.normals.as_ref().unwrap());
        let expect = DVec3::new(0.25, 0.25, 0.5);
        assert!((n - expect).length() < 1e-12, "{n:?}");
    }

    /// A gear-like outline with many edges: teeth of two radii.
    fn gear(teeth: usize) -> Polygon {
        let v: Vec<DVec3> = (0..teeth * 4)
            .map(|i| {
                let r = if (i / 2) % 2 == 0 { 1.0 } else { 0.8 };
                let a = i as f64 * std::f64::consts::TAU / (teeth * 4) as f64;
                DVec3::new(r * a.cos(), r * a.sin(), 0.25)
            })
            .collect();
        Polygon::new(&v, None, 0).unwrap()
    }

    #[test]
    fn banded_inside_test_matches_every_edge() {
        let p = gear(36);
        assert!(p.bands.is_some());
        let every_edge =
            |x: DVec2| (0..p.outline.len()).fold(false, |inside, i| inside ^ p.edge_flips(i, x));
        let mut rng = crate::geometry::world_tests::Rng::new(11);
        let mut inside = 0;
        for i in 0..20000 {
            // Vertex heights exactly, then random points.
            let y = match i % 4 {
                0 => p.outline[i / 4 % p.outline.len()].y,
                _ => rng.range(-1.2, 1.2),
            };
            let x = DVec2::new(rng.range(-1.2, 1.2), y);
            assert_eq!(p.contains(x), every_edge(x), "{x:?}");
            inside += p.contains(x) as usize;
        }
        assert!(inside > 5000, "only {inside} inside");
        assert!(!p.contains(DVec2::new(0.0, f64::NAN)));
    }

    #[test]
    fn crossings_outside_the_range_are_skipped() {
        let p = l_shape(None);
        let (o, d) = down_at(0.5, 0.5);
        assert_eq!(p.crossing_within(o, d, 0.0, 3.5), Some(3.0));
        assert_eq!(p.crossing_within(o, d, 0.0, 3.0), None);
        assert_eq!(p.crossing_within(o, d, 3.0, 9.0), None);
        assert_eq!(gear(36).crossing_within(o, d, 0.0, 9.0), Some(2.75));
    }
}
