//! Auxiliary outputs (`--aov`, SPEC section 5): facts about the first hit of
//! each pixel's centre ray instead of its colour.
//!
//! Values, one RGB triple per pixel (the same in all three channels for depth
//! and id), as written to `.pfm` and `.exr`:
//! * `depth`: the ray distance `t` of the first hit, `+inf` for a miss;
//! * `normal`: the shading normal turned to face the ray (SPEC's `n`), xyz;
//!   `(0,0,0)` for a miss;
//! * `id`: the object index in file order, `-1` for a miss;
//! * `emissive`, `ambient`, `diffuse`, `specular`, `reflected`,
//!   `transmitted`: that term of the pixel's colour at its camera hits,
//!   averaged over its samples like the colour (see [`Term`]); the six add
//!   up to the pixel's colour. `shadowed`: the light its shadows removed.
//!
//! The 8-bit formats cannot hold those, so [`to_displayable`] maps them:
//! depth to grey, nearest hit 1.0 down to farthest hit 0.1, misses 0;
//! normal to `0.5·(n + 1)`, misses 0; id to a fixed colour per object (a hash
//! of the index, each channel in [0.25, 1]), misses 0; the terms are colours
//! and are stored as they are.

use super::film::Film;
pub use super::terms::Term;
use crate::geometry::SurfaceHit;
use crate::scene::Color;
use glam::Vec3;

/// Which auxiliary image to make (`--aov`); its values are in the module
/// documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aov {
    /// Ray distance `t` of the first hit, `+inf` for a miss.
    Depth,
    /// Facing shading normal `n` of the first hit as xyz, zero for a miss.
    Normal,
    /// Object index of the first hit in file order, `-1` for a miss.
    Id,
    /// One term of the colour (see [`Term`]).
    Term(Term),
}

/// The terms' AOV names, in the order [`Aov::NAMES`] lists them.
const TERMS: [(&str, Term); 7] = [
    ("emissive", Term::Emissive),
    ("ambient", Term::Ambient),
    ("diffuse", Term::Diffuse),
    ("specular", Term::Specular),
    ("reflected", Term::Reflected),
    ("transmitted", Term::Transmitted),
    ("shadowed", Term::Shadowed),
];

impl Aov {
    /// The names [`Aov::parse`] accepts, for messages.
    pub const NAMES: &'static str =
        "depth, normal, id, emissive, ambient, diffuse, specular, reflected, transmitted, shadowed";

    /// The name `--aov` and the AOV file names use (one of [`Aov::NAMES`]).
    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Id => "id",
            Aov::Term(t) => TERMS
                .iter()
                .find(|(_, x)| *x == t)
                .map_or("term", |(n, _)| n),
        }
    }

    /// One of [`Aov::NAMES`].
    pub fn parse(name: &str) -> Result<Aov, String> {
        match name {
            "depth" => Ok(Aov::Depth),
            "normal" => Ok(Aov::Normal),
            "id" => Ok(Aov::Id),
            _ => TERMS
                .iter()
                .find(|(n, _)| *n == name)
                .map(|&(_, t)| Aov::Term(t))
                .ok_or_else(|| {
                    format!(
                        "unknown auxiliary output `{name}`; expected one of {}",
                        Aov::NAMES
                    )
                }),
        }
    }

    /// The value of a pixel whose centre ray has direction `dir` and first
    /// hit `hit`, for the AOVs that are facts of that hit (`None` for the
    /// terms, which take the pixel's whole trace).
    pub fn value(self, dir: Vec3, hit: Option<&SurfaceHit>) -> Option<Color> {
        Some(match (self, hit) {
            (Aov::Depth, Some(h)) => Color::splat(h.t),
            (Aov::Depth, None) => Color::splat(f32::INFINITY),
            (Aov::Normal, Some(h)) => super::shading::face_forward(h.ns, -dir),
            (Aov::Normal, None) => Color::ZERO,
            (Aov::Id, Some(h)) => Color::splat(h.object as f32),
            (Aov::Id, None) => Color::splat(-1.0),
            (Aov::Term(_), _) => return None,
        })
    }
}

