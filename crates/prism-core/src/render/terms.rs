//! The per-term AOVs (`--aov ambient|diffuse|…`): the camera hit's colour
//! split into the terms of SPEC 3 and 4, recorded by an [`Observer`] on the
//! renderer's recursion. The six terms of a pixel add up to its colour
//! (to rounding); `shadowed` is the light the shadows took away, so
//! colour + shadowed is what the pixel would be were its camera hit
//! unshadowed.

use super::observe::{LightShare, Observer, RayKind};
use super::shading::SurfaceColors;
use crate::geometry::{Ray, SurfaceHit};
use crate::scene::Color;
use glam::Vec3;

/// One term of a camera hit's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Term {
    /// `Ke`.
    Emissive,
    /// `Ka·(Ia + Σ IL_a)`.
    Ambient,
    /// `Σ_L A_L·SP_L·S_L·Kd·IL_d·(max(0, n·l) + Kt·max(0, -n·l))`.
    Diffuse,
    /// `Σ_L A_L·SP_L·S_L·Ks·IL_s·(spec(n, l) + Kt·spec(-n, l))`.
    Specular,
    /// `Ks·` the reflected ray's colour.
    Reflected,
    /// `Kt·` the transmitted ray's colour.
    Transmitted,
    /// `Σ_L A_L·SP_L·(1 − S_L)·(diffuse + specular response)`: the light
    /// the shadows removed.
    Shadowed,
}

/// A render with one term of the formula scaled at every hit (0 removes
/// it, 2 counts it twice): the image a tracer with that mistake makes.
/// `Shadowed` cannot be scaled (rendering without shadows is
/// [`RenderOptions::shadows`](super::RenderOptions::shadows)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermChange {
    /// Which term.
    pub term: Term,
    /// What it is multiplied by.
    pub factor: f32,
}

/// The factor each term is multiplied by (1 everywhere but the changed one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TermFactors {
    pub emissive: f32,
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub reflected: f32,
    pub transmitted: f32,
}

impl TermFactors {
    pub fn of(change: TermChange) -> TermFactors {
        let mut f = TermFactors {
            emissive: 1.0,
            ambient: 1.0,
            diffuse: 1.0,
            specular: 1.0,
            reflected: 1.0,
            transmitted: 1.0,
        };
        let slot = match change.term {
            Term::Emissive => &mut f.emissive,
            Term::Ambient => &mut f.ambient,
            Term::Diffuse => &mut f.diffuse,
            Term::Specular => &mut f.specular,
            Term::Reflected => &mut f.reflected,
            Term::Transmitted => &mut f.transmitted,
            Term::Shadowed => return f,
        };
        *slot = change.factor;
        f
    }
}

/// The terms of one sample's camera hit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TermColors {
    /// See [`Term::Emissive`].
    pub emissive: Color,
    /// See [`Term::Ambient`].
    pub ambient: Color,
    /// See [`Term::Diffuse`].
    pub diffuse: Color,
    /// See [`Term::Specular`].
    pub specular: Color,
    /// See [`Term::Reflected`].
    pub reflected: Color,
    /// See [`Term::Transmitted`].
    pub transmitted: Color,
    /// See [`Term::Shadowed`].
    pub shadowed: Color,
}

impl TermColors {
    /// The value of `term`.
    pub fn get(&self, term: Term) -> Color {
        match term {
            Term::Emissive => self.emissive,
            Term::Ambient => self.ambient,
            Term::Diffuse => self.diffuse,
            Term::Specular => self.specular,
            Term::Reflected => self.reflected,
            Term::Transmitted => self.transmitted,
            Term::Shadowed => self.shadowed,
        }
    }
}

/// Records the camera hit's terms (deeper hits only through the colours
/// their rays bring back).
#[derive(Default)]
pub(crate) struct TermRecorder {
    /// Rays open: 1 while at the camera ray's own hit.
    level: u32,
    /// The camera hit's `Ks` and `Kt`, for its children's shares.
    specular: Color,
    transmission: Color,
    /// The kind of the camera hit's child ray being traced.
    child: Option<RayKind>,
    pub terms: TermColors,
}

impl Observer for TermRecorder {
    const ACTIVE: bool = true;

    fn ray(&mut self, kind: RayKind, _ray: &Ray, _depth: u32, _weight: Color) {
        self.level += 1;
        if self.level == 2 {
            self.child = Some(kind);
        }
    }

    fn hit(&mut self, _hit: &SurfaceHit, _n: Vec3, colors: &SurfaceColors, _texel: Option<Color>) {
        if self.level == 1 {
            self.specular = colors.specular;
            self.transmission = colors.transmission;
        }
    }

    fn local(&mut self, emissive: Color, ambient: Color) {
        if self.level == 1 {
            self.terms.emissive = emissive;
            self.terms.ambient = ambient;
        }
    }

    fn light(&mut self, share: LightShare) {
        if self.level != 1 {
            return;
        }
        let strength = share.attenuation * share.spot;
        let t = &share.terms;
        let kt = self.transmission;
        let diffuse = t.diffuse + kt * t.back_diffuse;
        let specular = t.specular + kt * t.back_specular;
        self.terms.diffuse += strength * share.shadow * diffuse;
        self.terms.specular += strength * share.shadow * specular;
        self.terms.shadowed += strength * (Color::ONE - share.shadow) * (diffuse + specular);
    }

    fn done(&mut self, color: Color) {
        // A child of the camera hit closing: its share of the pixel.
        if self.level == 2 {
            match self.child {
                Some(RayKind::Reflected) => self.terms.reflected = self.specular * color,
                Some(RayKind::Transmitted) => self.terms.transmitted = self.transmission * color,
                _ => {}
            }
        }
        self.level = self.level.saturating_sub(1);
    }
}
