//! What the Whitted recursion can report as it runs, for the tools that
//! take a pixel apart (`prism explain`, the per-term AOVs). The renderer's
//! own pass uses [`Unobserved`], whose `ACTIVE = false` lets the compiler
//! drop every report and the work done only to make one, so an observed
//! trace and the render run the same arithmetic on the same values.

use super::shading::{LightTerms, SurfaceColors};
use crate::geometry::{Ray, SurfaceHit};
use crate::scene::Color;
use glam::Vec3;

/// Why a ray was traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// From the eye through the pixel.
    Camera,
    /// The mirror ray of a surface with `Ks`.
    Reflected,
    /// The transmitted ray of a surface with `Kt`.
    Transmitted,
}

impl RayKind {
    /// `camera`, `reflected` or `transmitted`.
    pub fn name(self) -> &'static str {
        match self {
            RayKind::Camera => "camera",
            RayKind::Reflected => "reflected",
            RayKind::Transmitted => "transmitted",
        }
    }
}

/// Why a reflected or transmitted ray was not traced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Untraced {
    /// The surface has no `Ks` (or `Kt`): nothing to trace.
    NoCoefficient,
    /// No recursion depth left.
    Depth,
    /// The branch's weight (product of the factors down to it) has its
    /// largest channel below the cut-off.
    Cutoff {
        /// The largest channel of the weight.
        weight: f32,
        /// The cut-off it fell below.
        cutoff: f32,
    },
    /// Snell's law has no solution: total internal reflection.
    TotalInternalReflection,
}

/// One surface an explained shadow ray crossed before the light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occluder {
    /// The object crossed (see [`SurfaceHit::object`]).
    pub object: u32,
    /// Distance from the shaded point along the shadow ray.
    pub t: f32,
    /// The `Kt` of its material, which multiplies the shadow factor.
    pub transmission: Color,
}

/// One light's share at one hit.
#[derive(Clone, Debug, PartialEq)]
pub struct LightShare {
    /// The light's index in the scene's light list.
    pub light: usize,
    /// Unit vector toward the light.
    pub l: Vec3,
    /// Distance to the light (infinite for directional lights).
    pub distance: f32,
    /// `A_L`.
    pub attenuation: f32,
    /// `SP_L`.
    pub spot: f32,
    /// The response before attenuation, spot and shadow.
    pub terms: LightTerms,
    /// `S_L`: the shadow rays' transmittance (1 without shadows).
    pub shadow: Color,
    /// The surfaces the (first) shadow ray crossed, nearest first; filled
    /// only by an observer that asks for them ([`Observer::OCCLUDERS`]).
    pub occluders: Vec<Occluder>,
    /// What the light adds: `A_L·SP_L·S_L·(terms' total)`.
    pub contribution: Color,
}

/// Receives the recursion's events, in order: for every ray `ray`, then
/// `hit` (with `local` and one `light` per light, then `untraced` or the
/// children's own events) or nothing for a miss, then `done` with its
/// colour.
pub trait Observer {
    /// `false` only for [`Unobserved`].
    const ACTIVE: bool;
    /// Whether shadow rays' occluders are listed (a second walk along each
    /// shadow ray).
    const OCCLUDERS: bool = false;
    /// A ray is about to be traced with `depth` levels left below it.
    fn ray(&mut self, _kind: RayKind, _ray: &Ray, _depth: u32, _weight: Color) {}
    /// The ray met `hit`; `n` is the facing shading normal, `colors` the
    /// material's colours there, `texel` the texture colour if any.
    fn hit(&mut self, _hit: &SurfaceHit, _n: Vec3, _colors: &SurfaceColors, _texel: Option<Color>) {
    }
    /// The emissive term `Ke` and the ambient term `Ka·(Ia + Σ IL_a)`.
    fn local(&mut self, _emissive: Color, _ambient: Color) {}
    /// One light's share (lights that cannot reach the point report a zero
    /// contribution).
    fn light(&mut self, _share: LightShare) {}
    /// A child ray of this kind was not traced.
    fn untraced(&mut self, _kind: RayKind, _why: Untraced) {}
    /// The ray's colour (the background for a miss).
    fn done(&mut self, _color: Color) {}
}

/// The renderer's observer: hears nothing.
pub struct Unobserved;

impl Observer for Unobserved {
    const ACTIVE: bool = false;
}