/// The AOV mapped to \[0,1\] for 8-bit files (see the module documentation).
pub fn to_displayable(film: &Film, aov: Aov) -> Film {
    let pixels = match aov {
        Aov::Depth => {
            let finite = film.pixels.iter().map(|c| c.x).filter(|t| t.is_finite());
            let (near, far) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
            let span = far - near;
            film.pixels
                .iter()
                .map(|c| {
                    if !c.x.is_finite() {
                        Color::ZERO
                    } else if span > 0.0 {
                        Color::splat(1.0 - 0.9 * (c.x - near) / span)
                    } else {
                        Color::ONE
                    }
                })
                .collect()
        }
        Aov::Normal => film
            .pixels
            .iter()
            .map(|n| {
                if *n == Vec3::ZERO {
                    Color::ZERO
                } else {
                    0.5 * (*n + 1.0)
                }
            })
            .collect(),
        Aov::Id => film.pixels.iter().map(|c| id_color(c.x)).collect(),
        Aov::Term(_) => film.pixels.clone(),
    };
    Film {
        width: film.width,
        height: film.height,
        pixels,
    }
}

/// A fixed colour for object `id` (negative: a miss, black).
fn id_color(id: f32) -> Color {
    if id < 0.0 {
        return Color::ZERO;
    }
    let mut h = (id as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    h ^= h >> 29;
    let channel = |shift: u32| 0.25 + 0.75 * ((h >> shift) & 0xff) as f32 / 255.0;
    Color::new(channel(0), channel(8), channel(16))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn hit(t: f32, object: u32) -> SurfaceHit {
        SurfaceHit {
            t,
            p: Vec3::ZERO,
            ng: Vec3::Z,
            ns: Vec3::Z,
            uv: Vec2::ZERO,
            material: 0,
            object,
            closed: true,
            p_error: 0.0,
            shape: crate::geometry::NO_SHAPE,
        }
    }

    #[test]
    fn values_of_hits_and_misses() {
        let d = -Vec3::Z;
        let value = |a: Aov, dir, h: Option<&SurfaceHit>| a.value(dir, h).unwrap();
        assert_eq!(value(Aov::Depth, d, Some(&hit(2.5, 0))), Color::splat(2.5));
        assert_eq!(value(Aov::Depth, d, None), Color::splat(f32::INFINITY));
        // Ray travelling +z meets a normal +z from behind: flipped to -z.
        assert_eq!(value(Aov::Normal, Vec3::Z, Some(&hit(1.0, 0))), -Vec3::Z);
        assert_eq!(value(Aov::Id, d, Some(&hit(1.0, 7))), Color::splat(7.0));
        assert_eq!(value(Aov::Id, d, None), Color::splat(-1.0));
        assert_eq!(Aov::Term(Term::Diffuse).value(d, None), None);
        assert_eq!(Aov::parse("normal"), Ok(Aov::Normal));
        assert!(Aov::parse("albedo")
            .unwrap_err()
            .contains("depth, normal, id"));
        for name in Aov::NAMES.split(", ") {
            assert_eq!(Aov::parse(name).map(Aov::name), Ok(name));
        }
    }

    #[test]
    fn depth_maps_near_to_white_and_misses_to_black() {
        let film = Film {
            width: 3,
            height: 1,
            pixels: vec![
                Color::splat(2.0),
                Color::splat(f32::INFINITY),
                Color::splat(4.0),
            ],
        };
        let shown = to_displayable(&film, Aov::Depth);
        assert_eq!(shown.pixels[..2], [Color::ONE, Color::ZERO]);
        // Farthest: 1 - 0.9·(4-2)/(4-2) = 0.1.
        assert!((shown.pixels[2] - Color::splat(0.1)).abs().max_element() < 1e-6);
    }

    #[test]
    fn normals_and_ids_map_into_the_unit_cube() {
        let film = Film {
            width: 2,
            height: 1,
            pixels: vec![-Vec3::X, Vec3::ZERO],
        };
        let shown = to_displayable(&film, Aov::Normal);
        assert_eq!(shown.pixels, vec![Color::new(0.0, 0.5, 0.5), Color::ZERO]);
        let a = id_color(3.0);
        assert_eq!(a, id_color(3.0));
        assert_ne!(a, id_color(4.0));
        assert!(a.min_element() >= 0.25 && a.max_element() <= 1.0);
        assert_eq!(id_color(-1.0), Color::ZERO);
    }
}
