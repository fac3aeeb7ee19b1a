//! Cone frustums (cylinders, cones, NFF open cones) in a canonical frame:
//! axis `z`, base disc at `z = 0` with radius `r0`, top disc at `z = 1` with
//! radius `r1`. The placement matrix maps canonical `z` onto the scene's
//! base→apex vector, so `x, y` keep the scene's units and only `z` is
//! stretched; normals come back through the inverse transpose.

use super::solid::{Crossings, LocalSurface};
use glam::{DMat4, DVec3, DVec4, Vec2};
use std::f64::consts::PI;

const SIDE: u8 = 0;
const BASE_CAP: u8 = 1;
const TOP_CAP: u8 = 2;

#[derive(Clone, Debug, PartialEq)]
pub struct Frustum {
    pub r0: f64,
    pub r1: f64,
    /// Closed by both discs (a solid); open frustums are thin sheets.
    pub capped: bool,
}

impl Frustum {
    /// The canonical frustum and its canonical-to-object matrix; `None` for
    /// a zero-length axis or two zero radii (no surface).
    pub fn placed(
        base: DVec3,
        base_radius: f64,
        apex: DVec3,
        apex_radius: f64,
        capped: bool,
    ) -> Option<(Frustum, DMat4)> {
        let axis = apex - base;
        let (r0, r1) = (base_radius.abs(), apex_radius.abs());
        let w = axis.try_normalize()?;
        if r0 == 0.0 && r1 == 0.0 || !r0.is_finite() || !r1.is_finite() {
            return None;
        }
        let (u, v) = w.any_orthonormal_pair();
        let local = DMat4::from_cols(
            u.extend(0.0),
            v.extend(0.0),
            axis.extend(0.0),
            DVec4::new(base.x, base.y, base.z, 1.0),
        );
        Some((Frustum { r0, r1, capped }, local))
    }

