//! Whitted recursion (SPEC sections 3 and 4, slides 29-35): local
//! illumination with shadow rays, then mirror and transmitted rays down to
//! depth 0 or until a branch's weight falls below the cut-off.

use super::light::Emitter;
use super::observe::{LightShare, Observer, Occluder, RayKind, Unobserved, Untraced};
use super::options::RenderOptions;
use super::sampler::Rng;
use super::shading::{face_forward, light_terms, reflect, refract, relative_ior, SurfaceColors};
use super::stats::RayStats;
use super::terms::TermFactors;
use super::texture;
use crate::geometry::{Ray, SurfaceHit, World};
use crate::scene::{Color, Material, Scene, Texture};
use glam::Vec3;

/// Lights, and recursion depths, whose last occluder a tile remembers (see
/// `Whitted::transmittance`); deeper rays share the last depth's slots.
const REMEMBERED_LIGHTS: usize = 8;
const REMEMBERED_DEPTHS: usize = 6;

/// Per light and depth left, the shape that last blocked a shadow ray of
/// the tile being rendered: `World::transmittance_hinted` tries it first.
/// Only a hint (the answer does not depend on it). Depths have their own:
/// a pixel's camera hit and its reflection's hit are far apart, their
/// neighbours' are not.
pub struct Occluders([u32; REMEMBERED_LIGHTS * REMEMBERED_DEPTHS]);

impl Default for Occluders {
    fn default() -> Self {
        Occluders([u32::MAX; REMEMBERED_LIGHTS * REMEMBERED_DEPTHS])
    }
}

/// Which `Occluders` slot shadow rays toward `light` from a hit with
/// `depth` levels left use; `None` past the remembered lights.
fn occluder_slot(light: usize, depth: u32) -> Option<usize> {
    let depth = (depth as usize).min(REMEMBERED_DEPTHS - 1);
    (light < REMEMBERED_LIGHTS).then_some(depth * REMEMBERED_LIGHTS + light)
}

/// Everything the recursion reads; shared by all threads.
pub struct Whitted<'a> {
    world: &'a World,
    materials: &'a [Material],
    textures: &'a [Texture],
    /// Used for a material index the scene does not have (readers prevent it).
    fallback: Material,
    emitters: Vec<Emitter>,
    /// `Ia + Σ_L IL_ambient`: what multiplies `Ka` (SPEC 3; the light
    /// ambients are zero except in dialect c, where `Ia` is zero).
    ambient: Color,
    background: Color,
    cutoff: f32,
    shadows: bool,
    light_samples: u32,
    /// `RenderOptions::term_change`'s factors; `None` (the formula as it
    /// is) skips them.
    factors: Option<TermFactors>,
}

/// What one pixel's rays carry besides the ray: its generator (sphere-light
/// samples), its tile's ray counters and remembered occluders.
pub struct PixelState<'s> {
    pub rng: &'s mut Rng,
    pub stats: &'s mut RayStats,
    pub occluders: &'s mut Occluders,
}

