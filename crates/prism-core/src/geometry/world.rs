//! The scene flattened for rendering: every shape in world space (or with
//! its object-to-world matrix), behind one acceleration structure.

use super::{Aabb, Ray};
use crate::diagnostics::Diagnostic;
use crate::scene::{Color, Scene};
use glam::{Vec2, Vec3};

/// What the renderer needs to know about the closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Ray distance.
    pub t: f32,
    pub p: Vec3,
    /// Unit geometric normal as the shape defines it (outward for closed
    /// shapes, `(v2-v1)×(v3-v1)` for triangles), in world space, not flipped.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normals), world space, not
    /// flipped toward the ray.
    pub ns: Vec3,
    /// Texture coordinate (triangles: interpolated; spheres: spherical map).
    pub uv: Vec2,
    pub material: u32,
    /// Index of the object in file order (for `--aov id`).
    pub object: u32,
    /// Closed shapes refract with Snell's law; thin ones pass rays straight.
    pub closed: bool,
    /// Bound on the floating-point error of `p`, for offsetting secondary rays.
    pub p_error: f32,
}

impl SurfaceHit {
    /// Origin for a ray leaving this hit in direction `dir`: `p` pushed along
    /// `ng` to the side `dir` goes, by the error bound of `p` (SPEC 2).
    pub fn spawn_origin(&self, dir: Vec3) -> Vec3 {
        let off = self.ng * self.p_error;
        if dir.dot(self.ng) >= 0.0 {
            self.p + off
        } else {
            self.p - off
        }
    }
}

pub struct World {}

impl World {
    /// Flattens `scene` at animation time `time`.
    pub fn build(scene: &Scene, time: f64) -> Result<World, Diagnostic> {
        let _ = (scene, time);
        todo!()
    }

    /// The closest hit with `0 < t < t_max`.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let _ = (ray, t_max);
        todo!()
    }

    /// Product of the transmission `Kt` of every surface crossing on
    /// `(0, t_max)` (SPEC 4); stops early once all channels are below
    /// `cutoff` (returning the product so far) or an opaque surface is hit.
    pub fn transmittance(&self, ray: &Ray, t_max: f32, cutoff: f32) -> Color {
        let _ = (ray, t_max, cutoff);
        todo!()
    }

    pub fn bounds(&self) -> Aabb {
        todo!()
    }
}
