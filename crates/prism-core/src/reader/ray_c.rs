//! `.ray` dialect c (Kazhdan modern, JHU 601.457 c.2018-2025):
//! docs/formats.md section 6.
//!
//! A file has three parts, read in order: the global part (camera, lights,
//! shader), the local part (textures, materials, vertices, included ray
//! files, key file) and the shapes. The reference reader leaves a part at
//! the first directive that does not belong to it, so a directive written
//! after its part is dropped; we keep that acceptance and say so in a
//! warning. Shapes nest (lists, transforms, CSG); they are parsed with an
//! explicit stack of open constructs, so deep nesting cannot overflow the
//! call stack.

use super::builder::forward_textures::ForwardTextures;
use super::builder::vertex_pool::{Capacity, VertexPool};
use super::lexer::{Comments, Lexer, Token};
use super::toolkit::camera::{half_angle_is_valid, up_is_parallel};
use super::toolkit::degenerate::triangle_is_degenerate;
use super::toolkit::index::{self, TableNoun};
use super::toolkit::tally::Tally;
use super::toolkit::values::read_colour;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{
    AnimationId, Attenuation, Camera, Color, CsgOp, Light, LightKind, Material, MaterialId, Node,
    Shape, SubsceneId, TextureId, Transform, Tri,
};
use glam::{DMat4, DVec3, Vec2, Vec3};

const MATERIALS: TableNoun = TableNoun::new("material", "material", "materials");
const VERTICES: TableNoun = TableNoun::new("vertex", "vertex", "vertices");
const RAY_FILES: TableNoun = TableNoun::new("ray file", "#ray_file", "#ray_files");
const TEXTURES: TableNoun = TableNoun::new("texture", "#texture", "#textures");

/// Deepest nesting of shape lists, transforms and CSG operations accepted.
/// The scene graph built from it is walked recursively further on, so the
/// limit keeps those walks far from a thread's stack size.
const MAX_NESTING: usize = 10000;

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part, Diagnostic> {
    let text = ctx.text(file);
    let mut reader = Reader::new(ctx, file, role, &text);
    reader.read_all()?;
    reader.finish()
}

/// The three parts of a file, in the order they must appear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    Global,
    Local,
    Shapes,
}

fn section_of(name: &str) -> Option<Section> {
    match name {
        "camera" | "light_dir" | "light_point" | "light_spot" | "light_sphere" | "shader" => {
            Some(Section::Global)
        }
        "texture" | "material" | "vertex" | "ray_file" | "key_file" => Some(Section::Local),
        "shape_sphere" | "shape_box" | "shape_cylinder" | "shape_cone" | "shape_torus"
        | "shape_triangle" | "shape_triangles" | "shape_list_begin" | "static_affine"
        | "dynamic_affine" | "shape_union" | "shape_intersection" | "shape_difference"
        | "ray_file_instance" => Some(Section::Shapes),
        _ => None,
    }
}

/// What a dropped global or local directive is, for the warning.
fn belongs_to(name: &str) -> &'static str {
    match name {
        "camera" => "the camera belongs to the global part",
        "shader" => "the shader belongs to the global part",
        "texture" => "textures belong to the local part",
        "material" => "materials belong to the local part",
        "vertex" => "vertices belong to the local part",
        "ray_file" => "included ray files belong to the local part",
        "key_file" => "the key-frame file belongs to the local part",
        _ => "lights belong to the global part",
    }
}

/// A construct whose closing is still ahead in the file.
struct Frame {
    kind: FrameKind,
    /// The directive that opened it (for "never closed" errors).
    span: Span,
    /// Material of `#shape_triangle`s below it: the innermost
    /// `#shape_triangles` list's.
    triangle_material: Option<MaterialId>,
    /// Where the shapes read inside it go. A plain or triangle list inside
    /// another such list (or at the top level) adds nothing to the scene, so
    /// its shapes go straight to the enclosing list: the course's
    /// `_dog.ray` nests 1734 lists up to 16 deep and still becomes one
    /// triangle batch.
    receiver: Receiver,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Receiver {
    /// The file's top-level shapes.
    Part,
    /// The frame at this index of the stack (itself or an enclosing list).
    Frame(usize),
}

enum FrameKind {
    /// `#shape_list_begin` ... `#shape_list_end`; what the list becomes.
    List { kind: ListKind, children: Vec<Node> },
    /// `#static_affine` / `#dynamic_affine`: waits for exactly one shape.
    Affine(Transform),
    /// `#shape_difference`: waits for two shapes.
    Difference(Option<Node>),
}

#[derive(Clone, Copy)]
enum ListKind {
    Group,
    Triangles,
    Csg(CsgOp),
}

struct Reader<'a> {
    ctx: &'a mut LoadContext,
    lex: Lexer<'a>,
    file: FileId,
    role: Role,
    section: Section,
    /// The directives that ended the global and the local part.
    global_end: Option<Token<'a>>,
    local_end: Option<Token<'a>>,
    /// This file's tables, index in the file -> id in the scene.
    materials: Vec<MaterialId>,
    textures: Vec<TextureId>,
    ray_files: Vec<SubsceneId>,
    key_file: Option<AnimationId>,
    mesh: VertexPool,
    /// Material texture indices, checked once all textures are known.
    pending_textures: ForwardTextures,
    stack: Vec<Frame>,
    part: Part,
    camera: Option<(Camera, Span)>,
    degenerate_triangles: Tally,
    zero_normals: Tally,
    ignored_lights: Tally,
}

