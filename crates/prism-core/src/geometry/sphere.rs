//! The unit sphere at the origin: every scene sphere (and ellipsoid, under a
//! non-uniform scale) is this shape behind its object-to-world matrix.

use super::solid::{Crossings, LocalSurface};
use glam::{DVec3, Vec2};
use std::f64::consts::PI;

/// Both crossings of the line `o + t·d` with the unit sphere. The roots of
/// `A t² + B t + C` (SPEC 2) use the stable form: the discriminant from the
/// distance of the line to the centre (pbrt-v4 6.8.5), the second root as
/// `C / q` so neither suffers cancellation.
pub fn crossings(o: DVec3, d: DVec3, out: &mut Crossings) {
    let a = d.length_squared();
    let half_b = o.dot(d);
    let c = o.length_squared() - 1.0;
    let closest = o - (half_b / a) * d;
    let disc = a * (1.0 - closest.length_squared());
    if disc < 0.0 || a == 0.0 {
        return;
    }
    let q = -(half_b + disc.sqrt().copysign(half_b));
    if q == 0.0 {
        out.push(0.0, 0);
        out.push(0.0, 0);
        return;
    }
    let (t0, t1) = (q / a, c / q);
    out.push(t0.min(t1), 0);
    out.push(t0.max(t1), 0);
}

/// The point re-projected onto the sphere, its outward normal, and the
/// spherical texture coordinate about `+y`: `u = φ/2π` with `φ = 0` on `+x`
/// growing toward `-z` (counter-clockwise seen from `+y`), `v = θ/π` with `θ`
/// measured from the `-y` pole, so `v = 0` at the bottom, `1` at the top and
/// an image maps upright (its bottom row, `v = 0`, at the south pole).
/// The texture coordinate is left zero unless `with_uv` (its `atan2` and
/// `acos` are a good part of a hit's cost, wasted on untextured materials).
pub fn surface(p: DVec3, with_uv: bool) -> LocalSurface {
    let n = p.normalize_or(DVec3::Y);
    let uv = if with_uv { uv(n) } else { Vec2::ZERO };
    LocalSurface { p: n, n, uv }
}

fn uv(n: DVec3) -> Vec2 {
    let mut phi = (-n.z).atan2(n.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let theta = (-n.y).clamp(-1.0, 1.0).acos();
    Vec2::new((phi / (2.0 * PI)) as f32, (theta / PI) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_are_sorted_roots() {
        let mut c = Crossings::default();
        crossings(
            DVec3::new(0.0, 0.0, -5.0),
            DVec3::new(0.0, 0.0, 2.0),
            &mut c,
        );
        let t: Vec<f64> = c.as_slice().iter().map(|x| x.t).collect();
        assert_eq!(t, vec![2.0, 3.0]);
        let mut miss = Crossings::default();
        crossings(DVec3::new(0.0, 1.5, -5.0), DVec3::Z, &mut miss);
        assert!(miss.as_slice().is_empty());
    }

    #[test]
    fn uv_origin_and_poles() {
        let on_x = surface(DVec3::X, true);
        assert_eq!(on_x.uv, Vec2::new(0.0, 0.5));
        let on_minus_z = surface(DVec3::NEG_Z, true);
        assert!((on_minus_z.uv.x - 0.25).abs() < 1e-7);
        assert_eq!(surface(DVec3::Y, true).uv.y, 1.0);
        assert_eq!(surface(DVec3::NEG_Y, true).uv.y, 0.0);
        assert_eq!(surface(DVec3::X, false).uv, Vec2::ZERO, "not asked for");
    }
}
