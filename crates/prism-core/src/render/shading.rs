//! The local illumination formulas of SPEC section 3 (slides 16-28) and the
//! ray directions of section 4 (slides 31-35), as pure functions of unit
//! vectors and colours.

use crate::scene::Color;
use glam::Vec3;

/// The colours of a material at one point, textures applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceColors {
    pub emissive: Color,
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    pub transmission: Color,
    pub shininess: f32,
}

/// The shading normal turned to face the viewer: `n·w ≥ 0`.
/// `-ns` is a flip of the sign bits, done without a branch (rays meet
/// glass from either side in turn: mispredicted).
pub fn face_forward(ns: Vec3, w: Vec3) -> Vec3 {
    let flip = ((ns.dot(w) < 0.0) as u32) << 31;
    Vec3::from_array(ns.to_array().map(|v| f32::from_bits(v.to_bits() ^ flip)))
}

/// `spec(m, l) = max(0, v·R)^N` with `R = 2(m·l)m - l`, and 0 when
/// `m·l ≤ 0`. `powf` gives `0^0 = 1`, as the SPEC asks.
pub fn phong_specular(m: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    let ml = m.dot(l);
    if ml <= 0.0 {
        return 0.0;
    }
    let r = 2.0 * ml * m - l;
    v.dot(r).max(0.0).powf(shininess)
}

/// The four parts of one light's response (see [`light_response`]): the
/// front diffuse and specular terms and the back-lighting ones of slide 28
/// (before their `Kt` factor; zero when `Kt` is zero).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerms {
    /// `Kd·IL_d·max(0, n·l)`.
    pub diffuse: Color,
    /// `Ks·IL_s·spec(n, l)`.
    pub specular: Color,
    /// `Kd·IL_d·max(0, -n·l)`.
    pub back_diffuse: Color,
    /// `Ks·IL_s·spec(-n, l)`.
    pub back_specular: Color,
}

impl LightTerms {
    /// `diffuse + specular + Kt·(back_diffuse + back_specular)`, the sum
    /// taken in the order `light_response` has always used.
    pub fn total(&self, transmission: Color) -> Color {
        let front = self.diffuse + self.specular;
        if transmission == Color::ZERO {
            return front;
        }
        front + transmission * (self.back_diffuse + self.back_specular)
    }
}

/// The parts of [`light_response`], separately.
// Inlined into the shading loop: out of line, its four colours went
// through memory on every light of every hit.
#[inline(always)]
pub fn light_terms(
    s: &SurfaceColors,
    n: Vec3,
    w: Vec3,
    l: Vec3,
    il_diffuse: Color,
    il_specular: Color,
) -> LightTerms {
    // Without `Ks` the highlight's `powf` is skipped: a finite exponent
    // in `[0, 1e7)` keeps `spec` finite (its base is at most 1 + a few
    // ulps), so the term is `0·IL_s·0`, the same (signed) zero or NaN as
    // with the true `spec`.
    let no_highlight = s.specular == Color::ZERO && (0.0..1e7).contains(&s.shininess);
    let side = |m: Vec3| {
        let spec = if no_highlight {
            0.0
        } else {
            phong_specular(m, l, w, s.shininess)
        };
        (
            s.diffuse * il_diffuse * m.dot(l).max(0.0),
            s.specular * il_specular * spec,
        )
    };
    let (diffuse, specular) = side(n);
    let (back_diffuse, back_specular) = if s.transmission == Color::ZERO {
        (Color::ZERO, Color::ZERO)
    } else {
        side(-n)
    };
    LightTerms {
        diffuse,
        specular,
        back_diffuse,
        back_specular,
    }
}

/// What one light of diffuse colour `il_diffuse` and specular colour
/// `il_specular`, arriving from direction `l`, adds at a point seen from `w`
/// with facing normal `n`, before shadow, attenuation and spot factors:
/// the front term `Kd·IL_d·max(0, n·l) + Ks·IL_s·spec(n, l)` plus the
/// back-lighting term of slide 28, `Kt·(Kd·IL_d·max(0, -n·l) + Ks·IL_s·spec(-n, l))`.
/// For one-colour lights `IL_d = IL_s = IL`, which is SPEC 3's formula.
/// The tests' statement of the formula; the renderer takes its parts,
/// [`light_terms`], and their [`LightTerms::total`].
#[cfg(test)]
pub fn light_response(
    s: &SurfaceColors,
    n: Vec3,
    w: Vec3,
    l: Vec3,
    il_diffuse: Color,
    il_specular: Color,
) -> Color {
    light_terms(s, n, w, l, il_diffuse, il_specular).total(s.transmission)
}

