use glam::Vec3;

/// A ray `origin + t·dir`. `dir` is unit length for every ray the renderer
/// makes, so `t` is a distance. `repr(C)`: the AVX-512 packet setup reads
/// sixteen rays as 96 consecutive floats.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray { origin, dir }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}
