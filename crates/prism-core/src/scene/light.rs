use super::Color;
use glam::DVec3;

/// `A_L = 1 / (constant + linear·d + quadratic·d²)` (SPEC section 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f64,
    pub linear: f64,
    pub quadratic: f64,
}

impl Attenuation {
    pub const NONE: Attenuation = Attenuation {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// `direction` is the way the light travels; `l = -normalize(direction)`.
    Directional { direction: DVec3 },
    Point {
        position: DVec3,
        attenuation: Attenuation,
    },
    /// `cutoff` is the half angle of the cone in radians.
    Spot {
        position: DVec3,
        direction: DVec3,
        attenuation: Attenuation,
        cutoff: f64,
        dropoff: f64,
    },
    /// Dialect c `#light_sphere`: a spherical area light (soft shadows).
    Sphere {
        position: DVec3,
        radius: f64,
        attenuation: Attenuation,
    },
}

/// A light. Dialects with one light colour set `diffuse = specular = colour`
/// and `ambient = 0`; dialect c carries three colours (SPEC section 3).
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    pub name: Option<String>,
}

impl Light {
    /// A light of one colour, as every dialect but c writes them.
    pub fn single(kind: LightKind, color: Color) -> Light {
        Light {
            kind,
            ambient: Color::ZERO,
            diffuse: color,
            specular: color,
            name: None,
        }
    }
}