impl<'a> Reader<'a> {
    fn new(ctx: &'a mut LoadContext, file: FileId, role: Role, text: &'a str) -> Reader<'a> {
        let comments = Comments {
            slash_slash: true,
            ..Comments::default()
        };
        Reader {
            ctx,
            lex: Lexer::new(text, file, comments),
            file,
            role,
            section: Section::Global,
            global_end: None,
            local_end: None,
            materials: Vec::new(),
            textures: Vec::new(),
            ray_files: Vec::new(),
            key_file: None,
            mesh: VertexPool::default(),
            pending_textures: ForwardTextures::default(),
            stack: Vec::new(),
            part: Part::default(),
            camera: None,
            degenerate_triangles: Tally::default(),
            zero_normals: Tally::default(),
            ignored_lights: Tally::default(),
        }
    }

    fn read_all(&mut self) -> Result<(), Diagnostic> {
        while let Some(tok) = self.lex.next() {
            let Some(name) = tok.text.strip_prefix('#') else {
                self.stray_token(tok)?;
                continue;
            };
            if self.section == Section::Global {
                if section_of(name) == Some(Section::Global) {
                    self.global_directive(tok, name)?;
                    continue;
                }
                self.section = Section::Local;
                self.global_end = Some(tok);
            }
            if self.section == Section::Local {
                if section_of(name) == Some(Section::Local) {
                    self.local_directive(name)?;
                    continue;
                }
                self.section = Section::Shapes;
                self.local_end = Some(tok);
            }
            self.shape_section_directive(tok, name)?;
        }
        self.check_all_closed()
    }

    /// A token that does not start with `#` where a directive is expected:
    /// the top-level shape loop of the reference skips it, everywhere else
    /// it is fatal ("directive must start with a '#'").
    fn stray_token(&mut self, tok: Token<'a>) -> Result<(), Diagnostic> {
        if self.section == Section::Shapes && self.stack.is_empty() {
            let skipped = 1 + self.skip_arguments();
            let what = match skipped - 1 {
                0 => "it is".to_string(),
                1 => "it and the token after it are".to_string(),
                n => format!("it and the {n} tokens after it are"),
            };
            self.ctx.warn(
                tok.span,
                format!(
                    "stray token `{}` where a directive is expected: {what} ignored, as the reference reader does",
                    tok.text
                ),
            );
            return Ok(());
        }
        Err(Diagnostic::error(
            tok.span,
            format!(
                "expected a directive (a word starting with `#`), found `{}`",
                tok.text
            ),
        )
        .with_note("does the directive before it have too many arguments?"))
    }

    /// Skips the non-directive tokens that follow; returns how many.
    fn skip_arguments(&mut self) -> usize {
        let mut skipped = 0;
        while let Some(t) = self.lex.peek() {
            if t.text.starts_with('#') {
                break;
            }
            self.lex.next();
            skipped += 1;
        }
        skipped
    }

    /// Where the next token starts (for spans over several arguments).
    fn next_start(&mut self) -> usize {
        self.lex
            .peek()
            .map_or(self.lex.offset(), |t| t.span.start as usize)
    }

    fn line_of(&self, span: Span) -> usize {
        self.ctx.sources.line_col(span).0
    }

    // ---- global part ------------------------------------------------------

    fn global_directive(&mut self, tok: Token<'a>, name: &str) -> Result<(), Diagnostic> {
        match name {
            "camera" => self.camera(tok),
            "shader" => {
                // OpenGL preview only: nothing to render.
                self.lex.expect("the vertex shader file name of #shader")?;
                self.lex
                    .expect("the fragment shader file name of #shader")?;
                Ok(())
            }
            _ => self.light(tok, name),
        }
    }

    fn camera(&mut self, tok: Token<'a>) -> Result<(), Diagnostic> {
        let position = self.lex.vec3("the camera position (3 numbers)")?;
        let direction = self.lex.vec3("the camera view direction (3 numbers)")?;
        let up = self.lex.vec3("the camera up vector (3 numbers)")?;
        let angle = self.lex.number("the camera field of view `ha` (radians)")?;
        let camera = Camera {
            position,
            direction,
            up,
            // c's `ha` is the full vertical angle (SPEC 1).
            half_angle: angle / 2.0,
        };
        // Last camera wins; included files' cameras are discarded.
        if self.role == Role::TopLevel {
            self.camera = Some((camera, tok.span));
        }
        Ok(())
    }

    fn light(&mut self, tok: Token<'a>, name: &str) -> Result<(), Diagnostic> {
        let ambient = self.color("the ambient colour")?;
        let diffuse = self.color("the diffuse colour")?;
        let specular = self.color("the specular colour")?;
        let kind = match name {
            "light_dir" => LightKind::Directional {
                direction: self.lex.vec3("the light direction (3 numbers)")?,
            },
            "light_point" => LightKind::Point {
                position: self.lex.vec3("the light position (3 numbers)")?,
                attenuation: self.attenuation()?,
            },
            "light_spot" => LightKind::Spot {
                position: self.lex.vec3("the light position (3 numbers)")?,
                direction: self.lex.vec3("the spot direction (3 numbers)")?,
                attenuation: self.attenuation()?,
                cutoff: self.lex.number("the spot cut-off angle (radians)")?,
                dropoff: self.lex.number("the spot drop-off exponent")?,
            },
            _ => LightKind::Sphere {
                position: self.lex.vec3("the light position (3 numbers)")?,
                radius: self.lex.number("the light radius")?,
                attenuation: self.attenuation()?,
            },
        };
        if self.role == Role::Include {
            self.ignored_lights.add(tok.span);
            return Ok(());
        }
        if matches!(kind, LightKind::Directional { direction } | LightKind::Spot { direction, .. }
            if direction == DVec3::ZERO)
        {
            self.ctx.warn(
                tok.span,
                format!("`#{name}` has a zero direction and lights nothing: ignored"),
            );
            return Ok(());
        }
        self.part.lights.push(Light {
            kind,
            ambient,
            diffuse,
            specular,
            name: None,
        });
        Ok(())
    }

    fn color(&mut self, what: &str) -> Result<Color, Diagnostic> {
        read_colour(&mut self.lex, &format!("{what} (3 numbers)"))
    }

    fn attenuation(&mut self) -> Result<Attenuation, Diagnostic> {
        let [constant, linear, quadratic] = self
            .lex
            .numbers::<3>("the attenuation `ca la qa` (3 numbers)")?;
        Ok(Attenuation {
            constant,
            linear,
            quadratic,
        })
    }

    // ---- local part -------------------------------------------------------

    fn local_directive(&mut self, name: &str) -> Result<(), Diagnostic> {
        match name {
            "texture" => {
                let t = self.lex.expect("the texture file name")?;
                let id = self.ctx.texture(t.text, t.span, self.file);
                self.textures.push(id);
            }
            "material" => self.material()?,
            "vertex" => self.vertex()?,
            "ray_file" => {
                let t = self.lex.expect("the included ray file name")?;
                let id = self.ctx.include(t.text, t.span, self.file)?;
                self.ray_files.push(id);
            }
            _ => {
                // A second #key_file replaces the first, as in the reference.
                let t = self.lex.expect("the key-frame file name")?;
                self.key_file = Some(self.ctx.key_file(t.text, t.span, self.file)?);
            }
        }
        Ok(())
    }

    fn material(&mut self) -> Result<(), Diagnostic> {
        let emissive = self.color("the emissive colour")?;
        let ambient = self.color("the ambient colour")?;
        let diffuse = self.color("the diffuse colour")?;
        let specular = self.color("the specular colour")?;
        let shininess = self.lex.number("the specular fall-off")? as f32;
        let transmission = self.color("the transparent colour")?;
        let ior = self.lex.number("the index of refraction")? as f32;
        let tex = self.lex.expect("the texture index")?;
        let index = tex.text.parse::<i64>().map_err(|_| {
            Diagnostic::error(
                tex.span,
                format!(
                    "expected the texture index (an integer, -1 for none), found `{}`",
                    tex.text
                ),
            )
        })?;
        let s = self.lex.expect("the material name `!name!`")?;
        let name = s
            .text
            .strip_prefix('!')
            .and_then(|n| n.strip_suffix('!'))
            .ok_or_else(|| {
                Diagnostic::error(
                    s.span,
                    format!(
                        "poorly formed material string `{}`: it must start and end with `!`, e.g. `!glass!` or `!!`",
                        s.text
                    ),
                )
            })?;
        let id = self.ctx.scene.add_material(Material {
            name: name.to_string(),
            emissive,
            ambient,
            diffuse,
            specular,
            shininess,
            transmission,
            ior,
            texture: None,
        });
        self.materials.push(id);
        if index != -1 {
            self.pending_textures.add(id, index, tex.span);
        }
        Ok(())
    }

    fn vertex(&mut self) -> Result<(), Diagnostic> {
        let position = self.lex.vec3("the vertex position (3 numbers)")?;
        let normal_start = self.next_start();
        let normal = self.lex.vec3("the vertex normal (3 numbers)")?;
        let normal_span = self.lex.span(normal_start, self.lex.offset());
        let [s, t] = self
            .lex
            .numbers::<2>("the texture coordinates (2 numbers)")?;
        let normal = if normal == DVec3::ZERO {
            self.zero_normals.add(normal_span);
            Vec3::ZERO
        } else {
            normal.normalize().as_vec3()
        };
        self.mesh.push(
            self.ctx,
            position.as_vec3(),
            normal,
            Vec2::new(s as f32, t as f32),
        );
        Ok(())
    }

    // ---- shapes -----------------------------------------------------------

    fn shape_section_directive(&mut self, tok: Token<'a>, name: &str) -> Result<(), Diagnostic> {
        if section_of(name) == Some(Section::Shapes) {
            return self.shape(tok, name);
        }
        if name == "shape_list_end" {
            return match self.stack.pop() {
                Some(Frame {
                    kind: FrameKind::List { kind, children },
                    span,
                    receiver,
                    ..
                }) => {
                    if receiver == Receiver::Frame(self.stack.len()) {
                        self.close_list(kind, children, span)
                    } else {
                        // Its shapes are already in the enclosing list.
                        Ok(())
                    }
                }
                Some(open) => Err(Diagnostic::error(
                    tok.span,
                    format!(
                        "`#shape_list_end` where the `{}` of line {} expects a shape",
                        self.frame_directive(&open),
                        self.line_of(open.span)
                    ),
                )),
                None => {
                    self.ctx.warn(
                        tok.span,
                        "`#shape_list_end` without an open `#shape_list_begin`: ignored, as the reference reader does",
                    );
                    Ok(())
                }
            };
        }
        if let Some(open) = self.stack.last() {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "unexpected directive `{}` inside the `{}` of line {}: expected a shape",
                    tok.text,
                    self.frame_directive(open),
                    self.line_of(open.span)
                ),
            ));
        }
        let skipped = self.skip_arguments();
        let args = match skipped {
            0 => String::new(),
            1 => "; its argument is skipped".to_string(),
            n => format!("; its {n} arguments are skipped"),
        };
        let message = match section_of(name) {
            Some(Section::Global) => self.late_message(tok, name, self.global_end),
            Some(Section::Local) => self.late_message(tok, name, self.local_end),
            _ => format!("unknown directive `{}` ignored", tok.text),
        } + &args;
        let mut warning = Diagnostic::warning(tok.span, message);
        if matches!(name, "background" | "ambient") {
            warning = warning.with_note(
                "dialect c has no #background or #ambient: misses are black and ambient light comes from each light's ambient colour",
            );
        }
        self.ctx.diags.push(warning);
        Ok(())
    }

    /// A global or local directive after its part has ended.
    fn late_message(&self, tok: Token<'a>, name: &str, ended_by: Option<Token<'a>>) -> String {
        let after = ended_by.map_or(String::new(), |e| {
            format!(" after `{}` (line {})", e.text, self.line_of(e.span))
        });
        let part = if section_of(name) == Some(Section::Global) {
            "which ends at the first directive that is not a camera, light or shader"
        } else {
            "which ends at the first directive that is not a texture, material, vertex, ray_file or key_file"
        };
        format!(
            "`{}`{after} is ignored by the reference reader ({}, {part})",
            tok.text,
            belongs_to(name)
        )
    }

    fn frame_directive(&self, frame: &Frame) -> &'static str {
        match frame.kind {
            FrameKind::List {
                kind: ListKind::Group,
                ..
            } => "#shape_list_begin",
            FrameKind::List {
                kind: ListKind::Triangles,
                ..
            } => "#shape_triangles",
            FrameKind::List {
                kind: ListKind::Csg(CsgOp::Union),
                ..
            } => "#shape_union",
            FrameKind::List {
                kind: ListKind::Csg(_),
                ..
            } => "#shape_intersection",
            FrameKind::Affine(Transform::Static(_)) => "#static_affine",
            FrameKind::Affine(Transform::KeyFramed { .. }) => "#dynamic_affine",
            FrameKind::Difference(_) => "#shape_difference",
        }
    }

    fn shape(&mut self, tok: Token<'a>, name: &str) -> Result<(), Diagnostic> {
        match name {
            "shape_sphere" => {
                let material = self.material_index("#shape_sphere")?;
                let center = self.lex.vec3("the sphere centre (3 numbers)")?;
                let radius = self.lex.number("the sphere radius")?;
                self.deliver_shape(Shape::Sphere { center, radius }, material, tok.span)
            }
            "shape_box" => {
                let material = self.material_index("#shape_box")?;
                let center = self.lex.vec3("the box centre (3 numbers)")?;
                let size = self.lex.vec3("the box side lengths (3 numbers)")?;
                self.deliver_shape(Shape::Box { center, size }, material, tok.span)
            }
            "shape_cylinder" | "shape_cone" => {
                let what = if name == "shape_cone" {
                    "cone"
                } else {
                    "cylinder"
                };
                let material = self.material_index(tok.text)?;
                let center = self.lex.vec3(&format!("the {what} centre (3 numbers)"))?;
                let radius = self.lex.number(&format!("the {what} radius"))?;
                let height = self.lex.number(&format!("the {what} height"))?;
                // Axis +y through the centre, full height, capped; the cone's
                // apex is at the top (docs/formats.md 6.2, SPEC 2).
                let half = DVec3::new(0.0, height / 2.0, 0.0);
                let cone = name == "shape_cone";
                let shape =
                    Shape::capped_cylinder_or_cone(center - half, center + half, radius, cone);
                self.deliver_shape(shape, material, tok.span)
            }
            "shape_torus" => {
                let material = self.material_index("#shape_torus")?;
                let center = self.lex.vec3("the torus centre (3 numbers)")?;
                let inner = self.lex.number("the torus inner (tube) radius")?;
                let outer = self.lex.number("the torus outer (ring) radius")?;
                // SPEC 2: iRadius is the tube radius, oRadius the ring radius.
                let shape = Shape::Torus {
                    center,
                    axis: DVec3::Y,
                    ring_radius: outer,
                    tube_radius: inner,
                };
                self.deliver_shape(shape, material, tok.span)
            }
            "shape_triangle" => self.triangle(tok),
            "shape_triangles" => {
                let material = self.material_index("#shape_triangles")?;
                self.expect_list_begin(tok)?;
                self.open(tok, FrameKind::list(ListKind::Triangles), Some(material))
            }
            "shape_list_begin" => self.open_inherited(tok, FrameKind::list(ListKind::Group)),
            "shape_union" | "shape_intersection" => {
                let op = if name == "shape_union" {
                    CsgOp::Union
                } else {
                    CsgOp::Intersection
                };
                self.expect_list_begin(tok)?;
                self.open_inherited(tok, FrameKind::list(ListKind::Csg(op)))
            }
            "shape_difference" => self.open_inherited(tok, FrameKind::Difference(None)),
            "static_affine" => {
                let start = self.next_start();
                let m = self.lex.numbers::<16>("the 16 numbers of #static_affine")?;
                // Written column by column (docs/formats.md 6.2).
                let matrix = DMat4::from_cols_array(&m);
                if matrix.determinant() == 0.0 {
                    let span = self.lex.span(start, self.lex.offset());
                    self.ctx.warn(
                        span,
                        "this #static_affine matrix is singular (determinant 0): the shape under it is flattened and cannot be rendered properly",
                    );
                }
                self.open_inherited(tok, FrameKind::Affine(Transform::Static(matrix)))
            }
            "dynamic_affine" => {
                let transform = self.key_framed()?;
                self.open_inherited(tok, FrameKind::Affine(transform))
            }
            _ => {
                let instance = self.ray_file_index()?;
                self.deliver(Node::Instance(instance))
            }
        }
    }

    /// `#dynamic_affine name`: a parameter of this file's key-frame file.
    fn key_framed(&mut self) -> Result<Transform, Diagnostic> {
        let p = self.lex.expect("the key-frame parameter name")?;
        let Some(animation) = self.key_file else {
            return Err(Diagnostic::error(
                p.span,
                format!("`#dynamic_affine {}`: no key-frame file", p.text),
            )
            .with_note("declare one with `#key_file name.key` before the shapes"));
        };
        let anim = &self.ctx.scene.animations[animation as usize];
        let parameter = anim.parameter(p.text).ok_or_else(|| {
            Diagnostic::error(
                p.span,
                format!("the key-frame file has no parameter `{}`", p.text),
            )
            .with_note(format!(
                "its parameters are: {}",
                anim.parameters.join(", ")
            ))
        })?;
        Ok(Transform::KeyFramed {
            animation,
            parameter,
        })
    }

    /// `#shape_triangles`, `#shape_union` and `#shape_intersection` must be
    /// followed by a shape list.
    fn expect_list_begin(&mut self, tok: Token<'a>) -> Result<(), Diagnostic> {
        let next = self
            .lex
            .expect(&format!("`#shape_list_begin` after `{}`", tok.text))?;
        if next.text == "#shape_list_begin" {
            return Ok(());
        }
        Err(Diagnostic::error(
            next.span,
            format!(
                "`{}` expects `#shape_list_begin` next, found `{}`",
                tok.text, next.text
            ),
        ))
    }

    fn open_inherited(&mut self, tok: Token<'a>, kind: FrameKind) -> Result<(), Diagnostic> {
        let inherited = self.stack.last().and_then(|f| f.triangle_material);
        self.open(tok, kind, inherited)
    }

    fn open(
        &mut self,
        tok: Token<'a>,
        kind: FrameKind,
        triangle_material: Option<MaterialId>,
    ) -> Result<(), Diagnostic> {
        if self.stack.len() >= MAX_NESTING {
            return Err(Diagnostic::error(
                tok.span,
                format!("shapes nested more than {MAX_NESTING} deep (lists, transforms and CSG operations)"),
            ));
        }
        let parent = self.receiver();
        let flattens = matches!(
            kind,
            FrameKind::List {
                kind: ListKind::Group | ListKind::Triangles,
                ..
            }
        ) && self.collects(parent);
        let receiver = if flattens {
            parent
        } else {
            Receiver::Frame(self.stack.len())
        };
        self.stack.push(Frame {
            kind,
            span: tok.span,
            triangle_material,
            receiver,
        });
        Ok(())
    }

    /// Where a shape read now goes.
    fn receiver(&self) -> Receiver {
        self.stack.last().map_or(Receiver::Part, |f| f.receiver)
    }

    /// The list a shape read now joins, if the receiver simply collects.
    fn collecting_list(&mut self) -> Option<&mut Vec<Node>> {
        match self.receiver() {
            Receiver::Part => Some(&mut self.part.shapes),
            Receiver::Frame(i) => match &mut self.stack[i].kind {
                FrameKind::List {
                    kind: ListKind::Group | ListKind::Triangles,
                    children,
                } => Some(children),
                _ => None,
            },
        }
    }

    /// Whether `receiver` simply collects shapes (the top level, plain and
    /// triangle lists), as opposed to a transform, difference or CSG list
    /// that must get its operands as separate nodes.
    fn collects(&self, receiver: Receiver) -> bool {
        match receiver {
            Receiver::Part => true,
            Receiver::Frame(i) => matches!(
                self.stack[i].kind,
                FrameKind::List {
                    kind: ListKind::Group | ListKind::Triangles,
                    ..
                }
            ),
        }
    }

    fn close_list(
        &mut self,
        kind: ListKind,
        children: Vec<Node>,
        span: Span,
    ) -> Result<(), Diagnostic> {
        let node = match kind {
            // The usual triangle list is one batch: no group around it.
            ListKind::Triangles => match <[Node; 1]>::try_from(children) {
                Ok([only]) => only,
                Err(children) => Node::group(children),
            },
            ListKind::Group => Node::group(children),
            ListKind::Csg(op) => {
                if children.is_empty() {
                    self.ctx
                        .warn(span, "this CSG operation has no shapes: it is empty");
                }
                Node::Csg { op, children }
            }
        };
        self.deliver(node)
    }

    fn check_all_closed(&self) -> Result<(), Diagnostic> {
        let Some(open) = self.stack.last() else {
            return Ok(());
        };
        let message = match &open.kind {
            FrameKind::List { .. } => format!(
                "the shape list of this `{}` is not closed by `#shape_list_end` before the end of the file",
                self.frame_directive(open)
            ),
            FrameKind::Affine(_) => format!(
                "this `{}` has no shape to transform before the end of the file",
                self.frame_directive(open)
            ),
            FrameKind::Difference(first) => format!(
                "this `#shape_difference` needs two shapes and has {} before the end of the file",
                if first.is_some() { "one" } else { "none" }
            ),
        };
        Err(Diagnostic::error(open.span, message))
    }

    fn deliver_shape(
        &mut self,
        shape: Shape,
        material: MaterialId,
        origin: Span,
    ) -> Result<(), Diagnostic> {
        self.deliver(Node::Shape {
            shape,
            material,
            origin: Some(origin),
        })
    }

    /// Hands a finished shape to the innermost open construct; a transform
    /// or difference that is then complete is closed and handed on in turn.
    fn deliver(&mut self, node: Node) -> Result<(), Diagnostic> {
        let mut node = node;
        loop {
            let Receiver::Frame(i) = self.receiver() else {
                self.part.shapes.push(node);
                return Ok(());
            };
            if i + 1 < self.stack.len() {
                // Only lists receive for the frames above them.
                if let FrameKind::List { children, .. } = &mut self.stack[i].kind {
                    children.push(node);
                }
                return Ok(());
            }
            let Some(mut frame) = self.stack.pop() else {
                return Ok(());
            };
            node = match frame.kind {
                FrameKind::List {
                    ref mut children, ..
                } => {
                    children.push(node);
                    self.stack.push(frame);
                    return Ok(());
                }
                FrameKind::Difference(None) => {
                    frame.kind = FrameKind::Difference(Some(node));
                    self.stack.push(frame);
                    return Ok(());
                }
                FrameKind::Difference(Some(first)) => Node::Csg {
                    op: CsgOp::Difference,
                    children: vec![first, node],
                },
                FrameKind::Affine(transform) => Node::Group {
                    transform,
                    children: vec![node],
                },
            };
        }
    }

    /// `#shape_triangle i1 i2 i3`: joins the innermost list's batch of
    /// triangles, so a triangle list costs one node, not one per triangle.
    fn triangle(&mut self, tok: Token<'a>) -> Result<(), Diagnostic> {
        let Some(material) = self.stack.last().and_then(|f| f.triangle_material) else {
            return Err(Diagnostic::error(
                tok.span,
                "`#shape_triangle` outside a `#shape_triangles` list has no material",
            )
            .with_note(
                "write it inside `#shape_triangles m #shape_list_begin ... #shape_list_end`",
            ));
        };
        let mut v = [0u32; 3];
        for slot in &mut v {
            *slot = self.vertex_index()?;
        }
        let mesh = self.mesh.id_or_reserve(self.ctx);
        let [a, b, c] = v.map(|i| self.mesh.positions()[i as usize]);
        if triangle_is_degenerate(a, b, c) {
            self.degenerate_triangles.add(tok.span);
            return Ok(());
        }
        let tri = Tri { v, material };
        let Some(list) = self.collecting_list() else {
            // A transform or CSG operand of its own.
            return self.deliver(Node::Triangles {
                mesh,
                tris: vec![tri],
                origins: vec![tok.span],
            });
        };
        match list.last_mut() {
            Some(Node::Triangles {
                mesh: m,
                tris,
                origins,
            }) if *m == mesh => {
                tris.push(tri);
                origins.push(tok.span);
            }
            _ => list.push(Node::Triangles {
                mesh,
                tris: vec![tri],
                origins: vec![tok.span],
            }),
        }
        Ok(())
    }

    // ---- indices (fatal in the reference) ---------------------------------

    fn index_token(&mut self, what: &str) -> Result<(i64, Span), Diagnostic> {
        let t = self.lex.expect(what)?;
        let i = t.text.parse::<i64>().map_err(|_| {
            Diagnostic::error(
                t.span,
                format!("expected {what} (an integer), found `{}`", t.text),
            )
        })?;
        Ok((i, t.span))
    }

    fn material_index(&mut self, directive: &str) -> Result<MaterialId, Diagnostic> {
        let (i, span) = self.index_token(&format!("the material index of {directive}"))?;
        index::entry(&self.materials, i, span, MATERIALS).map_err(|e| {
            if i == -1 {
                e.with_note("dialect c has no default material (index -1)")
            } else {
                e
            }
        })
    }

    fn vertex_index(&mut self) -> Result<u32, Diagnostic> {
        let (i, span) = self.index_token("a vertex index of #shape_triangle")?;
        let count = self.mesh.len();
        match u32::try_from(i) {
            Ok(v) if (v as usize) < count => Ok(v),
            _ => Err(index::out_of_range(i, count, span, VERTICES)),
        }
    }

    fn ray_file_index(&mut self) -> Result<SubsceneId, Diagnostic> {
        let (i, span) = self.index_token("the ray file index of #ray_file_instance")?;
        index::entry(&self.ray_files, i, span, RAY_FILES)
    }

    /// Material texture indices are checked once the file is read, as the
    /// reference does: a material may name a texture declared after it.
    fn resolve_textures(&mut self) -> Result<(), Diagnostic> {
        let pending = std::mem::take(&mut self.pending_textures);
        pending
            .resolve(self.ctx, &self.textures)
            .map_err(|missing| {
                Diagnostic::error(
                    missing.span,
                    format!(
                        "texture index {} is out of range: {} (-1 means no texture)",
                        missing.index,
                        index::declared(self.textures.len(), TEXTURES)
                    ),
                )
            })
    }

    // ---- end of file ------------------------------------------------------

    fn finish(mut self) -> Result<Part, Diagnostic> {
        self.resolve_textures()?;
        self.report_tallies();
        std::mem::take(&mut self.mesh).store(self.ctx, Capacity::Keep);
        if let Some((camera, span)) = self.camera {
            if let Some(why) = camera_problem(&camera) {
                self.ctx.warn(
                    span,
                    format!("this camera cannot be rendered: {why} (give another with --camera)"),
                );
            }
            self.part.camera = Some(camera);
        }
        Ok(self.part)
    }

    fn report_tallies(&mut self) {
        if let Some((n, span)) = self.degenerate_triangles.report() {
            self.ctx.warn(
                span,
                format!(
                    "{n} degenerate (zero-area) triangle{} dropped, the first here",
                    plural(n)
                ),
            );
        }
        if let Some((n, span)) = self.zero_normals.report() {
            self.ctx.warn(
                span,
                format!(
                    "{n} vertex normal{} zero, the first here: those vertices use the face normal",
                    if n == 1 { " is" } else { "s are" }
                ),
            );
        }
        if let Some((n, span)) = self.ignored_lights.report() {
            self.ctx.warn(
                span,
                format!(
                    "{n} light{} in this included file ignored: only the top-level file's lights are used",
                    plural(n)
                ),
            );
        }
    }
}

