//! `.ray` dialect b (the Princeton COS426 "R3" parser): docs/formats.md
//! section 5. No counts, material index first on every shape, cylinders and
//! cones on an arbitrary axis with a half height.
//!
//! Differences from the reference, on purpose:
//! * each point/spot light keeps its own attenuation (the R3 parser's
//!   global "last light wins" is a bug SPEC 3 does not copy);
//! * a run of unrecognised tokens (an unknown directive and its arguments)
//!   gives one warning naming what was skipped, not one per token;
//! * out-of-range material or vertex indices, unchecked by R3, are errors.

use super::builder::triangle_batch::TriangleBatch;
use super::lexer::{Comments, Lexer, Token};
use super::ray_ab::{
    camera, locate, read_light, FileMesh, CAMERA_LAYOUT, TRIANGLE_LAYOUT, VERTEX_LAYOUT,
};
use super::toolkit::args::Args;
use super::toolkit::values::rgb;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{Color, Material, MaterialId, Node, Shape, TextureId};
use glam::DVec3;

pub fn read(ctx: &mut LoadContext, file: FileId, _role: Role) -> Result<Part, Diagnostic> {
    // Included files are read like the top-level one; the loader keeps only
    // their shapes.
    let text = ctx.text(file);
    let mut reader = Reader {
        ctx,
        lex: Lexer::new(&text, file, Comments::default()),
        file,
        part: Part::default(),
        materials: Vec::new(),
        default_material: None,
        textures: Vec::new(),
        mesh: FileMesh::default(),
        tris: TriangleBatch::default(),
        camera_at: None,
    };
    reader.run()?;
    Ok(reader.finish())
}

const MATERIAL_LAYOUT: &str =
    "ar ag ab  dr dg db  sr sg sb  er eg eb  ks kt ir  texture  name (15 numbers)";

fn is_directive(text: &str) -> bool {
    matches!(
        text,
        "#vertex"
            | "#shape_triangle"
            | "#shape_sphere"
            | "#shape_box"
            | "#shape_cylinder"
            | "#shape_cone"
            | "#material"
            | "#texture"
            | "#light_point"
            | "#light_spot"
            | "#light_dir"
            | "#camera"
            | "#group_begin"
            | "#group_end"
    )
}

struct Reader<'t, 'c> {
    ctx: &'c mut LoadContext,
    lex: Lexer<'t>,
    file: FileId,
    part: Part,
    materials: Vec<MaterialId>,
    default_material: Option<MaterialId>,
    textures: Vec<TextureId>,
    mesh: FileMesh,
    /// All triangles of the file: one `Node::Triangles`, placed where the
    /// first of them appears among the shapes.
    tris: TriangleBatch,
    camera_at: Option<Span>,
}

