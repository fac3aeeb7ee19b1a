//! NFF, Eric Haines' Neutral File Format as the SPD generators write it
//! (docs/formats.md section 13), mapped to the scene model as SPEC section 3 says.
//!
//! The file is read as a token stream: SPD writes `c` on one line, NFF.TXT on
//! three, and both must work.

use super::lexer::{parse_number, Comments, Lexer, Token};
use super::toolkit::camera::{half_angle_is_valid, up_is_parallel};
use super::toolkit::degenerate::triangle_is_degenerate;
use super::toolkit::tally::Tally;
use super::toolkit::values::read_colour;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{
    Attenuation, Camera, Color, Light, LightKind, Material, MaterialId, Mesh, MeshId, Node, Shape,
    Tri,
};
use glam::{DVec3, Vec3};
use std::collections::HashMap;

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part, Diagnostic> {
    let text = ctx.text(file);
    let mut reader = NffReader {
        lex: Lexer::new(&text, file, nff_comments()),
        text_len: text.len(),
        part: Part::default(),
        light_colors: Vec::new(),
        material: None,
        fills: HashMap::new(),
        mesh: None,
        run: Vec::new(),
        run_origins: Vec::new(),
        seen_viewpoint: false,
        seen_object: false,
        // An included file's viewpoint is ignored, so it need not have one.
        warned_object_before_viewpoint: role == Role::Include,
        warned_light_after_object: false,
        degenerate: Tally::default(),
    };
    reader.read_all(ctx)?;
    Ok(reader.finish(ctx))
}

fn nff_comments() -> Comments {
    Comments {
        hash_space: true,
        ..Comments::default()
    }
}

/// The intensity SPD's Readme suggests for each of `lights` lights and for
/// the ambient term: `1/(2·√NL)`. A file without lights gets the value for
/// one light, so its ambient term is not infinite.
pub fn light_intensity(lights: usize) -> f32 {
    0.5 / (lights.max(1) as f32).sqrt()
}

/// SPEC section 3's reading of `f r g b Kd Ks Shine T ior`.
pub fn nff_material(color: [f64; 3], kd: f64, ks: f64, shine: f64, t: f64, ior: f64) -> Material {
    let c = Color::new(color[0] as f32, color[1] as f32, color[2] as f32);
    Material {
        name: String::new(),
        emissive: Color::ZERO,
        ambient: c * 0.1,
        diffuse: c * kd as f32,
        specular: Color::splat(ks as f32),
        shininess: shine as f32,
        transmission: Color::splat(t as f32),
        ior: ior as f32,
        texture: None,
    }
}

/// Objects before any `f`: plain white diffuse, no mirror, no highlight.
fn default_nff_material() -> Material {
    Material {
        name: "default".into(),
        ..nff_material([1.0; 3], 1.0, 0.0, 1.0, 0.0, 1.0)
    }
}

struct NffReader<'a> {
    lex: Lexer<'a>,
    text_len: usize,
    part: Part,
    /// Each light's own colour (`l x y z r g b`), if it gave one.
    light_colors: Vec<Option<Color>>,
    material: Option<MaterialId>,
    /// The material each distinct `f` line made: SPD files repeat the same
    /// few (lattice has 8,281 `f` lines and three materials), and one
    /// entry per line would spread the hits' material loads over a table
    /// far bigger than the caches.
    fills: HashMap<[u64; 8], MaterialId>,
    mesh: Option<MeshId>,
    /// Triangles since the last other shape, so file order is kept.
    run: Vec<Tri>,
    /// The `p`/`pp` line of each of `run`.
    run_origins: Vec<Span>,
    seen_viewpoint: bool,
    seen_object: bool,
    warned_object_before_viewpoint: bool,
    warned_light_after_object: bool,
    /// Dropped zero-area polygons.
    degenerate: Tally,
}

impl<'a> NffReader<'a> {
    fn read_all(&mut self, ctx: &mut LoadContext) -> Result<(), Diagnostic> {
        while let Some(tok) = self.lex.next() {
            match tok.text {
                "v" => self.viewpoint(tok)?,
                "b" => self.part.background = Some(self.color("the `b` background colour")?),
                "l" => self.light(ctx, tok)?,
                "f" => self.fill(ctx)?,
                "c" => self.cone(ctx, tok)?,
                "s" => self.sphere(ctx, tok)?,
                "p" => self.polygon(ctx, tok, false)?,
                "pp" => self.polygon(ctx, tok, true)?,
                // `#comment` without a space after the `#`.
                t if t.starts_with('#') => self.lex.skip_line(),
                t => {
                    return Err(
                        Diagnostic::error(tok.span, format!("unknown NFF entity `{t}`"))
                            .with_note("NFF entities are v, b, l, f, c, s, p, pp and # comments"),
                    )
                }
            }
        }
        Ok(())
    }