impl FrameKind {
    fn list(kind: ListKind) -> FrameKind {
        FrameKind::List {
            kind,
            children: Vec::new(),
        }
    }
}

/// Why a camera cannot produce an image (SPEC 1), if it cannot.
fn camera_problem(camera: &Camera) -> Option<&'static str> {
    let t = camera.direction;
    let up = camera.up;
    if t == DVec3::ZERO {
        Some("its view direction is zero")
    } else if up == DVec3::ZERO {
        Some("its up vector is zero")
    } else if up_is_parallel(t.normalize(), up) {
        Some("its up vector is parallel to the view direction")
    } else if !half_angle_is_valid(camera.half_angle) {
        Some("its field of view `ha` is not between 0 and pi radians")
    } else {
        None
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Animation;
    use crate::test_util::{shared_path, temp_dir};
    use std::path::{Path, PathBuf};

    struct Parsed {
        result: Result<Part, Diagnostic>,
        ctx: LoadContext,
    }

    impl Parsed {
        fn part(&self) -> &Part {
            match &self.result {
                Ok(p) => p,
                Err(e) => panic!("unexpected error: {}", self.ctx.sources.render(e)),
            }
        }

        fn error(&self) -> (String, usize, String) {
            match &self.result {
                Ok(_) => panic!("expected an error"),
                Err(e) => {
                    let span = e.span.expect("error with a span");
                    let text = &self.ctx.sources.file(span.file).bytes;
                    let token =
                        String::from_utf8_lossy(&text[span.start as usize..span.end as usize]);
                    (
                        e.message.clone(),
                        self.ctx.sources.line_col(span).0,
                        token.into_owned(),
                    )
                }
            }
        }

        fn warnings(&self) -> Vec<String> {
            self.ctx
                .diags
                .items
                .iter()
                .map(|d| d.message.clone())
                .collect()
        }

        fn warning_lines(&self) -> Vec<usize> {
            let lines = self.ctx.diags.items.iter();
            lines
                .map(|d| self.ctx.sources.line_col(d.span.unwrap()).0)
                .collect()
        }

        fn material(&self, id: MaterialId) -> &Material {
            &self.ctx.scene.materials[id as usize]
        }
    }

    fn parse_with(path: &Path, text: &str, setup: impl FnOnce(&mut Reader)) -> Parsed {
        let (mut ctx, file) = crate::reader::test_read::context_with(path, text);
        let text = ctx.text(file);
        let mut reader = Reader::new(&mut ctx, file, Role::TopLevel, &text);
        setup(&mut reader);
        let result = reader.read_all().and_then(|()| reader.finish());
        Parsed { result, ctx }
    }

    fn parse(text: &str) -> Parsed {
        parse_with(Path::new("/nonexistent/scene.ray"), text, |_| {})
    }

    const MATERIAL: &str = "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !!\n";

    fn shapes(text: &str) -> Vec<Node> {
        parse(&format!("{MATERIAL}{text}")).part().shapes.clone()
    }

    fn only_shape(text: &str) -> Shape {
        match shapes(text).as_slice() {
            [Node::Shape {
                shape, material: 0, ..
            }] => shape.clone(),
            other => panic!("expected one shape, got {other:?}"),
        }
    }

    #[test]
    fn camera_last_wins_and_ha_is_the_full_angle() {
        let p = parse("#camera 1 2 3  0 0 -1  0 1 0  0.5\n#camera 4 5 6  0 -1 0  0 0 -1  1.2\n#shape_list_begin #shape_list_end");
        let cam = p.part().camera.unwrap();
        assert_eq!(cam.position, DVec3::new(4.0, 5.0, 6.0));
        assert_eq!(cam.direction, DVec3::new(0.0, -1.0, 0.0));
        assert_eq!(cam.up, DVec3::new(0.0, 0.0, -1.0));
        assert_eq!(cam.half_angle, 0.6);
        assert!(p.warnings().is_empty(), "{:?}", p.warnings());
    }

    #[test]
    fn degenerate_top_level_camera_is_a_warning() {
        let p = parse("#camera 0 0 0  0 0 0  0 0 0  0\n");
        assert!(p.part().camera.is_some());
        assert_eq!(
            p.warnings(),
            ["this camera cannot be rendered: its view direction is zero (give another with --camera)"]
        );
    }

    #[test]
    fn lights_carry_three_colours_in_file_order() {
        let p = parse(concat!(
            "#light_dir 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  1 -2 3\n",
            "#light_point 1 1 1  2 2 2  3 3 3  4 5 6  7 8 9\n",
            "#light_spot 0 0 0  1 0 0  0 1 0  1 2 3  0 -1 0  0.5 0.25 0.125  0.3 64\n",
            "#light_sphere 0 0 1  0 1 1  1 1 1  -1 -2 -3  0.75  1 0 0.01\n",
        ));
        let lights = &p.part().lights;
        assert_eq!(lights.len(), 4);
        assert_eq!(lights[0].ambient, Color::new(0.1, 0.2, 0.3));
        assert_eq!(lights[0].diffuse, Color::new(0.4, 0.5, 0.6));
        assert_eq!(lights[0].specular, Color::new(0.7, 0.8, 0.9));
        assert_eq!(
            lights[0].kind,
            LightKind::Directional {
                direction: DVec3::new(1.0, -2.0, 3.0)
            }
        );
        let att = |constant, linear, quadratic| Attenuation {
            constant,
            linear,
            quadratic,
        };
        assert_eq!(
            lights[1].kind,
            LightKind::Point {
                position: DVec3::new(4.0, 5.0, 6.0),
                attenuation: att(7.0, 8.0, 9.0)
            }
        );
        assert_eq!(lights[1].specular, Color::splat(3.0));
        assert_eq!(
            lights[2].kind,
            LightKind::Spot {
                position: DVec3::new(1.0, 2.0, 3.0),
                direction: DVec3::new(0.0, -1.0, 0.0),
                attenuation: att(0.5, 0.25, 0.125),
                cutoff: 0.3,
                dropoff: 64.0
            }
        );
        assert_eq!(lights[2].diffuse, Color::new(1.0, 0.0, 0.0));
        assert_eq!(
            lights[3].kind,
            LightKind::Sphere {
                position: DVec3::new(-1.0, -2.0, -3.0),
                radius: 0.75,
                attenuation: att(1.0, 0.0, 0.01)
            }
        );
        assert_eq!(lights[3].ambient, Color::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn zero_direction_light_is_dropped_with_a_warning() {
        let p = parse("#light_dir 1 1 1 1 1 1 1 1 1 0 0 0\n");
        assert!(p.part().lights.is_empty());
        assert_eq!(
            p.warnings(),
            ["`#light_dir` has a zero direction and lights nothing: ignored"]
        );
    }

    #[test]
    fn shader_is_accepted_silently() {
        let p = parse("#shader a.vert a.frag\n#camera 0 0 5 0 0 -1 0 1 0 1\n");
        assert!(
            p.part().camera.is_some(),
            "the shader stays in the global part"
        );
        assert!(p.warnings().is_empty(), "{:?}", p.warnings());
    }

    #[test]
    fn material_reads_17_numbers_texture_index_and_name() {
        let p = parse(concat!(
            "#texture missing.png\n",
            "#material 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  1 0.5 0.25  64  0.3 0.2 0.1  1.5  0  !glass!\n",
            "#material 0 0 0 0 0 0 0 0 0 0 0 0 1 0 0 0 1 -1 !!\n",
        ));
        p.part();
        let m = p.material(0);
        assert_eq!(m.name, "glass");
        assert_eq!(m.emissive, Color::new(0.1, 0.2, 0.3));
        assert_eq!(m.ambient, Color::new(0.4, 0.5, 0.6));
        assert_eq!(m.diffuse, Color::new(0.7, 0.8, 0.9));
        assert_eq!(m.specular, Color::new(1.0, 0.5, 0.25));
        assert_eq!(m.shininess, 64.0);
        assert_eq!(m.transmission, Color::new(0.3, 0.2, 0.1));
        assert_eq!(m.ior, 1.5);
        assert_eq!(m.texture, Some(0));
        assert_eq!(p.material(1).texture, None);
        assert_eq!(p.material(1).name, "");
        // The missing image is the texture reader's warning only.
        assert_eq!(p.warnings().len(), 1, "{:?}", p.warnings());
    }

    #[test]
    fn material_may_name_a_texture_declared_after_it() {
        let p = parse(
            "#material 0 0 0 0 0 0 0 0 0 0 0 0 1 0 0 0 1 1 !!\n#texture a.png\n#texture b.png\n",
        );
        p.part();
        assert_eq!(p.material(0).texture, Some(1));
    }

    #[test]
    fn material_errors_point_at_the_offending_token() {
        let p = parse("#material 0 0 0 0 0 0 0 0 0 0 0 0 1 0 0 0 1 -1 !oops\n");
        let (msg, line, token) = p.error();
        assert!(
            msg.starts_with("poorly formed material string `!oops`"),
            "{msg}"
        );
        assert_eq!((line, token.as_str()), (1, "!oops"));

        let p = parse("#texture a.png\n#material 0 0 0 0 0 0 0 0 0 0 0 0 1 0 0 0 1\n 3 !!\n");
        let (msg, line, token) = p.error();
        assert_eq!(
            msg,
            "texture index 3 is out of range: this file declares 1 #texture (index 0) (-1 means no texture)"
        );
        assert_eq!((line, token.as_str()), (3, "3"));
    }

    #[test]
    fn shapes_follow_the_c_argument_order() {
        assert_eq!(
            only_shape("#shape_sphere 0  1 2 3  4"),
            Shape::Sphere {
                center: DVec3::new(1.0, 2.0, 3.0),
                radius: 4.0
            }
        );
        assert_eq!(
            only_shape("#shape_box 0  1 2 3  4 5 6"),
            Shape::Box {
                center: DVec3::new(1.0, 2.0, 3.0),
                size: DVec3::new(4.0, 5.0, 6.0)
            }
        );
        assert_eq!(
            only_shape("#shape_cylinder 0  1 2 3  0.5 4"),
            Shape::Cone {
                base: DVec3::new(1.0, 0.0, 3.0),
                base_radius: 0.5,
                apex: DVec3::new(1.0, 4.0, 3.0),
                apex_radius: 0.5,
                capped: true
            }
        );
        assert_eq!(
            only_shape("#shape_cone 0  1 2 3  0.5 4"),
            Shape::Cone {
                base: DVec3::new(1.0, 0.0, 3.0),
                base_radius: 0.5,
                apex: DVec3::new(1.0, 4.0, 3.0),
                apex_radius: 0.0,
                capped: true
            }
        );
    }

    #[test]
    fn torus_inner_radius_is_the_tube_and_outer_the_ring() {
        assert_eq!(
            only_shape("#shape_torus 0  1 2 3  0.18 0.45"),
            Shape::Torus {
                center: DVec3::new(1.0, 2.0, 3.0),
                axis: DVec3::Y,
                ring_radius: 0.45,
                tube_radius: 0.18
            }
        );
    }

    #[test]
    fn shape_material_index_is_checked_with_its_span() {
        let p = parse(&format!("{MATERIAL}#shape_sphere 1 0 0 0 1\n"));
        let (msg, line, token) = p.error();
        assert_eq!(
            msg,
            "material index 1 is out of range: this file declares 1 material (index 0)"
        );
        assert_eq!((line, token.as_str()), (2, "1"));
        let p = parse("#shape_sphere -1 0 0 0 1\n");
        assert_eq!(
            p.error().0,
            "material index -1 is out of range: this file declares no materials"
        );
    }

    fn matrix_of(node: &Node) -> DMat4 {
        match node {
            Node::Group {
                transform: Transform::Static(m),
                children,
            } if children.len() == 1 => *m,
            other => panic!("expected a one-child static group, got {other:?}"),
        }
    }

    #[test]
    fn static_affine_is_column_major_and_matches_the_a2_rows() {
        let s =
            shapes("#static_affine 0.5 0 0 0 0 1 0 0 0 0 0.5 0 0 2.5 0 1\n#shape_sphere 0 0 0 0 1");
        let m = matrix_of(&s[0]);
        // a2's `#group_begin` rows `0.5 0 0 0 / 0 1 0 2.5 / 0 0 0.5 0 / 0 0 0 1`.
        let a2_rows = [
            0.5, 0., 0., 0., 0., 1., 0., 2.5, 0., 0., 0.5, 0., 0., 0., 0., 1.,
        ];
        assert_eq!(m, DMat4::from_cols_array(&a2_rows).transpose());
        let (scale, _, translation) = m.to_scale_rotation_translation();
        assert_eq!(translation, DVec3::new(0.0, 2.5, 0.0));
        assert_eq!(scale, DVec3::new(0.5, 1.0, 0.5));
    }

    #[test]
    fn static_affine_applies_to_exactly_one_shape() {
        let s = shapes(concat!(
            "#static_affine 2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n",
            "  #shape_sphere 0 0 0 0 1\n",
            "#shape_sphere 0 5 0 0 1\n",
            "#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 7 8 9 1\n",
            "  #shape_list_begin\n    #shape_sphere 0 0 0 0 1\n    #shape_box 0 0 0 0 1 1 1\n  #shape_list_end\n",
        ));
        assert_eq!(s.len(), 3);
        assert_eq!(matrix_of(&s[0]), DMat4::from_scale(DVec3::splat(2.0)));
        assert!(matches!(s[1], Node::Shape { .. }));
        assert_eq!(
            matrix_of(&s[2]),
            DMat4::from_translation(DVec3::new(7.0, 8.0, 9.0))
        );
        let Node::Group { children, .. } = &s[2] else {
            unreachable!()
        };
        let Node::Group { children: list, .. } = &children[0] else {
            panic!("the list is the one transformed shape: {children:?}")
        };
        assert_eq!(list.len(), 2);
    }

    #[test]
    fn nested_affines_compose_outer_times_inner() {
        let s = shapes(concat!(
            "#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 1 0 0 1\n",
            "  #static_affine 2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n",
            "    #shape_sphere 0 0 0 0 1\n",
        ));
        assert_eq!(s.len(), 1);
        let outer = matrix_of(&s[0]);
        let Node::Group { children, .. } = &s[0] else {
            unreachable!()
        };
        let inner = matrix_of(&children[0]);
        assert_eq!(outer, DMat4::from_translation(DVec3::X));
        assert_eq!(inner, DMat4::from_scale(DVec3::splat(2.0)));
    }

    #[test]
    fn triangle_lists_become_one_batch_with_the_list_material() {
        let p = parse(concat!(
            "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !a!\n",
            "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !b!\n",
            "#vertex 0 0 0  0 0 2  0 0\n#vertex 1 0 0  0 0 0  1 0\n#vertex 0 1 0  0 0 1  0 1\n",
            "#shape_triangles 1\n#shape_list_begin\n",
            "  #shape_triangle 0 1 2\n  #shape_triangle 2 1 0\n",
            "#shape_list_end\n",
        ));
        let part = p.part();
        let [Node::Triangles { mesh, tris, .. }] = part.shapes.as_slice() else {
            panic!("{:?}", part.shapes)
        };
        assert_eq!(
            tris,
            &[
                Tri {
                    v: [0, 1, 2],
                    material: 1
                },
                Tri {
                    v: [2, 1, 0],
                    material: 1
                }
            ]
        );
        let mesh = &p.ctx.scene.meshes[*mesh as usize];
        assert_eq!(mesh.positions[1], Vec3::X);
        assert_eq!(mesh.normals, [Vec3::Z, Vec3::ZERO, Vec3::Z]);
        assert_eq!(mesh.uvs[2], Vec2::new(0.0, 1.0));
        assert_eq!(
            p.warnings(),
            ["1 vertex normal is zero, the first here: those vertices use the face normal"]
        );
    }

    #[test]
    fn triangle_errors_and_degenerate_triangles() {
        let vertices =
            "#vertex 0 0 0 0 0 1 0 0\n#vertex 1 0 0 0 0 1 0 0\n#vertex 0 1 0 0 0 1 0 0\n";
        let p = parse(&format!(
            "{MATERIAL}{vertices}#shape_triangles 0 #shape_list_begin\n#shape_triangle 0 1 3\n#shape_list_end"
        ));
        let (msg, line, token) = p.error();
        assert_eq!(
            msg,
            "vertex index 3 is out of range: this file declares 3 vertices (indices 0 to 2)"
        );
        assert_eq!((line, token.as_str()), (6, "3"));

        let p = parse(&format!("{MATERIAL}{vertices}#shape_triangle 0 1 2\n"));
        assert_eq!(
            p.error().0,
            "`#shape_triangle` outside a `#shape_triangles` list has no material"
        );

        let p = parse(&format!(
            "{MATERIAL}{vertices}#shape_triangles 0 #shape_list_begin\n#shape_triangle 0 1 2\n#shape_triangle 0 0 2\n#shape_triangle 1 1 1\n#shape_list_end"
        ));
        let [Node::Triangles { tris, .. }] = p.part().shapes.as_slice() else {
            panic!("{:?}", p.part().shapes)
        };
        assert_eq!(tris.len(), 1);
        assert_eq!(
            p.warnings(),
            ["2 degenerate (zero-area) triangles dropped, the first here"]
        );
        assert_eq!(p.warning_lines(), [7]);

        let p = parse(&format!(
            "{MATERIAL}#shape_triangles 0 #shape_sphere 0 0 0 0 1"
        ));
        let (msg, _, token) = p.error();
        assert_eq!(
            msg,
            "`#shape_triangles` expects `#shape_list_begin` next, found `#shape_sphere`"
        );
        assert_eq!(token, "#shape_sphere");
    }

    #[test]
    fn triangles_keep_file_order_around_other_shapes() {
        let s = shapes(concat!(
            "#vertex 0 0 0 0 0 1 0 0\n#vertex 1 0 0 0 0 1 0 0\n#vertex 0 1 0 0 0 1 0 0\n",
            "#shape_triangles 0 #shape_list_begin\n",
            "  #shape_triangle 0 1 2\n",
            "  #static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1\n    #shape_triangle 0 1 2\n",
            "  #shape_sphere 0 0 0 0 1\n",
            "  #shape_triangle 0 1 2\n  #shape_triangle 2 1 0\n",
            "#shape_list_end\n",
        ));
        // A list at the top level adds nothing: its shapes are the file's.
        let children = &s;
        let batch_sizes: Vec<_> = children
            .iter()
            .map(|c| match c {
                Node::Triangles { tris, .. } => tris.len(),
                _ => 0,
            })
            .collect();
        assert_eq!(batch_sizes, [1, 0, 0, 2]);
        let Node::Group {
            children: moved, ..
        } = &children[1]
        else {
            panic!()
        };
        assert!(
            matches!(moved[0], Node::Triangles { .. }),
            "the transformed triangle keeps the list material"
        );
    }

    #[test]
    fn nested_plain_lists_flatten_except_as_operands() {
        let s = shapes(concat!(
            "#vertex 0 0 0 0 0 1 0 0\n#vertex 1 0 0 0 0 1 0 0\n#vertex 0 1 0 0 0 1 0 0\n",
            "#shape_triangles 0 #shape_list_begin\n",
            "  #shape_list_begin #shape_triangle 0 1 2 #shape_list_begin #shape_triangle 1 2 0 #shape_list_end #shape_list_end\n",
            "  #shape_triangle 2 0 1\n",
            "#shape_list_end\n",
            "#shape_list_begin #shape_sphere 0 0 0 0 1 #shape_list_end\n",
            "#shape_difference #shape_sphere 0 0 0 0 2\n",
            "  #shape_list_begin #shape_sphere 0 1 0 0 1 #shape_list_begin #shape_sphere 0 2 0 0 1 #shape_list_end #shape_list_end\n",
        ));
        assert_eq!(s.len(), 3, "{s:?}");
        let Node::Triangles { tris, .. } = &s[0] else {
            panic!("{:?}", s[0])
        };
        let order: Vec<[u32; 3]> = tris.iter().map(|t| t.v).collect();
        assert_eq!(order, [[0, 1, 2], [1, 2, 0], [2, 0, 1]]);
        assert!(matches!(s[1], Node::Shape { .. }));
        let Node::Csg {
            op: CsgOp::Difference,
            children,
        } = &s[2]
        else {
            panic!("{:?}", s[2])
        };
        let Node::Group {
            children: subtrahend,
            ..
        } = &children[1]
        else {
            panic!("{children:?}")
        };
        assert_eq!(
            subtrahend.len(),
            2,
            "the operand list stays one node, its inner list flattens"
        );
    }

    #[test]
    fn csg_structure_follows_the_lens_file() {
        let s = shapes(concat!(
            "#shape_intersection\r\n  #shape_list_begin\r\n",
            "    #shape_sphere 0 0 -0.95 0 1.5\r\n    #shape_sphere 0 0 0.95 0 1.5\r\n",
            "    #shape_cylinder 0 0 0 0 1 2\r\n  #shape_list_end\r\n",
            "#shape_difference\r\n   #shape_cylinder 0 0 0 0 1.1 0.3\r\n   #shape_cylinder 0 0 0 0 1 1\r\n",
            "#shape_union #shape_list_begin #shape_sphere 0 0 0 0 1 #shape_list_end\r\n",
        ));
        assert_eq!(s.len(), 3);
        let Node::Csg {
            op: CsgOp::Intersection,
            children,
        } = &s[0]
        else {
            panic!("{:?}", s[0])
        };
        assert_eq!(children.len(), 3);
        let Node::Csg {
            op: CsgOp::Difference,
            children,
        } = &s[1]
        else {
            panic!("{:?}", s[1])
        };
        let radii: Vec<f64> = children
            .iter()
            .map(|c| match c {
                Node::Shape {
                    shape: Shape::Cone { base_radius, .. },
                    ..
                } => *base_radius,
                _ => 0.0,
            })
            .collect();
        assert_eq!(radii, [1.1, 1.0], "first minus second");
        assert!(matches!(&s[2], Node::Csg { op: CsgOp::Union, children } if children.len() == 1));
    }

    #[test]
    fn unclosed_constructs_are_errors_at_their_directive() {
        let p = parse(&format!(
            "{MATERIAL}#shape_difference\n#shape_sphere 0 0 0 0 1\n"
        ));
        assert_eq!(
            p.error(),
            (
                "this `#shape_difference` needs two shapes and has one before the end of the file"
                    .into(),
                2,
                "#shape_difference".into()
            )
        );
        let p = parse(&format!(
            "{MATERIAL}#shape_list_begin\n#shape_sphere 0 0 0 0 1\n"
        ));
        assert_eq!(p.error().1, 2);
        let p = parse(&format!(
            "{MATERIAL}#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"
        ));
        assert_eq!(
            p.error().0,
            "this `#static_affine` has no shape to transform before the end of the file"
        );
    }

    #[test]
    fn unknown_directives_inside_lists_are_fatal_and_outside_warnings() {
        let p = parse(&format!(
            "{MATERIAL}#shape_list_begin\n#shape_blob 0 1 2\n#shape_list_end"
        ));
        let (msg, line, _) = p.error();
        assert_eq!(
            msg,
            "unexpected directive `#shape_blob` inside the `#shape_list_begin` of line 2: expected a shape"
        );
        assert_eq!(line, 3);
        let p = parse(&format!(
            "{MATERIAL}#shape_difference #shape_blob 1 #shape_sphere 0 0 0 0 1 #shape_sphere 0 0 0 0 1"
        ));
        assert!(p
            .error()
            .0
            .starts_with("unexpected directive `#shape_blob`"));

        let p = parse(&format!(
            "{MATERIAL}#shape_sphere 0 0 0 0 1\n#background 1 1 1\n#shape_sphere 0 0 0 0 2\n"
        ));
        assert_eq!(p.part().shapes.len(), 2);
        assert_eq!(
            p.warnings(),
            ["unknown directive `#background` ignored; its 3 arguments are skipped"]
        );
        assert_eq!(p.ctx.diags.items[0].notes.len(), 1);
    }

    #[test]
    fn late_directives_are_dropped_with_a_warning() {
        let p = parse(concat!(
            "#camera 0 0 5 0 0 -1 0 1 0 1\n",
            "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !a!\n",
            "#light_point 1 1 1 1 1 1 1 1 1 0 0 0 1 0 0\n",
            "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !b!\n",
            "#shape_sphere 0 0 0 0 1\n",
        ));
        let part = p.part();
        assert!(part.lights.is_empty());
        assert_eq!(
            p.ctx.scene.materials.len(),
            1,
            "the reference drops the second material too"
        );
        assert_eq!(part.shapes.len(), 1);
        assert_eq!(
            p.warnings(),
            [
                "`#light_point` after `#material` (line 2) is ignored by the reference reader (lights belong to the global part, which ends at the first directive that is not a camera, light or shader); its 15 arguments are skipped",
                "`#material` after `#light_point` (line 3) is ignored by the reference reader (materials belong to the local part, which ends at the first directive that is not a texture, material, vertex, ray_file or key_file); its 19 arguments are skipped",
            ]
        );
        assert_eq!(p.warning_lines(), [3, 4]);
    }

    #[test]
    fn material_after_the_first_shape_is_dropped() {
        let p = parse(&format!(
            "{MATERIAL}#shape_sphere 0 0 0 0 1\n{MATERIAL}#shape_sphere 1 0 0 0 1\n"
        ));
        assert_eq!(p.warnings().len(), 1);
        assert!(
            p.warnings()[0].starts_with("`#material` after `#shape_sphere` (line 2) is ignored")
        );
        assert_eq!(
            p.error().0,
            "material index 1 is out of range: this file declares 1 material (index 0)"
        );
    }

    #[test]
    fn comments_and_crlf() {
        let p = parse(concat!(
            "// a scene\r\n#camera 0 0 5 0 0 -1 0 1 0 1 // the eye\r\n",
            "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !!\r\n",
            "// shapes\r\n#shape_sphere 0 0 0 0 1\r\n//#shape_sphere 0 0 0 0 2\r\n",
        ));
        assert_eq!(p.part().shapes.len(), 1);
        assert!(p.warnings().is_empty(), "{:?}", p.warnings());
    }

    #[test]
    fn stray_tokens_are_fatal_before_the_shapes_and_skipped_among_them() {
        let p = parse("#camera 0 0 5 0 0 -1 0 1 0 1 1\n");
        assert_eq!(
            p.error(),
            (
                "expected a directive (a word starting with `#`), found `1`".into(),
                1,
                "1".into()
            )
        );
        let p = parse(&format!(
            "{MATERIAL}#shape_sphere 0 0 0 0 1 2 3\n#shape_list_end\n"
        ));
        assert_eq!(p.part().shapes.len(), 1);
        assert_eq!(
            p.warnings(),
            [
                "stray token `2` where a directive is expected: it and the token after it are ignored, as the reference reader does",
                "`#shape_list_end` without an open `#shape_list_begin`: ignored, as the reference reader does",
            ]
        );
    }

    #[test]
    fn dynamic_affine_needs_a_key_file() {
        let p = parse(&format!(
            "{MATERIAL}#dynamic_affine arm\n#shape_sphere 0 0 0 0 1"
        ));
        let (msg, line, token) = p.error();
        assert_eq!(msg, "`#dynamic_affine arm`: no key-frame file");
        assert_eq!((line, token.as_str()), (2, "arm"));
    }

    #[test]
    fn dynamic_affine_names_a_key_file_parameter_ignoring_case() {
        let text = format!("{MATERIAL}#dynamic_affine ELBOW\n  #shape_sphere 0 0 0 0 1\n#dynamic_affine knee #shape_sphere 0 0 0 0 1");
        let p = parse_with(Path::new("/nonexistent/a.ray"), &text, |r| {
            r.ctx.scene.animations.push(Animation {
                parameters: vec!["shoulder".into(), "Elbow".into()],
                duration: 1.0,
                frames: 1,
                matrices: vec![DMat4::IDENTITY; 2],
            });
            r.key_file = Some(0);
        });
        let (msg, line, _) = p.error();
        assert_eq!(msg, "the key-frame file has no parameter `knee`");
        assert_eq!(line, 4);
        let p = parse_with(
            Path::new("/nonexistent/a.ray"),
            &text[..text.len() - 45],
            |r| {
                r.ctx.scene.animations.push(Animation {
                    parameters: vec!["shoulder".into(), "Elbow".into()],
                    duration: 1.0,
                    frames: 1,
                    matrices: vec![DMat4::IDENTITY; 2],
                });
                r.key_file = Some(0);
            },
        );
        let [Node::Group {
            transform,
            children,
        }] = p.part().shapes.as_slice()
        else {
            panic!("{:?}", p.part().shapes)
        };
        assert_eq!(
            *transform,
            Transform::KeyFramed {
                animation: 0,
                parameter: 1
            }
        );
        assert_eq!(children.len(), 1);
    }

    #[test]
    fn key_file_that_does_not_exist_is_an_error_at_its_name() {
        let p = parse("#key_file nowhere.key\n");
        let (msg, line, token) = p.error();
        assert_eq!(msg, "key-frame file `nowhere.key` not found");
        assert_eq!((line, token.as_str()), (1, "nowhere.key"));
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let mut text = String::from(MATERIAL);
        for _ in 0..MAX_NESTING + 5 {
            text.push_str("#shape_list_begin\n");
        }
        let p = parse(&text);
        let (msg, line, _) = p.error();
        assert_eq!(
            msg,
            "shapes nested more than 10000 deep (lists, transforms and CSG operations)"
        );
        assert_eq!(line, MAX_NESTING + 2);

        // Exactly the limit: a transform and a list per line.
        let lines = MAX_NESTING / 2;
        let mut text = String::from(MATERIAL);
        for _ in 0..lines {
            text.push_str("#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 #shape_list_begin\n");
        }
        text.push_str("#shape_sphere 0 0 0 0 1\n");
        for _ in 0..lines {
            text.push_str("#shape_list_end\n");
        }
        let p = parse(&text);
        assert_eq!(p.part().shapes.len(), 1);
        let mut nodes = 0;
        p.part().shapes[0].visit(&mut |_| nodes += 1);
        assert_eq!(nodes, 2 * lines + 1);
    }

    #[test]
    fn ray_files_resolve_against_the_including_file() {
        let dir = temp_dir("include");
        std::fs::create_dir_all(dir.join("parts")).unwrap();
        std::fs::write(
            dir.join("top.ray"),
            "// top\n#camera 0 0 5 0 0 -1 0 1 0 1\n#light_dir 1 1 1 1 1 1 1 1 1 0 0 -1\n#ray_file parts/mid.ray\n#ray_file_instance 0\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("parts/mid.ray"),
            "// mid\n#camera 0 0 0 0 0 0 0 0 0 0\n#light_point 1 1 1 1 1 1 1 1 1 0 0 0 1 0 0\n#ray_file leaf.ray\n#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 1 0 1\n#ray_file_instance 0\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("parts/leaf.ray"),
            "// leaf\n#camera 0 0 0 0 0 0 0 0 0 0\n#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !leaf!\n#shape_sphere 0 0 0 0 1\n",
        )
        .unwrap();
        let loaded = crate::reader::load(&dir.join("top.ray"), &Default::default());
        let scene = match &loaded.result {
            Ok(s) => s,
            Err(e) => panic!("{}", loaded.sources.render(e)),
        };
        let messages: Vec<&str> = loaded
            .diagnostics
            .iter()
            .map(|d| d.message.as_str())
            .collect();
        assert_eq!(
            messages,
            ["1 light in this included file ignored: only the top-level file's lights are used"]
        );
        assert_eq!(scene.lights.len(), 1);
        assert_eq!(scene.subscenes.len(), 2);
        assert_eq!(scene.materials[0].name, "leaf");
        // top -> instance of mid (subscene 1) -> affine -> instance of leaf (0).
        let Node::Group { children, .. } = &scene.root else {
            panic!()
        };
        assert_eq!(children, &[Node::Instance(1)]);
        let Node::Group { children, .. } = &scene.subscenes[1].root else {
            panic!()
        };
        let Node::Group { children, .. } = &children[0] else {
            panic!()
        };
        assert_eq!(children, &[Node::Instance(0)]);
    }

    #[test]
    fn errors_in_an_included_file_say_where_it_was_included() {
        let dir = temp_dir("include-error");
        std::fs::write(dir.join("top.ray"), "// top\n#ray_file bad.ray\n").unwrap();
        std::fs::write(dir.join("bad.ray"), "// bad\n#shape_sphere 0 0 0 0 1\n").unwrap();
        let loaded = crate::reader::load(&dir.join("top.ray"), &Default::default());
        let Err(e) = &loaded.result else {
            panic!("expected an error")
        };
        assert_eq!(
            e.message,
            "material index 0 is out of range: this file declares no materials"
        );
        assert_eq!(loaded.sources.line_col(e.span.unwrap()).0, 2);
        let note = format!(
            "in the file included at {}:2",
            dir.join("top.ray").display()
        );
        assert_eq!(e.notes, [note]);
    }

    #[test]
    fn missing_ray_file_is_an_error_at_its_line() {
        let p = parse("#camera 0 0 5 0 0 -1 0 1 0 1\n\n#ray_file  _sphere2.ray\n");
        let (msg, line, token) = p.error();
        assert_eq!(msg, "included file `_sphere2.ray` not found");
        assert_eq!((line, token.as_str()), (3, "_sphere2.ray"));
        let p = parse(&format!("{MATERIAL}#ray_file_instance 0"));
        assert_eq!(
            p.error().0,
            "ray file index 0 is out of range: this file declares no #ray_files"
        );
    }

    /// A file of the course whose dialect-c scenes the tests below load
    /// (fails when the shared folder or the file is missing).
    fn corpus_file(name: &str) -> PathBuf {
        shared_path(&format!(
            "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/{name}"
        ))
    }

    fn load_ok(path: &Path) -> crate::Scene {
        let loaded = crate::reader::load(path, &Default::default());
        match loaded.result {
            Ok(scene) => scene,
            Err(e) => panic!("{}", loaded.sources.render(&e)),
        }
    }

    #[test]
    fn course_test_ray_loads_as_written() {
        let path = corpus_file("test.ray");
        let scene = load_ok(&path);
        let camera = scene.camera.unwrap();
        assert_eq!(camera.half_angle, 0.523 / 2.0);
        assert_eq!(camera.position, DVec3::new(0.0, 10.0, 10.0));
        assert_eq!(scene.lights.len(), 1);
        assert_eq!(scene.lights[0].ambient, Color::splat(0.5));
        let Node::Group { children, .. } = &scene.root else {
            panic!()
        };
        assert_eq!(children.len(), 2);
        let (scale, _, translation) = matrix_of(&children[0]).to_scale_rotation_translation();
        assert_eq!(
            (scale, translation),
            (DVec3::new(0.5, 1.0, 0.5), DVec3::new(0.0, 2.5, 0.0))
        );
        let Node::Group {
            children: torus, ..
        } = &scene.subscenes[0].root
        else {
            panic!()
        };
        assert!(matches!(
            torus.as_slice(),
            [Node::Shape {
                shape: Shape::Torus {
                    ring_radius: 3.0,
                    tube_radius: 2.0,
                    ..
                },
                ..
            }]
        ));
    }

    #[test]
    fn course_dog_is_one_batch_of_3220_triangles() {
        let path = corpus_file("_dog.ray");
        let scene = load_ok(&path);
        let Node::Group { children, .. } = &scene.root else {
            panic!()
        };
        let [Node::Triangles { mesh, tris, .. }] = children.as_slice() else {
            panic!("{children:?}")
        };
        assert_eq!(tris.len(), 3220);
        assert_eq!(scene.meshes[*mesh as usize].positions.len(), 1618);
        // The file writes 0.523599 (about pi/6).
        let ha = "0.523599".parse::<f64>().unwrap();
        assert_eq!(scene.camera.unwrap().half_angle, ha / 2.0);
    }

    /// Loads every dialect-c file of the public corpus and prints what
    /// happens: `cargo test -p prism-core --lib ray_c::tests::corpus -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn corpus() {
        let root = shared_path("scenes/public");
        let index = std::fs::read_to_string(root.join("PROVENANCE.md")).unwrap();
        let mut repo = String::new();
        for line in index.lines() {
            if let Some(r) = line.strip_prefix("### ") {
                repo = r.replace('/', "__");
            }
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            if cells.len() > 3 && cells[2] == "c" {
                let path = root.join(&repo).join(cells[1].trim_matches('`'));
                if !path.exists() {
                    continue;
                }
                let l = crate::reader::load(&path, &Default::default());
                let status = if l.result.is_ok() { "ok" } else { "FAILED" };
                eprintln!("== {} {status}", path.display());
                for d in l.all_diagnostics() {
                    eprint!("{}", l.sources.render(d));
                }
            }
        }
    }
}