impl<'t> Reader<'t, '_> {
    fn run(&mut self) -> Result<(), Diagnostic> {
        while let Some(tok) = self.lex.next() {
            match tok.text {
                "#vertex" => self.vertex(tok)?,
                "#shape_triangle" => self.triangle(tok)?,
                "#shape_sphere" | "#shape_box" | "#shape_cylinder" | "#shape_cone" => {
                    self.shape(tok)?
                }
                "#material" => self.material(tok)?,
                "#texture" => self.texture(tok)?,
                "#light_point" | "#light_spot" | "#light_dir" => self.light(tok)?,
                "#camera" => self.camera(tok)?,
                "#group_begin" | "#group_end" => {
                    return Err(Diagnostic::error(
                        tok.span,
                        "groups are not supported in dialect b",
                    )
                    .with_note("the R3 parser aborts here (\"Group nodes not implemented\")"))
                }
                _ => self.unrecognised(tok),
            }
        }
        Ok(())
    }

    /// Skips `first` and every following token up to the next directive.
    fn unrecognised(&mut self, first: Token<'t>) {
        let mut skipped = 0usize;
        let mut end = first.span.end;
        while let Some(t) = self.lex.peek() {
            if is_directive(t.text) {
                break;
            }
            self.lex.next();
            skipped += 1;
            end = t.span.end;
        }
        let span = Span { end, ..first.span };
        let message = if first.text.starts_with('#') {
            format!(
                "unknown directive `{}` skipped with its {skipped} argument(s)",
                first.text
            )
        } else {
            format!(
                "{} unrecognised token(s) from `{}` skipped",
                skipped + 1,
                first.text
            )
        };
        self.ctx.warn(
            span,
            format!("{message} (the R3 parser warns about each token and skips it)"),
        );
    }

    fn vertex(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let mut args = Args::new(tok, VERTEX_LAYOUT);
        let v = args.numbers::<8>(&mut self.lex)?;
        self.mesh.push_vertex(self.ctx, v, &args)
    }

    /// `-1` is the default material; others index the materials read so far.
    fn material_ref(&mut self, m: i64, at: Span) -> Result<MaterialId, Diagnostic> {
        if m == -1 {
            return Ok(*self
                .default_material
                .get_or_insert_with(|| self.ctx.scene.add_material(Material::default_material())));
        }
        let found = usize::try_from(m)
            .ok()
            .and_then(|i| self.materials.get(i).copied());
        found.ok_or_else(|| {
            Diagnostic::error(
                at,
                format!(
                    "material index {m} is out of range: {} materials are defined before this shape",
                    self.materials.len()
                ),
            )
            .with_note("-1 is the default material")
        })
    }

    fn triangle(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let mut args = Args::new(tok, TRIANGLE_LAYOUT);
        let m = args.integer(&mut self.lex)?;
        let material_at = args.last_span();
        let mut v = [0u32; 3];
        let vertices = self.mesh.len();
        for slot in &mut v {
            let i = args.integer(&mut self.lex)?;
            *slot = u32::try_from(i)
                .ok()
                .filter(|&i| (i as usize) < vertices)
                .ok_or_else(|| {
                    Diagnostic::error(
                        args.last_span(),
                        format!(
                            "vertex index {i} is out of range: {vertices} vertices are defined before this triangle"
                        ),
                    )
                })?;
        }
        let material = self.material_ref(m, material_at)?;
        // Repeated indices make a zero-area triangle: dropped and counted.
        if let Some(tri) = self.mesh.triangle(v, material, args.whole_span()) {
            self.tris.push(tri, tok.span, self.part.shapes.len());
        }
        Ok(())
    }

    fn shape(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let layout = match tok.text {
            "#shape_sphere" => "m  cx cy cz  r",
            "#shape_box" => "m  cx cy cz  lx ly lz",
            _ => "m  cx cy cz  ax ay az  r  h",
        };
        let mut args = Args::new(tok, layout);
        let m = args.integer(&mut self.lex)?;
        let material_at = args.last_span();
        let center = DVec3::from_array(args.numbers::<3>(&mut self.lex)?);
        let shape = match tok.text {
            "#shape_sphere" => Shape::Sphere {
                center,
                radius: args.number(&mut self.lex)?,
            },
            "#shape_box" => Shape::Box {
                center,
                size: DVec3::from_array(args.numbers::<3>(&mut self.lex)?),
            },
            _ => {
                let axis = DVec3::from_array(args.numbers::<3>(&mut self.lex)?);
                let [radius, half_height] = args.numbers::<2>(&mut self.lex)?;
                // `R3Span(c - h*a, c + h*a)`: h is a half height along the
                // unnormalised axis; the cone's apex is the span's end.
                Shape::capped_cylinder_or_cone(
                    center - half_height * axis,
                    center + half_height * axis,
                    radius,
                    tok.text == "#shape_cone",
                )
            }
        };
        let material = self.material_ref(m, material_at)?;
        self.part.shapes.push(Node::Shape {
            shape,
            material,
            origin: Some(tok.span),
        });
        Ok(())
    }

    fn material(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let mut args = Args::new(tok, MATERIAL_LAYOUT);
        let v = args.numbers::<15>(&mut self.lex)?;
        let texture = args.integer(&mut self.lex)?;
        let texture_at = args.last_span();
        let name = args.word(&mut self.lex)?;
        let texture = self.texture_ref(texture, texture_at);
        let material = Material {
            name: name.text.to_string(),
            ambient: rgb(&v),
            diffuse: rgb(&v[3..]),
            specular: rgb(&v[6..]),
            emissive: rgb(&v[9..]),
            // R3Brdf takes ks as the Phong exponent and kt as transmission.
            shininess: v[12] as f32,
            transmission: Color::splat(v[13] as f32),
            ior: v[14] as f32,
            texture,
        };
        let id = self.ctx.scene.add_material(material);
        self.materials.push(id);
        Ok(())
    }

    /// R3 warns about a texture index it has no texture for and goes on.
    fn texture_ref(&mut self, index: i64, at: Span) -> Option<TextureId> {
        if index == -1 {
            return None;
        }
        let found = usize::try_from(index)
            .ok()
            .and_then(|i| self.textures.get(i).copied());
        if found.is_none() {
            self.ctx.warn(
                at,
                format!(
                    "texture index {index} is out of range ({} textures defined so far): the material is untextured",
                    self.textures.len()
                ),
            );
        }
        found
    }

    fn texture(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let name = Args::new(tok, "filename").word(&mut self.lex)?;
        let path = locate(self.ctx, name.text, name.span, self.file, "texture");
        let id = self.ctx.texture(&path, name.span, self.file);
        self.textures.push(id);
        Ok(())
    }

    fn light(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        read_light(self.ctx, &mut self.part, &mut self.lex, tok)
    }

    /// `#camera x y z  tx ty tz  ux uy uz  ha`: a direction (not a point)
    /// to look along, and the half-height angle. The last camera wins.
    fn camera(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        let mut args = Args::new(tok, CAMERA_LAYOUT);
        let v = args.numbers::<10>(&mut self.lex)?;
        let at = |i: usize| DVec3::new(v[i], v[i + 1], v[i + 2]);
        let camera = camera(&args, at(0), at(3), at(6), v[9])?;
        if let Some(previous) = self.camera_at {
            let line = self.ctx.sources.line_col(previous).0;
            self.ctx.warn(
                tok.span,
                format!("this `#camera` replaces the one at line {line} (in dialect b the last camera wins)"),
            );
        }
        self.part.camera = Some(camera);
        self.camera_at = Some(tok.span);
        Ok(())
    }

    fn finish(mut self) -> Part {
        self.tris.place(&mut self.part.shapes, self.mesh.id());
        self.mesh.finish(self.ctx);
        self.part
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::test_read::{read_text, Read};
    use crate::scene::{Attenuation, LightKind};

    fn b(text: &str) -> Read {
        read_text(&std::env::temp_dir().join("t.ray"), text, |ctx, file| {
            read(ctx, file, Role::TopLevel)
        })
    }

    #[test]
    fn cylinder_has_a_half_height_on_an_unnormalised_axis() {
        let r = b("#shape_cylinder -1  1 2 3  0 2 0  0.5  1.5");
        assert_eq!(
            r.shapes()[0].0,
            &Shape::Cone {
                base: DVec3::new(1.0, -1.0, 3.0),
                base_radius: 0.5,
                apex: DVec3::new(1.0, 5.0, 3.0),
                apex_radius: 0.5,
                capped: true
            }
        );
    }

    #[test]
    fn cone_apex_is_at_the_end_of_the_axis() {
        let r = b("#shape_cone -1  0 0 0  1 0 0  2  3");
        assert_eq!(
            r.shapes()[0].0,
            &Shape::Cone {
                base: DVec3::new(-3.0, 0.0, 0.0),
                base_radius: 2.0,
                apex: DVec3::new(3.0, 0.0, 0.0),
                apex_radius: 0.0,
                capped: true
            }
        );
    }

    #[test]
    fn sphere_and_box_put_the_material_first() {
        let r = b("#material 0 0 0 1 1 1 0 0 0 0 0 0 10 0 1 -1 m0\n\
                   #shape_sphere 0  1 2 3  4\n#shape_box -1  1 2 3  4 5 6");
        let s = r.shapes();
        assert_eq!(
            s[0],
            (
                &Shape::Sphere {
                    center: DVec3::new(1.0, 2.0, 3.0),
                    radius: 4.0
                },
                0
            )
        );
        assert_eq!(
            s[1].0,
            &Shape::Box {
                center: DVec3::new(1.0, 2.0, 3.0),
                size: DVec3::new(4.0, 5.0, 6.0)
            }
        );
        assert_eq!(
            r.ctx.scene.materials[s[1].1 as usize],
            Material::default_material()
        );
    }

    #[test]
    fn material_uses_raw_shininess_and_scalar_transmission() {
        let r = b("#material 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  0.15 0.25 0.35  20 0.5 1.3  -1  glass\n\
                   #shape_sphere 0 0 0 0 1");
        let m = &r.ctx.scene.materials[r.shapes()[0].1 as usize];
        assert_eq!(m.name, "glass");
        assert_eq!(m.ambient, Color::new(0.1, 0.2, 0.3));
        assert_eq!(m.diffuse, Color::new(0.4, 0.5, 0.6));
        assert_eq!(m.specular, Color::new(0.7, 0.8, 0.9));
        assert_eq!(m.emissive, Color::new(0.15, 0.25, 0.35));
        assert_eq!(m.shininess, 20.0);
        assert_eq!(m.transmission, Color::splat(0.5));
        assert_eq!(m.ior, 1.3);
        assert_eq!(m.texture, None);
    }

    #[test]
    fn out_of_range_texture_index_warns() {
        let r = b("#material 0 0 0 1 1 1 0 0 0 0 0 0 10 0 1 2 m\n");
        r.part();
        assert_eq!(
            r.warnings(),
            ["texture index 2 is out of range (0 textures defined so far): the material is untextured"]
        );
    }

    #[test]
    fn last_camera_wins_and_keeps_its_half_angle() {
        let r = b("#camera 0 0 0  0 0 -1  0 1 0  0.5\n#camera 1 2 3  1 0 0  0 0 1  0.4\n");
        let c = r.part().camera.unwrap();
        assert_eq!(c.position, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(c.direction, DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(c.up, DVec3::new(0.0, 0.0, 1.0));
        assert_eq!(c.half_angle, 0.4);
        assert_eq!(
            r.warnings(),
            ["this `#camera` replaces the one at line 1 (in dialect b the last camera wins)"]
        );
    }

    #[test]
    fn each_light_keeps_its_attenuation() {
        let r = b(
            "#light_point 1 1 1  0 0 0  1 0 0\n#light_spot 1 1 1  0 0 0  0 -1 0  0 0 1  0.5 2\n",
        );
        let lights = &r.part().lights;
        let att = |k: &LightKind| match k {
            LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                *attenuation
            }
            _ => panic!(),
        };
        assert_eq!(att(&lights[0].kind), Attenuation::NONE);
        assert_eq!(
            att(&lights[1].kind),
            Attenuation {
                constant: 0.0,
                linear: 0.0,
                quadratic: 1.0
            }
        );
    }

    #[test]
    fn unknown_tokens_are_skipped_with_a_warning() {
        let r = b("#background 1 1 1\n#shape_sphere -1 0 0 0 1\nstray\n#shape_sphere -1 0 0 0 2\n");
        assert_eq!(r.shapes().len(), 2);
        assert_eq!(
            r.warnings(),
            [
                "unknown directive `#background` skipped with its 3 argument(s) (the R3 parser warns about each token and skips it)",
                "1 unrecognised token(s) from `stray` skipped (the R3 parser warns about each token and skips it)",
            ]
        );
    }

    #[test]
    fn groups_are_refused() {
        let r = b("#group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
        assert_eq!(r.error().message, "groups are not supported in dialect b");
    }

    #[test]
    fn triangles_batch_and_check_their_indices() {
        let vertices =
            "#vertex 0 0 0 0 0 1 0 0\n#vertex 1 0 0 0 0 1 0 0\n#vertex 0 1 0 0 0 1 0 0\n";
        let r = b(&format!(
            "#shape_sphere -1 0 0 0 1\n{vertices}#shape_triangle -1 0 1 2\n#shape_triangle -1 0 0 2\n"
        ));
        let p = r.part();
        assert!(matches!(&p.shapes[1], Node::Triangles { tris, .. } if tris.len() == 1));
        assert_eq!(r.warnings(), ["1 degenerate (zero-area) triangle dropped"]);
        let r = b(&format!("{vertices}#shape_triangle -1 0 1 3\n"));
        assert_eq!(
            r.error().message,
            "vertex index 3 is out of range: 3 vertices are defined before this triangle"
        );
        let r = b(&format!("{vertices}#shape_triangle 0 0 1 2\n"));
        assert_eq!(
            r.error().message,
            "material index 0 is out of range: 0 materials are defined before this shape"
        );
    }

    #[test]
    fn missing_argument_is_an_error() {
        let r = b("#light_dir 1 1 1 0 0\n#shape_sphere -1 0 0 0 1");
        assert_eq!(
            r.error().message,
            "`#light_dir` expects a number for `dz`, found `#shape_sphere`"
        );
    }
}