    fn color(&mut self, what: &str) -> Result<Color, Diagnostic> {
        read_colour(&mut self.lex, what)
    }

    /// `v` then `from`, `at`, `up`, `angle`, `hither`, `resolution`.
    /// NFF.TXT fixes that order; any order is accepted, but the first four
    /// are required.
    fn viewpoint(&mut self, v: Token) -> Result<(), Diagnostic> {
        let (mut from, mut at, mut up, mut angle) = (None, None, None, None);
        while let Some(tok) = self.lex.peek() {
            match tok.text {
                "from" | "at" | "up" | "angle" | "hither" | "resolution" => self.lex.next(),
                _ => break,
            };
            match tok.text {
                "from" => from = Some(self.lex.vec3("the `from` eye position")?),
                "at" => at = Some(self.lex.vec3("the `at` point")?),
                "up" => up = Some((self.lex.vec3("the `up` vector")?, tok.span)),
                "angle" => angle = Some((self.lex.number("the `angle` in degrees")?, tok.span)),
                "hither" => {
                    // Near plane for hidden-surface programs; a ray tracer
                    // ignores it (docs/formats.md 13.2).
                    self.lex.number("the `hither` distance")?;
                }
                _ => self.part.resolution = Some(self.resolution()?),
            }
        }
        let missing = |name: &str| {
            Diagnostic::error(
                v.span,
                format!("the `v` viewpoint block has no `{name}` line"),
            )
            .with_note("expected `from`, `at`, `up`, `angle`, `hither` and `resolution` lines")
        };
        let from = from.ok_or_else(|| missing("from"))?;
        let at = at.ok_or_else(|| missing("at"))?;
        let up = up.ok_or_else(|| missing("up"))?;
        let angle = angle.ok_or_else(|| missing("angle"))?;
        let ((up, up_span), (angle, angle_span)) = (up, angle);
        if at == from {
            return Err(Diagnostic::error(
                v.span,
                "`at` equals `from`: the view direction is undefined",
            ));
        }
        // The conditions the renderer's camera needs (SPEC 1), refused here
        // so that `check` and `render` say so at the line that breaks them.
        if up_is_parallel((at - from).normalize(), up) {
            return Err(Diagnostic::error(
                up_span,
                format!(
                    "the `up` vector ({}, {}, {}) is zero or parallel to the view direction from `from` to `at`",
                    up.x, up.y, up.z
                ),
            ));
        }
        let half_angle = (angle / 2.0).to_radians();
        if !half_angle_is_valid(half_angle) {
            return Err(Diagnostic::error(
                angle_span,
                format!("the `angle` is {angle}°; it must be between 0 and 180 (the full vertical angle)"),
            ));
        }
        self.part.camera = Some(Camera {
            position: from,
            direction: at - from,
            up,
            half_angle,
        });
        self.seen_viewpoint = true;
        Ok(())
    }

