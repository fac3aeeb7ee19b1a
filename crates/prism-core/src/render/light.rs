//! Lights prepared for shading: where light arrives from at a point, and how
//! strongly (attenuation × spot effect, SPEC section 3), plus the sample
//! points of sphere lights for soft shadows.

use super::sampler::{stratified, Rng};
use super::shading::{attenuation, spot_factor};
use crate::scene::{Attenuation, Color, Light, LightKind};
use glam::{DVec3, Vec3};

/// A scene light in the renderer's f32 form.
#[derive(Clone, Debug)]
pub struct Emitter {
    pub shape: EmitterShape,
    pub diffuse: Color,
    pub specular: Color,
}

#[derive(Clone, Copy, Debug)]
pub enum EmitterShape {
    /// `toward` is the unit vector to the light, `-normalize(direction)`.
    Directional { toward: Vec3 },
    Point {
        position: DVec3,
        attenuation: Attenuation,
    },
    Spot {
        position: DVec3,
        /// Unit cone axis.
        axis: Vec3,
        attenuation: Attenuation,
        cos_cutoff: f32,
        dropoff: f32,
    },
    /// Shaded as a point light at its centre; only its shadows are soft.
    Sphere {
        position: DVec3,
        radius: f64,
        attenuation: Attenuation,
    },
}

/// The light arriving at a point, before shadows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incidence {
    /// Unit vector from the point toward the light (zero when the point is at
    /// the light).
    pub l: Vec3,
    /// Distance to the light; infinite for directional lights.
    pub dist: f32,
    /// `A_L · SP_L`.
    pub strength: f32,
    /// `A_L`, the attenuation (1 for directional lights).
    pub attenuation: f32,
    /// `SP_L`, the spot factor (1 for other lights).
    pub spot: f32,
}

impl Emitter {
    pub fn new(light: &Light) -> Emitter {
        let shape = match light.kind {
            LightKind::Directional { direction } => EmitterShape::Directional {
                toward: (-direction).normalize_or_zero().as_vec3(),
            },
            LightKind::Point {
                position,
                attenuation,
            } => EmitterShape::Point {
                position,
                attenuation,
            },
            LightKind::Spot {
                position,
                direction,
                attenuation,
                cutoff,
                dropoff,
            } => EmitterShape::Spot {
                position,
                axis: direction.normalize_or_zero().as_vec3(),
                attenuation,
                cos_cutoff: cutoff.cos() as f32,
                dropoff: dropoff as f32,
            },
            LightKind::Sphere {
                position,
                radius,
                attenuation,
            } => EmitterShape::Sphere {
                position,
                radius,
                attenuation,
            },
        };
        Emitter {
            shape,
            diffuse: light.diffuse,
            specular: light.specular,
        }
    }

    /// Direction, distance and strength of this light at `p`.
    #[inline(always)]
    pub fn incidence(&self, p: Vec3) -> Incidence {
        match self.shape {
            EmitterShape::Directional { toward } => Incidence {
                l: toward,
                dist: f32::INFINITY,
                strength: 1.0,
                attenuation: 1.0,
                spot: 1.0,
            },
            EmitterShape::Point {
                position,
                attenuation: a,
            }
            | EmitterShape::Sphere {
                position,
                attenuation: a,
                ..
            } => positional(position, p, a, 1.0),
            EmitterShape::Spot {
                position,
                axis,
                attenuation: a,
                cos_cutoff,
                dropoff,
            } => {
                let from_light = (p.as_dvec3() - position).normalize_or_zero().as_vec3();
                let sp = spot_factor(axis.dot(from_light), cos_cutoff, dropoff);
                positional(position, p, a, sp)
            }
        }
    }

    /// How many shadow rays this light takes per shaded point: `samples`
    /// for a sphere light when `samples > 1`, else one.
    pub fn shadow_rays(&self, samples: u32) -> u32 {
        match self.shape {
            EmitterShape::Sphere { .. } if samples > 1 => samples,
            _ => 1,
        }
    }

    /// Where shadow ray `k` of `n` ([`Self::shadow_rays`]) from `p` goes:
    /// `None` for directional lights (toward `Incidence::l`, unbounded); the
    /// light's position for point and spot lights and for a sphere light
    /// with `n = 1`; otherwise stratified point `k` on the cap of the sphere
    /// that faces `p` (uniform over the disc the sphere shows to `p`, lifted
    /// onto its near surface), so the shadow factors average to the part of
    /// the visible light that `p` sees.
    pub fn shadow_target(&self, p: Vec3, k: u32, n: u32, rng: &mut Rng) -> Option<Vec3> {
        match self.shape {
            EmitterShape::Directional { .. } => None,
            EmitterShape::Point { position, .. } | EmitterShape::Spot { position, .. } => {
                Some(position.as_vec3())
            }
            EmitterShape::Sphere {
                position, radius, ..
            } => Some(if n <= 1 {
                position.as_vec3()
            } else {
                sphere_cap_point(position, radius, p.as_dvec3(), stratified(k, n, rng))
            }),
        }
    }
}

