//! The cube `[-1,1]³`: every scene box (centre, full sizes) is this cube
//! behind its object-to-world matrix. Slab test in f64.

use super::solid::{Crossings, LocalSurface};
use glam::{DVec3, Vec2};

/// Part number of a face: `2·axis` for the `-1` face, `2·axis + 1` for `+1`.
fn face(axis: usize, positive: bool) -> u8 {
    (2 * axis + positive as usize) as u8
}

/// Entry and exit of the line `o + t·d` through the cube, with their faces.
pub fn crossings(o: DVec3, d: DVec3, out: &mut Crossings) {
    let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut near_face, mut far_face) = (0, 0);
    for axis in 0..3 {
        let (oi, di) = (o[axis], d[axis]);
        if di == 0.0 {
            if oi.abs() > 1.0 {
                return;
            }
            continue;
        }
        let t_minus = (-1.0 - oi) / di;
        let t_plus = (1.0 - oi) / di;
        let (t_in, t_out, in_positive) = if di > 0.0 {
            (t_minus, t_plus, false)
        } else {
            (t_plus, t_minus, true)
        };
        if t_in > near {
            near = t_in;
            near_face = face(axis, in_positive);
        }
        if t_out < far {
            far = t_out;
            far_face = face(axis, !in_positive);
        }
    }
    if near <= far && near.is_finite() && far.is_finite() {
        out.push(near, near_face);
        out.push(far, far_face);
    }
}

/// The point snapped onto face `part`, its outward normal, and the face's
/// two other coordinates mapped to `[0,1]` as texture coordinate.
pub fn surface(p: DVec3, part: u8) -> LocalSurface {
    let axis = (part / 2) as usize % 3;
    let sign = if part % 2 == 1 { 1.0 } else { -1.0 };
    let mut q = p.clamp(DVec3::splat(-1.0), DVec3::splat(1.0));
    q[axis] = sign;
    let mut n = DVec3::ZERO;
    n[axis] = sign;
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    LocalSurface {
        p: q,
        n,
        uv: Vec2::new(((q[a] + 1.0) * 0.5) as f32, ((q[b] + 1.0) * 0.5) as f32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_and_exit_faces() {
        let mut c = Crossings::default();
        crossings(DVec3::new(-3.0, 0.5, 0.0), DVec3::X, &mut c);
        let s = c.as_slice();
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].t, s[0].part), (2.0, 0));
        assert_eq!((s[1].t, s[1].part), (4.0, 1));
        assert_eq!(surface(DVec3::new(1.0, 0.5, 0.0), 1).n, DVec3::X);
    }

    #[test]
    fn parallel_ray_outside_a_slab_misses() {
        let mut c = Crossings::default();
        crossings(DVec3::new(-3.0, 1.5, 0.0), DVec3::X, &mut c);
        assert!(c.as_slice().is_empty());
        let mut diag = Crossings::default();
        crossings(
            DVec3::new(-3.0, -3.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            &mut diag,
        );
        assert_eq!(diag.as_slice()[0].t, 2.0);
    }
}
