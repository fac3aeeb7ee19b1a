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
        let outline = vertices
            .iter()
            .map(|p| DVec2::new((*p - origin).dot(u), (*p - origin).dot(v)))
            .collect();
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
            + self.normals.as_ref().map_or(0, |n| n.capacity() * 24)
    }

    /// The line parameter where `o + t·d` crosses the polygon, if it does.
    pub fn crossing(&self, o: DVec3, d: DVec3) -> Option<f64> {
        let denom = self.n.dot(d);
        if denom == 0.0 {
            return None;
        }
        let t = (self.origin - o).dot(self.n) / denom;
        let q = o + t * d - self.origin;
        let x = DVec2::new(q.dot(self.u), q.dot(self.v));
        (t.is_finite() && self.contains(x)).then_some(t)
    }

    /// Even-odd crossing number of a ray from `x` toward `+u`.
    fn contains(&self, x: DVec2) -> bool {
        let mut inside = false;
        let n = self.outline.len();
        for i in 0..n {
            let a = self.outline[i];
            let b = self.outline[(i + 1) % n];
            if (a.y > x.y) != (b.y > x.y) {
                let cross_x = a.x + (x.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if x.x < cross_x {
                    inside = !inside;
                }
            }
        }
        inside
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
}
