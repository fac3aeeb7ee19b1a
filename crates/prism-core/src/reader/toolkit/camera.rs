//! SPEC section 1's conditions for a camera that can form an image, in the
//! one wording of arithmetic every reader checks; each reader decides
//! whether a failure is an error or a warning and how it reads.

use glam::DVec3;

/// Whether `up` is zero or parallel to the unit view direction `t`: within
/// a millionth of its length of it, the image's vertical is undefined.
pub(crate) fn up_is_parallel(t: DVec3, up: DVec3) -> bool {
    t.cross(up).length() <= 1e-6 * up.length()
}

/// Whether a half-height angle in radians gives a finite view (strictly
/// between 0 and pi/2).
pub(crate) fn half_angle_is_valid(radians: f64) -> bool {
    radians > 0.0 && radians < std::f64::consts::FRAC_PI_2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_must_leave_the_view_direction() {
        assert!(!up_is_parallel(DVec3::NEG_Z, DVec3::Y));
        assert!(up_is_parallel(DVec3::NEG_Z, DVec3::ZERO));
        assert!(up_is_parallel(DVec3::NEG_Z, DVec3::new(0.0, 0.0, 5.0)));
        // |t x up| = 1e-7 against 1e-6 * |up| ~ 1e-6: still parallel.
        assert!(up_is_parallel(DVec3::Z, DVec3::new(1e-7, 0.0, 1.0)));
        // 1e-5 against ~1e-6: usable.
        assert!(!up_is_parallel(DVec3::Z, DVec3::new(1e-5, 0.0, 1.0)));
    }

    #[test]
    fn the_half_angle_is_open_at_both_ends() {
        assert!(half_angle_is_valid(0.4));
        assert!(!half_angle_is_valid(0.0));
        assert!(!half_angle_is_valid(std::f64::consts::FRAC_PI_2));
        assert!(!half_angle_is_valid(-0.1));
        assert!(!half_angle_is_valid(f64::NAN));
    }
}
