//! What `.ray` dialects a1, a2 and b share beyond the toolkit: their
//! fixed argument layouts, the one-colour light directives, the camera
//! check, the vertex pool of `#vertex` lines and the parent-folder lookup
//! of file names. Each dialect's reader keeps its own grammar and calls
//! these for the directives the three spell alike (docs/formats.md 3-5).

use super::builder::vertex_pool::{Capacity, VertexPool};
use super::lexer::{Lexer, Token};
use super::toolkit::args::Args;
use super::toolkit::camera::{half_angle_is_valid, up_is_parallel};
use super::toolkit::degenerate::triangle_is_degenerate;
use super::toolkit::tally::Tally;
use super::toolkit::values::{rgb, vec3};
use super::{LoadContext, Part};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{Attenuation, Camera, Light, LightKind, MaterialId, MeshId, Tri};
use glam::{DVec3, Vec2};
use std::borrow::Cow;
use std::path::Path;

/// Argument layouts, shown in error notes; their words name the arguments.
pub(super) const CAMERA_LAYOUT: &str = "px py pz  dx dy dz  ux uy uz  ha";
pub(super) const POINT_LAYOUT: &str = "r g b  px py pz  ca la qa";
pub(super) const SPOT_LAYOUT: &str = "r g b  px py pz  dx dy dz  ca la qa  sc sd";
pub(super) const DIR_LAYOUT: &str = "r g b  dx dy dz";
pub(super) const VERTEX_LAYOUT: &str = "px py pz  nx ny nz  ts tt";
pub(super) const TRIANGLE_LAYOUT: &str = "m  i1 i2 i3";

/// A camera as SPEC section 1 needs it; `half_angle` already in radians.
pub(super) fn camera(
    args: &Args,
    position: DVec3,
    direction: DVec3,
    up: DVec3,
    half_angle: f64,
) -> Result<Camera, Diagnostic> {
    let Some(t) = direction.try_normalize() else {
        return Err(Diagnostic::error(
            args.whole_span(),
            "the camera's view direction is the zero vector",
        ));
    };
    if up_is_parallel(t, up) {
        return Err(Diagnostic::error(
            args.whole_span(),
            "the camera's up vector is zero or parallel to its view direction",
        ));
    }
    if !half_angle_is_valid(half_angle) {
        return Err(Diagnostic::error(
            args.last_span(),
            format!(
                "the camera's half-height angle is {half_angle} rad; it must be between 0 and pi/2"
            ),
        ));
    }
    Ok(Camera {
        position,
        direction,
        up,
        half_angle,
    })
}

fn attenuation(v: &[f64]) -> Attenuation {
    match v {
        [constant, linear, quadratic, ..] => Attenuation {
            constant: *constant,
            linear: *linear,
            quadratic: *quadratic,
        },
        _ => Attenuation::NONE,
    }
}

/// `#light_point r g b px py pz ca la qa`.
fn point_light(v: [f64; 9]) -> Light {
    Light::single(
        LightKind::Point {
            position: vec3(&v[3..]),
            attenuation: attenuation(&v[6..]),
        },
        rgb(&v),
    )
}

/// `#light_spot r g b px py pz dx dy dz ca la qa sc sd`; `None` for a zero
/// direction.
fn spot_light(v: [f64; 14]) -> Option<Light> {
    let direction = vec3(&v[6..]);
    (direction != DVec3::ZERO).then(|| {
        Light::single(
            LightKind::Spot {
                position: vec3(&v[3..]),
                direction,
                attenuation: attenuation(&v[9..]),
                cutoff: v[12],
                dropoff: v[13],
            },
            rgb(&v),
        )
    })
}

/// `#light_dir r g b dx dy dz`; `None` for a zero direction.
fn directional_light(v: [f64; 6]) -> Option<Light> {
    let direction = vec3(&v[3..]);
    (direction != DVec3::ZERO).then(|| Light::single(LightKind::Directional { direction }, rgb(&v)))
}

