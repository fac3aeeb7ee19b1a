use super::{Color, TextureId};

/// A material in the one normalised form of SPEC section 3. Readers convert:
/// a1/d shininess ×128, scalar transmission replicated to RGB, NFF's
/// `f` line mapped to these fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name the file gives it (`!name!` in dialects a and c, MTL's
    /// `newmtl`); empty or `default` where the format has none (NFF).
    pub name: String,
    /// Emission `Ke`, added whatever the lighting.
    pub emissive: Color,
    /// Ambient reflectance `Ka`, multiplied by the scene's `Ia`.
    pub ambient: Color,
    /// Diffuse reflectance `Kd`.
    pub diffuse: Color,
    /// Highlight colour and mirror-reflection weight.
    pub specular: Color,
    /// Phong exponent `N`, as used in `max(0, v·R)^N`.
    pub shininess: f32,
    /// Transmission `Kt` per channel.
    pub transmission: Color,
    /// Index of refraction; `≤ 0` means 1.
    pub ior: f32,
    /// The texture multiplying `Ka` and `Kd`, if any.
    pub texture: Option<TextureId>,
}

impl Material {
    /// The default material of a1/b (index -1): `Ka = 0.2`, `Kd = Ks = 0.8`,
    /// `N = 128`, no emission or transmission.
    pub fn default_material() -> Material {
        Material {
            name: "default".into(),
            emissive: Color::ZERO,
            ambient: Color::splat(0.2),
            diffuse: Color::splat(0.8),
            specular: Color::splat(0.8),
            shininess: 128.0,
            transmission: Color::ZERO,
            ior: 1.0,
            texture: None,
        }
    }
}
