//! The material of mesh files (OBJ, PLY) that name none, or none usable:
//! one definition, so every mesh reader renders such a file alike.

use crate::scene::{Color, Material};

/// The material of mesh files without (usable) materials: grey diffuse,
/// `Ka = 0.2·Kd`, no specular, `N = 1`.
pub(crate) fn default_mesh_material() -> Material {
    Material {
        name: "default".into(),
        emissive: Color::ZERO,
        ambient: Color::splat(0.16),
        diffuse: Color::splat(0.8),
        specular: Color::ZERO,
        shininess: 1.0,
        transmission: Color::ZERO,
        ior: 1.0,
        texture: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grey_diffuse_with_a_fifth_as_ambient() {
        let m = default_mesh_material();
        assert_eq!(m.diffuse, Color::splat(0.8));
        assert_eq!(m.ambient, Color::splat(0.16));
        assert_eq!((m.specular, m.transmission), (Color::ZERO, Color::ZERO));
        assert_eq!((m.shininess, m.ior, m.texture), (1.0, 1.0, None));
    }
}