    pub fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.r0.max(self.r1);
        (DVec3::new(-r, -r, 0.0), DVec3::new(r, r, 1.0))
    }

    pub(super) fn radius_at(&self, z: f64) -> f64 {
        self.r0 + (self.r1 - self.r0) * z
    }

    /// Crossings of the line `o + t·d` (added to `out`, which is empty). A
    /// capped frustum is convex, so its crossings are the smallest and
    /// largest of the side and cap candidates: exactly two, whatever
    /// rounding does at the rims. An open one has its side's.
    pub fn crossings(&self, o: DVec3, d: DVec3, out: &mut Crossings) {
        if !self.capped {
            self.side_crossings(o, d, out);
            return;
        }
        let mut found = Crossings::default();
        self.side_crossings(o, d, &mut found);
        self.cap_crossing(o, d, 0.0, self.r0, BASE_CAP, &mut found);
        self.cap_crossing(o, d, 1.0, self.r1, TOP_CAP, &mut found);
        let all = found.as_slice();
        if all.len() >= 2 {
            let first = all.iter().min_by(|a, b| a.t.total_cmp(&b.t));
            let last = all.iter().max_by(|a, b| a.t.total_cmp(&b.t));
            if let (Some(f), Some(l)) = (first, last) {
                out.push(f.t, f.part);
                out.push(l.t, l.part);
            }
        }
    }

    /// Roots of `x² + y² = (r0 + k z)²` with `0 ≤ z ≤ 1`, stable quadratic.
    fn side_crossings(&self, o: DVec3, d: DVec3, out: &mut Crossings) {
        let k = self.r1 - self.r0;
        let r_o = self.r0 + k * o.z;
        let a = d.x * d.x + d.y * d.y - k * k * d.z * d.z;
        let half_b = o.x * d.x + o.y * d.y - k * r_o * d.z;
        let c = o.x * o.x + o.y * o.y - r_o * r_o;
        let mut keep = |t: f64| {
            let z = o.z + t * d.z;
            if (0.0..=1.0).contains(&z) && t.is_finite() {
                out.push(t, SIDE);
            }
        };
        if a == 0.0 {
            if half_b != 0.0 {
                keep(-c / (2.0 * half_b));
            }
            return;
        }
        let disc = half_b * half_b - a * c;
        if disc < 0.0 {
            return;
        }
        let q = -(half_b + disc.sqrt().copysign(half_b));
        keep(q / a);
        if q != 0.0 {
            keep(c / q);
        }
    }

    fn cap_crossing(&self, o: DVec3, d: DVec3, z: f64, r: f64, part: u8, out: &mut Crossings) {
        if d.z == 0.0 || r == 0.0 {
            return;
        }
        let t = (z - o.z) / d.z;
        let (x, y) = (o.x + t * d.x, o.y + t * d.y);
        if x * x + y * y <= r * r {
            out.push(t, part);
        }
    }

    /// The point snapped onto `part`, the outward normal, and a texture
    /// coordinate: side `u = φ/2π` about the axis, `v = z`; caps the disc
    /// mapped onto `[0,1]²`.
    /// The side's `atan2` is skipped unless `with_uv`.
    pub fn surface(&self, p: DVec3, part: u8, with_uv: bool) -> LocalSurface {
        match part {
            SIDE => {
                let z = p.z.clamp(0.0, 1.0);
                let r = self.radius_at(z);
                let radial = glam::DVec2::new(p.x, p.y).normalize_or(glam::DVec2::X);
                let (x, y) = (radial.x * r, radial.y * r);
                let k = self.r1 - self.r0;
                let n = if r == 0.0 {
                    DVec3::new(0.0, 0.0, -k.signum())
                } else {
                    DVec3::new(x, y, -k * r)
                };
                let uv = if with_uv {
                    let mut phi = y.atan2(x);
                    if phi < 0.0 {
                        phi += 2.0 * PI;
                    }
                    Vec2::new((phi / (2.0 * PI)) as f32, z as f32)
                } else {
                    Vec2::ZERO
                };
                LocalSurface {
                    p: DVec3::new(x, y, z),
                    n,
                    uv,
                }
            }
            _ => {
                let (z, r, nz) = if part == BASE_CAP {
                    (0.0, self.r0, -1.0)
                } else {
                    (1.0, self.r1, 1.0)
                };
                let xy = glam::DVec2::new(p.x, p.y);
                let xy = if xy.length() > r {
                    xy.normalize() * r
                } else {
                    xy
                };
                LocalSurface {
                    p: DVec3::new(xy.x, xy.y, z),
                    n: DVec3::new(0.0, 0.0, nz),
                    uv: Vec2::new((0.5 + 0.5 * xy.x / r) as f32, (0.5 + 0.5 * xy.y / r) as f32),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder(capped: bool) -> Frustum {
        Frustum {
            r0: 1.0,
            r1: 1.0,
            capped,
        }
    }

    fn ts(f: &Frustum, o: DVec3, d: DVec3) -> Vec<(f64, u8)> {
        let mut c = Crossings::default();
        f.crossings(o, d, &mut c);
        let mut v: Vec<_> = c.as_slice().iter().map(|c| (c.t, c.part)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    }

    #[test]
    fn capped_cylinder_through_side_and_caps() {
        let f = cylinder(true);
        assert_eq!(
            ts(&f, DVec3::new(-3.0, 0.0, 0.5), DVec3::X),
            vec![(2.0, SIDE), (4.0, SIDE)]
        );
        assert_eq!(
            ts(&f, DVec3::new(0.5, 0.0, -2.0), DVec3::Z),
            vec![(2.0, BASE_CAP), (3.0, TOP_CAP)]
        );
    }

    #[test]
    fn open_cylinder_has_no_caps() {
        let f = cylinder(false);
        assert!(ts(&f, DVec3::new(0.5, 0.0, -2.0), DVec3::Z).is_empty());
        // Enters through the bottom opening, leaves through the side.
        let d = DVec3::new(1.0, 0.0, 1.0);
        let hits = ts(&f, DVec3::new(-0.5, 0.0, -0.5), d);
        assert_eq!(hits.len(), 1);
        assert!((hits[0].0 - 1.5).abs() < 1e-12);
    }

    #[test]
    fn cone_side_normal_leans_toward_the_apex() {
        let f = Frustum {
            r0: 1.0,
            r1: 0.0,
            capped: true,
        };
        let s = f.surface(DVec3::new(0.5, 0.0, 0.5), SIDE, true);
        assert_eq!(s.p, DVec3::new(0.5, 0.0, 0.5));
        let n = s.n.normalize();
        assert!((n - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-12);
        // Along the axis from below: base cap, then the apex.
        let hits = ts(&f, DVec3::new(0.0, 0.0, -1.0), DVec3::Z);
        assert_eq!(hits.len(), 2);
        assert_eq!(hits[0], (1.0, BASE_CAP));
        assert!((hits[1].0 - 2.0).abs() < 1e-12);
    }
}
