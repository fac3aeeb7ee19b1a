//! `.ray` dialects a1 (Princeton COS426) and a2 (Kazhdan JHU/UVA):
//! docs/formats.md sections 3 and 4.
//!
//! One pass over the tokens with an explicit stack of open groups: the
//! course `dog.ray` nests 1734 groups, which recursion would turn into a
//! stack-depth hazard. What ends up in the scene follows the reference
//! parsers; where they are silent (stopping at a stray token, skipping a
//! triangle with bad indices) a warning says what was lost, and their fatal
//! errors are errors.
//!
//! Choices the brief left open:
//! * a1 `#joint_begin TYPE name` (joints driven by one scalar per key frame)
//!   is an error: prism animates only a2 joints, whose key files hold
//!   matrices. a1 `#key_file` is skipped with a warning for the same reason.
//! * A `#material` whose arity belongs to the other dialect is an error that
//!   names both layouts; the file is never reinterpreted.
//! * A second `#camera`, `#background` or `#ambient` is read and ignored
//!   with a warning: the first one wins (docs/formats.md 3.2).
//! * An include, texture or key file found neither next to the including
//!   file, nor next to the top-level file, nor in the working directory is
//!   looked up in up to four parent folders, with a warning: a2 files name
//!   them relative to whatever working directory their course assumed.
//!
//! What a1 and a2 share with dialect b (layouts, lights, the camera check,
//! the vertex pool) is in `ray_ab.rs`.

use super::builder::forward_textures::ForwardTextures;
use super::builder::group_stack::GroupStack;
use super::lexer::{parse_number, Comments, Lexer, Token};
use super::ray_ab::{
    camera, locate, read_light, FileMesh, CAMERA_LAYOUT, TRIANGLE_LAYOUT, VERTEX_LAYOUT,
};
use super::toolkit::args::Args;
use super::toolkit::values::{rgb, vec3};
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{
    AnimationId, Color, Format, Material, MaterialId, Node, Shape, SubsceneId, TextureId, Transform,
};
use glam::{DMat4, DVec3};

pub fn read(
    ctx: &mut LoadContext,
    file: FileId,
    _role: Role,
    format: Format,
) -> Result<Part, Diagnostic> {
    // Included files are read exactly like the top-level one; the loader
    // keeps only their shapes.
    let text = ctx.text(file);
    let dialect = match format {
        Format::RayA1 => Dialect::A1,
        _ => Dialect::A2,
    };
    let mut reader = Reader::new(ctx, &text, file, dialect);
    reader.run()?;
    reader.finish()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dialect {
    A1,
    A2,
}

impl Dialect {
    fn name(self) -> &'static str {
        match self {
            Dialect::A1 => "a1",
            Dialect::A2 => "a2",
        }
    }

    /// Numbers of a `#material` before its texture index.
    fn material_numbers(self) -> usize {
        match self {
            Dialect::A1 => 15,
            Dialect::A2 => 17,
        }
    }

    fn material_layout(self) -> &'static str {
        match self {
            Dialect::A1 => "ar ag ab  dr dg db  sr sg sb  er eg eb  kspec ktran ir  tex  !name!",
            Dialect::A2 => "er eg eb  ar ag ab  dr dg db  sr sg sb sfo  tr tg tb  ir  tex  !name!",
        }
    }
}

const MATRIX_LAYOUT: &str = "m11 m12 m13 m14  m21 m22 m23 m24  m31 m32 m33 m34  m41 m42 m43 m44 \
                             (16 numbers, row by row)";

/// Things `#X_num` counts, in the order the reference checks them at the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Counted {
    Light,
    Material,
    Texture,
    RayFile,
    Vertex,
    KeyFile,
}

impl Counted {
    fn count_directive(self) -> &'static str {
        match self {
            Counted::Light => "#light_num",
            Counted::Material => "#material_num",
            Counted::Texture => "#texture_num",
            Counted::RayFile => "#ray_file_num",
            Counted::Vertex => "#vertex_num",
            Counted::KeyFile => "#key_file_num",
        }
    }

    fn items(self) -> &'static str {
        match self {
            Counted::Light => "lights",
            Counted::Material => "materials",
            Counted::Texture => "textures",
            Counted::RayFile => "ray files",
            Counted::Vertex => "vertices",
            Counted::KeyFile => "key files",
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Count {
    /// The declared number and the span of its `#X_num n`.
    declared: Option<(usize, Span)>,
    defined: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FrameKind {
    Group,
    Joint,
}

impl FrameKind {
    fn begin(self) -> &'static str {
        match self {
            FrameKind::Joint => "#joint_begin",
            FrameKind::Group => "#group_begin",
        }
    }

    fn end(self) -> &'static str {
        match self {
            FrameKind::Joint => "#joint_end",
            FrameKind::Group => "#group_end",
        }
    }
}

/// Bad-index triangles listed one by one before the rest are only counted.
const LISTED_BAD_TRIANGLES: usize = 20;

struct Reader<'t, 'c> {
    ctx: &'c mut LoadContext,
    lex: Lexer<'t>,
    text: &'t str,
    file: FileId,
    dialect: Dialect,
    part: Part,
    counts: [Count; 6],
    materials: Vec<MaterialId>,
    default_material: Option<MaterialId>,
    /// Materials whose texture index is resolved at the end: the reference
    /// lets a material name a texture declared after it.
    texture_refs: ForwardTextures,
    textures: Vec<TextureId>,
    ray_files: Vec<SubsceneId>,
    key_files: Vec<AnimationId>,
    mesh: FileMesh,
    /// Open groups and joints, each with its transform.
    groups: GroupStack<(FrameKind, Transform)>,
    first_shape: Option<Span>,
    camera_at: Option<Span>,
    background_at: Option<Span>,
    ambient_at: Option<Span>,
    bad_triangles: usize,
    first_unlisted_bad_triangle: Option<Span>,
    stopped_at: Option<Span>,
}

impl<'t, 'c> Reader<'t, 'c> {
    fn new(ctx: &'c mut LoadContext, text: &'t str, file: FileId, dialect: Dialect) -> Self {
        Reader {
            ctx,
            lex: Lexer::new(text, file, Comments::default()),
            text,
            file,
            dialect,
            part: Part::default(),
            counts: [Count::default(); 6],
            materials: Vec::new(),
            default_material: None,
            texture_refs: ForwardTextures::default(),
            textures: Vec::new(),
            ray_files: Vec::new(),
            key_files: Vec::new(),
            mesh: FileMesh::default(),
            groups: GroupStack::default(),
            first_shape: None,
            camera_at: None,
            background_at: None,
            ambient_at: None,
            bad_triangles: 0,
            first_unlisted_bad_triangle: None,
            stopped_at: None,
        }
    }

    fn line(&self, span: Span) -> usize {
        self.ctx.sources.line_col(span).0
    }

    fn run(&mut self) -> Result<(), Diagnostic> {
        if self.text.trim_ascii().is_empty() {
            self.ctx.warn(
                Span::new(self.file, 0, 0),
                "the file is empty: it adds nothing to the scene",
            );
        }
        let mut unknown = None;
        while let Some(tok) = self.lex.next() {
            if !tok.text.starts_with('#') {
                return self.stray(tok, unknown);
            }
            unknown = self.directive(tok)?;
        }
        Ok(())
    }