#[inline(always)]
fn positional(position: DVec3, p: Vec3, a: Attenuation, spot: f32) -> Incidence {
    let to_light = position - p.as_dvec3();
    let dist = to_light.length();
    let atten = attenuation(a.constant, a.linear, a.quadratic, dist) as f32;
    Incidence {
        l: to_light.normalize_or_zero().as_vec3(),
        dist: dist as f32,
        strength: atten * spot,
        attenuation: atten,
        spot,
    }
}

/// A point of the sphere `(centre, radius)` seen from `p`: `uv ∈ [0,1)²`
/// maps to the unit disc (polar, area-uniform), the disc is placed across
/// the direction from `p` to the centre, and the point is lifted onto the
/// hemisphere facing `p`. When `p` is inside the sphere, the centre.
fn sphere_cap_point(centre: DVec3, radius: f64, p: DVec3, uv: glam::Vec2) -> Vec3 {
    let axis = centre - p;
    let dist = axis.length();
    if dist <= radius || dist == 0.0 {
        return centre.as_vec3();
    }
    let axis = axis / dist;
    let (a, b) = axis.any_orthonormal_pair();
    let rho = (uv.x as f64).sqrt();
    let phi = std::f64::consts::TAU * uv.y as f64;
    let (x, y) = (rho * phi.cos(), rho * phi.sin());
    let h = (1.0 - x * x - y * y).max(0.0).sqrt();
    (centre + radius * (x * a + y * b - h * axis)).as_vec3()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(kind: LightKind) -> Emitter {
        Emitter::new(&Light::single(kind, Color::ONE))
    }

    #[test]
    fn directional_light_comes_from_minus_its_direction() {
        let e = light(LightKind::Directional {
            direction: DVec3::new(0.0, -2.0, 0.0),
        });
        let i = e.incidence(Vec3::new(5.0, 5.0, 5.0));
        assert_eq!(i.l, Vec3::Y);
        assert_eq!(i.dist, f32::INFINITY);
        assert_eq!(i.strength, 1.0);
    }

    #[test]
    fn point_light_attenuates_with_distance() {
        // Light 4 units above p with (0, 0, 1): strength 1/16.
        let e = light(LightKind::Point {
            position: DVec3::new(0.0, 4.0, 0.0),
            attenuation: Attenuation {
                constant: 0.0,
                linear: 0.0,
                quadratic: 1.0,
            },
        });
        let i = e.incidence(Vec3::ZERO);
        assert_eq!(i.l, Vec3::Y);
        assert_eq!(i.dist, 4.0);
        assert_eq!(i.strength, 1.0 / 16.0);
    }

    #[test]
    fn spot_light_cone() {
        // Spot at (0,10,0) pointing down, cut-off 30°, drop-off 1, no attenuation.
        let e = light(LightKind::Spot {
            position: DVec3::new(0.0, 10.0, 0.0),
            direction: DVec3::NEG_Y,
            attenuation: Attenuation::NONE,
            cutoff: 30f64.to_radians(),
            dropoff: 1.0,
        });
        // Straight below: cos α = 1.
        assert!((e.incidence(Vec3::ZERO).strength - 1.0).abs() < 1e-6);
        // At 29° off the axis: cos 29° = 0.87462.
        let inside = Vec3::new(10.0 * 29f32.to_radians().tan(), 0.0, 0.0);
        let s = e.incidence(inside).strength;
        assert!((s - 29f32.to_radians().cos()).abs() < 1e-5, "{s}");
        // At 31°: outside the cone.
        let outside = Vec3::new(10.0 * 31f32.to_radians().tan(), 0.0, 0.0);
        assert_eq!(e.incidence(outside).strength, 0.0);
    }

    #[test]
    fn sphere_light_samples_lie_on_the_facing_cap() {
        let e = light(LightKind::Sphere {
            position: DVec3::new(0.0, 10.0, 0.0),
            radius: 2.0,
            attenuation: Attenuation::NONE,
        });
        let mut rng = Rng::for_pixel(0, 0);
        assert_eq!(e.shadow_rays(1), 1);
        assert_eq!(
            e.shadow_target(Vec3::ZERO, 0, 1, &mut rng),
            Some(Vec3::new(0.0, 10.0, 0.0))
        );
        assert_eq!(e.shadow_rays(16), 16);
        for k in 0..16 {
            let q = e.shadow_target(Vec3::ZERO, k, 16, &mut rng).unwrap();
            let from_centre = q - Vec3::new(0.0, 10.0, 0.0);
            assert!((from_centre.length() - 2.0).abs() < 1e-4);
            assert!(from_centre.y <= 0.0, "on the lower cap, facing p: {q}");
        }
    }
}