    fn resolution(&mut self) -> Result<(u32, u32), Diagnostic> {
        let mut size = [0u32; 2];
        for s in &mut size {
            let tok = self.lex.expect("the `resolution` width and height")?;
            *s = tok
                .text
                .parse::<u32>()
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| {
                    Diagnostic::error(
                        tok.span,
                        format!(
                            "expected a positive integer for `resolution`, found `{}`",
                            tok.text
                        ),
                    )
                })?;
        }
        Ok((size[0], size[1]))
    }

    /// `l x y z [r g b]`: the colour is optional (NFF 2.7).
    fn light(&mut self, ctx: &mut LoadContext, l: Token) -> Result<(), Diagnostic> {
        if self.seen_object && !self.warned_light_after_object {
            self.warned_light_after_object = true;
            ctx.warn(
                l.span,
                "light after the first object: NFF wants all lights before any object; it is used anyway",
            );
        }
        let position = self.lex.vec3("the light position")?;
        let color = match self.lex.peek() {
            Some(t) if parse_number(t.text).is_some() => Some(self.color("the light colour")?),
            _ => None,
        };
        self.part.lights.push(Light::single(
            LightKind::Point {
                position,
                attenuation: Attenuation::NONE,
            },
            Color::ZERO,
        ));
        self.light_colors.push(color);
        Ok(())
    }

    fn fill(&mut self, ctx: &mut LoadContext) -> Result<(), Diagnostic> {
        let values = self
            .lex
            .numbers::<8>("the `f` values (r g b Kd Ks Shine T ior)")?;
        let [r, g, b, kd, ks, shine, t, ior] = values;
        let id = *self
            .fills
            .entry(values.map(f64::to_bits))
            .or_insert_with(|| {
                ctx.scene
                    .add_material(nff_material([r, g, b], kd, ks, shine, t, ior))
            });
        self.material = Some(id);
        Ok(())
    }

    /// The current material; objects before any `f` get a default one.
    fn object_material(&mut self, ctx: &mut LoadContext, at: Span) -> MaterialId {
        if !self.seen_viewpoint && !self.warned_object_before_viewpoint {
            self.warned_object_before_viewpoint = true;
            ctx.warn(
                at,
                "object before the `v` viewpoint: NFF wants the viewpoint first; the object is kept",
            );
        }
        self.seen_object = true;
        match self.material {
            Some(m) => m,
            None => {
                let m = ctx.scene.add_material(default_nff_material());
                ctx.warn(
                    at,
                    "object before any `f` material: using a white diffuse default until the first `f`",
                );
                self.material = Some(m);
                m
            }
        }
    }

    /// `c bx by bz br ax ay az ar`: an open cone or cylinder (no caps).
    fn cone(&mut self, ctx: &mut LoadContext, c: Token) -> Result<(), Diagnostic> {
        let [bx, by, bz, mut br, ax, ay, az, mut ar] = self
            .lex
            .numbers::<8>("the `c` values (base x y z radius, apex x y z radius)")?;
        let span = self.span_from(c);
        let material = self.object_material(ctx, span);
        let (base, apex) = (DVec3::new(bx, by, bz), DVec3::new(ax, ay, az));
        if br < 0.0 && ar < 0.0 {
            ctx.warn(
                span,
                "cone with negative radii (only the inside visible): drawn as an ordinary open cone",
            );
            (br, ar) = (-br, -ar);
        } else if br < 0.0 || ar < 0.0 {
            return Err(Diagnostic::error(
                span,
                format!("cone radii must both be ≥ 0 (or both negative), found {br} and {ar}"),
            ));
        }
        if base == apex || (br == 0.0 && ar == 0.0) {
            ctx.warn(
                span,
                "degenerate cone (base equals apex, or both radii 0) skipped",
            );
            return Ok(());
        }
        self.push_shape(
            Shape::Cone {
                base,
                base_radius: br,
                apex,
                apex_radius: ar,
                capped: false,
            },
            material,
            span,
        );
        Ok(())
    }

    /// `s x y z r`.
    fn sphere(&mut self, ctx: &mut LoadContext, s: Token) -> Result<(), Diagnostic> {
        let [x, y, z, r] = self
            .lex
            .numbers::<4>("the `s` values (centre x y z, radius)")?;
        let span = self.span_from(s);
        let material = self.object_material(ctx, span);
        if r == 0.0 {
            ctx.warn(span, "sphere of radius 0 skipped");
            return Ok(());
        }
        if r < 0.0 {
            ctx.warn(
                span,
                "sphere with a negative radius (only the inside visible): drawn as an ordinary sphere",
            );
        }
        self.push_shape(
            Shape::Sphere {
                center: DVec3::new(x, y, z),
                radius: r.abs(),
            },
            material,
            span,
        );
        Ok(())
    }

    /// `p n` + n vertices, `pp n` + n vertex+normal lines. Triangles go to
    /// the file's mesh; larger polygons, possibly concave, stay polygons.
    fn polygon(
        &mut self,
        ctx: &mut LoadContext,
        p: Token,
        with_normals: bool,
    ) -> Result<(), Diagnostic> {
        let what = if with_normals { "pp" } else { "p" };
        let count_tok = self.lex.expect("the vertex count")?;
        let n = count_tok
            .text
            .parse::<usize>()
            .ok()
            .filter(|&n| n >= 3)
            .ok_or_else(|| {
                Diagnostic::error(
                    count_tok.span,
                    format!(
                        "expected the `{what}` vertex count (an integer ≥ 3), found `{}`",
                        count_tok.text
                    ),
                )
            })?;
        // Each vertex needs at least "0 0 0 " in the file.
        let per_vertex = if with_normals { 12 } else { 6 };
        let remaining = self.text_len.saturating_sub(self.lex.offset());
        let room = remaining / per_vertex + 1;
        let mut vertices = Vec::with_capacity(n.min(room));
        let mut normals = Vec::with_capacity(if with_normals { n.min(room) } else { 0 });
        for _ in 0..n {
            vertices.push(self.lex.vec3("a polygon vertex (x y z)")?);
            if with_normals {
                normals.push(self.lex.vec3("a vertex normal (nx ny nz)")?);
            }
        }
        let span = self.span_from(p);
        let material = self.object_material(ctx, span);
        if polygon_area_vector(&vertices) == DVec3::ZERO {
            self.count_degenerate(span);
            return Ok(());
        }
        if n == 3 {
            self.push_triangle(
                ctx,
                &vertices,
                with_normals.then_some(&normals[..]),
                material,
                span,
            );
        } else {
            self.push_shape(
                Shape::Polygon {
                    vertices,
                    normals: with_normals.then_some(normals),
                },
                material,
                span,
            );
        }
        Ok(())
    }

    fn count_degenerate(&mut self, span: Span) {
        self.degenerate.add(span);
    }

    fn push_triangle(
        &mut self,
        ctx: &mut LoadContext,
        vertices: &[DVec3],
        normals: Option<&[DVec3]>,
        material: MaterialId,
        span: Span,
    ) {
        let corners = [0, 1, 2].map(|i| vertices[i].as_vec3());
        if triangle_is_degenerate(corners[0], corners[1], corners[2]) {
            // Non-zero in f64, zero once stored as f32.
            self.count_degenerate(span);
            return;
        }
        let id = *self
            .mesh
            .get_or_insert_with(|| ctx.scene.add_mesh(Mesh::default()));
        let mesh = &mut ctx.scene.meshes[id as usize];
        let first = mesh.positions.len() as u32;
        mesh.positions.extend_from_slice(&corners);
        match normals {
            Some(ns) => {
                // The pool holds one normal per vertex once any vertex has one.
                mesh.normals.resize(first as usize, Vec3::ZERO);
                mesh.normals.extend(ns.iter().map(|n| n.as_vec3()));
            }
            None if !mesh.normals.is_empty() => mesh.normals.extend([Vec3::ZERO; 3]),
            None => {}
        }
        self.run.push(Tri {
            v: [first, first + 1, first + 2],
            material,
        });
        self.run_origins.push(span);
    }

    fn push_shape(&mut self, shape: Shape, material: MaterialId, origin: Span) {
        self.close_run();
        self.part.shapes.push(Node::Shape {
            shape,
            material,
            origin: Some(origin),
        });
    }

    /// Ends the current run of triangles, so that the shapes keep file order.
    fn close_run(&mut self) {
        if let (Some(mesh), false) = (self.mesh, self.run.is_empty()) {
            let tris = std::mem::take(&mut self.run);
            let origins = std::mem::take(&mut self.run_origins);
            self.part.shapes.push(Node::Triangles {
                mesh,
                tris,
                origins,
            });
        }
    }

    /// From the start of `first` to the end of the last token read.
    fn span_from(&self, first: Token) -> Span {
        self.lex.span(first.span.start as usize, self.lex.offset())
    }

    fn finish(mut self, ctx: &mut LoadContext) -> Part {
        self.close_run();
        if let Some((count, span)) = self.degenerate.report() {
            ctx.warn(
                span,
                format!("dropped {count} degenerate (zero-area) polygon(s); this is the first"),
            );
        }
        let white = Color::splat(light_intensity(self.part.lights.len()));
        for (light, color) in self.part.lights.iter_mut().zip(&self.light_colors) {
            let c = color.unwrap_or(white);
            light.diffuse = c;
            light.specular = c;
        }
        self.part.ambient = Some(white);
        self.part
    }
}