/// Reads `#light_point`, `#light_spot` or `#light_dir` (one-colour
/// layouts of a1/a2/b) into `part`; a zero direction skips the light with a
/// warning.
pub(super) fn read_light<'t>(
    ctx: &mut LoadContext,
    part: &mut Part,
    lex: &mut Lexer<'t>,
    tok: Token<'t>,
) -> Result<(), Diagnostic> {
    let light = match tok.text {
        "#light_point" => Some(point_light(Args::new(tok, POINT_LAYOUT).numbers(lex)?)),
        "#light_spot" => spot_light(Args::new(tok, SPOT_LAYOUT).numbers(lex)?),
        _ => directional_light(Args::new(tok, DIR_LAYOUT).numbers(lex)?),
    };
    match light {
        Some(light) => part.lights.push(light),
        None => ctx.warn(
            tok.span,
            format!("`{}` has a zero direction vector: light skipped", tok.text),
        ),
    }
    Ok(())
}

/// A file name as the loader should be given it: unchanged when it resolves
/// the usual way, else the absolute path of a match in one of the four
/// folders above the including file (with a warning).
pub(super) fn locate<'n>(
    ctx: &mut LoadContext,
    name: &'n str,
    span: Span,
    file: FileId,
    what: &str,
) -> Cow<'n, str> {
    if ctx.resolve(name, file).is_some() {
        return Cow::Borrowed(name);
    }
    let here = ctx.path(file);
    let found = here
        .parent()
        .into_iter()
        .flat_map(Path::ancestors)
        .skip(1)
        .take(4)
        .filter(|dir| !dir.as_os_str().is_empty())
        .map(|dir| dir.join(name))
        .find(|p| ctx.is_file(p))
        .and_then(|p| ctx.canonical(&p).to_str().map(str::to_owned));
    match found {
        Some(path) => {
            ctx.warn(
                span,
                format!(
                    "{what} `{name}` is not next to this file nor the top-level file; \
                     using {path}, found in a parent folder (the reference parsers resolve \
                     names against their working directory)"
                ),
            );
            Cow::Owned(path)
        }
        None => Cow::Borrowed(name),
    }
}

/// The vertex pool of one file and the triangles dropped as degenerate.
#[derive(Default)]
pub(super) struct FileMesh {
    pool: VertexPool,
    degenerate: Tally,
}

impl FileMesh {
    pub(super) fn len(&self) -> usize {
        self.pool.len()
    }

    pub(super) fn id(&self) -> Option<MeshId> {
        self.pool.id()
    }

    pub(super) fn reserve(&mut self, n: usize) {
        self.pool.reserve(n);
    }

    /// Adds `#vertex px py pz nx ny nz ts tt`. A zero normal stays zero (the
    /// renderer uses the face normal there); others are normalised.
    pub(super) fn push_vertex(
        &mut self,
        ctx: &mut LoadContext,
        v: [f64; 8],
        args: &Args,
    ) -> Result<(), Diagnostic> {
        let position = vec3(&v);
        if position.abs().max_element() > f64::from(f32::MAX) {
            return Err(Diagnostic::error(
                args.whole_span(),
                "vertex position too large: prism stores vertices as 32-bit floats (at most ~3.4e38)",
            ));
        }
        let normal = vec3(&v[3..]).try_normalize().unwrap_or(DVec3::ZERO);
        self.pool.push(
            ctx,
            position.as_vec3(),
            normal.as_vec3(),
            Vec2::new(v[6] as f32, v[7] as f32),
        );
        Ok(())
    }

    /// The triangle on vertices `v` (each `< len()`), or `None` when it has
    /// no area: those are dropped and reported once per file.
    pub(super) fn triangle(
        &mut self,
        v: [u32; 3],
        material: MaterialId,
        span: Span,
    ) -> Option<Tri> {
        let [a, b, c] = v.map(|i| self.pool.positions()[i as usize]);
        if triangle_is_degenerate(a, b, c) {
            self.degenerate.add(span);
            return None;
        }
        Some(Tri { v, material })
    }

    /// Stores the pool in the scene (normals dropped when all are zero) and
    /// reports the degenerate triangles.
    pub(super) fn finish(self, ctx: &mut LoadContext) {
        if let Some((n, span)) = self.degenerate.report() {
            let what = if n == 1 {
                "1 degenerate (zero-area) triangle dropped".to_string()
            } else {
                format!("{n} degenerate (zero-area) triangles dropped; this is the first")
            };
            ctx.warn(span, what);
        }
        self.pool.store(ctx, Capacity::Shrink);
    }
}
