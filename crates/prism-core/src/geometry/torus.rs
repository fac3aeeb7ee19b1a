//! The torus about the `z` axis through the origin: ring radius `ring`,
//! tube radius `tube`, in units of the larger of the two (the placement
//! matrix carries the scale, axis and centre).
//!
//! Robustness (SPEC 2: no speckles when grazing or far away):
//! * the caller has moved the ray origin to the point of the line nearest
//!   the centre, and the direction is normalised here, so the quartic's
//!   coefficients are all of order one;
//! * roots are isolated, not solved in closed form: the roots of the
//!   second derivative (a quadratic) split the chord through the bounding
//!   sphere into pieces where the first derivative is monotone; its roots
//!   split it into pieces where the quartic is monotone, and each piece
//!   whose ends differ in sign holds exactly one root, found by Newton's
//!   method kept inside the bracket by bisection. Signs at shared ends are
//!   evaluated once, so the number of crossings is always even.

use super::solid::{Crossings, LocalSurface};
use glam::{DMat4, DVec3, DVec4, Vec2};
use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq)]
pub struct Torus {
    pub ring: f64,
    pub tube: f64,
}

impl Torus {
    /// The canonical torus and its canonical-to-object matrix; `None`
    /// without a usable axis or with both radii zero.
    pub fn placed(
        center: DVec3,
        axis: DVec3,
        ring_radius: f64,
        tube_radius: f64,
    ) -> Option<(Torus, DMat4)> {
        let w = axis.try_normalize()?;
        let (ring, tube) = (ring_radius.abs(), tube_radius.abs());
        let scale = ring.max(tube);
        if scale == 0.0 || !scale.is_finite() {
            return None;
        }
        let (u, v) = w.any_orthonormal_pair();
        let local = DMat4::from_cols(
            (u * scale).extend(0.0),
            (v * scale).extend(0.0),
            (w * scale).extend(0.0),
            DVec4::new(center.x, center.y, center.z, 1.0),
        );
        let t = Torus {
            ring: ring / scale,
            tube: tube / scale,
        };
        Some((t, local))
    }

    pub fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.ring + self.tube;
        (DVec3::new(-r, -r, -self.tube), DVec3::new(r, r, self.tube))
    }

    /// `(|p|² + R² - r²)² - 4R²(x² + y²)`: negative inside the tube.
    fn implicit(&self, p: DVec3) -> f64 {
        let (rr, tt) = (self.ring * self.ring, self.tube * self.tube);
        let g = p.length_squared() + rr - tt;
        g * g - 4.0 * rr * (p.x * p.x + p.y * p.y)
    }

    /// Every crossing of `o + t·d` (`o` near the centre), sorted.
    pub fn crossings(&self, o: DVec3, d: DVec3, out: &mut Crossings) {
        let len = d.length();
        let du = d / len;
        let reach = self.ring + self.tube;
        let along = o.dot(du);
        let o = o - along * du;
        let gap = reach * reach - o.length_squared();
        if gap <= 0.0 {
            return;
        }
        let half = gap.sqrt() * (1.0 + 1e-9) + reach * 1e-9;
        let quartic = self.quartic(o, du);
        let f = |s: f64| self.implicit(o + s * du);
        let mut roots = [0.0; 4];
        let n = quartic_roots(&quartic, &f, -half, half, &mut roots);
        for &s in &roots[..n] {
            out.push((s - along) / len, 0);
        }
    }

    /// Coefficients `[c0 … c4]` of the implicit function along `o + s·d`,
    /// `|d| = 1`.
    fn quartic(&self, o: DVec3, d: DVec3) -> [f64; 5] {
        let (rr, tt) = (self.ring * self.ring, self.tube * self.tube);
        let b = 2.0 * o.dot(d);
        let c = o.length_squared() + rr - tt;
        let e2 = d.x * d.x + d.y * d.y;
        let e1 = 2.0 * (o.x * d.x + o.y * d.y);
        let e0 = o.x * o.x + o.y * o.y;
        [
            c * c - 4.0 * rr * e0,
            2.0 * b * c - 4.0 * rr * e1,
            b * b + 2.0 * c - 4.0 * rr * e2,
            2.0 * b,
            1.0,
        ]
    }

    /// The point projected onto the tube, the outward normal (away from the
    /// tube's centre line), and `u` = angle about the axis / 2π,
    /// `v` = angle around the tube / 2π (0 on the outer equator).
    /// The two `atan2`s of the texture coordinate are skipped unless `with_uv`.
    pub fn surface(&self, p: DVec3, with_uv: bool) -> LocalSurface {
        let radial = glam::DVec2::new(p.x, p.y).normalize_or(glam::DVec2::X);
        let center = DVec3::new(radial.x * self.ring, radial.y * self.ring, 0.0);
        let out = (p - center).normalize_or(DVec3::new(radial.x, radial.y, 0.0));
        let q = center + out * self.tube;
        if !with_uv {
            return LocalSurface {
                p: q,
                n: out,
                uv: Vec2::ZERO,
            };
        }
        let mut u = radial.y.atan2(radial.x);
        if u < 0.0 {
            u += 2.0 * PI;
        }
        let mut v = out.z.atan2(out.x * radial.x + out.y * radial.y);
        if v < 0.0 {
            v += 2.0 * PI;
        }
        LocalSurface {
            p: q,
            n: out,
            uv: Vec2::new((u / (2.0 * PI)) as f32, (v / (2.0 * PI)) as f32),
        }
    }
}

fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