/// Twice the polygon's area times its unit normal (Newell's method); zero
/// for a polygon without area.
fn polygon_area_vector(vertices: &[DVec3]) -> DVec3 {
    let first = vertices[0];
    vertices
        .windows(2)
        .skip(1)
        .map(|w| (w[0] - first).cross(w[1] - first))
        .sum()
}

#[cfg(test)]
mod tests {
    use crate::reader::{load_source, Loaded};
    use crate::scene::{LightKind, Node, Scene, Shape};
    use glam::{DVec3, Vec3};
    use std::path::Path;

    const VIEW: &str =
        "v\nfrom 1 2 3\nat 1 2 13\nup 0 1 0\nangle 45\nhither 0.01\nresolution 640 480\n";

    fn load(text: &str) -> Loaded {
        load_source(
            Path::new("/tmp/prism-test/t.nff"),
            text.as_bytes().to_vec(),
            &Default::default(),
        )
    }

    fn scene(text: &str) -> Scene {
        let l = load(text);
        match l.result {
            Ok(s) => s,
            Err(e) => panic!("{}", l.sources.render(&e)),
        }
    }

    fn warnings(text: &str) -> Vec<String> {
        load(text)
            .diagnostics
            .iter()
            .map(|d| d.message.clone())
            .collect()
    }