/// `1 / (ca + la·d + qa·d²)`, or 1 when that denominator is not positive.
pub fn attenuation(constant: f64, linear: f64, quadratic: f64, dist: f64) -> f64 {
    let denom = constant + linear * dist + quadratic * dist * dist;
    // Unattenuated lights (the common case) skip the division: 1 / 1 = 1.
    if denom == 1.0 {
        1.0
    } else if denom > 0.0 {
        1.0 / denom
    } else {
        1.0
    }
}

/// The spot effect `max(0, cos α)^sd` if `cos α ≥ cos(sc)`, else 0, given
/// `cos α = normalize(spot_dir)·normalize(P - light_pos)` and `cos(sc)`.
pub fn spot_factor(cos_alpha: f32, cos_cutoff: f32, dropoff: f32) -> f32 {
    if cos_alpha >= cos_cutoff {
        cos_alpha.max(0.0).powf(dropoff)
    } else {
        0.0
    }
}

/// Mirror direction `r = 2(n·w)n - w` (slide 31).
pub fn reflect(n: Vec3, w: Vec3) -> Vec3 {
    2.0 * n.dot(w) * n - w
}

/// Snell refraction of slide 35 with `η = ηi/ηr`, facing normal `n`,
/// `w` toward the viewer: `cos θi = n·w`, `sin²θr = η²(1 - cos²θi)`,
/// `d' = (η·cos θi - cos θr)·n - η·w`; `None` on total internal reflection
/// (`sin θr > 1`).
pub fn refract(n: Vec3, w: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = n.dot(w);
    let sin2_r = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_r > 1.0 {
        return None;
    }
    let cos_r = (1.0 - sin2_r).sqrt();
    Some(((eta * cos_i - cos_r) * n - eta * w).normalize())
}

