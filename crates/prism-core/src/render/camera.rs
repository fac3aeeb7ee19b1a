//! Camera rays exactly as SPEC section 1 (slides 3-6), computed in f64 and
//! stored as f32 rays.

use crate::diagnostics::{Diagnostic, Severity};
use crate::geometry::Ray;
use crate::scene::Camera;
use glam::{DVec3, Vec2};

/// The view plane of a camera for one image size: `C00` and the edge vectors
/// `v1 = C01 - C00` (left to right) and `v2 = C10 - C00` (bottom to top).
#[derive(Clone, Copy, Debug)]
pub struct CameraRays {
    eye: DVec3,
    c00: DVec3,
    v1: DVec3,
    v2: DVec3,
    width: u32,
    height: u32,
}

impl CameraRays {
    /// `t = normalize(dir)`, `r = normalize(t × up)`, `u = r × t`;
    /// `C00 = P0 + t - tanθ·u - (w/h)·tanθ·r`, `v1 = 2(w/h)·tanθ·r`,
    /// `v2 = 2·tanθ·u`. Errors: a zero view direction, an up vector parallel
    /// to it (`|t × up| ≤ 1e-6·|up|`, which includes a zero up), a half angle
    /// outside `(0, π/2)`, non-finite numbers.
    pub fn new(camera: &Camera, width: u32, height: u32) -> Result<CameraRays, Diagnostic> {
        let finite = camera.position.is_finite()
            && camera.direction.is_finite()
            && camera.up.is_finite()
            && camera.half_angle.is_finite();
        if !finite {
            return Err(render_error("the camera has a non-finite number"));
        }
        if camera.direction.length() == 0.0 {
            return Err(render_error(
                "the camera's view direction is the zero vector",
            ));
        }
        let t = camera.direction.normalize();
        let side = t.cross(camera.up);
        if side.length() <= 1e-6 * camera.up.length() {
            return Err(render_error(format!(
                "the camera's up vector ({}, {}, {}) is parallel to its view direction ({}, {}, {}) or zero",
                camera.up.x,
                camera.up.y,
                camera.up.z,
                camera.direction.x,
                camera.direction.y,
                camera.direction.z
            )));
        }
        let theta = camera.half_angle;
        if !(theta > 0.0 && theta < std::f64::consts::FRAC_PI_2) {
            return Err(render_error(format!(
                "the camera's half-height angle is {theta} rad ({}°); it must be between 0 and 90°",
                theta.to_degrees()
            )));
        }
        let r = side.normalize();
        let u = r.cross(t);
        let tan = theta.tan();
        let aspect = width as f64 / height as f64;
        Ok(CameraRays {
            eye: camera.position,
            c00: camera.position + t - tan * u - aspect * tan * r,
            v1: 2.0 * aspect * tan * r,
            v2: 2.0 * tan * u,
            width,
            height,
        })
    }

    /// The ray through position `offset` (in `[0,1)²`, `(0.5, 0.5)` = centre,
    /// `y` upward) of the pixel at column `x` and image row `row` (row 0 at
    /// the top, which is `j = h-1` counted from the bottom):
    /// `Pij = C00 + (i+ox)/w·v1 + (j+oy)/h·v2`.
    pub fn ray(&self, x: u32, row: u32, offset: Vec2) -> Ray {
        let i = x as f64 + offset.x as f64;
        let j = (self.height - 1 - row) as f64 + offset.y as f64;
        let pij = self.c00 + i / self.width as f64 * self.v1 + j / self.height as f64 * self.v2;
        let dir = (pij - self.eye).normalize();
        Ray::new(self.eye.as_vec3(), dir.as_vec3())
    }
}

/// An error of the render request (camera, options) rather than of a file
/// position: no span, shown as `prism: error: ...`.
pub(crate) fn render_error(message: impl Into<String>) -> Diagnostic {
    Diagnostic {
        severity: Severity::Error,
        message: message.into(),
        span: None,
        path: None,
        notes: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(direction: DVec3, up: DVec3, half_angle: f64) -> Camera {
        Camera {
            position: DVec3::new(1.0, 2.0, 3.0),
            direction,
            up,
            half_angle,
        }
    }

    fn close(a: glam::Vec3, b: glam::Vec3) -> bool {
        (a - b).length() < 1e-6
    }

    #[test]
    fn pixel_centres_follow_the_slides() {
        // Looking down -z with up +y, θ = 45° (tanθ = 1), a 4×2 image:
        // t = (0,0,-1), r = t×up = (1,0,0), u = (0,1,0), w/h = 2.
        // C00 = eye + t - u - 2r, v1 = 4r, v2 = 2u.
        let cam = camera(DVec3::NEG_Z, DVec3::Y, std::f64::consts::FRAC_PI_4);
        let rays = CameraRays::new(&cam, 4, 2).unwrap();
        // Column 0, top row (j = 1): P = C00 + 0.5/4·4r + 1.5/2·2u
        //   = eye + (-2 + 0.5, -1 + 1.5, -1) = eye + (-1.5, 0.5, -1).
        let ray = rays.ray(0, 0, Vec2::splat(0.5));
        assert_eq!(ray.origin, glam::Vec3::new(1.0, 2.0, 3.0));
        let expect = glam::Vec3::new(-1.5, 0.5, -1.0).normalize();
        assert!(close(ray.dir, expect), "{:?}", ray.dir);
        // Column 3, bottom row (j = 0): eye + (-2 + 3.5, -1 + 0.5, -1).
        let ray = rays.ray(3, 1, Vec2::splat(0.5));
        assert!(close(ray.dir, glam::Vec3::new(1.5, -0.5, -1.0).normalize()));
        // Offset (0,0) of column 0 row 1 is the corner C00 itself.
        let ray = rays.ray(0, 1, Vec2::ZERO);
        assert!(close(
            ray.dir,
            glam::Vec3::new(-2.0, -1.0, -1.0).normalize()
        ));
    }

    #[test]
    fn up_need_not_be_orthogonal_and_is_not_reversed() {
        // up tilted toward the view direction still gives u = (0,1,0).
        let cam = camera(DVec3::NEG_Z, DVec3::new(0.0, 1.0, -5.0), 0.5);
        let rays = CameraRays::new(&cam, 1, 1).unwrap();
        let centre = rays.ray(0, 0, Vec2::splat(0.5));
        assert!(close(centre.dir, glam::Vec3::NEG_Z));
        let top = rays.ray(0, 0, Vec2::new(0.5, 1.0));
        assert!(top.dir.y > 0.0);
    }

    #[test]
    fn parallel_or_zero_up_is_an_error() {
        for up in [
            DVec3::new(0.0, 0.0, 2.0),
            DVec3::ZERO,
            DVec3::new(1e-8, 0.0, -1.0),
        ] {
            let e = CameraRays::new(&camera(DVec3::NEG_Z, up, 0.5), 8, 8).unwrap_err();
            assert!(e.message.contains("parallel"), "{}", e.message);
        }
        let e = CameraRays::new(&camera(DVec3::ZERO, DVec3::Y, 0.5), 8, 8).unwrap_err();
        assert!(e.message.contains("zero vector"));
        let e = CameraRays::new(&camera(DVec3::NEG_Z, DVec3::Y, 0.0), 8, 8).unwrap_err();
        assert!(e.message.contains("half-height angle"));
    }
}