    fn shapes(s: &Scene) -> Vec<Node> {
        let mut out = Vec::new();
        s.root.visit(&mut |n| {
            if matches!(n, Node::Shape { .. } | Node::Triangles { .. }) {
                out.push(n.clone())
            }
        });
        out
    }

    #[test]
    fn fill_maps_to_the_spec_material() {
        let s = scene(&format!(
            "{VIEW}l 0 9 0\nf 1 0.5 0.25 0.8 0.3 45 0.2 1.5\ns 0 0 0 1\n"
        ));
        let m = &s.materials[0];
        assert_eq!(m.diffuse, Vec3::new(0.8, 0.4, 0.2));
        assert_eq!(m.ambient, Vec3::new(0.1, 0.05, 0.025));
        assert_eq!(m.specular, Vec3::splat(0.3));
        assert_eq!(m.shininess, 45.0);
        assert_eq!(m.transmission, Vec3::splat(0.2));
        assert_eq!(m.ior, 1.5);
        assert_eq!(m.emissive, Vec3::ZERO);
    }

    #[test]
    fn repeated_fills_share_one_material() {
        // SPD files restate the material before every object.
        let red = "f 1 0 0 0.5 0.5 10 0 1\n";
        let blue = "f 0 0 1 0.5 0.5 10 0 1\n";
        let s = scene(&format!(
            "{VIEW}{red}s 0 0 0 1\n{blue}s 3 0 0 1\n{red}s 6 0 0 1\n{blue}s 9 0 0 1\n"
        ));
        assert_eq!(s.materials.len(), 2);
        let materials: Vec<u32> = shapes(&s)
            .iter()
            .map(|n| match n {
                Node::Shape { material, .. } => *material,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(materials, [0, 1, 0, 1]);
        assert_eq!(s.materials[1].diffuse, Vec3::new(0.0, 0.0, 0.5));
    }

    #[test]
    fn ior_zero_is_kept() {
        let s = scene(&format!("{VIEW}f 1 1 1 1 0 100000 0 0\ns 0 0 0 1\n"));
        assert_eq!(s.materials[0].ior, 0.0);
        assert_eq!(s.materials[0].shininess, 100000.0);
    }

    #[test]
    fn lights_share_one_over_two_root_nl() {
        // Four lights: 1/(2·√4) = 0.25 each and for the ambient term; the one
        // with its own colour keeps it.
        let s = scene(&format!(
            "{VIEW}l 1 0 0\nl 2 0 0\nl 3 0 0 0.5 0.6 0.7\nl 4 0 0\nf 1 1 1 1 0 1 0 1\ns 0 0 0 1\n"
        ));
        assert_eq!(s.lights.len(), 4);
        assert_eq!(s.ambient, Vec3::splat(0.25));
        assert_eq!(s.lights[0].diffuse, Vec3::splat(0.25));
        assert_eq!(s.lights[0].specular, Vec3::splat(0.25));
        assert_eq!(s.lights[2].diffuse, Vec3::new(0.5, 0.6, 0.7));
        assert_eq!(
            s.lights[1].kind,
            LightKind::Point {
                position: DVec3::new(2.0, 0.0, 0.0),
                attenuation: crate::scene::Attenuation::NONE
            }
        );
        let one = scene(&format!("{VIEW}l 1 0 0\n"));
        assert_eq!(one.lights[0].diffuse, Vec3::splat(0.5));
    }

    #[test]
    fn viewpoint_becomes_the_camera() {
        let s = scene(&format!("b 0.1 0.2 0.3\n{VIEW}"));
        let c = s.camera.unwrap();
        assert_eq!(c.position, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(c.direction, DVec3::new(0.0, 0.0, 10.0));
        assert_eq!(c.up, DVec3::new(0.0, 1.0, 0.0));
        assert!((c.half_angle - 22.5f64.to_radians()).abs() < 1e-15);
        assert_eq!(s.resolution, Some((640, 480)));
        assert_eq!(s.background, Vec3::new(0.1, 0.2, 0.3));
    }

    #[test]
    fn cone_on_one_line_or_three() {
        let one = scene(&format!("{VIEW}f 1 1 1 1 0 1 0 1\nc 0 0 0 2 0 5 0 1\n"));
        let three = scene(&format!("{VIEW}f 1 1 1 1 0 1 0 1\nc\n0 0 0 2\n0 5 0 1\n"));
        let expected = Shape::Cone {
            base: DVec3::ZERO,
            base_radius: 2.0,
            apex: DVec3::new(0.0, 5.0, 0.0),
            apex_radius: 1.0,
            capped: false,
        };
        for s in [one, three] {
            match &shapes(&s)[..] {
                [Node::Shape {
                    shape, material: 0, ..
                }] => assert_eq!(*shape, expected),
                ref other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn concave_polygon_stays_a_polygon() {
        // An L shape: a fan from vertex 0 would cover the notch.
        let s = scene(&format!(
            "{VIEW}f 1 1 1 1 0 1 0 1\np 6\n0 0 0\n2 0 0\n2 1 0\n1 1 0\n1 2 0\n0 2 0\n"
        ));
        match &shapes(&s)[..] {
            [Node::Shape {
                shape:
                    Shape::Polygon {
                        vertices,
                        normals: None,
                    },
                ..
            }] => {
                assert_eq!(vertices.len(), 6);
                assert_eq!(vertices[4], DVec3::new(1.0, 2.0, 0.0));
            }
            ref other => panic!("{other:?}"),
        }
        assert!(s.meshes.is_empty());
    }

    #[test]
    fn triangles_go_to_the_mesh_with_patch_normals() {
        let s = scene(&format!(
            "{VIEW}f 1 1 1 1 0 1 0 1\np 3\n0 0 0\n1 0 0\n0 1 0\n\
             pp 3\n0 0 1 0 0 1\n1 0 1 0 0.6 0.8\n0 1 1 0 0 1\n\
             p 3\n0 0 2\n1 0 2\n0 1 2\n"
        ));
        let m = &s.meshes[0];
        assert_eq!(m.positions.len(), 9);
        assert_eq!(m.normals.len(), 9);
        assert_eq!(m.normals[0], Vec3::ZERO);
        assert_eq!(m.normals[4], Vec3::new(0.0, 0.6, 0.8));
        assert_eq!(m.normals[8], Vec3::ZERO);
        assert_eq!(m.positions[3], Vec3::new(0.0, 0.0, 1.0));
        match &shapes(&s)[..] {
            [Node::Triangles { tris, .. }] => {
                assert_eq!(tris.len(), 3);
                assert_eq!(tris[1].v, [3, 4, 5]);
            }
            ref other => panic!("{other:?}"),
        }
    }

    #[test]
    fn polygon_patch_keeps_its_normals() {
        let s = scene(&format!(
            "{VIEW}f 1 1 1 1 0 1 0 1\npp 4\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 1 0\n0 1 0 0 0 1\n"
        ));
        match &shapes(&s)[..] {
            [Node::Shape {
                shape: Shape::Polygon {
                    normals: Some(n), ..
                },
                ..
            }] => {
                assert_eq!(n[2], DVec3::new(0.0, 1.0, 0.0))
            }
            ref other => panic!("{other:?}"),
        }
    }

    #[test]
    fn file_order_is_kept_between_triangles_and_shapes() {
        let s = scene(&format!(
            "{VIEW}f 1 1 1 1 0 1 0 1\np 3\n0 0 0\n1 0 0\n0 1 0\ns 0 0 0 1\np 3\n0 0 0\n1 0 0\n0 1 0\n"
        ));
        let kinds: Vec<bool> = shapes(&s)
            .iter()
            .map(|n| matches!(n, Node::Triangles { .. }))
            .collect();
        assert_eq!(kinds, [true, false, true]);
    }

    #[test]
    fn comments_are_skipped() {
        let s = scene(&format!(
            "# a comment\n#no space either\n{VIEW}f 1 1 1 1 0 1 0 1 # trailing\ns 0 0 0 # inside\n 2\n"
        ));
        match &shapes(&s)[..] {
            [Node::Shape {
                shape: Shape::Sphere { radius, .. },
                ..
            }] => assert_eq!(*radius, 2.0),
            ref other => panic!("{other:?}"),
        }
    }

    #[test]
    fn ordering_problems_are_warnings() {
        let w = warnings("s 0 0 0 1\nl 0 5 0\n");
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].starts_with("object before the `v` viewpoint"), "{w:?}");
        assert!(w[1].starts_with("object before any `f` material"), "{w:?}");
        assert!(w[2].starts_with("light after the first object"), "{w:?}");
        let s = scene("s 0 0 0 1\n");
        assert_eq!(s.materials[0].diffuse, Vec3::ONE);
        assert_eq!(s.materials[0].specular, Vec3::ZERO);
    }

    #[test]
    fn degenerate_triangles_are_dropped_with_one_warning() {
        let text = format!(
            "{VIEW}f 1 1 1 1 0 1 0 1\np 3\n0 0 0\n1 1 1\n2 2 2\np 3\n0 0 0\n0 0 0\n0 1 0\np 3\n0 0 0\n1 0 0\n0 1 0\n"
        );
        let l = load(&text);
        assert_eq!(l.diagnostics.len(), 1);
        assert!(l.diagnostics[0].message.starts_with("dropped 2 degenerate"));
        assert_eq!(l.sources.line_col(l.diagnostics[0].span.unwrap()).0, 9);
        let s = l.result.unwrap();
        assert_eq!(shapes(&s).len(), 1);
    }

    #[test]
    fn errors_name_the_problem() {
        let err = |t: &str| load(t).result.unwrap_err().message;
        assert_eq!(err("x 1 2 3\n"), "unknown NFF entity `x`");
        assert_eq!(
            err("s 0 0 zero 1\n"),
            "expected the `s` values (centre x y z, radius), found `zero`"
        );
        assert!(err("p 2\n0 0 0\n1 0 0\n").contains("an integer ≥ 3"));
        assert!(err("v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\n").contains("no `angle`"));
        // A huge count fails at the end of the data without allocating it.
        assert!(err("p 4000000000\n0 0 0\n").starts_with("unexpected end of file"));
    }

    #[test]
    fn a_camera_the_renderer_cannot_use_is_refused_at_its_line() {
        let at = |t: &str| {
            let l = load(t);
            let e = l.result.unwrap_err();
            let text = l.sources.render(&e);
            (e.message, text.lines().next().unwrap_or("").to_string())
        };
        let view = |up: &str, angle: &str| {
            format!("v\nfrom 0 0 0\nat 0 0 -5\nup {up}\nangle {angle}\nhither 1\nresolution 8 8\n")
        };
        let (message, head) = at(&view("0 0 0", "45"));
        assert_eq!(
            message,
            "the `up` vector (0, 0, 0) is zero or parallel to the view direction from `from` to `at`"
        );
        assert!(
            head.starts_with("/tmp/prism-test/t.nff:4:1: error:"),
            "{head}"
        );
        let (message, _) = at(&view("0 0 3", "45"));
        assert!(message.contains("parallel"), "{message}");
        let (message, head) = at(&view("0 1 0", "180"));
        assert_eq!(
            message,
            "the `angle` is 180°; it must be between 0 and 180 (the full vertical angle)"
        );
        assert!(
            head.starts_with("/tmp/prism-test/t.nff:5:1: error:"),
            "{head}"
        );
        assert!(at(&view("0 1 0", "0")).0.contains("between 0 and 180"));
        // A slanted up vector is fine: only its part across the view counts.
        assert!(load(&view("0 1 1", "45")).result.is_ok());
    }

    #[test]
    fn every_truncation_is_handled_without_panic() {
        let text = format!(
            "b 0 0 0\n{VIEW}l 1 2 3 1 1 1\nf 1 1 1 1 0 1 0 1\nc 0 0 0 1 0 1 0 1\ns 0 0 0 1\n\
             p 3\n0 0 0\n1 0 0\n0 1 0\npp 4\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n"
        );
        for len in 0..text.len() {
            let _ = load(&text[..len]);
        }
    }
}
