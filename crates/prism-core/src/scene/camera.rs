use glam::DVec3;

/// A pinhole camera as SPEC section 1 defines it. `half_angle` is the
/// half-height angle θ in radians, already converted from the dialect's own
/// convention (a2/c full angle, d degrees, NFF full angle in degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    /// View direction (need not be unit length).
    pub direction: DVec3,
    pub up: DVec3,
    pub half_angle: f64,
}
