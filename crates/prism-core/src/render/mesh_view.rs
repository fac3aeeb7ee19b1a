//! The automatic view of a mesh file rendered on its own (SPEC 6): the
//! camera framing its bounding box and the light over the camera's shoulder
//! (`pipeline` gives them to the scenes that need them).

use crate::geometry::Aabb;
use crate::scene::{Camera, Color, Light, LightKind};
use glam::DVec3;

/// Half-height angle of the automatic camera: 30°.
pub const AUTO_HALF_ANGLE_DEG: f64 = 30.0;

/// A camera on the `+z` side of `bounds` looking down `-z`, up `+y`,
/// θ = 30°, at the distance where the bounding sphere of the box (centre
/// the box centre, radius half its diagonal) just fits the narrower of the
/// vertical and horizontal fields (`aspect` = width / height). An empty or
/// degenerate box is treated as the unit sphere about its centre (or the
/// origin).
pub fn auto_camera(bounds: Aabb, aspect: f64) -> Camera {
    let (centre, radius) = if bounds.is_empty() {
        (DVec3::ZERO, 1.0)
    } else {
        let r = 0.5 * bounds.extent().as_dvec3().length();
        let c = bounds.center().as_dvec3();
        (
            if c.is_finite() { c } else { DVec3::ZERO },
            if r > 0.0 && r.is_finite() { r } else { 1.0 },
        )
    };
    let theta = AUTO_HALF_ANGLE_DEG.to_radians();
    let horizontal = (aspect * theta.tan()).atan();
    let dist = radius / theta.min(horizontal).sin();
    Camera {
        position: centre + DVec3::new(0.0, 0.0, dist),
        direction: DVec3::NEG_Z,
        up: DVec3::Y,
        half_angle: theta,
    }
}

/// A white directional light from over the automatic camera's left
/// shoulder: it arrives from up, left and behind the viewer, travelling
/// along `(1, -1, -2)` (so `l = (-1, 1, 2)/√6`).
pub fn auto_light() -> Light {
    Light::single(
        LightKind::Directional {
            direction: DVec3::new(1.0, -1.0, -2.0),
        },
        Color::ONE,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn auto_camera_frames_the_bounding_sphere() {
        // Box [-1,1]×[-2,2]×[-2,2]: centre 0, half diagonal √(1+4+4) = 3.
        // θ = 30°, aspect 4/3 (horizontal wider): distance 3 / sin 30° = 6.
        let b = Aabb {
            min: Vec3::new(-1.0, -2.0, -2.0),
            max: Vec3::new(1.0, 2.0, 2.0),
        };
        let c = auto_camera(b, 4.0 / 3.0);
        assert!((c.position - DVec3::new(0.0, 0.0, 6.0)).length() < 1e-9);
        assert_eq!(c.direction, DVec3::NEG_Z);
        assert_eq!(c.up, DVec3::Y);
        assert!((c.half_angle - std::f64::consts::PI / 6.0).abs() < 1e-12);
        // Portrait 1:2: horizontal half angle atan(0.5·tan 30°) = 16.102°,
        // distance 3 / sin(16.102°) = 10.817.
        let c = auto_camera(b, 0.5);
        assert!((c.position.z - 10.8167).abs() < 1e-3, "{}", c.position.z);
        // Empty box: the unit sphere at the origin, distance 2.
        let c = auto_camera(Aabb::EMPTY, 1.0);
        assert!((c.position - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-9);
    }

    #[test]
    fn auto_light_is_white_and_from_behind_the_viewer() {
        let l = auto_light();
        assert_eq!(l.diffuse, Color::ONE);
        let LightKind::Directional { direction } = l.kind else {
            panic!("directional");
        };
        // Travels away from the viewer (-z), downward and rightward.
        assert!(direction.z < 0.0 && direction.y < 0.0 && direction.x > 0.0);
    }
}
