//! Whether a triangle has no area. Every reader drops such triangles (they
//! have no normal to shade with); the test lives here so that they all
//! agree on what "no area" means.

use glam::{DVec3, Vec3};

/// A triangle on stored (`f32`) corners whose cross product, taken in
/// `f64`, is zero or not finite. In `f64` the cross product of finite `f32`
/// corners is exact enough that only truly collinear corners count.
pub(crate) fn triangle_is_degenerate(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let n = (b.as_dvec3() - a.as_dvec3()).cross(c.as_dvec3() - a.as_dvec3());
    n == DVec3::ZERO || !n.is_finite()
}

/// A triangle whose cross product, taken in `f32`, is exactly zero: the
/// test dialect d has always applied to its inline corners. A sliver whose
/// area underflows `f32` counts as degenerate here but not for
/// [`triangle_is_degenerate`]; an overflowing one counts for neither.
pub(crate) fn zero_area_in_f32(a: Vec3, b: Vec3, c: Vec3) -> bool {
    (b - a).cross(c - a) == Vec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collinear_and_repeated_corners_are_degenerate() {
        let (a, b) = (Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        assert!(triangle_is_degenerate(a, b, b * 2.0));
        assert!(triangle_is_degenerate(a, a, b));
        assert!(zero_area_in_f32(a, b, b * 2.0));
        assert!(zero_area_in_f32(a, a, b));
    }

    #[test]
    fn a_right_triangle_is_not_degenerate() {
        // Cross product (0, 0, 1) in either precision.
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!(!triangle_is_degenerate(a, b, c));
        assert!(!zero_area_in_f32(a, b, c));
    }

    #[test]
    fn an_area_below_f32_range_is_zero_only_in_f32() {
        // Legs of 1e-30: the cross product is 1e-60, representable in f64
        // but flushed to zero in f32.
        let (a, b, c) = (Vec3::ZERO, Vec3::X * 1e-30, Vec3::Y * 1e-30);
        assert!(!triangle_is_degenerate(a, b, c));
        assert!(zero_area_in_f32(a, b, c));
    }

    #[test]
    fn non_finite_corners_are_degenerate_in_f64_only() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 1.0, 0.0));
        assert!(triangle_is_degenerate(a, b, c));
        // NaN compares unequal to zero.
        assert!(!zero_area_in_f32(a, b, c));
    }
}