/// `η = ηi/ηr` for a ray with direction `d` crossing a closed surface of
/// geometric (outward) normal `ng` and index `ior` (`≤ 0` means 1):
/// entering (`d·ng < 0`) goes from 1 to `ior`, leaving from `ior` to 1.
pub fn relative_ior(d: Vec3, ng: Vec3, ior: f32) -> f32 {
    let ior = if ior <= 0.0 { 1.0 } else { ior };
    if d.dot(ng) < 0.0 {
        1.0 / ior
    } else {
        ior
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    fn matte(kd: f32, ks: f32, kt: f32, shininess: f32) -> SurfaceColors {
        SurfaceColors {
            emissive: Color::ZERO,
            ambient: Color::ZERO,
            diffuse: Color::splat(kd),
            specular: Color::splat(ks),
            transmission: Color::splat(kt),
            shininess,
        }
    }

    #[test]
    fn attenuation_at_a_known_distance() {
        // ca = 1, la = 0.5, qa = 0.25 at d = 2: 1 + 1 + 1 = 3 -> 1/3.
        assert!((attenuation(1.0, 0.5, 0.25, 2.0) - 1.0 / 3.0).abs() < 1e-12);
        // The course's (0, 0, 1) at d = 4: 1/16.
        assert_eq!(attenuation(0.0, 0.0, 1.0, 4.0), 1.0 / 16.0);
        // A zero or negative denominator means no attenuation.
        assert_eq!(attenuation(0.0, 0.0, 0.0, 3.0), 1.0);
        assert_eq!(attenuation(-5.0, 1.0, 0.0, 2.0), 1.0);
    }

    #[test]
    fn spot_factor_at_the_cut_off() {
        // Cut-off 30°: cos = 0.8660254. Drop-off 2.
        let cc = 30f32.to_radians().cos();
        // Just inside (29.9°): cos α^2 = cos²(29.9°) ≈ 0.75087.
        let inside = 29.9f32.to_radians().cos();
        let f = spot_factor(inside, cc, 2.0);
        assert!((f - inside * inside).abs() < 1e-7 && f > 0.75, "{f}");
        // Just outside (30.1°): 0.
        assert_eq!(spot_factor(30.1f32.to_radians().cos(), cc, 2.0), 0.0);
        // Drop-off 0: a hard-edged cone of factor 0^0.. = 1 inside.
        assert_eq!(spot_factor(inside, cc, 0.0), 1.0);
        // A cut-off beyond 90° admits points behind the light with factor max(0,cos)^sd = 0.
        assert_eq!(spot_factor(-0.5, 120f32.to_radians().cos(), 1.0), 0.0);
    }

    #[test]
    fn specular_peak_and_falloff() {
        let n = Vec3::Z;
        let l = Vec3::new(1.0, 0.0, 1.0).normalize();
        // Viewer exactly along the mirror direction R = 2(n·l)n - l = (-1,0,1)/√2: v·R = 1 -> 1^N = 1
        // (f32 rounding leaves v·R one ulp below 1; ^50 stays within 1e-5).
        let v = Vec3::new(-1.0, 0.0, 1.0).normalize();
        assert!((phong_specular(n, l, v, 50.0) - 1.0).abs() < 1e-5);
        // Viewer along n: v·R = cos 45° = 0.70711; ^2 = 0.5.
        assert!((phong_specular(n, l, Vec3::Z, 2.0) - 0.5).abs() < 1e-6);
        // Light below the surface: 0 even with N = 0.
        assert_eq!(phong_specular(n, -l, v, 0.0), 0.0);
        // N = 0 and v·R = 0 (viewer along l... here v ⟂ R): 0^0 = 1.
        let perp = Vec3::new(1.0, 0.0, 1.0).normalize();
        assert_eq!(phong_specular(n, l, perp, 0.0), 1.0);
    }

    #[test]
    fn no_highlight_without_ks_is_the_full_formula_bit_for_bit() {
        let mut state = 0x9E3779B97F4A7C15u64;
        let mut unit = || {
            let mut c = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 40) as f32 / (1u64 << 23) as f32 - 1.0
            };
            Vec3::new(c(), c(), c()).normalize_or(Vec3::Z)
        };
        for i in 0..2000 {
            let shininess = [0.0, 1.0, 3.0827, 100000.0, 9.9e6][i % 5];
            let s = matte(0.7, 0.0, [0.0, 0.4][i % 2], shininess);
            let (n, w, l) = (unit(), unit(), unit());
            let il = Color::new(1.0, -0.5, 0.0);
            let side = |m: Vec3| {
                s.diffuse * il * m.dot(l).max(0.0)
                    + s.specular * il * phong_specular(m, l, w, s.shininess)
            };
            let full = side(n) + s.transmission * side(-n);
            let got = light_response(&s, n, w, l, il, il);
            assert_eq!(
                got.to_array().map(f32::to_bits),
                full.to_array().map(f32::to_bits)
            );
        }
    }

    #[test]
    fn head_on_diffuse_and_specular() {
        // Light, viewer and normal all along +z: Kd·1 + Ks·1^N = 0.5 + 0.25.
        let s = matte(0.5, 0.25, 0.0, 10.0);
        let c = light_response(&s, Vec3::Z, Vec3::Z, Vec3::Z, Color::ONE, Color::ONE);
        assert!(close(c, Color::splat(0.75)));
    }

    #[test]
    fn light_terms_are_the_parts_of_the_response() {
        // Head-on light with Kd 0.5, Ks 0.25, Kt 0.5 and a light behind:
        // front: diffuse 0.5·1·1, specular 0.25·1^10; the back side sees
        // max(0, -n·l) = 0 and spec(-n, l) = 0.
        let s = matte(0.5, 0.25, 0.5, 10.0);
        let t = light_terms(&s, Vec3::Z, Vec3::Z, Vec3::Z, Color::ONE, Color::ONE);
        assert!(close(t.diffuse, Color::splat(0.5)));
        assert!(close(t.specular, Color::splat(0.25)));
        assert_eq!(t.back_diffuse, Color::ZERO);
        let back = light_terms(&s, Vec3::Z, Vec3::Z, -Vec3::Z, Color::ONE, Color::ONE);
        // Light from behind: back diffuse Kd·1 = 0.5, times Kt in the total: 0.25.
        assert!(close(back.back_diffuse, Color::splat(0.5)));
        assert!(close(back.total(s.transmission), Color::splat(0.25)));
    }

    #[test]
    fn back_lighting_term_of_slide_28() {
        // Light behind the surface (l = -n) and Kt = 0.5, Kd = 0.8:
        // front term max(0, n·l) = 0; back term Kt·Kd·max(0, -n·l) = 0.5·0.8·1.
        // spec(-n, l): R = 2·1·(-n) - l = -n, v·R = w·(-n) = -1 -> 0.
        let s = matte(0.8, 0.3, 0.5, 4.0);
        let c = light_response(&s, Vec3::Z, Vec3::Z, -Vec3::Z, Color::ONE, Color::ONE);
        assert!(close(c, Color::splat(0.4)), "{c}");
        // Opaque (Kt = 0): nothing from behind.
        let c = light_response(
            &matte(0.8, 0.3, 0.0, 4.0),
            Vec3::Z,
            Vec3::Z,
            -Vec3::Z,
            Color::ONE,
            Color::ONE,
        );
        assert_eq!(c, Color::ZERO);
    }

    #[test]
    fn diffuse_and_specular_light_colours_are_separate() {
        // Dialect c: Kd multiplies IL_diffuse and Ks multiplies IL_specular.
        let s = matte(1.0, 1.0, 0.0, 1.0);
        let c = light_response(
            &s,
            Vec3::Z,
            Vec3::Z,
            Vec3::Z,
            Color::new(0.2, 0.0, 0.0),
            Color::new(0.0, 0.3, 0.0),
        );
        assert!(close(c, Color::new(0.2, 0.3, 0.0)));
    }

    #[test]
    fn mirror_direction() {
        // w = (1,0,1)/√2 about n = z: r = 2·(1/√2)·z - w = (-1,0,1)/√2.
        let w = Vec3::new(1.0, 0.0, 1.0).normalize();
        assert!(close(
            reflect(Vec3::Z, w),
            Vec3::new(-1.0, 0.0, 1.0).normalize()
        ));
    }

    #[test]
    fn snell_direction_and_total_internal_reflection() {
        // Entering glass (η = 1/1.5) at 45°: sin θr = 0.70711/1.5 = 0.47140,
        // cos θr = 0.88192; the ray keeps its tangential direction: d' = (sin θr, 0, -cos θr).
        let n = Vec3::Z;
        let w = Vec3::new(-1.0, 0.0, 1.0).normalize(); // ray travelling (+1, 0, -1)/√2
        let d = refract(n, w, 1.0 / 1.5).unwrap();
        assert!(close(d, Vec3::new(0.471_404_5, 0.0, -0.881_917_1)), "{d}");
        // Normal incidence passes straight.
        assert!(close(refract(n, Vec3::Z, 1.0 / 1.5).unwrap(), -Vec3::Z));
        // Leaving glass (η = 1.5) at 45°: sin θr = 1.06066 > 1 -> TIR.
        assert_eq!(refract(n, w, 1.5), None);
        // Critical angle 41.81° for 1.5: at 41° still refracts.
        let a = 41f32.to_radians();
        let w41 = Vec3::new(-a.sin(), 0.0, a.cos());
        assert!(refract(n, w41, 1.5).is_some());
    }

    #[test]
    fn entering_and_leaving_indices() {
        let ng = Vec3::Z;
        assert!((relative_ior(-Vec3::Z, ng, 1.5) - 1.0 / 1.5).abs() < 1e-7);
        assert_eq!(relative_ior(Vec3::Z, ng, 1.5), 1.5);
        assert_eq!(relative_ior(-Vec3::Z, ng, 0.0), 1.0);
        assert_eq!(relative_ior(Vec3::Z, ng, -2.0), 1.0);
    }

    #[test]
    fn facing_normal() {
        assert_eq!(face_forward(Vec3::Z, -Vec3::Z), -Vec3::Z);
        assert_eq!(face_forward(Vec3::Z, Vec3::Z), Vec3::Z);
    }
}
