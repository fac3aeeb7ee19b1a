use glam::DVec3;

/// A pinhole camera as SPEC section 1 defines it. `half_angle` is the
/// half-height angle θ in radians, already converted from the dialect's own
/// convention (a2/c full angle, d degrees, NFF full angle in degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye, in world space.
    pub position: DVec3,
    /// View direction (need not be unit length).
    pub direction: DVec3,
    /// Up vector (need not be unit length or perpendicular to `direction`,
    /// but must not be parallel to it).
    pub up: DVec3,
    /// Half-height angle θ of the view, in radians.
    pub half_angle: f64,
}