impl<'a> Whitted<'a> {
    pub fn new(scene: &'a Scene, world: &'a World, options: &RenderOptions) -> Whitted<'a> {
        let ambient = scene.ambient + scene.lights.iter().map(|l| l.ambient).sum::<Color>();
        Whitted {
            world,
            materials: &scene.materials,
            textures: &scene.textures,
            fallback: Material::default_material(),
            emitters: scene.lights.iter().map(Emitter::new).collect(),
            ambient,
            background: scene.background,
            cutoff: options.cutoff,
            shadows: options.shadows,
            light_samples: options.light_samples,
            factors: options.term_change.map(TermFactors::of),
        }
    }

    /// The colour seen along `ray` (unit direction) with `depth` levels of
    /// recursion left; `weight` is the product of the `Ks`/`Kt` factors that
    /// led here (1 for a camera ray). The caller counts the ray itself.
    #[cfg(test)]
    pub fn trace(&self, ray: &Ray, depth: u32, weight: Color, st: &mut PixelState) -> Color {
        let hit = self.world.intersect(ray, f32::INFINITY);
        self.trace_from(ray, hit.as_ref(), depth, weight, st)
    }

    /// `trace` of a ray leaving the hit `from` (see
    /// `World::intersect_leaving`).
    #[allow(clippy::too_many_arguments)]
    fn trace_leaving<O: Observer>(
        &self,
        from: &SurfaceHit,
        kind: RayKind,
        ray: &Ray,
        depth: u32,
        weight: Color,
        st: &mut PixelState,
        obs: &mut O,
    ) -> Color {
        let hit = self.world.intersect_leaving(from, ray, f32::INFINITY);
        self.trace_observed(ray, hit.as_ref(), kind, depth, weight, st, obs)
    }

    /// `trace` with the ray's closest hit already found (camera rays are
    /// intersected as packets).
    pub fn trace_from(
        &self,
        ray: &Ray,
        hit: Option<&SurfaceHit>,
        depth: u32,
        weight: Color,
        st: &mut PixelState,
    ) -> Color {
        self.trace_observed(
            ray,
            hit,
            RayKind::Camera,
            depth,
            weight,
            st,
            &mut Unobserved,
        )
    }

    /// `trace_from` telling `obs` what happens; the colour is the same.
    #[allow(clippy::too_many_arguments)]
    pub fn trace_observed<O: Observer>(
        &self,
        ray: &Ray,
        hit: Option<&SurfaceHit>,
        kind: RayKind,
        depth: u32,
        weight: Color,
        st: &mut PixelState,
        obs: &mut O,
    ) -> Color {
        if O::ACTIVE {
            obs.ray(kind, ray, depth, weight);
        }
        let color = match hit {
            Some(hit) => self.shade(ray, hit, depth, weight, st, obs),
            None => self.background,
        };
        if O::ACTIVE {
            obs.done(color);
        }
        color
    }

    fn shade<O: Observer>(
        &self,
        ray: &Ray,
        hit: &SurfaceHit,
        depth: u32,
        weight: Color,
        st: &mut PixelState,
        obs: &mut O,
    ) -> Color {
        let w = -ray.dir;
        let n = face_forward(hit.ns, w);
        let mut s = self.surface_colors(hit);
        let mut ambient = self.ambient * s.ambient;
        // A changed term scales the colours it is made of; `Ks` and `Kt`
        // keep weighting the children's rays (so the cut-off sees the
        // same weights) and are scaled where they multiply the colour.
        let (mut ks, mut kt) = (s.specular, s.transmission);
        if let Some(f) = &self.factors {
            s.emissive *= f.emissive;
            ambient *= f.ambient;
            ks *= f.reflected;
            kt *= f.transmitted;
        }
        if O::ACTIVE {
            obs.hit(hit, n, &s, self.texel(hit));
            obs.local(s.emissive, ambient);
        }
        let mut color = s.emissive + ambient;
        for (light, emitter) in self.emitters.iter().enumerate() {
            let slot = occluder_slot(light, depth);
            color += self.direct(light, slot, emitter, hit, n, w, &s, st, obs);
        }
        if depth == 0 {
            if O::ACTIVE {
                for (kind, k) in [
                    (RayKind::Reflected, s.specular),
                    (RayKind::Transmitted, s.transmission),
                ] {
                    let why = if k.max_element() > 0.0 {
                        Untraced::Depth
                    } else {
                        Untraced::NoCoefficient
                    };
                    obs.untraced(kind, why);
                }
            }
            return color;
        }
        let reflected_weight = weight * s.specular;
        if self.worth_tracing(reflected_weight) {
            let r = reflect(n, w).normalize();
            let next = Ray::new(hit.spawn_origin(r), r);
            st.stats.reflected += 1;
            let kind = RayKind::Reflected;
            color +=
                ks * self.trace_leaving(hit, kind, &next, depth - 1, reflected_weight, st, obs);
        } else if O::ACTIVE {
            obs.untraced(RayKind::Reflected, self.why_untraced(reflected_weight));
        }
        let transmitted_weight = weight * s.transmission;
        if self.worth_tracing(transmitted_weight) {
            if let Some(t) = self.transmitted_direction(ray, hit) {
                let next = Ray::new(hit.spawn_origin(t), t);
                st.stats.transmitted += 1;
                let kind = RayKind::Transmitted;
                color += kt
                    * self.trace_leaving(hit, kind, &next, depth - 1, transmitted_weight, st, obs);
            } else if O::ACTIVE {
                obs.untraced(RayKind::Transmitted, Untraced::TotalInternalReflection);
            }
        } else if O::ACTIVE {
            obs.untraced(RayKind::Transmitted, self.why_untraced(transmitted_weight));
        }
        color
    }

    /// Why a branch of this weight is not traced (`worth_tracing` is false).
    fn why_untraced(&self, weight: Color) -> Untraced {
        let m = weight.max_element();
        if m > 0.0 {
            Untraced::Cutoff {
                weight: m,
                cutoff: self.cutoff,
            }
        } else {
            Untraced::NoCoefficient
        }
    }

    /// A branch is traced when the largest channel of its weight reaches the
    /// cut-off; a zero weight is never traced, even with a zero cut-off.
    fn worth_tracing(&self, weight: Color) -> bool {
        let m = weight.max_element();
        m > 0.0 && m >= self.cutoff
    }

    /// Thin surfaces pass the ray straight on; closed ones bend it by Snell's
    /// law about the facing shading normal, `None` on total internal
    /// reflection.
    pub(crate) fn transmitted_direction(&self, ray: &Ray, hit: &SurfaceHit) -> Option<Vec3> {
        if !hit.closed {
            return Some(ray.dir);
        }
        let w = -ray.dir;
        let eta = relative_ior(ray.dir, hit.ng, self.material(hit).ior);
        refract(face_forward(hit.ns, w), w, eta)
    }

    /// One light's direct and back-lighting terms at `hit`, shadowed.
    #[allow(clippy::too_many_arguments)]
    fn direct<O: Observer>(
        &self,
        light: usize,
        slot: Option<usize>,
        emitter: &Emitter,
        hit: &SurfaceHit,
        n: Vec3,
        w: Vec3,
        s: &SurfaceColors,
        st: &mut PixelState,
        obs: &mut O,
    ) -> Color {
        let inc = emitter.incidence(hit.p);
        let share = |terms, shadow, occluders, contribution| LightShare {
            light,
            l: inc.l,
            distance: inc.dist,
            attenuation: inc.attenuation,
            spot: inc.spot,
            terms,
            shadow,
            occluders,
            contribution,
        };
        if inc.strength <= 0.0 {
            if O::ACTIVE {
                obs.light(share(
                    Default::default(),
                    Color::ONE,
                    Vec::new(),
                    Color::ZERO,
                ));
            }
            return Color::ZERO;
        }
        let mut terms = light_terms(s, n, w, inc.l, emitter.diffuse, emitter.specular);
        if let Some(f) = &self.factors {
            terms.diffuse *= f.diffuse;
            terms.back_diffuse *= f.diffuse;
            terms.specular *= f.specular;
            terms.back_specular *= f.specular;
        }
        let unshadowed = terms.total(s.transmission);
        if unshadowed.max_element() <= 0.0 {
            if O::ACTIVE {
                obs.light(share(terms, Color::ONE, Vec::new(), Color::ZERO));
            }
            return Color::ZERO;
        }
        let shadow = self.shadow(slot, emitter, hit, inc.l, inc.dist, st);
        let contribution = inc.strength * shadow * unshadowed;
        if O::ACTIVE {
            let occluders = if O::OCCLUDERS && self.shadows {
                self.occluders_toward(hit, inc.l, inc.dist)
            } else {
                Vec::new()
            };
            obs.light(share(terms, shadow, occluders, contribution));
        }
        contribution
    }

    /// The surfaces between `hit` and the light (toward its centre), nearest
    /// first, found one after another by closest-hit queries: a report,
    /// not part of the shading (which takes the transmittance in one query).
    fn occluders_toward(&self, hit: &SurfaceHit, dir: Vec3, dist: f32) -> Vec<Occluder> {
        /// A shadow ray through more surfaces than this is not listed further.
        const LISTED: usize = 64;
        // `dist` is infinite for a directional light.
        let mut left = dist;
        let mut out = Vec::new();
        let (mut from, mut travelled) = (*hit, 0.0);
        while out.len() < LISTED {
            let ray = Ray::new(from.spawn_origin(dir), dir);
            let Some(next) = self.world.intersect_leaving(&from, &ray, left) else {
                break;
            };
            travelled += next.t;
            left -= next.t;
            out.push(Occluder {
                object: next.object,
                t: travelled,
                transmission: self.material(&next).transmission,
            });
            if self.material(&next).transmission == Color::ZERO {
                break;
            }
            from = next;
        }
        out
    }

    /// `S_L` (SPEC 4): the transmittance from the hit to the light, averaged
    /// over the light's shadow rays; 1 without shadows.
    // Inlined into the light loop, as before the observer came in: out of
    // line, its arguments and the light's data went through memory.
    #[inline(always)]
    fn shadow(
        &self,
        slot: Option<usize>,
        emitter: &Emitter,
        hit: &SurfaceHit,
        l: Vec3,
        dist: f32,
        st: &mut PixelState,
    ) -> Color {
        if !self.shadows {
            return Color::ONE;
        }
        let n = emitter.shadow_rays(self.light_samples);
        let mut sum = Color::ZERO;
        for k in 0..n {
            let (dir, t_max) = match emitter.shadow_target(hit.p, k, n, st.rng) {
                None => (l, f32::INFINITY),
                Some(_) if n == 1 => (l, dist),
                Some(target) => {
                    let to = target - hit.p;
                    (to.normalize_or_zero(), to.length())
                }
            };
            let origin = hit.spawn_origin(dir);
            st.stats.shadow += 1;
            sum += self.transmittance(slot, hit, &Ray::new(origin, dir), t_max, st.occluders);
        }
        // One ray (the common case) needs no division.
        if n == 1 {
            sum
        } else {
            sum / n as f32
        }
    }

    /// The transmittance of the shadow ray leaving `hit`, the last
    /// occluder of its `slot` tried first.
    fn transmittance(
        &self,
        slot: Option<usize>,
        hit: &SurfaceHit,
        ray: &Ray,
        t_max: f32,
        occluders: &mut Occluders,
    ) -> Color {
        let mut unremembered = u32::MAX;
        let last = (slot.and_then(|s| occluders.0.get_mut(s))).unwrap_or(&mut unremembered);
        (self.world).shadow_transmittance(hit, ray, t_max, self.cutoff, last)
    }

    fn material(&self, hit: &SurfaceHit) -> &Material {
        self.materials
            .get(hit.material as usize)
            .unwrap_or(&self.fallback)
    }

    /// The texture colour at the hit, if its material has a readable texture.
    fn texel(&self, hit: &SurfaceHit) -> Option<Color> {
        self.material(hit)
            .texture
            .and_then(|id| self.textures.get(id as usize))
            .and_then(|t| t.image.as_deref())
            .map(|img| texture::sample(img, hit.uv))
    }

    /// The material's colours at the hit, its texture (if it has a readable
    /// one) multiplying `Ka` and `Kd`.
    fn surface_colors(&self, hit: &SurfaceHit) -> SurfaceColors {
        let m = self.material(hit);
        let texel = self.texel(hit).unwrap_or(Color::ONE);
        SurfaceColors {
            emissive: m.emissive,
            ambient: m.ambient * texel,
            diffuse: m.diffuse * texel,
            specular: m.specular,
            transmission: m.transmission,
            shininess: m.shininess,
        }
    }
}
