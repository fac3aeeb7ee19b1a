use super::Color;
use glam::DVec3;

/// `A_L = 1 / (constant + linear·d + quadratic·d²)` (SPEC section 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// The constant term `ca`.
    pub constant: f64,
    /// The coefficient `la` of the distance.
    pub linear: f64,
    /// The coefficient `qa` of the squared distance.
    pub quadratic: f64,
}

impl Attenuation {
    /// No attenuation: `A_L = 1` at every distance.
    pub const NONE: Attenuation = Attenuation {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };
}

/// Where a light is and how its strength varies (SPEC section 3). Positions
/// and directions are in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// `direction` is the way the light travels; `l = -normalize(direction)`.
    Directional {
        /// The way the light travels (need not be unit length).
        direction: DVec3,
    },
    /// A point light, shining equally in every direction.
    Point {
        /// Where the light is.
        position: DVec3,
        /// Its fall-off with distance.
        attenuation: Attenuation,
    },
    /// `cutoff` is the half angle of the cone in radians.
    Spot {
        /// The apex of the cone.
        position: DVec3,
        /// The cone's axis, the way the light shines (need not be unit
        /// length).
        direction: DVec3,
        /// Its fall-off with distance.
        attenuation: Attenuation,
        /// Half angle of the cone, in radians; no light outside it.
        cutoff: f64,
        /// Exponent `sd` of the spot effect `max(0, cos α)^sd` inside the
        /// cone.
        dropoff: f64,
    },
    /// Dialect c `#light_sphere`: a spherical area light (soft shadows).
    Sphere {
        /// The centre, where it shades from as a point light.
        position: DVec3,
        /// Its radius, over which shadow rays are spread
        /// (`--light-samples`).
        radius: f64,
        /// Its fall-off with distance.
        attenuation: Attenuation,
    },
}

/// A light. Dialects with one light colour set `diffuse = specular = colour`
/// and `ambient = 0`; dialect c carries three colours (SPEC section 3).
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Where it is and how it falls off.
    pub kind: LightKind,
    /// Colour added to the ambient term `Σ IL_ambient·Ka` (dialect c; zero
    /// elsewhere).
    pub ambient: Color,
    /// Colour `IL` multiplying the diffuse term `Kd`.
    pub diffuse: Color,
    /// Colour `IL` multiplying the highlight term `Ks`.
    pub specular: Color,
    /// The name the file gives the light (dialect d), if any.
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