/// Roots of the monic-ish quartic `c` on `[lo, hi]`, its values taken from
/// `f` (the unexpanded implicit function, more accurate near the surface).
fn quartic_roots(
    c: &[f64; 5],
    f: &impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    out: &mut [f64; 4],
) -> usize {
    let d1 = [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4]];
    let d2 = [d1[1], 2.0 * d1[2], 3.0 * d1[3]];
    // Split points for the first derivative: roots of the second.
    let mut s2 = [lo, 0.0, 0.0, hi];
    let n2 = quadratic_roots_in(&d2, lo, hi, &mut s2[1..3]);
    s2[n2 + 1] = hi;
    // Split points for the quartic: roots of the first derivative.
    let mut s1 = [lo; 6];
    let mut n1 = 1;
    let df1 = |x: f64| horner(&d1, x);
    let dd1 = |x: f64| horner(&d2, x);
    // (A zero of the first derivative exactly at a split point is itself a
    // split point.)
    for w in s2[..n2 + 2].windows(2) {
        let (fa, fb) = (df1(w[0]), df1(w[1]));
        if fb == 0.0 && w[1] < hi {
            s1[n1] = w[1];
            n1 += 1;
        } else if fa != 0.0 && fb != 0.0 && (fa < 0.0) != (fb < 0.0) {
            s1[n1] = bracketed_root(&df1, &dd1, w[0], w[1], fa);
            n1 += 1;
        }
    }
    s1[n1] = hi;
    let splits = &s1[..n1 + 1];
    let mut values = [0.0; 6];
    for (v, &x) in values.iter_mut().zip(splits) {
        *v = f(x);
    }
    let values = &values[..splits.len()];
    let df = |x: f64| horner(&d1, x);
    let mut n = 0;
    let mut push = |x: f64| {
        if n < out.len() {
            out[n] = x;
            n += 1;
        }
    };
    for i in 0..splits.len() - 1 {
        let (fa, fb) = (values[i], values[i + 1]);
        if fa != 0.0 && fb != 0.0 && (fa < 0.0) != (fb < 0.0) {
            push(bracketed_root(f, &df, splits[i], splits[i + 1], fa));
        }
    }
    // A zero exactly at a split point (a critical point of the quartic) is
    // a crossing when the sign changes across it, and a tangent touch (two
    // coincident crossings, like a grazed sphere) when it does not.
    for i in 1..splits.len() - 1 {
        if values[i] != 0.0 {
            continue;
        }
        let before = values[..i].iter().rev().find(|v| **v != 0.0);
        let after = values[i + 1..].iter().find(|v| **v != 0.0);
        let crosses = matches!((before, after), (Some(a), Some(b)) if (*a < 0.0) != (*b < 0.0));
        push(splits[i]);
        if !crosses {
            push(splits[i]);
        }
    }
    n
}

/// Roots of `c0 + c1 x + c2 x²` strictly inside `(lo, hi)`, ascending.
fn quadratic_roots_in(c: &[f64; 3], lo: f64, hi: f64, out: &mut [f64]) -> usize {
    let [c0, c1, c2] = *c;
    let mut roots = [f64::NAN; 2];
    if c2 == 0.0 {
        if c1 != 0.0 {
            roots[0] = -c0 / c1;
        }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc >= 0.0 {
            let q = -0.5 * (c1 + disc.sqrt().copysign(c1));
            roots[0] = q / c2;
            if q != 0.0 {
                roots[1] = c0 / q;
            }
        }
    }
    if roots[1] < roots[0] {
        roots.swap(0, 1);
    }
    let mut n = 0;
    for r in roots {
        if r > lo && r < hi {
            out[n] = r;
            n += 1;
        }
    }
    n
}

/// The root of `f` in `[a, b]`, given `f(a)` (nonzero, of the opposite
/// sign to `f(b)`): Newton steps, replaced by bisection whenever they leave
/// the shrinking bracket.
fn bracketed_root(
    f: &impl Fn(f64) -> f64,
    df: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
) -> f64 {
    let (mut lo, mut hi) = (a, b);
    let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1.0);
    let mut x = 0.5 * (lo + hi);
    for _ in 0..100 {
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (fa < 0.0) {
            lo = x;
        } else {
            hi = x;
        }
        let mut next = x - fx / df(x);
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= tol || hi - lo <= tol {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn torus() -> Torus {
        Torus {
            ring: 1.0,
            tube: 0.25,
        }
    }

    fn hits(t: &Torus, o: DVec3, d: DVec3) -> Vec<f64> {
        let mut c = Crossings::default();
        t.crossings(o, d, &mut c);
        c.as_slice().iter().map(|c| c.t).collect()
    }

    #[test]
    fn four_crossings_through_the_hole_plane() {
        // Along x in the ring plane: tube at |x| in [0.75, 1.25].
        let t = hits(&torus(), DVec3::ZERO, DVec3::X);
        let expect = [-1.25, -0.75, 0.75, 1.25];
        assert_eq!(t.len(), 4);
        for (a, b) in t.iter().zip(expect) {
            assert!((a - b).abs() < 1e-13, "{a} vs {b}");
        }
    }

    #[test]
    fn axis_ray_through_the_hole_misses() {
        assert!(hits(&torus(), DVec3::ZERO, DVec3::Z).is_empty());
    }

    #[test]
    fn non_unit_direction_scales_t() {
        let t = hits(
            &torus(),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 4.0),
        );
        assert_eq!(t.len(), 2);
        assert!((t[0] + 0.0625).abs() < 1e-13 && (t[1] - 0.0625).abs() < 1e-13);
    }

    #[test]
    fn surface_projects_onto_the_tube() {
        let s = torus().surface(DVec3::new(0.0, 1.3, 0.01), true);
        assert!(torus().implicit(s.p).abs() < 1e-14);
        assert!(s.n.y > 0.99);
    }
}