    /// Reads one directive; returns it back if it is unknown.
    fn directive(&mut self, tok: Token<'t>) -> Result<Option<Token<'t>>, Diagnostic> {
        match tok.text {
            "#vertex" => self.vertex(tok)?,
            "#shape_triangle" => self.triangle(tok)?,
            "#camera" => self.camera(tok)?,
            "#background" | "#ambient" => self.environment(tok)?,
            "#light_num" => self.count(tok, Counted::Light)?,
            "#material_num" => self.count(tok, Counted::Material)?,
            "#texture_num" => self.count(tok, Counted::Texture)?,
            "#ray_file_num" => self.count(tok, Counted::RayFile)?,
            "#vertex_num" => self.count(tok, Counted::Vertex)?,
            "#key_file_num" if self.dialect == Dialect::A2 => self.count(tok, Counted::KeyFile)?,
            "#light_point" | "#light_spot" | "#light_dir" => self.light(tok)?,
            "#texture" => self.texture(tok)?,
            "#material" => self.material(tok)?,
            "#ray_file" => self.ray_file(tok)?,
            "#key_file" => self.key_file(tok)?,
            "#group_begin" => self.group_begin(tok)?,
            "#joint_begin" => self.joint_begin(tok)?,
            "#group_end" => self.close(tok, FrameKind::Group)?,
            "#joint_end" => self.close(tok, FrameKind::Joint)?,
            "#ray_file_instance" => self.instance(tok)?,
            "#shape_sphere" | "#shape_box" | "#shape_cylinder" | "#shape_cone" => {
                self.shape(tok)?
            }
            _ => {
                self.ctx.warn(
                    tok.span,
                    format!(
                        "unknown directive `{}` ignored (the {} reference skips its name and reads on)",
                        tok.text,
                        self.dialect.name()
                    ),
                );
                return Ok(Some(tok));
            }
        }
        Ok(None)
    }

    /// A token that does not start with `#` where a directive is expected:
    /// the reference's `fscanf(" #%s")` loop ends there.
    fn stray(&mut self, tok: Token<'t>, unknown: Option<Token<'t>>) -> Result<(), Diagnostic> {
        let what = match unknown {
            Some(u) => format!(
                "`{}` (an argument of the unknown directive `{}`)",
                tok.text, u.text
            ),
            None => format!("stray token `{}`", tok.text),
        };
        let stop = format!(
            "the {} reference parser stops reading at the first token that does not start with `#`",
            self.dialect.name()
        );
        if let Some((kind, at)) = self.open_frame() {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "{what} inside a group: {stop}, so the `{}` at line {} is never closed",
                    kind.begin(),
                    self.line(at)
                ),
            ));
        }
        let rest = self
            .text
            .get(tok.span.end as usize..)
            .unwrap_or("")
            .split_ascii_whitespace()
            .filter(|t| t.starts_with('#'))
            .count();
        let ignored = match rest {
            0 => "nothing after it is read".to_string(),
            1 => "the remaining directive is ignored".to_string(),
            n => format!("the remaining {n} directives are ignored"),
        };
        self.ctx
            .warn(tok.span, format!("{what}: {stop}; {ignored}"));
        self.stopped_at = Some(tok.span);
        Ok(())
    }

    /// The innermost open group or joint and where it opened, if any.
    fn open_frame(&self) -> Option<(FrameKind, Span)> {
        self.groups.innermost().map(|(&(kind, _), at)| (kind, at))
    }

    /// Global directives must come before the first shape or group.
    fn global(&self, tok: Token<'t>) -> Result<(), Diagnostic> {
        if let Some((kind, at)) = self.open_frame() {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "`{}` is not allowed inside a group (the `{}` at line {})",
                    tok.text,
                    kind.begin(),
                    self.line(at)
                ),
            )
            .with_note(
                "cameras, lights, counts, textures, materials, vertices, ray files and key \
                 files must come before the first shape or group",
            ));
        }
        if let Some(first) = self.first_shape {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "`{}` comes after the first shape or group (line {}); the {} reference \
                     accepts it only before",
                    tok.text,
                    self.line(first),
                    self.dialect.name()
                ),
            ));
        }
        Ok(())
    }

    fn shape_started(&mut self, tok: Token<'t>) {
        if self.first_shape.is_none() {
            self.first_shape = Some(tok.span);
        }
    }

    fn count(&mut self, tok: Token<'t>, kind: Counted) -> Result<(), Diagnostic> {
        self.global(tok)?;
        let mut args = Args::new(tok, "n");
        let n = args.integer(&mut self.lex)?;
        if let Some((_, first)) = self.counts[kind as usize].declared {
            return Err(Diagnostic::error(
                args.whole_span(),
                format!(
                    "`{}` given twice (first at line {})",
                    tok.text,
                    self.line(first)
                ),
            ));
        }
        let n = if n >= 0 {
            usize::try_from(n).unwrap_or(usize::MAX)
        } else if matches!(kind, Counted::RayFile | Counted::KeyFile) {
            self.ctx.warn(
                args.last_span(),
                format!("negative `{}` read as 0, as the reference does", tok.text),
            );
            0
        } else {
            return Err(Diagnostic::error(
                args.last_span(),
                format!("`{}` cannot be negative", tok.text),
            ));
        };
        if kind == Counted::Vertex {
            // At least 23 bytes a vertex ("#vertex" and 8 one-digit numbers).
            let left = self.text.len().saturating_sub(self.lex.offset());
            let room = left / 23;
            if n > room {
                return Err(Diagnostic::error(
                    args.last_span(),
                    format!(
                        "`#vertex_num {n}` cannot be right: the rest of the file ({left} bytes) holds at most {room} vertices"
                    ),
                ));
            }
            self.mesh.reserve(n);
        }
        self.counts[kind as usize].declared = Some((n, args.whole_span()));
        Ok(())
    }

    /// Checks that one more item counted by `kind` may be defined and counts it.
    fn count_item(&mut self, tok: Token<'t>, kind: Counted) -> Result<(), Diagnostic> {
        let count = self.counts[kind as usize];
        let Some((declared, at)) = count.declared else {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "`{}` before `{}`: the {} reference needs the count first",
                    tok.text,
                    kind.count_directive(),
                    self.dialect.name()
                ),
            ));
        };
        if count.defined >= declared {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "more {} than `{} {declared}` declares (line {})",
                    kind.items(),
                    kind.count_directive(),
                    self.line(at)
                ),
            ));
        }
        self.counts[kind as usize].defined += 1;
        Ok(())
    }

    fn camera(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        let mut args = Args::new(tok, CAMERA_LAYOUT);
        let v = args.numbers::<10>(&mut self.lex)?;
        if let Some(first) = self.camera_at {
            self.ctx.warn(
                tok.span,
                format!(
                    "second `#camera` ignored: the first one (line {}) wins",
                    self.line(first)
                ),
            );
            return Ok(());
        }
        // a1's angle is the half-height angle, a2's the full one (SPEC 1).
        let half_angle = match self.dialect {
            Dialect::A1 => v[9],
            Dialect::A2 => v[9] / 2.0,
        };
        self.part.camera = Some(camera(
            &args,
            vec3(&v),
            vec3(&v[3..]),
            vec3(&v[6..]),
            half_angle,
        )?);
        self.camera_at = Some(tok.span);
        Ok(())
    }

    /// `#background r g b` and `#ambient r g b`: the first one wins.
    fn environment(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        let v = Args::new(tok, "r g b").numbers::<3>(&mut self.lex)?;
        let background = tok.text == "#background";
        let seen = if background {
            &mut self.background_at
        } else {
            &mut self.ambient_at
        };
        if let Some(first) = *seen {
            let line = self.line(first);
            self.ctx.warn(
                tok.span,
                format!(
                    "second `{}` ignored: the first one (line {line}) wins",
                    tok.text
                ),
            );
            return Ok(());
        }
        *seen = Some(tok.span);
        let slot = if background {
            &mut self.part.background
        } else {
            &mut self.part.ambient
        };
        *slot = Some(rgb(&v));
        Ok(())
    }

    fn light(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        self.count_item(tok, Counted::Light)?;
        read_light(self.ctx, &mut self.part, &mut self.lex, tok)
    }

    fn texture(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        self.count_item(tok, Counted::Texture)?;
        let name = Args::new(tok, "filename").word(&mut self.lex)?;
        let path = locate(self.ctx, name.text, name.span, self.file, "texture");
        let id = self.ctx.texture(&path, name.span, self.file);
        self.textures.push(id);
        Ok(())
    }

    fn material(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        self.count_item(tok, Counted::Material)?;
        let layout = self.dialect.material_layout();
        let wanted = self.dialect.material_numbers();
        // Read every number up to the name, so that a wrong arity can be
        // reported as such rather than as a confusing token mismatch.
        let mut v = [0.0f64; 18];
        let mut n = 0usize;
        let mut last = tok;
        while let Some(t) = self.lex.peek() {
            let Some(x) = parse_number(t.text) else { break };
            self.lex.next();
            if let Some(slot) = v.get_mut(n) {
                *slot = x;
            }
            n += 1;
            last = t;
        }
        if n != wanted + 1 {
            let message = match n {
                0 => "`#material` has no numbers".to_string(),
                n => format!(
                    "material has {} numbers before the texture index; a1 expects 15, a2 expects 17",
                    n - 1
                ),
            };
            return Err(Diagnostic::error(tok.span, message).with_note(format!(
                "this file is read as dialect {}: `#material` takes {layout}",
                self.dialect.name()
            )));
        }
        let texture = last.text.parse::<i64>().map_err(|_| {
            Diagnostic::error(
                last.span,
                format!(
                    "the texture index of `#material` must be an integer (-1 for none), found `{}`",
                    last.text
                ),
            )
        })?;
        let name = self.material_name(tok)?;
        let material = match self.dialect {
            Dialect::A2 => Material {
                name,
                emissive: rgb(&v),
                ambient: rgb(&v[3..]),
                diffuse: rgb(&v[6..]),
                specular: rgb(&v[9..]),
                shininess: v[12] as f32,
                transmission: rgb(&v[13..]),
                ior: v[16] as f32,
                texture: None,
            },
            // kspec is normalised to [0, 1]; ktran is one number (SPEC 3).
            Dialect::A1 => Material {
                name,
                ambient: rgb(&v),
                diffuse: rgb(&v[3..]),
                specular: rgb(&v[6..]),
                emissive: rgb(&v[9..]),
                shininess: (128.0 * v[12]) as f32,
                transmission: Color::splat(v[13] as f32),
                ior: v[14] as f32,
                texture: None,
            },
        };
        let id = self.ctx.scene.add_material(material);
        self.materials.push(id);
        if texture != -1 {
            let declared = self.counts[Counted::Texture as usize]
                .declared
                .map_or(0, |(n, _)| n);
            match usize::try_from(texture) {
                Ok(t) if t < declared => self.texture_refs.add(id, texture, last.span),
                _ => {
                    return Err(Diagnostic::error(
                        last.span,
                        format!(
                            "texture index {texture} is out of range: `#texture_num` declares {declared}"
                        ),
                    )
                    .with_note("-1 means no texture; `#texture_num` must come before the materials"))
                }
            }
        }
        Ok(())
    }

    /// `!name!` after the texture index; `!!` for no name.
    fn material_name(&mut self, tok: Token<'t>) -> Result<String, Diagnostic> {
        let mut args = Args::new(tok, self.dialect.material_layout())
            .starting_at(self.dialect.material_numbers() + 1);
        let t = args.word(&mut self.lex)?;
        let Some(inner) = t.text.strip_prefix('!') else {
            return Err(Diagnostic::error(
                t.span,
                format!(
                    "`#material` expects its name as `!name!` (`!!` for none) after the texture index, found `{}`",
                    t.text
                ),
            ));
        };
        Ok(inner.strip_suffix('!').unwrap_or(inner).to_string())
    }

    fn vertex(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        self.count_item(tok, Counted::Vertex)?;
        let mut args = Args::new(tok, VERTEX_LAYOUT);
        let v = args.numbers::<8>(&mut self.lex)?;
        self.mesh.push_vertex(self.ctx, v, &args)
    }

    fn ray_file(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        self.count_item(tok, Counted::RayFile)?;
        let name = Args::new(tok, "filename").word(&mut self.lex)?;
        let path = locate(self.ctx, name.text, name.span, self.file, "included file");
        let id = self.ctx.include(&path, name.span, self.file)?;
        self.ray_files.push(id);
        Ok(())
    }

    fn key_file(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.global(tok)?;
        let name = Args::new(tok, "filename").word(&mut self.lex)?;
        if self.dialect == Dialect::A1 {
            self.ctx.warn(
                tok.span,
                "a1 key-frame files are not supported (prism animates a2 joints only): `#key_file` ignored",
            );
            return Ok(());
        }
        self.count_item(tok, Counted::KeyFile)?;
        let path = locate(self.ctx, name.text, name.span, self.file, "key-frame file");
        let id = self.ctx.key_file(&path, name.span, self.file)?;
        self.key_files.push(id);
        Ok(())
    }

    fn group_begin(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.shape_started(tok);
        let m = Args::new(tok, MATRIX_LAYOUT).numbers::<16>(&mut self.lex)?;
        // Written row by row, for column vectors (docs/formats.md 3.4).
        let transform = Transform::Static(DMat4::from_cols_array(&m).transpose());
        self.groups.open((FrameKind::Group, transform), tok.span);
        Ok(())
    }

    fn joint_begin(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.shape_started(tok);
        if self.dialect == Dialect::A1 {
            return Err(Diagnostic::error(
                tok.span,
                "a1 joints (`#joint_begin TYPE name`, driven by scalar key frames) are not supported",
            )
            .with_note("prism animates a2 joints: `#joint_begin name` with a .key file of matrices"));
        }
        let name = Args::new(tok, "name").word(&mut self.lex)?;
        let found = self.key_files.iter().find_map(|&id| {
            let animation = self.ctx.scene.animations.get(id as usize)?;
            Some((id, animation.parameter(name.text)?))
        });
        let Some((animation, parameter)) = found else {
            return Err(self.unknown_joint(name));
        };
        let transform = Transform::KeyFramed {
            animation,
            parameter,
        };
        let span = Span {
            end: name.span.end,
            ..tok.span
        };
        self.groups.open((FrameKind::Joint, transform), span);
        Ok(())
    }

    fn unknown_joint(&self, name: Token<'t>) -> Diagnostic {
        let e = Diagnostic::error(
            name.span,
            format!(
                "joint `{}` is not a parameter of any key file of this file",
                name.text
            ),
        );
        if self.key_files.is_empty() {
            return e.with_note("this file declares no `#key_file`");
        }
        let names: Vec<&str> = self
            .key_files
            .iter()
            .filter_map(|&id| self.ctx.scene.animations.get(id as usize))
            .flat_map(|a| a.parameters.iter().map(String::as_str))
            .take(24)
            .collect();
        e.with_note(format!(
            "its key files define: {} (names match ignoring case)",
            names.join(", ")
        ))
    }

    fn close(&mut self, tok: Token<'t>, kind: FrameKind) -> Result<(), Diagnostic> {
        let Some((open, at)) = self.open_frame() else {
            return Err(Diagnostic::error(
                tok.span,
                format!("`{}` without a matching `{}`", tok.text, kind.begin()),
            ));
        };
        if open != kind {
            return Err(Diagnostic::error(
                tok.span,
                format!(
                    "`{}` closes the `{}` at line {}, which needs `{}`",
                    tok.text,
                    open.begin(),
                    self.line(at),
                    open.end()
                ),
            ));
        }
        if let Some(group) = self.groups.close(self.mesh.id()) {
            self.groups.push(Node::Group {
                transform: group.kind.1,
                children: group.children,
            });
        }
        Ok(())
    }

    fn instance(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.shape_started(tok);
        let mut args = Args::new(tok, "n");
        let n = args.integer(&mut self.lex)?;
        let declared = self.counts[Counted::RayFile as usize]
            .declared
            .map_or(0, |(n, _)| n);
        let index = usize::try_from(n).ok().filter(|&i| i < declared);
        let Some(&id) = index.and_then(|i| self.ray_files.get(i)) else {
            return Err(Diagnostic::error(
                args.last_span(),
                format!(
                    "`#ray_file_instance {n}`: there is no ray file {n} (`#ray_file_num` declares {declared}, {} read)",
                    self.ray_files.len()
                ),
            ));
        };
        self.groups.push(Node::Instance(id));
        Ok(())
    }

    /// The material of a shape: a1's -1 is the default material.
    fn material_ref(&mut self, m: i64, at: Span) -> Result<MaterialId, Diagnostic> {
        if m == -1 && self.dialect == Dialect::A1 {
            return Ok(*self
                .default_material
                .get_or_insert_with(|| self.ctx.scene.add_material(Material::default_material())));
        }
        let declared = self.counts[Counted::Material as usize]
            .declared
            .map_or(0, |(n, _)| n);
        let index = usize::try_from(m).ok().filter(|&i| i < declared);
        if let Some(&id) = index.and_then(|i| self.materials.get(i)) {
            return Ok(id);
        }
        let why = if m < 0 {
            format!("material index {m} is negative")
        } else if index.is_none() {
            format!("material index {m} is out of range: `#material_num` declares {declared}")
        } else {
            format!("material {m} is declared by `#material_num` but not defined")
        };
        let note = match self.dialect {
            Dialect::A1 => "-1 is the default material; `#material_num` and the materials come before the shapes",
            Dialect::A2 => "`#material_num` and the materials come before the shapes",
        };
        Err(Diagnostic::error(at, why).with_note(note))
    }

    fn shape(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.shape_started(tok);
        let layout = match (tok.text, self.dialect) {
            ("#shape_sphere", _) => "m  cx cy cz  r",
            ("#shape_box", _) => "m  cx cy cz  lx ly lz",
            // The a1 skeleton reads the cone's height before its radius
            // (docs/formats.md 4, 10.8).
            ("#shape_cone", Dialect::A1) => "m  cx cy cz  h  r",
            _ => "m  cx cy cz  r  h",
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
                let [a, b] = args.numbers::<2>(&mut self.lex)?;
                let (radius, height) = match (tok.text, self.dialect) {
                    ("#shape_cone", Dialect::A1) => (b, a),
                    _ => (a, b),
                };
                // Axis +y through the centre, full height; cone apex up.
                let half = DVec3::new(0.0, height / 2.0, 0.0);
                let cone = tok.text == "#shape_cone";
                Shape::capped_cylinder_or_cone(center - half, center + half, radius, cone)
            }
        };
        let material = self.material_ref(m, material_at)?;
        self.groups.push(Node::Shape {
            shape,
            material,
            origin: Some(tok.span),
        });
        Ok(())
    }

    fn triangle(&mut self, tok: Token<'t>) -> Result<(), Diagnostic> {
        self.shape_started(tok);
        let mut args = Args::new(tok, TRIANGLE_LAYOUT);
        let mut v = [0i64; 4];
        if self.dialect == Dialect::A1 {
            for x in &mut v {
                *x = args.integer(&mut self.lex)?;
            }
        } else {
            // a2's reference skips a triangle whose four integers do not
            // scan and reads on from the token that stopped it.
            for (i, x) in v.iter_mut().enumerate() {
                match args.integer_if_any(&mut self.lex) {
                    Some(n) => *x = n,
                    None => {
                        self.bad_triangle(
                            args.whole_span(),
                            format!(
                                "triangle skipped: `#shape_triangle` has {i} of its 4 integer arguments ({TRIANGLE_LAYOUT})"
                            ),
                        );
                        return Ok(());
                    }
                }
            }
        }
        let [m, i1, i2, i3] = v;
        let span = args.whole_span();
        let vertices = self.mesh.len();
        let index = |i: i64| u32::try_from(i).ok().filter(|&i| (i as usize) < vertices);
        let problem = match (index(i1), index(i2), index(i3)) {
            (Some(a), Some(b), Some(c)) if a != b && a != c && b != c => None,
            (Some(_), Some(_), Some(_)) => Some(format!(
                "the vertices of a triangle must be distinct, found {i1} {i2} {i3}"
            )),
            _ => Some(format!(
                "vertex index out of range in {i1} {i2} {i3}: the file defines {vertices} vertices"
            )),
        };
        if let Some(problem) = problem {
            if self.dialect == Dialect::A1 {
                return Err(Diagnostic::error(span, problem));
            }
            self.bad_triangle(
                span,
                format!("triangle skipped: {problem} (the a2 reference skips it too)"),
            );
            return Ok(());
        }
        let material = self.material_ref(m, span)?;
        // Indices were range-checked above.
        let tri = [i1 as u32, i2 as u32, i3 as u32];
        if let Some(tri) = self.mesh.triangle(tri, material, span) {
            self.groups.push_triangle(tri, tok.span);
        }
        Ok(())
    }

    fn bad_triangle(&mut self, span: Span, message: String) {
        self.bad_triangles += 1;
        if self.bad_triangles <= LISTED_BAD_TRIANGLES {
            self.ctx.warn(span, message);
        } else {
            self.first_unlisted_bad_triangle.get_or_insert(span);
        }
    }

    fn finish(mut self) -> Result<Part, Diagnostic> {
        if let Some((kind, at)) = self.open_frame() {
            return Err(Diagnostic::error(
                at,
                format!(
                    "this `{}` is never closed: the file ends before its `{}`",
                    kind.begin(),
                    kind.end()
                ),
            ));
        }
        // Fewer items than declared is fatal for these; the reference does
        // not check vertices or key files.
        for kind in [
            Counted::Light,
            Counted::Material,
            Counted::Texture,
            Counted::RayFile,
        ] {
            self.check_complete(kind)?;
        }
        let vertices = self.counts[Counted::Vertex as usize];
        if let Some((declared, at)) = vertices.declared {
            if vertices.defined < declared {
                self.ctx.warn(
                    at,
                    format!(
                        "`#vertex_num {declared}` but the file defines {} vertices (the reference does not check this)",
                        vertices.defined
                    ),
                );
            }
        }
        if let Some(span) = self.first_unlisted_bad_triangle {
            let n = self.bad_triangles - LISTED_BAD_TRIANGLES;
            self.ctx.warn(
                span,
                format!("{n} more triangles with bad vertex indices skipped (not listed); this is the first"),
            );
        }
        // Every index is below `#texture_num`, and `check_complete` has
        // required that many textures: none is missing.
        let texture_refs = std::mem::take(&mut self.texture_refs);
        let _ = texture_refs.resolve(self.ctx, &self.textures);
        let mesh_id = self.mesh.id();
        std::mem::take(&mut self.mesh).finish(self.ctx);
        let mut part = std::mem::take(&mut self.part);
        part.shapes = std::mem::take(&mut self.groups).finish(mesh_id);
        Ok(part)
    }

    fn check_complete(&self, kind: Counted) -> Result<(), Diagnostic> {
        let count = self.counts[kind as usize];
        let Some((declared, at)) = count.declared else {
            return Ok(());
        };
        if count.defined >= declared {
            return Ok(());
        }
        let e = Diagnostic::error(
            at,
            format!(
                "`{} {declared}` declares {declared} {}, but the file defines {}",
                kind.count_directive(),
                kind.items(),
                count.defined
            ),
        );
        Err(match self.stopped_at {
            Some(stop) => e.with_note(format!(
                "reading stopped early at line {} (see the warning there)",
                self.line(stop)
            )),
            None => e,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostics::Severity;
    use crate::reader::test_read::{read_text, Read};
    use crate::scene::{Animation, Attenuation, LightKind, Tri};
    use crate::test_util::temp_dir;
    use glam::{Vec2, Vec3};
    use std::path::{Path, PathBuf};

    /// Reads `text` as `format`, as if it were `dir/t.ray`.
    fn read_in(dir: &Path, format: Format, text: &str) -> Read {
        read_text(&dir.join("t.ray"), text, |ctx, file| {
            read(ctx, file, Role::TopLevel, format)
        })
    }

    fn a2(text: &str) -> Read {
        read_in(&std::env::temp_dir(), Format::RayA2, text)
    }

    fn a1(text: &str) -> Read {
        read_in(&std::env::temp_dir(), Format::RayA1, text)
    }

    const MAT_A2: &str =
        "#material_num 1\n#material 0 0 0 0.1 0.1 0.1 0.5 0.5 0.5 0.2 0.2 0.2 8 0 0 0 1 -1 !!\n";

    fn only_shape(part: &Part) -> (&Shape, MaterialId) {
        match part.shapes.as_slice() {
            [Node::Shape {
                shape, material, ..
            }] => (shape, *material),
            other => panic!("expected one shape, found {other:?}"),
        }
    }

    #[test]
    fn camera_arguments_and_half_angle_per_dialect() {
        let text = "#camera 1 2 3  0 0 -2  0 1 0  0.8";
        let r = a2(text);
        let c = r.part().camera.unwrap();
        assert_eq!(c.position, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(c.direction, DVec3::new(0.0, 0.0, -2.0));
        assert_eq!(c.up, DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(c.half_angle, 0.4);
        assert_eq!(a1(text).part().camera.unwrap().half_angle, 0.8);
    }

    #[test]
    fn first_camera_background_and_ambient_win_with_warnings() {
        let r = a2("#camera 0 0 0 0 0 -1 0 1 0 1\n#camera 9 9 9 0 0 -1 0 1 0 1\n\
                    #background 0.1 0.2 0.3\n#background 1 1 1\n#ambient 0.5 0.25 0\n#ambient 1 1 1\n");
        let p = r.part();
        assert_eq!(p.camera.unwrap().position, DVec3::ZERO);
        assert_eq!(p.background, Some(Color::new(0.1, 0.2, 0.3)));
        assert_eq!(p.ambient, Some(Color::new(0.5, 0.25, 0.0)));
        assert_eq!(
            r.warnings(),
            [
                "second `#camera` ignored: the first one (line 1) wins",
                "second `#background` ignored: the first one (line 3) wins",
                "second `#ambient` ignored: the first one (line 5) wins",
            ]
        );
    }

    #[test]
    fn background_is_left_unset_when_absent() {
        assert_eq!(a2("#light_num 0").part().background, None);
    }

    #[test]
    fn camera_with_up_along_the_view_is_an_error() {
        let r = a2("#camera 0 0 0  0 2 0  0 1 0  0.5");
        assert!(
            r.error().message.contains("parallel"),
            "{}",
            r.error().message
        );
    }

    #[test]
    fn light_arguments_in_order() {
        let r = a2("#light_num 3\n\
                    #light_point 1 0.5 0.25  1 2 3  0.1 0.2 0.3\n\
                    #light_spot 0.5 0.5 0.5  4 5 6  0 -1 0  1 0 0.5  0.7 2\n\
                    #light_dir 0.2 0.3 0.4  1 -1 0\n");
        let p = r.part();
        assert_eq!(p.lights.len(), 3);
        assert_eq!(p.lights[0].diffuse, Color::new(1.0, 0.5, 0.25));
        assert_eq!(p.lights[0].specular, Color::new(1.0, 0.5, 0.25));
        assert_eq!(
            p.lights[0].kind,
            LightKind::Point {
                position: DVec3::new(1.0, 2.0, 3.0),
                attenuation: Attenuation {
                    constant: 0.1,
                    linear: 0.2,
                    quadratic: 0.3
                }
            }
        );
        assert_eq!(
            p.lights[1].kind,
            LightKind::Spot {
                position: DVec3::new(4.0, 5.0, 6.0),
                direction: DVec3::new(0.0, -1.0, 0.0),
                attenuation: Attenuation {
                    constant: 1.0,
                    linear: 0.0,
                    quadratic: 0.5
                },
                cutoff: 0.7,
                dropoff: 2.0,
            }
        );
        assert_eq!(
            p.lights[2].kind,
            LightKind::Directional {
                direction: DVec3::new(1.0, -1.0, 0.0)
            }
        );
        assert_eq!(p.lights[2].diffuse, Color::new(0.2, 0.3, 0.4));
    }

    #[test]
    fn a2_material_layout() {
        let r = a2(
            "#material_num 1\n#material 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  \
                    0.15 0.25 0.35 12  0.45 0.55 0.65  1.5  -1  !glass!\n#shape_sphere 0 0 0 0 1",
        );
        let (_, id) = only_shape(r.part());
        let m = r.material(id);
        assert_eq!(m.name, "glass");
        assert_eq!(m.emissive, Color::new(0.1, 0.2, 0.3));
        assert_eq!(m.ambient, Color::new(0.4, 0.5, 0.6));
        assert_eq!(m.diffuse, Color::new(0.7, 0.8, 0.9));
        assert_eq!(m.specular, Color::new(0.15, 0.25, 0.35));
        assert_eq!(m.shininess, 12.0);
        assert_eq!(m.transmission, Color::new(0.45, 0.55, 0.65));
        assert_eq!(m.ior, 1.5);
        assert_eq!(m.texture, None);
    }

    #[test]
    fn a1_material_layout_scales_kspec_and_spreads_ktran() {
        let r = a1(
            "#material_num 1\n#material 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  \
                    0.15 0.25 0.35  0.5 0.25 1.4  -1  !!\n#shape_sphere 0 0 0 0 1",
        );
        let (_, id) = only_shape(r.part());
        let m = r.material(id);
        assert_eq!(m.name, "");
        assert_eq!(m.ambient, Color::new(0.1, 0.2, 0.3));
        assert_eq!(m.diffuse, Color::new(0.4, 0.5, 0.6));
        assert_eq!(m.specular, Color::new(0.7, 0.8, 0.9));
        assert_eq!(m.emissive, Color::new(0.15, 0.25, 0.35));
        assert_eq!(m.shininess, 64.0);
        assert_eq!(m.transmission, Color::splat(0.25));
        assert_eq!(m.ior, 1.4);
    }

    #[test]
    fn sixteen_number_material_names_the_arity_problem() {
        let text = "#material_num 1\n#material\n 0.5 0.5 0.5\n 1 1 1\n 0 0 0\n 0 0 0 0\n 0.6 0\n 1.4\n -1\n !!\n";
        for r in [a2(text), a1(text)] {
            let e = r.error();
            assert_eq!(
                e.message,
                "material has 16 numbers before the texture index; a1 expects 15, a2 expects 17"
            );
            assert_eq!(r.line(e), 2);
        }
    }

    #[test]
    fn a1_material_in_an_a2_file_is_an_error() {
        let r = a2("#material_num 1\n#material 0 0 0 1 1 1 0 1 0 0 0 0 0.6 0 1.4 -1 !!\n");
        assert_eq!(
            r.error().message,
            "material has 15 numbers before the texture index; a1 expects 15, a2 expects 17"
        );
    }

    #[test]
    fn material_name_must_be_bang_quoted() {
        let r = a2("#material_num 1\n#material 0 0 0 0 0 0 0 0 0 0 0 0 1 0 0 0 1 -1 glass\n");
        assert!(
            r.error().message.contains("`!name!`"),
            "{}",
            r.error().message
        );
    }

    #[test]
    fn shapes_arguments_and_geometry() {
        let r = a2(&format!(
            "{MAT_A2}#shape_sphere 0 1 2 3 4\n#shape_box 0 1 2 3 4 5 6\n\
             #shape_cylinder 0 1 2 3 0.5 4\n#shape_cone 0 1 2 3 0.5 4\n"
        ));
        let shapes: Vec<&Shape> = r
            .part()
            .shapes
            .iter()
            .map(|n| match n {
                Node::Shape { shape, .. } => shape,
                other => panic!("{other:?}"),
            })
            .collect();
        let c = DVec3::new(1.0, 2.0, 3.0);
        assert_eq!(
            shapes[0],
            &Shape::Sphere {
                center: c,
                radius: 4.0
            }
        );
        assert_eq!(
            shapes[1],
            &Shape::Box {
                center: c,
                size: DVec3::new(4.0, 5.0, 6.0)
            }
        );
        assert_eq!(
            shapes[2],
            &Shape::Cone {
                base: DVec3::new(1.0, 0.0, 3.0),
                base_radius: 0.5,
                apex: DVec3::new(1.0, 4.0, 3.0),
                apex_radius: 0.5,
                capped: true
            }
        );
        assert_eq!(
            shapes[3],
            &Shape::Cone {
                base: DVec3::new(1.0, 0.0, 3.0),
                base_radius: 0.5,
                apex: DVec3::new(1.0, 4.0, 3.0),
                apex_radius: 0.0,
                capped: true
            }
        );
    }

    #[test]
    fn a1_cone_reads_height_before_radius() {
        let r = a1("#shape_cone -1  0 0 0  4 0.5");
        assert_eq!(r.warnings(), Vec::<&str>::new());
        let (shape, id) = only_shape(r.part());
        assert_eq!(
            shape,
            &Shape::Cone {
                base: DVec3::new(0.0, -2.0, 0.0),
                base_radius: 0.5,
                apex: DVec3::new(0.0, 2.0, 0.0),
                apex_radius: 0.0,
                capped: true
            }
        );
        assert_eq!(r.material(id), &Material::default_material());
    }

    #[test]
    fn a1_default_material_is_added_once() {
        let r = a1("#shape_sphere -1 0 0 0 1\n#shape_sphere -1 0 0 0 2");
        let ids: Vec<MaterialId> = r
            .part()
            .shapes
            .iter()
            .map(|n| match n {
                Node::Shape { material, .. } => *material,
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(ids, [0, 0]);
        assert_eq!(r.ctx.scene.materials.len(), 1);
    }

    #[test]
    fn negative_material_is_an_error_in_a2() {
        let r = a2(&format!("{MAT_A2}#shape_sphere -1 0 0 0 1"));
        assert_eq!(r.error().message, "material index -1 is negative");
        let r = a2(&format!("{MAT_A2}#shape_sphere 1 0 0 0 1"));
        assert_eq!(
            r.error().message,
            "material index 1 is out of range: `#material_num` declares 1"
        );
    }

    const SQUARE: &str = "#vertex_num 4\n\
        #vertex 0 0 0  0 0 2  0 0\n#vertex 1 0 0  0 0 0  1 0\n\
        #vertex 1 1 0  0 0 0  1 1\n#vertex 0 1 0  0 0 0  0 1\n";

    #[test]
    fn vertices_and_triangles_batch_into_one_node() {
        let r = a2(&format!(
            "{MAT_A2}{SQUARE}#shape_triangle 0 0 1 2\n#shape_sphere 0 0 0 0 1\n#shape_triangle 0 0 2 3\n"
        ));
        let p = r.part();
        assert_eq!(p.shapes.len(), 2);
        let Node::Triangles { mesh, tris, .. } = &p.shapes[0] else {
            panic!("{:?}", p.shapes[0]);
        };
        assert_eq!(
            tris,
            &[
                Tri {
                    v: [0, 1, 2],
                    material: 0
                },
                Tri {
                    v: [0, 2, 3],
                    material: 0
                }
            ]
        );
        let m = &r.ctx.scene.meshes[*mesh as usize];
        assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
        assert_eq!(m.normals[0], Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(m.normals[1], Vec3::ZERO);
        assert_eq!(m.uvs[3], Vec2::new(0.0, 1.0));
        assert!(matches!(p.shapes[1], Node::Shape { .. }));
    }

    #[test]
    fn all_zero_normals_are_dropped() {
        let r = a2(&format!(
            "{MAT_A2}#vertex_num 3\n#vertex 0 0 0 0 0 0 0 0\n#vertex 1 0 0 0 0 0 0 0\n\
             #vertex 0 1 0 0 0 0 0 0\n#shape_triangle 0 0 1 2"
        ));
        r.part();
        assert!(r.ctx.scene.meshes[0].normals.is_empty());
        assert_eq!(r.ctx.scene.meshes[0].positions.len(), 3);
    }

    #[test]
    fn a2_skips_bad_triangles_with_warnings() {
        let r = a2(&format!(
            "{MAT_A2}{SQUARE}#shape_triangle 0 0 1 4\n#shape_triangle 0 1 1 2\n#shape_triangle 0 0 1\n\
             #shape_triangle 0 0 1 2\n"
        ));
        let p = r.part();
        let Node::Triangles { tris, .. } = &p.shapes[0] else {
            panic!()
        };
        assert_eq!(tris.len(), 1);
        assert_eq!(
            r.warnings(),
            [
                "triangle skipped: vertex index out of range in 0 1 4: the file defines 4 vertices (the a2 reference skips it too)",
                "triangle skipped: the vertices of a triangle must be distinct, found 1 1 2 (the a2 reference skips it too)",
                "triangle skipped: `#shape_triangle` has 3 of its 4 integer arguments (m  i1 i2 i3)",
            ]
        );
    }

    #[test]
    fn a1_bad_triangle_is_an_error() {
        let r = a1(&format!("{SQUARE}#shape_triangle -1 0 0 1\n"));
        assert_eq!(
            r.error().message,
            "the vertices of a triangle must be distinct, found 0 0 1"
        );
    }

    #[test]
    fn degenerate_triangles_give_one_warning() {
        let r = a2(&format!(
            "{MAT_A2}#vertex_num 3\n#vertex 0 0 0 0 0 0 0 0\n#vertex 1 0 0 0 0 0 0 0\n\
             #vertex 2 0 0 0 0 0 0 0\n#shape_triangle 0 0 1 2\n#shape_triangle 0 2 1 0\n"
        ));
        assert!(r.part().shapes.is_empty());
        assert_eq!(
            r.warnings(),
            ["2 degenerate (zero-area) triangles dropped; this is the first"]
        );
        assert_eq!(r.line(&r.ctx.diags.items[0]), 7);
    }

    #[test]
    fn group_matrix_is_read_row_by_row() {
        // The course test.ray ellipsoid.
        let r = a2(&format!(
            "{MAT_A2}#group_begin\n 0.5 0 0 0\n 0 1 0 2.5\n 0 0 0.5 0\n 0 0 0 1\n\
             #shape_sphere 0 0 0 0 1\n#group_end\n"
        ));
        let Node::Group {
            transform: Transform::Static(m),
            children,
        } = &r.part().shapes[0]
        else {
            panic!()
        };
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        assert_eq!(translation, DVec3::new(0.0, 2.5, 0.0));
        assert_eq!(scale, DVec3::new(0.5, 1.0, 0.5));
        assert_eq!(rotation, glam::DQuat::IDENTITY);
        assert_eq!(
            m.transform_point3(DVec3::new(0.0, 1.0, 0.0)),
            DVec3::new(0.0, 3.5, 0.0)
        );
        assert_eq!(children.len(), 1);
    }

    #[test]
    fn triangles_stay_in_their_group() {
        let r = a2(&format!(
            "{MAT_A2}{SQUARE}#shape_triangle 0 0 1 2\n\
             #group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n#shape_sphere 0 0 0 0 1\n\
             #shape_triangle 0 0 2 3\n#shape_triangle 0 0 1 3\n#group_end\n"
        ));
        let p = r.part();
        assert!(matches!(&p.shapes[0], Node::Triangles { tris, .. } if tris.len() == 1));
        let Node::Group { children, .. } = &p.shapes[1] else {
            panic!()
        };
        assert!(matches!(children[0], Node::Shape { .. }));
        assert!(matches!(&children[1], Node::Triangles { tris, .. } if tris.len() == 2));
    }

    #[test]
    fn deeply_nested_groups_do_not_recurse() {
        let depth = 2000;
        let mut text = String::from(MAT_A2);
        for _ in 0..depth {
            text.push_str("#group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
        }
        text.push_str("#shape_sphere 0 0 0 0 1\n");
        for _ in 0..depth {
            text.push_str("#group_end\n");
        }
        let r = a2(&text);
        let mut levels = 0;
        let mut node = &r.part().shapes[0];
        while let Node::Group { children, .. } = node {
            levels += 1;
            node = &children[0];
        }
        assert_eq!(levels, depth);
        // Dropping the 2000-deep tree must not overflow the test thread's stack either.
        drop(r);
    }

    #[test]
    fn truncated_group_matrix_names_the_missing_number() {
        let r = a2(&format!("{MAT_A2}#group_begin\n\t1 0"));
        let e = r.error();
        assert_eq!(
            e.message,
            "the file ends inside `#group_begin`: expected a number for `m13`"
        );
        assert_eq!(r.line(e), 3);
    }

    #[test]
    fn unclosed_and_mismatched_groups() {
        let g = "#group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
        let r = a2(&format!("{MAT_A2}{g}#shape_sphere 0 0 0 0 1\n"));
        assert_eq!(
            r.error().message,
            "this `#group_begin` is never closed: the file ends before its `#group_end`"
        );
        assert_eq!(r.line(r.error()), 3);
        let r = a2("#group_end");
        assert_eq!(
            r.error().message,
            "`#group_end` without a matching `#group_begin`"
        );
        let r = a2(&format!("{g}#joint_end"));
        assert_eq!(
            r.error().message,
            "`#joint_end` closes the `#group_begin` at line 1, which needs `#group_end`"
        );
    }

    #[test]
    fn stray_token_stops_reading_with_a_warning() {
        let r = a2(&format!(
            "{MAT_A2}#shape_sphere 0 0 0 0 1\n// a comment\n#shape_sphere 0 0 0 0 2\n#shape_box 0 0 0 0 1 1 1\n"
        ));
        assert_eq!(r.part().shapes.len(), 1);
        assert_eq!(
            r.warnings(),
            [
                "stray token `//`: the a2 reference parser stops reading at the first token that \
              does not start with `#`; the remaining 2 directives are ignored"
            ]
        );
        assert_eq!(r.line(&r.ctx.diags.items[0]), 4);
    }

    #[test]
    fn unknown_directive_warns_then_stops_at_its_argument() {
        let r = a2("#light_num 0\n#fog 0.5\n#camera 0 0 0 0 0 -1 0 1 0 1\n");
        assert_eq!(r.part().camera, None);
        assert_eq!(
            r.warnings(),
            [
                "unknown directive `#fog` ignored (the a2 reference skips its name and reads on)",
                "`0.5` (an argument of the unknown directive `#fog`): the a2 reference parser stops \
                 reading at the first token that does not start with `#`; the remaining directive is ignored",
            ]
        );
        // An unknown directive without arguments lets reading go on.
        let r = a2("#fog\n#background 1 0 0\n");
        assert_eq!(r.part().background, Some(Color::new(1.0, 0.0, 0.0)));
        assert_eq!(r.warnings().len(), 1);
    }

    #[test]
    fn stray_token_inside_a_group_is_an_error() {
        let r = a2(&format!(
            "{MAT_A2}#group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n#shape_sphere 0 0 0 0 1 2\n#group_end"
        ));
        assert_eq!(
            r.error().message,
            "stray token `2` inside a group: the a2 reference parser stops reading at the first \
             token that does not start with `#`, so the `#group_begin` at line 3 is never closed"
        );
    }

    #[test]
    fn stopping_early_explains_the_count_error() {
        let r = a2("#light_num 2\n#light_dir 1 1 1 0 0 -1 extra\n#light_dir 1 1 1 0 0 -1\n");
        let e = r.error();
        assert_eq!(
            e.message,
            "`#light_num 2` declares 2 lights, but the file defines 1"
        );
        assert_eq!(r.line(e), 1);
        assert_eq!(
            e.notes,
            ["reading stopped early at line 2 (see the warning there)"]
        );
    }

    #[test]
    fn count_rules() {
        let cases = [
            ("#light_dir 1 1 1 0 0 -1", "`#light_dir` before `#light_num`: the a2 reference needs the count first"),
            ("#light_num 1\n#light_num 1", "`#light_num` given twice (first at line 1)"),
            ("#light_num 0\n#light_dir 1 1 1 0 0 -1", "more lights than `#light_num 0` declares (line 1)"),
            ("#material_num -1", "`#material_num` cannot be negative"),
            ("#texture_num 2\n#texture a.bmp", "`#texture_num 2` declares 2 textures, but the file defines 1"),
            ("#material_num 1", "`#material_num 1` declares 1 materials, but the file defines 0"),
            ("#ray_file_num 1", "`#ray_file_num 1` declares 1 ray files, but the file defines 0"),
            ("#vertex_num 1\n#vertex 0 0 0 0 0 0 0 0\n#vertex 0 0 0 0 0 0 0 0", "more vertices than `#vertex_num 1` declares (line 1)"),
            ("#shape_sphere 0 0 0 0 1", "material index 0 is out of range: `#material_num` declares 0"),
            ("#ray_file_instance 0", "`#ray_file_instance 0`: there is no ray file 0 (`#ray_file_num` declares 0, 0 read)"),
        ];
        for (text, message) in cases {
            let r = a2(text);
            let e = r.error();
            assert_eq!(e.message, message, "for {text:?}");
        }
        // A count the rest of the file cannot hold is refused before any
        // allocation; fewer vertices than declared is only a warning.
        let r = a2("#vertex_num 4000000000\n#vertex 0 0 0 0 0 0 0 0");
        assert_eq!(
            r.error().message,
            "`#vertex_num 4000000000` cannot be right: the rest of the file (24 bytes) holds at most 1 vertices"
        );
        let r = a2("#vertex_num 2\n#vertex 0 0 0 0 0 0 0 0\n                                ");
        r.part();
        assert_eq!(r.warnings(), ["`#vertex_num 2` but the file defines 1 vertices (the reference does not check this)"]);
    }

    #[test]
    fn global_directives_must_precede_shapes() {
        let r = a2(&format!("{MAT_A2}#shape_sphere 0 0 0 0 1\n#light_num 1\n"));
        assert_eq!(
            r.error().message,
            "`#light_num` comes after the first shape or group (line 3); the a2 reference accepts it only before"
        );
        let r = a2(&format!(
            "{MAT_A2}#group_begin 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n#camera 0 0 0 0 0 -1 0 1 0 1\n#group_end"
        ));
        assert_eq!(
            r.error().message,
            "`#camera` is not allowed inside a group (the `#group_begin` at line 3)"
        );
    }

    #[test]
    fn wrong_argument_is_reported_at_its_token() {
        let r = a2(&format!("{MAT_A2}#shape_sphere 0 0 0 0 #group_end"));
        let e = r.error();
        assert_eq!(
            e.message,
            "`#shape_sphere` expects a number for `r`, found `#group_end`"
        );
        assert_eq!(e.notes, ["`#shape_sphere` takes: m  cx cy cz  r"]);
        assert_eq!(r.ctx.sources.line_col(e.span.unwrap()), (3, 23));
    }

    #[test]
    fn crlf_and_empty_files() {
        let r = a2("#light_num 1\r\n#light_dir\r\n 1 1 1\r\n 0 -1 0\r\n");
        assert_eq!(r.part().lights.len(), 1);
        let r = a2("");
        assert!(r.part().shapes.is_empty());
        assert_eq!(
            r.warnings(),
            ["the file is empty: it adds nothing to the scene"]
        );
    }

    #[test]
    fn missing_texture_warns_and_textures_link_by_index() {
        let dir = temp_dir("textures");
        let r = read_in(
            &dir,
            Format::RayA2,
            "#texture_num 1\n#material_num 1\n\
             #material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 0 !!\n#texture nowhere.bmp\n#shape_sphere 0 0 0 0 1",
        );
        let (_, id) = only_shape(r.part());
        assert_eq!(r.material(id).texture, Some(0));
        assert_eq!(
            r.warnings(),
            ["texture `nowhere.bmp` not found; the material renders untextured"]
        );
        let r = a2(
            "#texture_num 1\n#material_num 1\n#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 1 !!\n",
        );
        assert_eq!(
            r.error().message,
            "texture index 1 is out of range: `#texture_num` declares 1"
        );
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        path
    }

    const SPHERE_FILE: &str = "#material_num 1\n#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !!\n#shape_sphere 0 0 0 0 1\n";

    #[test]
    fn includes_resolve_relative_to_the_including_file() {
        let dir = temp_dir("includes");
        write(&dir, "sub/ball.ray", SPHERE_FILE);
        write(
            &dir,
            "sub/mid.ray",
            "#ray_file_num 1\n#ray_file ball.ray\n#ray_file_instance 0\n#ray_file_instance 0\n",
        );
        let top = write(
            &dir,
            "top.ray",
            "#ray_file_num 2\n#ray_file sub/ball.ray\n#ray_file sub/mid.ray\n#ray_file_instance 1\n",
        );
        let l = crate::reader::load(&top, &Default::default());
        let scene = l
            .result
            .as_ref()
            .unwrap_or_else(|e| panic!("{}", l.sources.render(e)));
        assert!(l.diagnostics.is_empty());
        // Subscenes in the order they finish: ball (top's), ball (mid's), mid.
        assert_eq!(scene.subscenes.len(), 3);
        let Node::Group { children, .. } = &scene.root else {
            panic!()
        };
        assert_eq!(children, &[Node::Instance(2)]);
        let Node::Group { children, .. } = &scene.subscenes[2].root else {
            panic!()
        };
        assert_eq!(children, &[Node::Instance(1), Node::Instance(1)]);
        // Each file keeps its own materials.
        assert_eq!(scene.materials.len(), 2);
    }

    #[test]
    fn includes_found_only_in_a_parent_folder_warn() {
        let dir = temp_dir("parent");
        write(&dir, "Files/ball.ray", SPHERE_FILE);
        // Written for a working directory one level above the file.
        let top = write(
            &dir,
            "Files/scene.ray",
            "#ray_file_num 1\n#ray_file ./Files/ball.ray\n#ray_file_instance 0\n",
        );
        let l = crate::reader::load(&top, &Default::default());
        let scene = l
            .result
            .as_ref()
            .unwrap_or_else(|e| panic!("{}", l.sources.render(e)));
        assert_eq!(scene.subscenes.len(), 1);
        assert_eq!(l.diagnostics.len(), 1);
        assert!(
            l.diagnostics[0].message.starts_with(
                "included file `./Files/ball.ray` is not next to this file nor the top-level file; using "
            ),
            "{}",
            l.diagnostics[0].message
        );
    }

    #[test]
    fn missing_include_is_an_error() {
        let dir = temp_dir("missing");
        let r = read_in(&dir, Format::RayA2, "#ray_file_num 1\n#ray_file nope.ray\n");
        assert_eq!(r.error().message, "included file `nope.ray` not found");
    }

    const KEYS: &str = "#DOFS 2 ROOT blob\n#DURATION 2\n#FRAMES 1\n\
        1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0 5 6 7 1\n";

    #[test]
    fn joints_take_their_matrix_from_the_key_file() {
        let dir = temp_dir("joints");
        write(&dir, "anim.key", KEYS);
        let r = read_in(
            &dir,
            Format::RayA2,
            &format!(
                "#key_file_num 1\n#key_file anim.key\n{MAT_A2}#joint_begin BLOB\n#shape_sphere 0 0 0 0 1\n#joint_end\n"
            ),
        );
        let p = r.part();
        // The sphere keeps its directive (line 6 of the scene).
        let Node::Group { children, .. } = &p.shapes[0] else {
            panic!("{:?}", p.shapes[0])
        };
        let Node::Shape { origin, .. } = children[0] else {
            panic!("{:?}", children[0])
        };
        let line = |s| r.ctx.sources.line_col(s).0;
        assert_eq!(origin.map(line), Some(6));
        assert_eq!(
            p.shapes[0],
            Node::Group {
                transform: Transform::KeyFramed {
                    animation: 0,
                    parameter: 1
                },
                children: vec![Node::Shape {
                    origin,
                    shape: Shape::Sphere {
                        center: DVec3::ZERO,
                        radius: 1.0
                    },
                    material: 0
                }]
            }
        );
        let a: &Animation = &r.ctx.scene.animations[0];
        assert_eq!(
            a.matrix(1, 0.0).w_axis,
            glam::DVec4::new(5.0, 6.0, 7.0, 1.0)
        );
        let r = read_in(
            &dir,
            Format::RayA2,
            "#key_file_num 1\n#key_file anim.key\n#joint_begin knee\n#joint_end\n",
        );
        let e = r.error();
        assert_eq!(
            e.message,
            "joint `knee` is not a parameter of any key file of this file"
        );
        assert_eq!(
            e.notes,
            ["its key files define: ROOT, blob (names match ignoring case)"]
        );
    }

    #[test]
    fn a1_joints_are_rejected_and_key_files_skipped() {
        let r = a1("#key_file walk.key\n#joint_begin RotateX knee\n#joint_end\n");
        assert_eq!(
            r.error().message,
            "a1 joints (`#joint_begin TYPE name`, driven by scalar key frames) are not supported"
        );
        assert_eq!(
            r.warnings(),
            ["a1 key-frame files are not supported (prism animates a2 joints only): `#key_file` ignored"]
        );
    }

    #[test]
    fn warnings_are_not_errors() {
        let r = a2("#fog\n");
        assert!(r
            .ctx
            .diags
            .items
            .iter()
            .all(|d| d.severity == Severity::Warning));
    }
}
