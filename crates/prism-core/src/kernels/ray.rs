use glam::Vec3;

/// A ray `origin + t·dir`. `dir` is unit length for every ray the renderer
/// makes, so `t` is a distance. `repr(C)`: the AVX-512 packet setup reads
/// sixteen rays as 96 consecutive floats.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Ray {
    /// Where the ray starts, in world space.
    pub origin: Vec3,
    /// The direction `t` advances along (unit length for every ray the
    /// renderer makes).
    pub dir: Vec3,
}

impl Ray {
    /// The ray from `origin` along `dir`.
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray { origin, dir }
    }

    /// The point `origin + t·dir`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}
