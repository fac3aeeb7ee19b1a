//! `.ray` dialect d: Harvey Mudd CS155, `#version HMCCS155FALL2002` and
//! `#version HMCCS155FALL2005` (docs/formats.md section 7, SPEC sections 1-3, 6).
//!
//! What the file says is read as the course skeleton reads it; what the
//! skeleton does silently becomes a warning:
//!
//! * Tokens before `#version` are skipped (one warning); the version must be
//!   `HMCCS155FALL2002` or `HMCCS155FALL2005` ("unrecognized file type"
//!   otherwise). Reading stops at `#rayfile_end`; anything after it but
//!   white space and comments gets one warning.
//! * `//` and `/* */` comments anywhere; a `/*` inside a block comment and
//!   an unclosed block comment are warned, as the skeleton does.
//! * Directive names: the skeleton compares a fixed number of leading
//!   characters with `strncmp` (`#camera` on 6, so `#camer` and `#cameraXY`
//!   are cameras). The exact name always wins; a token that only the prefix
//!   rule accepts is read as that directive with a warning naming the rule.
//!   Where the skeleton compares one character past the name
//!   (`#rayfile_include`), only the exact name is accepted. No two prefixes
//!   overlap, so the choice never depends on the order of the checks.
//! * Objects take flags `-flag [value] ... --`: unknown flags are warnings,
//!   duplicate and missing required flags are errors.
//! * Material, macro and included-file names are linked after the whole file
//!   is read, so shapes may name a material defined further down; a later
//!   definition with the same name replaces the earlier one for every shape
//!   (warned).
//! * Shapes whose material has a texture but that lack `-t` get an
//!   untextured copy of the material: in the skeleton `-t` is what turns
//!   texture mapping on for a shape.
//! * Bump maps (`-u`) and Perlin noise (`-p`, `-po`, `-pp`) are accepted and
//!   warned once per file: they are not rendered.
//! * `#macro_begin -n name -- shapes #macro_end` (2015 skeleton) stores the
//!   shapes; every `#macro_instance name` gets a copy of them in a group.
//!
//! Groups are read with an explicit stack and nested at most
//! [`MAX_NESTING`] deep (macros included), so no input can overflow the
//! call stack; macro copies are capped at [`MAX_MACRO_NODES`] nodes.

use super::builder::group_stack::GroupStack;
use super::builder::material_refs::MaterialRefs;
use super::builder::names::Names;
use super::builder::vertex_pool::{Capacity, VertexPool};
use super::lexer::{number_problem, parse_number, Comments, Lexer, Token};
use super::toolkit::camera::up_is_parallel;
use super::toolkit::degenerate::zero_area_in_f32;
use super::toolkit::tally::Tally;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{
    Attenuation, Camera, Color, Light, LightKind, Material, Node, Shape, SubsceneId, Transform, Tri,
};
use glam::{DMat4, DVec3, Vec2, Vec3};

/// Deepest nesting of groups (and macro instances) accepted.
pub const MAX_NESTING: usize = 200;

/// Most nodes (and triangles) that macro instances may copy in one file.
pub const MAX_MACRO_NODES: usize = 1 << 20;

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part> {
    let text = ctx.text(file);
    let comments = CommentNotes::scan(&text, file);
    let lex = Lexer::new(
        &text,
        file,
        Comments {
            slash_slash: true,
            slash_star: true,
            hash_space: false,
        },
    );
    Reader::new(ctx, lex, role, comments).read_file()
}

// ---------------------------------------------------------------------------
// Directive names

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Directive {
    Version,
    RayfileEnd,
    Background,
    Ambient,
    Camera,
    LightDir,
    LightPoint,
    LightSpot,
    Material,
    RayfileInclude,
    MacroBegin,
    MacroEnd,
    GroupBegin,
    GroupEnd,
    Sphere,
    Triangle,
    Cylinder,
    Cone,
    Box,
    Torus,
    RayfileInstance,
    MacroInstance,
    Translate,
    Rotate,
    Scale,
}

/// A directive as the skeleton knows it: its name, how many characters its
/// `strncmp` compares, and its syntax (for error notes).
struct Known {
    directive: Directive,
    name: &'static str,
    compared: usize,
    syntax: &'static str,
}

const DIRECTIVES: [Known; 25] = [
    Known {
        directive: Directive::Version,
        name: "#version",
        compared: 8,
        syntax: "#version HMCCS155FALL2002|HMCCS155FALL2005",
    },
    Known {
        directive: Directive::RayfileEnd,
        name: "#rayfile_end",
        compared: 12,
        syntax: "#rayfile_end",
    },
    Known {
        directive: Directive::Background,
        name: "#background",
        compared: 10,
        syntax: "#background r g b",
    },
    Known {
        directive: Directive::Ambient,
        name: "#ambient",
        compared: 7,
        syntax: "#ambient r g b",
    },
    Known {
        directive: Directive::Camera,
        name: "#camera",
        compared: 6,
        syntax: "#camera px py pz  dx dy dz  ux uy uz  halfHeightAngleDegrees",
    },
    Known {
        directive: Directive::LightDir,
        name: "#light_dir",
        compared: 9,
        syntax: "#light_dir [-n name] --  r g b  dx dy dz",
    },
    Known {
        directive: Directive::LightPoint,
        name: "#light_point",
        compared: 11,
        syntax: "#light_point [-n name] --  r g b  px py pz  constant linear quadratic",
    },
    Known {
        directive: Directive::LightSpot,
        name: "#light_spot",
        compared: 10,
        syntax: "#light_spot [-n name] --  r g b  px py pz  dx dy dz  constant linear quadratic  cutoffDegrees dropoff",
    },
    Known {
        directive: Directive::Material,
        name: "#material",
        compared: 8,
        syntax: "#material -n name [-t texture] [-u bumpmap] [-p] [-po octaves] [-pp persistence] --  ar ag ab  dr dg db  sr sg sb  er eg eb  kshine ktrans refind",
    },
    Known {
        directive: Directive::RayfileInclude,
        name: "#rayfile_include",
        compared: 17,
        syntax: "#rayfile_include -n name -f file --",
    },
    Known {
        directive: Directive::MacroBegin,
        name: "#macro_begin",
        compared: 11,
        syntax: "#macro_begin -n name --  shapes  #macro_end",
    },
    Known {
        directive: Directive::MacroEnd,
        name: "#macro_end",
        compared: 10,
        syntax: "#macro_end",
    },
    Known {
        directive: Directive::GroupBegin,
        name: "#group_begin",
        compared: 12,
        syntax: "#group_begin [-n name] --  then 16 numbers row by row (HMCCS155FALL2002) or #translate/#rotate/#scale (HMCCS155FALL2005)  shapes  #group_end",
    },
    Known {
        directive: Directive::GroupEnd,
        name: "#group_end",
        compared: 10,
        syntax: "#group_end",
    },
    Known {
        directive: Directive::Sphere,
        name: "#sphere",
        compared: 7,
        syntax: "#sphere [-n name] -m material [-t] [-u bumpScale] --  cx cy cz  radius",
    },
    Known {
        directive: Directive::Triangle,
        name: "#triangle",
        compared: 9,
        syntax: "#triangle [-n name] -m material [-t] [-u bumpScale] --  x0 y0 z0  x1 y1 z1  x2 y2 z2 (with -t or -u each vertex is followed by its texture coordinates s t)",
    },
    Known {
        directive: Directive::Cylinder,
        name: "#cylinder",
        compared: 9,
        syntax: "#cylinder [-n name] -m material [-t] [-u bumpScale] [-c] --  cx cy cz  radius  length",
    },
    Known {
        directive: Directive::Cone,
        name: "#cone",
        compared: 5,
        syntax: "#cone [-n name] -m material [-t] [-c] [-u bumpScale] --  cx cy cz  radius  height",
    },
    Known {
        directive: Directive::Box,
        name: "#box",
        compared: 4,
        syntax: "#box [-n name] -m material [-t] [-u bumpScale] --  cx cy cz  sx sy sz",
    },
    Known {
        directive: Directive::Torus,
        name: "#torus",
        compared: 6,
        syntax: "#torus [-n name] -m material [-t] [-u bumpScale] --  cx cy cz  majorRadius minorRadius",
    },
    Known {
        directive: Directive::RayfileInstance,
        name: "#rayfile_instance",
        compared: 17,
        syntax: "#rayfile_instance name",
    },
    Known {
        directive: Directive::MacroInstance,
        name: "#macro_instance",
        compared: 15,
        syntax: "#macro_instance name",
    },
    Known {
        directive: Directive::Translate,
        name: "#translate",
        compared: 10,
        syntax: "#translate dx dy dz",
    },
    Known {
        directive: Directive::Rotate,
        name: "#rotate",
        compared: 7,
        syntax: "#rotate angleDegrees ax ay az",
    },
    Known {
        directive: Directive::Scale,
        name: "#scale",
        compared: 6,
        syntax: "#scale sx sy sz",
    },
];

/// The directive a token names, and whether it names it exactly.
fn classify(text: &str) -> Option<(&'static Known, bool)> {
    if let Some(k) = DIRECTIVES.iter().find(|k| k.name == text) {
        return Some((k, true));
    }
    DIRECTIVES
        .iter()
        .filter(|k| prefix_matches(text, k))
        .max_by_key(|k| k.name.len())
        .map(|k| (k, false))
}

/// `strncmp(text, name, compared) == 0`, C strings ending in NUL.
fn prefix_matches(text: &str, k: &Known) -> bool {
    if k.compared > k.name.len() {
        return text == k.name;
    }
    text.as_bytes().get(..k.compared) == Some(&k.name.as_bytes()[..k.compared])
}

// ---------------------------------------------------------------------------
// Flags

#[derive(Clone, Copy)]
enum FlagKind {
    Text,
    Number,
    Switch,
}

struct FlagSpec {
    name: &'static str,
    kind: FlagKind,
    required: bool,
}

const fn flag(name: &'static str, kind: FlagKind, required: bool) -> FlagSpec {
    FlagSpec {
        name,
        kind,
        required,
    }
}

const MAX_FLAGS: usize = 6;

const NAME_FLAG: [FlagSpec; 1] = [flag("-n", FlagKind::Text, false)];
const REQUIRED_NAME_FLAG: [FlagSpec; 1] = [flag("-n", FlagKind::Text, true)];
const INCLUDE_FLAGS: [FlagSpec; 2] = [
    flag("-n", FlagKind::Text, true),
    flag("-f", FlagKind::Text, true),
];
const MATERIAL_FLAGS: [FlagSpec; 6] = [
    flag("-n", FlagKind::Text, true),
    flag("-t", FlagKind::Text, false),
    flag("-u", FlagKind::Text, false),
    flag("-p", FlagKind::Switch, false),
    flag("-po", FlagKind::Number, false),
    flag("-pp", FlagKind::Number, false),
];
const SHAPE_FLAGS: [FlagSpec; 4] = [
    flag("-n", FlagKind::Text, false),
    flag("-m", FlagKind::Text, true),
    flag("-t", FlagKind::Switch, false),
    flag("-u", FlagKind::Number, false),
];
const CAPPED_SHAPE_FLAGS: [FlagSpec; 5] = [
    flag("-n", FlagKind::Text, false),
    flag("-m", FlagKind::Text, true),
    flag("-t", FlagKind::Switch, false),
    flag("-u", FlagKind::Number, false),
    flag("-c", FlagKind::Switch, false),
];

#[derive(Clone, Copy)]
enum FlagValue<'t> {
    Text(&'t str),
    Number(f64),
    Switch,
}

#[derive(Clone, Copy)]
struct FlagHit<'t> {
    value: FlagValue<'t>,
    /// The value's span (the flag's own for switches).
    span: Span,
}

/// The flags found, in the order of the directive's [`FlagSpec`]s.
struct Flags<'t>([Option<FlagHit<'t>>; MAX_FLAGS]);

impl<'t> Flags<'t> {
    fn text(&self, i: usize) -> Option<(&'t str, Span)> {
        match self.0[i] {
            Some(FlagHit {
                value: FlagValue::Text(t),
                span,
            }) => Some((t, span)),
            _ => None,
        }
    }

    fn number(&self, i: usize) -> Option<f64> {
        match self.0[i] {
            Some(FlagHit {
                value: FlagValue::Number(v),
                ..
            }) => Some(v),
            _ => None,
        }
    }

    fn is_set(&self, i: usize) -> bool {
        self.0[i].is_some()
    }

    fn span(&self, i: usize) -> Option<Span> {
        self.0[i].map(|h| h.span)
    }
}

// ---------------------------------------------------------------------------
// Comments the lexer skips but the skeleton warns about

/// Warnings about comments (nested `/*`, unclosed `/*`), found by one scan
/// that follows the lexer's comment rules, handed out in file order as the
/// reader passes them.
struct CommentNotes {
    notes: Vec<(Span, &'static str)>,
    next: usize,
}

impl CommentNotes {
    fn scan(text: &str, file: FileId) -> CommentNotes {
        let b = text.as_bytes();
        let mut notes = Vec::new();
        let mut i = 0;
        while i + 1 < b.len() {
            match (b[i], b[i + 1]) {
                (b'/', b'/') => {
                    i = b[i..]
                        .iter()
                        .position(|&c| c == b'\n')
                        .map_or(b.len(), |p| i + p + 1);
                }
                (b'/', b'*') => i = Self::skip_block(b, i, file, &mut notes),
                _ => i += 1,
            }
        }
        CommentNotes { notes, next: 0 }
    }

    /// Skips the block comment opened at `open`; returns the offset after it.
    fn skip_block(
        b: &[u8],
        open: usize,
        file: FileId,
        notes: &mut Vec<(Span, &'static str)>,
    ) -> usize {
        let mut k = open + 2;
        while k + 1 < b.len() {
            match (b[k], b[k + 1]) {
                (b'*', b'/') => return k + 2,
                (b'/', b'*') => notes.push((
                    Span::new(file, k, k + 2),
                    "`/*` inside a block comment: block comments do not nest, the first `*/` closes this one",
                )),
                _ => {}
            }
            k += 1;
        }
        notes.push((
            Span::new(file, open, open + 2),
            "block comment not closed: the rest of the file is ignored",
        ));
        b.len()
    }

    /// Reports the notes that lie before byte `upto`.
    fn flush(&mut self, upto: usize, ctx: &mut LoadContext) {
        while let Some(&(span, message)) = self.notes.get(self.next) {
            if span.start as usize >= upto {
                break;
            }
            ctx.warn(span, message);
            self.next += 1;
        }
    }
}

// ---------------------------------------------------------------------------
// What the parse produces before names are linked

/// A node whose names are not linked yet. Shapes and triangles carry a
/// material *reference* index (into `Reader::refs`) in their material field
/// until [`Reader::build`] replaces it with the material id.
enum Item<'t> {
    Node(Node),
    Group {
        transform: DMat4,
        span: Span,
        children: Vec<Item<'t>>,
    },
    RayfileInstance {
        name: &'t str,
        span: Span,
    },
    MacroInstance {
        name: &'t str,
        span: Span,
    },
}

/// What an open construct of the file is.
enum Open<'t> {
    Group(DMat4),
    Macro(&'t str),
}

impl<'t> From<Node> for Item<'t> {
    fn from(node: Node) -> Item<'t> {
        Item::Node(node)
    }
}

/// The open groups and macro bodies above the file's top level.
type Stack<'t> = GroupStack<Open<'t>, Item<'t>>;

enum MacroState<'t> {
    Unbuilt(Vec<Item<'t>>),
    Building,
    Built(Built),
}

/// Linked nodes with their size (nodes + triangles) and how many group
/// levels they hold below them.
struct Built {
    nodes: Vec<Node>,
    weight: usize,
    depth: usize,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    Fall2002,
    Fall2005,
}

impl Version {
    fn tag(self) -> &'static str {
        match self {
            Version::Fall2002 => "HMCCS155FALL2002",
            Version::Fall2005 => "HMCCS155FALL2005",
        }
    }
}

// ---------------------------------------------------------------------------
// The reader

struct Reader<'t, 'c> {
    ctx: &'c mut LoadContext,
    lex: Lexer<'t>,
    file: FileId,
    role: Role,
    version: Version,
    /// The directive being read and its token, for messages.
    current: &'static Known,
    current_span: Span,
    materials: MaterialRefs<'t>,
    includes: Names<'t, SubsceneId>,
    macros: Names<'t, MacroState<'t>>,
    macro_nodes: usize,
    mesh: VertexPool,
    degenerate: Tally,
    warned_bump: bool,
    warned_perlin: bool,
    camera_span: Option<Span>,
    background_span: Option<Span>,
    ambient_span: Option<Span>,
    comments: CommentNotes,
    part: Part,
}

type Result<T> = std::result::Result<T, Diagnostic>;

impl<'t, 'c> Reader<'t, 'c> {
    fn new(
        ctx: &'c mut LoadContext,
        lex: Lexer<'t>,
        role: Role,
        comments: CommentNotes,
    ) -> Reader<'t, 'c> {
        let file = lex.file();
        let here = lex.here();
        Reader {
            ctx,
            lex,
            file,
            role,
            version: Version::Fall2002,
            // `#version`, the first directive of every file.
            current: &DIRECTIVES[0],
            current_span: here,
            materials: MaterialRefs::new("#material"),
            includes: Names::default(),
            macros: Names::default(),
            macro_nodes: 0,
            mesh: VertexPool::default(),
            degenerate: Tally::default(),
            warned_bump: false,
            warned_perlin: false,
            camera_span: None,
            background_span: None,
            ambient_span: None,
            comments,
            part: Part::default(),
        }
    }

    fn read_file(mut self) -> Result<Part> {
        self.read_version()?;
        let items = self.read_body()?;
        self.finish_mesh();
        let built = self.build(items, 0)?;
        self.part.shapes = built.nodes;
        Ok(self.part)
    }

    fn line(&self, span: Span) -> usize {
        self.ctx.sources.line_col(span).0
    }

    // -- tokens -------------------------------------------------------------

    /// Reads the token as a directive, warning when only the skeleton's
    /// prefix rule accepts it.
    fn take_directive(&mut self, tok: Token<'t>) -> Option<&'static Known> {
        let (k, exact) = classify(tok.text)?;
        if !exact {
            self.ctx.warn(
                tok.span,
                format!(
                    "`{}` is read as `{}`: the reference reader compares only the first {} characters of this directive's name",
                    tok.text, k.name, k.compared
                ),
            );
        }
        self.current = k;
        self.current_span = tok.span;
        Some(k)
    }

    fn syntax_note(&self) -> String {
        format!("syntax: {}", self.current.syntax)
    }

    fn eof_error(&self, what: &str) -> Diagnostic {
        Diagnostic::error(
            self.lex.here(),
            format!(
                "unexpected end of file in `{}`: expected {what}",
                self.current.name
            ),
        )
        .with_note(self.syntax_note())
    }

    fn token(&mut self, what: &str) -> Result<Token<'t>> {
        match self.lex.next() {
            Some(t) => Ok(t),
            None => Err(self.eof_error(what)),
        }
    }

    fn number_span(&mut self, what: &str) -> Result<(f64, Span)> {
        let tok = self.token(what)?;
        if let Some(v) = parse_number(tok.text) {
            return Ok((v, tok.span));
        }
        if let Some(problem) = number_problem(tok.text) {
            return Err(Diagnostic::error(
                tok.span,
                format!("`{}`: {what}: {problem}", self.current.name),
            ));
        }
        match leading_number(tok.text) {
            Some((v, used)) => {
                self.ctx.warn(
                    tok.span,
                    format!(
                        "`{}` is read as {v} (the reference's `atof` ignores the trailing `{}`)",
                        tok.text,
                        &tok.text[used..]
                    ),
                );
                Ok((v, tok.span))
            }
            None => {
                let mut e = Diagnostic::error(
                    tok.span,
                    format!(
                        "`{}`: expected {what} (a number), found `{}`",
                        self.current.name, tok.text
                    ),
                );
                if tok.text.starts_with('#') {
                    e = e.with_note(format!(
                        "`{}` has too few numbers: the next directive starts here",
                        self.current.name
                    ));
                }
                Err(e.with_note(self.syntax_note()))
            }
        }
    }

    fn number(&mut self, what: &str) -> Result<f64> {
        self.number_span(what).map(|(v, _)| v)
    }

    fn vec3(&mut self, what: &str) -> Result<DVec3> {
        self.vec3_spanned(what).map(|(v, _)| v)
    }

    /// Three numbers and the span from the first to the last.
    fn vec3_spanned(&mut self, what: &str) -> Result<(DVec3, Span)> {
        let (x, first) = self.number_span(what)?;
        let y = self.number(what)?;
        let (z, last) = self.number_span(what)?;
        let span = self.lex.span(first.start as usize, last.end as usize);
        Ok((DVec3::new(x, y, z), span))
    }

    /// Three numbers that must fit an `f32` (colours, vertices).
    fn vec3_f32(&mut self, what: &str) -> Result<Vec3> {
        let mut out = [0f32; 3];
        for v in &mut out {
            *v = self.number_f32(what)?;
        }
        Ok(Vec3::from_array(out))
    }

    fn number_f32(&mut self, what: &str) -> Result<f32> {
        let (v, span) = self.number_span(what)?;
        let single = v as f32;
        if single.is_finite() {
            Ok(single)
        } else {
            Err(Diagnostic::error(
                span,
                format!(
                    "`{}`: {what} {v} is out of range (largest accepted magnitude {:e})",
                    self.current.name,
                    f32::MAX
                ),
            ))
        }
    }

    fn color(&mut self, what: &str) -> Result<Color> {
        self.vec3_f32(what)
    }

    // -- flags --------------------------------------------------------------

    /// `-flag [value] ... --` as the skeleton's `parseFlags` reads them.
    fn flags(&mut self, specs: &[FlagSpec]) -> Result<Flags<'t>> {
        let mut hits: [Option<FlagHit<'t>>; MAX_FLAGS] = [None; MAX_FLAGS];
        loop {
            let tok = self.token("`--` after the flags")?;
            if let Some(i) = specs.iter().position(|s| s.name == tok.text) {
                if let Some(first) = hits[i] {
                    return Err(Diagnostic::error(
                        tok.span,
                        format!("`{}`: duplicate flag `{}`", self.current.name, tok.text),
                    )
                    .with_note(format!("first given on line {}", self.line(first.span))));
                }
                hits[i] = Some(self.flag_value(&specs[i], tok)?);
            } else if tok.text.starts_with("--") {
                break;
            } else if tok.text.starts_with('-') {
                let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
                self.ctx.diags.push(
                    Diagnostic::warning(
                        tok.span,
                        format!(
                            "unknown flag `{}` of `{}` is ignored",
                            tok.text, self.current.name
                        ),
                    )
                    .with_note(format!("known flags: {}", names.join(" "))),
                );
            } else {
                return Err(Diagnostic::error(
                    tok.span,
                    format!(
                        "`{}`: unexpected `{}` among the flags; the flags end with `--`",
                        self.current.name, tok.text
                    ),
                )
                .with_note(self.syntax_note()));
            }
        }
        if let Some(missing) = specs
            .iter()
            .zip(&hits)
            .find(|(s, h)| s.required && h.is_none())
        {
            return Err(Diagnostic::error(
                self.current_span,
                format!(
                    "`{}` needs the flag `{}`",
                    self.current.name, missing.0.name
                ),
            )
            .with_note(self.syntax_note()));
        }
        Ok(Flags(hits))
    }

    fn flag_value(&mut self, spec: &FlagSpec, flag_tok: Token<'t>) -> Result<FlagHit<'t>> {
        match spec.kind {
            FlagKind::Switch => Ok(FlagHit {
                value: FlagValue::Switch,
                span: flag_tok.span,
            }),
            FlagKind::Number => {
                let what = format!("the value of flag `{}`", spec.name);
                let (v, span) = self.number_span(&what)?;
                Ok(FlagHit {
                    value: FlagValue::Number(v),
                    span,
                })
            }
            FlagKind::Text => {
                let tok = self.token("the flag's value")?;
                if tok.text == "--" {
                    return Err(Diagnostic::error(
                        tok.span,
                        format!(
                            "`{}`: flag `{}` needs a value before `--`",
                            self.current.name, spec.name
                        ),
                    )
                    .with_note(self.syntax_note()));
                }
                Ok(FlagHit {
                    value: FlagValue::Text(tok.text),
                    span: tok.span,
                })
            }
        }
    }

    fn warn_bump_once(&mut self, span: Span) {
        if !self.warned_bump {
            self.warned_bump = true;
            self.ctx.warn(
                span,
                "bump maps (`-u`) are not rendered; they are ignored in this file",
            );
        }
    }

    fn warn_perlin_once(&mut self, span: Span) {
        if !self.warned_perlin {
            self.warned_perlin = true;
            self.ctx.warn(
                span,
                "Perlin noise textures (`-p`, `-po`, `-pp`) are not rendered; they are ignored in this file",
            );
        }
    }

    // -- file structure -----------------------------------------------------

    /// Skips to `#version` and reads the version tag.
    fn read_version(&mut self) -> Result<()> {
        let mut skipped: Option<(Span, usize)> = None;
        let version_tok = loop {
            let Some(tok) = self.lex.next() else {
                return Err(Diagnostic::error(
                    self.lex.here(),
                    "no `#version` directive: a Harvey Mudd .ray file starts with `#version HMCCS155FALL2002` or `#version HMCCS155FALL2005`",
                ));
            };
            if matches!(classify(tok.text), Some((k, _)) if k.directive == Directive::Version) {
                break tok;
            }
            skipped.get_or_insert((tok.span, 0)).1 += 1;
        };
        if let Some((span, n)) = skipped {
            self.comments.flush(span.start as usize + 1, self.ctx);
            self.ctx.warn(
                span,
                format!("{n} token(s) before `#version` are ignored, as the reference reader does"),
            );
        }
        self.comments
            .flush(version_tok.span.start as usize, self.ctx);
        self.take_directive(version_tok);
        let tag = self.token("the version tag")?;
        self.version = [Version::Fall2002, Version::Fall2005]
            .into_iter()
            .find(|v| tag.text.starts_with(v.tag()))
            .ok_or_else(|| {
                Diagnostic::error(tag.span, format!("unrecognized file type `{}`", tag.text))
                    .with_note("expected HMCCS155FALL2002 or HMCCS155FALL2005")
            })?;
        if tag.text != self.version.tag() {
            self.ctx.warn(
                tag.span,
                format!(
                    "version `{}` is read as `{}` (the reference compares only its first {} characters)",
                    tag.text,
                    self.version.tag(),
                    self.version.tag().len()
                ),
            );
        }
        Ok(())
    }

    /// Reads directives up to `#rayfile_end` or the end of the file.
    fn read_body(&mut self) -> Result<Vec<Item<'t>>> {
        let mut stack = Stack::default();
        let mut end_reached = false;
        while let Some(tok) = self.lex.next() {
            self.comments.flush(tok.span.start as usize, self.ctx);
            if self.directive(tok, &mut stack)? {
                end_reached = true;
                break;
            }
        }
        let stop = self.lex.offset();
        self.comments.flush(stop, self.ctx);
        if end_reached {
            if let Some(extra) = self.lex.next() {
                self.ctx
                    .warn(extra.span, "text after `#rayfile_end` is ignored");
            }
        }
        self.close_unfinished(&mut stack);
        Ok(stack.finish(self.mesh.id()))
    }

    /// Groups and macros still open at the end of the file: the reference
    /// reports them and keeps what was read.
    fn close_unfinished(&mut self, stack: &mut Stack<'t>) {
        while let Some((open, span)) = stack.innermost() {
            let message = match open {
                Open::Group(_) => {
                    "`#group_begin` without `#group_end`: the group ends at the end of the file"
                }
                Open::Macro(_) => {
                    "`#macro_begin` without `#macro_end`: the macro ends at the end of the file"
                }
            };
            self.ctx.warn(span, message);
            self.end_frame(stack);
        }
    }

    /// Handles one directive; `true` at `#rayfile_end`.
    fn directive(&mut self, tok: Token<'t>, stack: &mut Stack<'t>) -> Result<bool> {
        let Some(k) = (if tok.text.starts_with('#') {
            self.take_directive(tok)
        } else {
            None
        }) else {
            return Err(self.unexpected(tok, stack));
        };
        let top_level = stack.depth() == 0;
        use Directive as D;
        match k.directive {
            D::RayfileEnd if top_level => return Ok(true),
            D::Background if top_level => self.background(tok.span)?,
            D::Ambient if top_level => self.ambient(tok.span)?,
            D::Camera if top_level => self.camera(tok.span)?,
            D::LightDir | D::LightPoint | D::LightSpot if top_level => self.light(k.directive)?,
            D::Material if top_level => self.material()?,
            D::RayfileInclude if top_level => self.include()?,
            D::MacroBegin if top_level => {
                let flags = self.flags(&REQUIRED_NAME_FLAG)?;
                let (name, _) = flags.text(0).unwrap_or(("", tok.span));
                stack.open(Open::Macro(name), tok.span);
            }
            D::GroupBegin => {
                if stack.depth() >= MAX_NESTING {
                    return Err(Diagnostic::error(
                        tok.span,
                        format!("groups nested more than {MAX_NESTING} deep"),
                    ));
                }
                self.flags(&NAME_FLAG)?;
                let transform = self.group_transform()?;
                stack.open(Open::Group(transform), tok.span);
            }
            D::GroupEnd if matches!(stack.innermost(), Some((Open::Group(_), _))) => {
                self.end_frame(stack);
            }
            D::MacroEnd if matches!(stack.innermost(), Some((Open::Macro(_), _))) => {
                self.end_frame(stack);
            }
            D::Sphere | D::Cylinder | D::Cone | D::Box | D::Torus => {
                let node = self.shape(k.directive, tok.span)?;
                stack.push(Item::Node(node));
            }
            D::Triangle => {
                if let Some(tri) = self.triangle()? {
                    // The slot is reserved at the first triangle, keeping
                    // mesh ids in file order.
                    self.mesh.id_or_reserve(self.ctx);
                    stack.push_triangle(tri, tok.span);
                }
            }
            D::RayfileInstance | D::MacroInstance => {
                let name = self.token("a name")?;
                let item = if k.directive == D::RayfileInstance {
                    Item::RayfileInstance {
                        name: name.text,
                        span: name.span,
                    }
                } else {
                    Item::MacroInstance {
                        name: name.text,
                        span: name.span,
                    }
                };
                stack.push(item);
            }
            _ => return Err(self.misplaced(k, tok, stack)),
        }
        Ok(false)
    }

    /// Closes the innermost group or macro.
    fn end_frame(&mut self, stack: &mut Stack<'t>) {
        let Some(closed) = stack.close(self.mesh.id()) else {
            return;
        };
        match closed.kind {
            Open::Group(transform) => stack.push(Item::Group {
                transform,
                span: closed.open,
                children: closed.children,
            }),
            Open::Macro(name) => {
                let span = closed.open;
                let body = MacroState::Unbuilt(closed.children);
                if let Some(first) = self.macros.define(name, body, span) {
                    let line = self.line(first);
                    self.ctx.warn(
                        span,
                        format!("macro `{name}` defined again (first on line {line}): every instance uses this definition"),
                    );
                }
            }
        }
    }

    fn unexpected(&self, tok: Token<'t>, stack: &Stack<'t>) -> Diagnostic {
        let what = if tok.text.starts_with('#') {
            format!("unknown directive `{}`", tok.text)
        } else {
            format!("unexpected `{}`: expected a directive (`#...`)", tok.text)
        };
        let mut e = Diagnostic::error(tok.span, what);
        if self.current.directive != Directive::Version {
            e = e.with_note(format!(
                "the previous directive, `{}` on line {}, takes: {}",
                self.current.name,
                self.line(self.current_span),
                self.current.syntax
            ));
        }
        if stack.depth() > 0 {
            e = e
                .with_note("inside a group or macro only shapes, groups and instances are allowed");
        }
        e
    }

    /// A known directive where it is not allowed.
    fn misplaced(&self, k: &'static Known, tok: Token<'t>, stack: &Stack<'t>) -> Diagnostic {
        use Directive as D;
        let open = match stack.innermost() {
            Some((Open::Group(_), span)) => Some(("group", span)),
            Some((Open::Macro(_), span)) => Some(("macro", span)),
            None => None,
        };
        let message = match (k.directive, open) {
            (D::GroupEnd | D::MacroEnd, None) => format!(
                "`{}` without a matching `{}`",
                k.name,
                k.name.replace("_end", "_begin")
            ),
            (D::GroupEnd | D::MacroEnd, Some((kind, span))) => format!(
                "`{}` while the `#{kind}_begin` on line {} is still open (it needs `#{kind}_end` first)",
                k.name,
                self.line(span)
            ),
            (D::Translate | D::Rotate | D::Scale, _) => format!(
                "`{}` is only allowed right after the flags of `#group_begin`, in {} files",
                k.name,
                Version::Fall2005.tag()
            ),
            (D::Version, _) => "a second `#version`".to_string(),
            (_, Some((kind, span))) => format!(
                "`{}` is not allowed inside a {kind} (the `#{kind}_begin` on line {}); it belongs at the top level",
                k.name,
                self.line(span)
            ),
            _ => format!("`{}` is not allowed here", k.name),
        };
        Diagnostic::error(tok.span, message)
    }

    // -- top-level directives -----------------------------------------------

    fn replaced(&mut self, previous: Option<Span>, span: Span) {
        if let Some(first) = previous {
            let line = self.line(first);
            self.ctx.warn(
                span,
                format!(
                    "`{}` given again: this one replaces the one on line {line}",
                    self.current.name
                ),
            );
        }
    }

    fn background(&mut self, span: Span) -> Result<()> {
        let c = self.color("the background colour")?;
        let previous = self.background_span.replace(span);
        self.replaced(previous, span);
        self.part.background = Some(c);
        Ok(())
    }

    fn ambient(&mut self, span: Span) -> Result<()> {
        let c = self.color("the ambient colour")?;
        let previous = self.ambient_span.replace(span);
        self.replaced(previous, span);
        self.part.ambient = Some(c);
        Ok(())
    }

    fn camera(&mut self, span: Span) -> Result<()> {
        let position = self.vec3("the camera position")?;
        let direction = self.vec3("the view direction")?;
        let (up, up_span) = self.vec3_spanned("the up vector")?;
        let (degrees, angle_span) = self.number_span("the half-height angle in degrees")?;
        if self.role == Role::TopLevel {
            check_camera(direction, up, degrees, span, up_span, angle_span)?;
        }
        let previous = self.camera_span.replace(span);
        self.replaced(previous, span);
        self.part.camera = Some(Camera {
            position,
            direction,
            up,
            half_angle: degrees.to_radians(),
        });
        Ok(())
    }

    fn light(&mut self, directive: Directive) -> Result<()> {
        let flags = self.flags(&NAME_FLAG)?;
        let colour = self.color("the light colour")?;
        let kind = match directive {
            Directive::LightDir => LightKind::Directional {
                direction: self.direction("the light direction")?,
            },
            Directive::LightPoint => LightKind::Point {
                position: self.vec3("the light position")?,
                attenuation: self.point_attenuation()?,
            },
            _ => {
                let position = self.vec3("the light position")?;
                let direction = self.direction("the spot direction")?;
                let [constant, linear, quadratic] = [
                    self.number("the constant attenuation")?,
                    self.number("the linear attenuation")?,
                    self.number("the quadratic attenuation")?,
                ];
                let cutoff = self.number("the cut-off angle in degrees")?;
                let dropoff = self.number("the drop-off exponent")?;
                LightKind::Spot {
                    position,
                    direction,
                    attenuation: Attenuation {
                        constant,
                        linear,
                        quadratic,
                    },
                    cutoff: cutoff.to_radians(),
                    dropoff,
                }
            }
        };
        let mut light = Light::single(kind, colour);
        light.name = flags.text(0).map(|(n, _)| n.to_string());
        self.part.lights.push(light);
        Ok(())
    }

    /// A direction that must not be zero (the skeleton normalises it).
    fn direction(&mut self, what: &str) -> Result<DVec3> {
        let (d, span) = self.vec3_spanned(what)?;
        if d == DVec3::ZERO {
            return Err(Diagnostic::error(
                span,
                format!("`{}`: {what} is the zero vector", self.current.name),
            ));
        }
        Ok(d)
    }

    /// Point-light coefficients as the skeleton keeps them: negative ones
    /// become 0, and all zero means constant 1.
    fn point_attenuation(&mut self) -> Result<Attenuation> {
        let mut a = Attenuation {
            constant: self.number("the constant attenuation")?.max(0.0),
            linear: self.number("the linear attenuation")?.max(0.0),
            quadratic: self.number("the quadratic attenuation")?.max(0.0),
        };
        if a.constant == 0.0 && a.linear == 0.0 && a.quadratic == 0.0 {
            a.constant = 1.0;
        }
        Ok(a)
    }

    fn material(&mut self) -> Result<()> {
        let span = self.current_span;
        let flags = self.flags(&MATERIAL_FLAGS)?;
        let ambient = self.color("the ambient colour")?;
        let diffuse = self.color("the diffuse colour")?;
        let specular = self.color("the specular colour")?;
        let emissive = self.color("the emissive colour")?;
        let (kshine, kshine_span) = self.number_span("kshine")?;
        let ktrans = self.number_f32("ktrans")?;
        let (refind, refind_span) = self.number_span("refind")?;
        if !(0.0..=1.0).contains(&kshine) {
            self.ctx.warn(
                kshine_span,
                format!("kshine {kshine} is outside [0, 1] and is clamped to it"),
            );
        }
        if refind < 1.0 {
            self.ctx.warn(
                refind_span,
                format!("index of refraction {refind} is below 1 and is read as 1"),
            );
        }
        let texture = flags
            .text(1)
            .map(|(name, tspan)| self.ctx.texture(name, tspan, self.file));
        if let Some(bump) = flags.span(2) {
            self.warn_bump_once(bump);
        }
        if let Some(p) = [3, 4, 5].into_iter().find_map(|i| flags.span(i)) {
            self.warn_perlin_once(p);
        }
        let (name, name_span) = flags.text(0).unwrap_or(("", span));
        let id = self.ctx.scene.add_material(Material {
            name: name.to_string(),
            emissive,
            ambient,
            diffuse,
            specular,
            shininess: (kshine.clamp(0.0, 1.0) * 128.0) as f32,
            transmission: Color::splat(ktrans),
            ior: refind.max(1.0) as f32,
            texture,
        });
        if let Some(first) = self.materials.define(name, id, name_span) {
            let line = self.line(first);
            self.ctx.warn(
                name_span,
                format!("material `{name}` defined again (first on line {line}): every shape using `{name}`, before or after this line, gets this definition"),
            );
        }
        Ok(())
    }

    fn include(&mut self) -> Result<()> {
        let flags = self.flags(&INCLUDE_FLAGS)?;
        let (Some((name, name_span)), Some((path, path_span))) = (flags.text(0), flags.text(1))
        else {
            return Ok(());
        };
        let id = self.ctx.include(path, path_span, self.file)?;
        if let Some(first) = self.includes.define(name, id, name_span) {
            let line = self.line(first);
            self.ctx.warn(
                name_span,
                format!("included file name `{name}` used again (first on line {line}): every `#rayfile_instance {name}` uses this file"),
            );
        }
        Ok(())
    }

    // -- groups -------------------------------------------------------------

    fn group_transform(&mut self) -> Result<DMat4> {
        let start = self
            .lex
            .peek()
            .map_or(self.lex.offset(), |t| t.span.start as usize);
        let m = match self.version {
            Version::Fall2002 => self.row_major_matrix()?,
            Version::Fall2005 => self.transform_list()?,
        };
        if !m.is_finite() || m.determinant() == 0.0 {
            let span = self.lex.span(start, self.lex.offset());
            return Err(Diagnostic::error(
                span,
                "the transform of this group is singular (it flattens the shapes to nothing)",
            ));
        }
        Ok(m)
    }

    fn row_major_matrix(&mut self) -> Result<DMat4> {
        if let Some(t) = self.lex.peek() {
            if let Some((k, _)) = classify(t.text) {
                if matches!(
                    k.directive,
                    Directive::Translate | Directive::Rotate | Directive::Scale
                ) {
                    return Err(Diagnostic::error(
                        t.span,
                        format!(
                            "`#group_begin`: expected the 16 numbers of the group matrix, found `{}`",
                            t.text
                        ),
                    )
                    .with_note(format!(
                        "`#translate`, `#rotate` and `#scale` belong to {} files; this file says {}",
                        Version::Fall2005.tag(),
                        Version::Fall2002.tag()
                    )));
                }
            }
        }
        let mut a = [0.0; 16];
        for v in &mut a {
            *v = self.number("the 16 numbers of the group matrix, row by row")?;
        }
        Ok(DMat4::from_cols_array(&a).transpose())
    }

    /// `#translate`, `#rotate`, `#scale` in any number, each multiplied on
    /// the right of the transform so far.
    fn transform_list(&mut self) -> Result<DMat4> {
        let group = self.current;
        let group_span = self.current_span;
        let mut m = DMat4::IDENTITY;
        while let Some(t) = self.lex.peek() {
            if !t.text.starts_with('#') {
                let e = Diagnostic::error(
                    t.span,
                    format!("`#group_begin`: unrecognized transform `{}`", t.text),
                );
                return Err(if parse_number(t.text).is_some() {
                    e.with_note(format!(
                        "{} groups use `#translate`, `#rotate` and `#scale`, not a 16-number matrix (that is {})",
                        Version::Fall2005.tag(),
                        Version::Fall2002.tag()
                    ))
                } else {
                    e
                });
            }
            let directive = match classify(t.text) {
                Some((k, _)) => k.directive,
                None => break,
            };
            let step = match directive {
                Directive::Translate | Directive::Rotate | Directive::Scale => {
                    self.lex.next();
                    self.take_directive(t);
                    self.transform_step(directive)?
                }
                _ => break,
            };
            m *= step;
        }
        self.current = group;
        self.current_span = group_span;
        Ok(m)
    }

    fn transform_step(&mut self, directive: Directive) -> Result<DMat4> {
        Ok(match directive {
            Directive::Translate => DMat4::from_translation(self.vec3("the translation")?),
            Directive::Scale => DMat4::from_scale(self.vec3("the scale factors")?),
            _ => {
                let degrees = self.number("the rotation angle in degrees")?;
                let axis = self.direction("the rotation axis")?;
                DMat4::from_axis_angle(axis.normalize(), degrees.to_radians())
            }
        })
    }

    // -- shapes -------------------------------------------------------------

    /// The common flags of a shape: its material reference and whether it
    /// reads texture coordinates (`-t`, or a non-zero bump scale `-u`).
    fn shape_material(&mut self, flags: &Flags<'t>) -> (u32, bool) {
        let textured = flags.is_set(2);
        let bumped = flags.number(3).is_some_and(|s| s != 0.0);
        if bumped {
            if let Some(span) = flags.span(3) {
                self.warn_bump_once(span);
            }
        }
        let (name, span) = flags.text(1).unwrap_or(("", self.current_span));
        (
            self.materials.reference(name, span, textured),
            textured || bumped,
        )
    }

    fn shape(&mut self, directive: Directive, origin: Span) -> Result<Node> {
        let capped_kind = matches!(directive, Directive::Cylinder | Directive::Cone);
        let flags = if capped_kind {
            self.flags(&CAPPED_SHAPE_FLAGS)?
        } else {
            self.flags(&SHAPE_FLAGS)?
        };
        let (material, _) = self.shape_material(&flags);
        let capped = capped_kind && flags.is_set(4);
        let center = self.vec3("the centre")?;
        let shape = match directive {
            Directive::Sphere => Shape::Sphere {
                center,
                radius: self.number("the radius")?.abs(),
            },
            Directive::Box => Shape::Box {
                center,
                size: self.vec3("the sizes")?.abs(),
            },
            Directive::Cylinder => {
                let radius = self.number("the radius")?.abs();
                let length = self.number("the length")?;
                Shape::Cone {
                    base: center,
                    base_radius: radius,
                    apex: center + DVec3::Z * length,
                    apex_radius: radius,
                    capped,
                }
            }
            Directive::Cone => {
                let radius = self.number("the base radius")?.abs();
                let height = self.number("the height")?;
                Shape::Cone {
                    base: center,
                    base_radius: radius,
                    apex: center + DVec3::Z * height,
                    apex_radius: 0.0,
                    capped,
                }
            }
            _ => Shape::Torus {
                center,
                axis: DVec3::Z,
                ring_radius: self.number("the major radius")?.abs(),
                tube_radius: self.number("the minor radius")?.abs(),
            },
        };
        Ok(Node::Shape {
            shape,
            material,
            origin: Some(origin),
        })
    }

    /// Reads a `#triangle` into the file's vertex pool; `None` (counted for
    /// one warning) when it has no area.
    fn triangle(&mut self) -> Result<Option<Tri>> {
        let span = self.current_span;
        let flags = self.flags(&SHAPE_FLAGS)?;
        let (material, with_uv) = self.shape_material(&flags);
        let mut p = [Vec3::ZERO; 3];
        let mut uv = [Vec2::ZERO; 3];
        for i in 0..3 {
            p[i] = self.vec3_f32("a vertex position")?;
            if with_uv {
                uv[i] = Vec2::new(
                    self.number_f32("a texture coordinate")?,
                    self.number_f32("a texture coordinate")?,
                );
            }
        }
        if zero_area_in_f32(p[0], p[1], p[2]) {
            self.degenerate.add(span);
            return Ok(None);
        }
        let (_, mesh) = self.mesh.mesh_mut(self.ctx);
        let first = mesh.positions.len();
        let last = u32::try_from(first + 2).map_err(|_| {
            Diagnostic::error(span, "more than 4 billion triangle vertices in one file")
        })?;
        let v0 = last - 2;
        if with_uv && mesh.uvs.len() < first {
            mesh.uvs.resize(first, Vec2::ZERO);
        }
        mesh.positions.extend_from_slice(&p);
        if with_uv || !mesh.uvs.is_empty() {
            mesh.uvs.extend_from_slice(&uv);
        }
        Ok(Some(Tri {
            v: [v0, v0 + 1, v0 + 2],
            material,
        }))
    }

    /// Stores the vertex pool and reports the dropped triangles.
    fn finish_mesh(&mut self) {
        if let Some((n, span)) = self.degenerate.report() {
            self.ctx.warn(
                span,
                format!(
                    "{n} triangle(s) with zero area in this file are dropped (this is the first)"
                ),
            );
        }
        std::mem::take(&mut self.mesh).store(self.ctx, Capacity::Keep);
    }

    // -- linking ------------------------------------------------------------

    /// Turns items into nodes, linking material, macro and include names.
    /// `depth` is the number of groups around `items` in the final tree.
    fn build(&mut self, items: Vec<Item<'t>>, depth: usize) -> Result<Built> {
        let mut built = Built {
            nodes: Vec::with_capacity(items.len()),
            weight: 0,
            depth: 0,
        };
        for item in items {
            let (node, weight, below) = match item {
                Item::Node(mut node) => {
                    self.materials.link(&mut self.ctx.scene, &mut node)?;
                    let weight = node_weight(&node);
                    (node, weight, 0)
                }
                Item::Group {
                    transform,
                    span,
                    children,
                } => {
                    check_nesting(depth + 1, span)?;
                    let inner = self.build(children, depth + 1)?;
                    let node = Node::Group {
                        transform: Transform::Static(transform),
                        children: inner.nodes,
                    };
                    (node, inner.weight + 1, inner.depth + 1)
                }
                Item::RayfileInstance { name, span } => {
                    (Node::Instance(self.subscene(name, span)?), 1, 0)
                }
                Item::MacroInstance { name, span } => {
                    let (nodes, weight, below) = self.instance_macro(name, span, depth)?;
                    (Node::group(nodes), weight + 1, below + 1)
                }
            };
            built.weight = built.weight.saturating_add(weight);
            built.depth = built.depth.max(below);
            built.nodes.push(node);
        }
        Ok(built)
    }

    fn subscene(&self, name: &str, span: Span) -> Result<SubsceneId> {
        match self.includes.get(name) {
            Some(&id) => Ok(id),
            None => Err(Diagnostic::error(
                span,
                format!("`#rayfile_instance`: no `#rayfile_include -n {name}` in this file"),
            )),
        }
    }

    /// A copy of a macro's nodes, building the macro on its first use.
    fn instance_macro(
        &mut self,
        name: &str,
        span: Span,
        depth: usize,
    ) -> Result<(Vec<Node>, usize, usize)> {
        let Some(state) = self.macros.get_mut(name) else {
            return Err(Diagnostic::error(
                span,
                format!("`#macro_instance`: no `#macro_begin -n {name}` in this file"),
            ));
        };
        let built = match std::mem::replace(state, MacroState::Building) {
            MacroState::Built(b) => b,
            MacroState::Building => {
                return Err(Diagnostic::error(
                    span,
                    format!("macro `{name}` instances itself (directly or through other macros)"),
                ))
            }
            MacroState::Unbuilt(items) => {
                check_nesting(depth + 1, span)?;
                self.build(items, depth + 1)?
            }
        };
        let result = if depth + 1 + built.depth > MAX_NESTING {
            Err(nesting_error(span))
        } else {
            self.macro_nodes = self.macro_nodes.saturating_add(built.weight);
            if self.macro_nodes > MAX_MACRO_NODES {
                Err(Diagnostic::error(
                    span,
                    format!("macro instances copy more than {MAX_MACRO_NODES} nodes in this file"),
                ))
            } else {
                Ok((built.nodes.clone(), built.weight, built.depth))
            }
        };
        if let Some(state) = self.macros.get_mut(name) {
            *state = MacroState::Built(built);
        }
        result
    }
}

/// The number C's `atof` reads from the start of `text` and how many bytes
/// it used, when `text` starts with one (`1s.0` -> 1, `0.5,` -> 0.5).
fn leading_number(text: &str) -> Option<(f64, usize)> {
    let b = text.as_bytes();
    let digits = |from: usize| from + b[from..].iter().take_while(|c| c.is_ascii_digit()).count();
    let mut end = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let int_end = digits(end);
    let mut mantissa = int_end > end;
    end = int_end;
    if b.get(end) == Some(&b'.') {
        let frac_end = digits(end + 1);
        mantissa |= frac_end > end + 1;
        end = frac_end;
    }
    if !mantissa {
        return None;
    }
    if matches!(b.get(end), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(b.get(end + 1), Some(b'+' | b'-')));
        let exp_end = digits(end + 1 + sign);
        if exp_end > end + 1 + sign {
            end = exp_end;
        }
    }
    parse_number(&text[..end]).map(|v| (v, end))
}

fn node_weight(node: &Node) -> usize {
    match node {
        Node::Triangles { tris, .. } => 1 + tris.len(),
        _ => 1,
    }
}

fn check_nesting(depth: usize, span: Span) -> Result<()> {
    if depth > MAX_NESTING {
        Err(nesting_error(span))
    } else {
        Ok(())
    }
}

fn nesting_error(span: Span) -> Diagnostic {
    Diagnostic::error(
        span,
        format!("groups and macro instances nested more than {MAX_NESTING} deep"),
    )
}

/// SPEC section 1: a view direction, an up vector not parallel to it, and
/// an angle that gives a finite view.
fn check_camera(
    direction: DVec3,
    up: DVec3,
    degrees: f64,
    span: Span,
    up_span: Span,
    angle_span: Span,
) -> Result<()> {
    if direction == DVec3::ZERO {
        return Err(Diagnostic::error(
            span,
            "`#camera`: the view direction is the zero vector",
        ));
    }
    if up_is_parallel(direction.normalize(), up) {
        return Err(Diagnostic::error(
            up_span,
            "`#camera`: the up vector is zero or parallel to the view direction",
        ));
    }
    if !(degrees > 0.0 && degrees < 90.0) {
        return Err(Diagnostic::error(
            angle_span,
            format!("`#camera`: half-height angle {degrees} degrees is not between 0 and 90"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostics::Severity;
    use crate::reader::{load, load_source, LoadOptions, Loaded};
    use crate::scene::{MaterialId, Scene};
    use crate::test_util::temp_dir;
    use std::f64::consts::PI;
    use std::path::Path;

    const V02: &str = "#version HMCCS155FALL2002\n";
    const V05: &str = "#version HMCCS155FALL2005\n";
    const MAT: &str = "#material -n m -- 0 0 0  1 1 1  0 0 0  0 0 0  0 0 1\n";

    fn load_text(text: &str) -> Loaded {
        load_source(
            Path::new("/nonexistent-prism-test/scene.ray"),
            text.as_bytes().to_vec(),
            &LoadOptions::default(),
        )
    }

    fn warnings(l: &Loaded) -> Vec<String> {
        l.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Warning)
            .map(|d| d.message.clone())
            .collect()
    }

    /// The scene and its warnings; panics with the rendered error.
    fn scene(text: &str) -> (Scene, Vec<String>) {
        let l = load_text(text);
        let w = warnings(&l);
        match l.result {
            Ok(s) => (s, w),
            Err(e) => panic!("{}", l.sources.render(&e)),
        }
    }

    /// The error's message, the text under its span and its line.
    fn error(text: &str) -> (String, String, usize) {
        let l = load_text(text);
        let e = l.result.as_ref().expect_err("the load should fail").clone();
        let span = e.span.expect("the error should have a span");
        let bytes = &l.sources.file(span.file).bytes;
        let under = String::from_utf8_lossy(&bytes[span.start as usize..span.end as usize]);
        (
            e.message.clone(),
            under.into_owned(),
            l.sources.line_col(span).0,
        )
    }

    fn top(s: &Scene) -> &[Node] {
        match &s.root {
            Node::Group { children, .. } => children,
            _ => panic!("root is a group"),
        }
    }

    fn shape(node: &Node) -> (&Shape, MaterialId) {
        match node {
            Node::Shape {
                shape, material, ..
            } => (shape, *material),
            other => panic!("expected a shape, found {other:?}"),
        }
    }

    fn group(node: &Node) -> (DMat4, &[Node]) {
        match node {
            Node::Group {
                transform: Transform::Static(m),
                children,
            } => (*m, children),
            other => panic!("expected a group, found {other:?}"),
        }
    }

    #[test]
    fn background_ambient_and_sphere_in_argument_order() {
        let (s, w) = scene(&format!(
            "{V02}#background 0.1 0.2 0.3\n#ambient 0.4 0.5 0.6\n{MAT}#sphere -n ball -m m -- 1 2 3 4\n#rayfile_end\n"
        ));
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(s.background, Color::new(0.1, 0.2, 0.3));
        assert_eq!(s.ambient, Color::new(0.4, 0.5, 0.6));
        let (sh, m) = shape(&top(&s)[0]);
        assert_eq!(
            *sh,
            Shape::Sphere {
                center: DVec3::new(1.0, 2.0, 3.0),
                radius: 4.0
            }
        );
        assert_eq!(s.materials[m as usize].name, "m");
    }

    #[test]
    fn camera_angle_is_converted_from_degrees() {
        let (s, _) = scene(&format!("{V02}#camera 1 2 10  0 0 -1  0 1 0  30\n"));
        let c = s.camera.unwrap();
        assert_eq!(c.position, DVec3::new(1.0, 2.0, 10.0));
        assert_eq!(c.direction, DVec3::new(0.0, 0.0, -1.0));
        assert_eq!(c.up, DVec3::new(0.0, 1.0, 0.0));
        assert!((c.half_angle - 0.5235987755982988).abs() < 1e-12);
    }

    #[test]
    fn a_second_camera_replaces_the_first_with_a_warning() {
        let (s, w) = scene(&format!(
            "{V02}#camera 0 0 0  0 0 -1  0 1 0  30\n#camera 5 5 5  0 0 -1  0 1 0  45\n"
        ));
        let c = s.camera.unwrap();
        assert_eq!(c.position, DVec3::splat(5.0));
        assert!((c.half_angle - PI / 4.0).abs() < 1e-12);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("replaces the one on line 2"), "{w:?}");
    }

    #[test]
    fn bad_cameras_are_errors_at_the_right_numbers() {
        let (msg, under, _) = error(&format!("{V02}#camera 0 0 0  0 1 0  0 2 0  30\n"));
        assert!(msg.contains("parallel"), "{msg}");
        assert_eq!(under, "0 2 0");
        let (msg, under, _) = error(&format!("{V02}#camera 0 0 0  0 0 -1  0 1 0  90\n"));
        assert!(msg.contains("between 0 and 90"), "{msg}");
        assert_eq!(under, "90");
    }

    #[test]
    fn directional_light_colour_then_direction() {
        let (s, _) = scene(&format!("{V02}#light_dir -n sun -- 1 0.5 0.25  0 -1 0\n"));
        let l = &s.lights[0];
        assert_eq!(l.name.as_deref(), Some("sun"));
        assert_eq!(l.diffuse, Color::new(1.0, 0.5, 0.25));
        assert_eq!(l.specular, l.diffuse);
        assert_eq!(l.ambient, Color::ZERO);
        assert_eq!(
            l.kind,
            LightKind::Directional {
                direction: DVec3::new(0.0, -1.0, 0.0)
            }
        );
    }

    #[test]
    fn point_light_attenuation_is_clamped_like_the_reference() {
        let (s, _) = scene(&format!(
            "{V02}#light_point -- 1 1 1  1 2 3  0.5 -2 0.1\n#light_point -n p -- 1 1 1  0 0 0  -1 0 -3\n"
        ));
        assert_eq!(
            s.lights[0].kind,
            LightKind::Point {
                position: DVec3::new(1.0, 2.0, 3.0),
                attenuation: Attenuation {
                    constant: 0.5,
                    linear: 0.0,
                    quadratic: 0.1
                }
            }
        );
        assert_eq!(s.lights[0].name, None);
        match s.lights[1].kind {
            LightKind::Point { attenuation, .. } => assert_eq!(attenuation, Attenuation::NONE),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn spot_light_cutoff_is_in_degrees() {
        let (s, _) = scene(&format!(
            "{V02}#light_spot -n s -- 1 0.9 0.8  0 5 0  0 -2 0  1 0.1 0.01  30 2\n"
        ));
        match s.lights[0].kind {
            LightKind::Spot {
                position,
                direction,
                attenuation,
                cutoff,
                dropoff,
            } => {
                assert_eq!(position, DVec3::new(0.0, 5.0, 0.0));
                assert_eq!(direction, DVec3::new(0.0, -2.0, 0.0));
                assert_eq!(
                    attenuation,
                    Attenuation {
                        constant: 1.0,
                        linear: 0.1,
                        quadratic: 0.01
                    }
                );
                assert!((cutoff - 0.5235987755982988).abs() < 1e-12);
                assert_eq!(dropoff, 2.0);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(s.lights[0].diffuse, Color::new(1.0, 0.9, 0.8));
    }

    #[test]
    fn material_numbers_in_order_with_kshine_times_128() {
        let (s, w) = scene(&format!(
            "{V02}#material -n glass -- 0.1 0.2 0.3  0.4 0.5 0.6  0.7 0.8 0.9  0.01 0.02 0.03  0.5 0.25 1.5\n"
        ));
        assert!(w.is_empty(), "{w:?}");
        let m = &s.materials[0];
        assert_eq!(m.name, "glass");
        assert_eq!(m.ambient, Color::new(0.1, 0.2, 0.3));
        assert_eq!(m.diffuse, Color::new(0.4, 0.5, 0.6));
        assert_eq!(m.specular, Color::new(0.7, 0.8, 0.9));
        assert_eq!(m.emissive, Color::new(0.01, 0.02, 0.03));
        assert_eq!(m.shininess, 64.0);
        assert_eq!(m.transmission, Color::splat(0.25));
        assert_eq!(m.ior, 1.5);
        assert_eq!(m.texture, None);
    }

    #[test]
    fn kshine_is_clamped_and_refind_below_one_reset_with_warnings() {
        let (s, w) = scene(&format!(
            "{V02}#material -n a -- 0 0 0 0 0 0 0 0 0 0 0 0  2 0 0.5\n#material -n b -- 0 0 0 0 0 0 0 0 0 0 0 0  -1 0 1\n"
        ));
        assert_eq!(s.materials[0].shininess, 128.0);
        assert_eq!(s.materials[0].ior, 1.0);
        assert_eq!(s.materials[1].shininess, 0.0);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("kshine 2"));
        assert!(w[1].contains("refraction 0.5"));
        assert!(w[2].contains("kshine -1"));
    }

    #[test]
    fn materials_link_after_the_file_and_the_last_definition_wins() {
        let (s, w) = scene(&format!(
            "{V02}#sphere -m m -- 0 0 0 1\n#material -n m -- 0 0 0  1 0 0  0 0 0  0 0 0  0 0 1\n#material -n m -- 0 0 0  0 1 0  0 0 0  0 0 0  0 0 1\n#sphere -m m -- 0 0 0 2\n"
        ));
        for node in top(&s) {
            let (_, m) = shape(node);
            assert_eq!(s.materials[m as usize].diffuse, Color::new(0.0, 1.0, 0.0));
        }
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("defined again (first on line 3)"), "{w:?}");
    }

    #[test]
    fn unknown_material_is_an_error_at_the_shape_m_value() {
        let (msg, under, line) = error(&format!("{V02}{MAT}#sphere -m nope -- 0 0 0 1\n"));
        assert_eq!(msg, "unknown material `nope`");
        assert_eq!(under, "nope");
        assert_eq!(line, 3);
    }

    #[test]
    fn triangles_go_into_the_file_mesh_in_order() {
        let (s, w) = scene(&format!(
            "{V02}{MAT}#triangle -m m -- 0 0 0  1 0 0  0 1 0\n#sphere -m m -- 0 0 0 1\n#triangle -m m -t -- 0 0 1 0.5 0.25  1 0 1 1 0  0 1 1 0 1\n"
        ));
        assert!(w.is_empty(), "{w:?}");
        let nodes = top(&s);
        assert_eq!(nodes.len(), 2, "one triangle node and the sphere");
        let Node::Triangles { mesh, tris, .. } = &nodes[0] else {
            panic!("{:?}", nodes[0])
        };
        assert_eq!(tris.len(), 2);
        assert_eq!(tris[0].v, [0, 1, 2]);
        assert_eq!(tris[1].v, [3, 4, 5]);
        let mesh = &s.meshes[*mesh as usize];
        assert_eq!(mesh.positions[1], Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(mesh.positions[5], Vec3::new(0.0, 1.0, 1.0));
        assert!(mesh.normals.is_empty());
        assert_eq!(mesh.uvs.len(), 6);
        assert_eq!(mesh.uvs[0], Vec2::ZERO);
        assert_eq!(mesh.uvs[3], Vec2::new(0.5, 0.25));
        assert_eq!(mesh.uvs[5], Vec2::new(0.0, 1.0));
        // ng = (v1 - v0) x (v2 - v0) = +z for the first triangle.
        let p = &mesh.positions;
        assert_eq!((p[1] - p[0]).cross(p[2] - p[0]), Vec3::Z);
    }

    #[test]
    fn degenerate_triangles_are_dropped_with_one_warning() {
        let (s, w) = scene(&format!(
            "{V02}{MAT}#triangle -m m -- 0 0 0  1 1 1  2 2 2\n#triangle -m m -- 0 0 0  1 0 0  0 1 0\n#triangle -m m -- 1 1 1  1 1 1  0 0 0\n"
        ));
        assert_eq!(
            w,
            ["2 triangle(s) with zero area in this file are dropped (this is the first)"]
        );
        let Node::Triangles { tris, mesh, .. } = &top(&s)[0] else {
            panic!()
        };
        assert_eq!(tris.len(), 1);
        assert_eq!(s.meshes[*mesh as usize].positions.len(), 3);
    }

    #[test]
    fn box_cylinder_cone_and_torus_geometry() {
        let (s, _) = scene(&format!(
            "{V02}{MAT}#box -m m -- 1 2 3  -2 4 6\n#cylinder -m m -- 0 0 1  2 5\n#cylinder -m m -c -- 0 0 0  1 1\n#cone -m m -c -- 1 1 1  3 4\n#torus -m m -- 0 1 0  5 1\n"
        ));
        let shapes: Vec<&Shape> = top(&s).iter().map(|n| shape(n).0).collect();
        assert_eq!(
            *shapes[0],
            Shape::Box {
                center: DVec3::new(1.0, 2.0, 3.0),
                size: DVec3::new(2.0, 4.0, 6.0)
            }
        );
        assert_eq!(
            *shapes[1],
            Shape::Cone {
                base: DVec3::new(0.0, 0.0, 1.0),
                base_radius: 2.0,
                apex: DVec3::new(0.0, 0.0, 6.0),
                apex_radius: 2.0,
                capped: false
            }
        );
        assert!(matches!(shapes[2], Shape::Cone { capped: true, .. }));
        assert_eq!(
            *shapes[3],
            Shape::Cone {
                base: DVec3::ONE,
                base_radius: 3.0,
                apex: DVec3::new(1.0, 1.0, 5.0),
                apex_radius: 0.0,
                capped: true
            }
        );
        assert_eq!(
            *shapes[4],
            Shape::Torus {
                center: DVec3::new(0.0, 1.0, 0.0),
                axis: DVec3::Z,
                ring_radius: 5.0,
                tube_radius: 1.0
            }
        );
    }

    #[test]
    fn row_major_2002_matrix_equals_the_2005_transform_list() {
        let body = "#sphere -m m -- 0 0 0 1\n#group_end\n";
        let (a, _) = scene(&format!(
            "{V02}{MAT}#group_begin -n g --\n 0 -2 0 1\n 2 0 0 2\n 0 0 2 3\n 0 0 0 1\n{body}"
        ));
        let (b, _) = scene(&format!(
            "{V05}{MAT}#group_begin -n g --\n#translate 1 2 3\n#rotate 90 0 0 5\n#scale 2 2 2\n{body}"
        ));
        let (ma, _) = group(&top(&a)[0]);
        let (mb, children) = group(&top(&b)[0]);
        assert_eq!(children.len(), 1);
        assert!(ma.abs_diff_eq(mb, 1e-12), "{ma:?} vs {mb:?}");
        // The scale applies first, then the rotation, then the translation.
        let p = mb.transform_point3(DVec3::X);
        assert!(p.abs_diff_eq(DVec3::new(1.0, 4.0, 3.0), 1e-12), "{p:?}");
    }

    #[test]
    fn nested_groups_nest_nodes_and_an_empty_2005_list_is_identity() {
        let (s, _) = scene(&format!(
            "{V05}{MAT}#group_begin --\n#translate 0 0 1\n#group_begin -n inner --\n#sphere -m m -- 0 0 0 1\n#group_end\n#sphere -m m -- 0 0 0 2\n#group_end\n"
        ));
        let (outer, children) = group(&top(&s)[0]);
        assert_eq!(outer, DMat4::from_translation(DVec3::Z));
        let (inner, inner_children) = group(&children[0]);
        assert_eq!(inner, DMat4::IDENTITY);
        assert_eq!(inner_children.len(), 1);
        assert!(matches!(shape(&children[1]).0, Shape::Sphere { radius, .. } if *radius == 2.0));
    }

    #[test]
    fn transform_syntax_must_match_the_version() {
        let (msg, under, _) = error(&format!(
            "{V02}{MAT}#group_begin --\n#translate 1 0 0\n#group_end\n"
        ));
        assert!(msg.contains("expected the 16 numbers"), "{msg}");
        assert_eq!(under, "#translate");
        let (msg, under, _) = error(&format!("{V05}#group_begin --\n1 0 0 0\n"));
        assert!(msg.contains("unrecognized transform"), "{msg}");
        assert_eq!(under, "1");
    }

    #[test]
    fn degenerate_transforms_are_errors() {
        let (msg, _, _) = error(&format!("{V05}#group_begin --\n#scale 1 0 1\n#group_end\n"));
        assert!(msg.contains("singular"), "{msg}");
        let (msg, under, _) = error(&format!("{V05}#group_begin --\n#rotate 30 0 0 0\n"));
        assert!(msg.contains("rotation axis is the zero vector"), "{msg}");
        assert_eq!(under, "0 0 0");
    }

    #[test]
    fn includes_resolve_against_the_including_file() {
        let dir = temp_dir("include");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(
            dir.join("sub/a.ray"),
            format!("{V02}{MAT}#rayfile_include -n inner -f b.ray --\n#rayfile_instance inner\n#sphere -m m -- 0 0 0 1\n"),
        )
        .unwrap();
        std::fs::write(
            dir.join("sub/b.ray"),
            format!("{V02}{MAT}#sphere -m m -- 0 0 0 7\n"),
        )
        .unwrap();
        let top_file = dir.join("top.ray");
        std::fs::write(
            &top_file,
            format!("{V02}#rayfile_instance a\n#rayfile_include -n a -f sub/a.ray --\n"),
        )
        .unwrap();
        let l = load(&top_file, &LoadOptions::default());
        let s = match l.result {
            Ok(s) => s,
            Err(e) => panic!("{}", l.sources.render(&e)),
        };
        assert_eq!(s.subscenes.len(), 2);
        let Node::Instance(a) = top(&s)[0] else {
            panic!("{:?}", top(&s)[0])
        };
        let sub_a = &s.subscenes[a as usize];
        assert!(sub_a.path.ends_with("sub/a.ray"));
        let (_, a_children) = group(&sub_a.root);
        let Node::Instance(b) = a_children[0] else {
            panic!()
        };
        assert!(s.subscenes[b as usize].path.ends_with("sub/b.ray"));
        let (_, b_children) = group(&s.subscenes[b as usize].root);
        assert!(matches!(shape(&b_children[0]).0, Shape::Sphere { radius, .. } if *radius == 7.0));
    }

    #[test]
    fn unknown_rayfile_instance_is_an_error_at_its_name() {
        let (msg, under, line) = error(&format!("{V02}\n#rayfile_instance ghost\n"));
        assert!(msg.contains("no `#rayfile_include -n ghost`"), "{msg}");
        assert_eq!(under, "ghost");
        assert_eq!(line, 3);
    }

    #[test]
    fn unknown_flags_warn_and_bad_flags_are_errors() {
        let (s, w) = scene(&format!("{V02}{MAT}#sphere -m m -q -- 0 0 0 1\n"));
        assert_eq!(top(&s).len(), 1);
        assert_eq!(w, ["unknown flag `-q` of `#sphere` is ignored"]);

        let (msg, under, _) = error(&format!("{V02}{MAT}#sphere -m m -m m -- 0 0 0 1\n"));
        assert_eq!(msg, "`#sphere`: duplicate flag `-m`");
        assert_eq!(under, "-m");

        let (msg, under, _) = error(&format!("{V02}#sphere -n s -- 0 0 0 1\n"));
        assert_eq!(msg, "`#sphere` needs the flag `-m`");
        assert_eq!(under, "#sphere");

        let (msg, under, _) = error(&format!(
            "{V02}#material -- 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1\n"
        ));
        assert_eq!(msg, "`#material` needs the flag `-n`");
        assert_eq!(under, "#material");

        let (msg, under, _) = error(&format!("{V02}#light_dir 1 1 1  0 -1 0\n"));
        assert!(msg.contains("unexpected `1` among the flags"), "{msg}");
        assert_eq!(under, "1");

        let (msg, _, _) = error(&format!("{V02}#light_point -n"));
        assert!(msg.contains("unexpected end of file"), "{msg}");

        let (msg, under, _) = error(&format!("{V02}{MAT}#box -m m -u -- 0 0 0 1 1 1\n"));
        assert!(msg.contains("value of flag `-u`"), "{msg}");
        assert_eq!(under, "--");
    }

    #[test]
    fn comments_are_skipped_anywhere_and_nesting_is_warned() {
        let (s, w) = scene(&format!(
            "// header\n{V02}{MAT}#sphere /* a */ -m m -- 1 // x\n 2 /* y\n z */ 3 4 // r\n#rayfile_end // done\n/* trailing */\n"
        ));
        assert!(w.is_empty(), "{w:?}");
        assert!(
            matches!(shape(&top(&s)[0]).0, Shape::Sphere { center, radius } if *center == DVec3::new(1.0, 2.0, 3.0) && *radius == 4.0)
        );

        let l = load_text(&format!(
            "{V02}/* outer /* inner */\n#background 1 1 1\n/* open"
        ));
        assert!(l.result.is_ok());
        let w = warnings(&l);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].starts_with("`/*` inside a block comment"));
        assert!(w[1].starts_with("block comment not closed"));
    }

    #[test]
    fn directive_names_match_by_prefix_like_strncmp() {
        assert_eq!(
            classify("#camera").map(|(k, e)| (k.directive, e)),
            Some((Directive::Camera, true))
        );
        assert_eq!(
            classify("#camer").map(|(k, e)| (k.directive, e)),
            Some((Directive::Camera, false))
        );
        assert_eq!(
            classify("#cameraman").map(|(k, e)| (k.directive, e)),
            Some((Directive::Camera, false))
        );
        assert!(classify("#came").is_none());
        assert_eq!(
            classify("#backgroun").map(|(k, _)| k.directive),
            Some(Directive::Background)
        );
        assert_eq!(classify("#light_poi").map(|(k, _)| k.directive), None);
        assert_eq!(
            classify("#conehead").map(|(k, _)| k.directive),
            Some(Directive::Cone)
        );
        assert!(classify("#rayfile_includes").is_none());
        assert_eq!(
            classify("#rayfile_instanceX").map(|(k, e)| (k.directive, e)),
            Some((Directive::RayfileInstance, false))
        );
        assert_eq!(
            classify("#rayfile_endless").map(|(k, _)| k.directive),
            Some(Directive::RayfileEnd)
        );

        let (s, w) = scene(&format!("{V02}#camer 0 0 0  0 0 -1  0 1 0  30\n"));
        assert!(s.camera.is_some());
        assert_eq!(w.len(), 1);
        assert!(w[0].starts_with("`#camer` is read as `#camera`"), "{w:?}");

        let (msg, under, _) = error(&format!("{V02}#came 0 0 0\n"));
        assert_eq!(msg, "unknown directive `#came`");
        assert_eq!(under, "#came");
    }

    #[test]
    fn version_is_required_and_checked() {
        let (msg, under, _) = error("#version HMCCS155FALL2003\n");
        assert_eq!(msg, "unrecognized file type `HMCCS155FALL2003`");
        assert_eq!(under, "HMCCS155FALL2003");

        let (s, w) = scene(&format!("junk tokens\n{V05}#background 1 0 0\n"));
        assert_eq!(s.background, Color::X);
        assert_eq!(
            w,
            ["2 token(s) before `#version` are ignored, as the reference reader does"]
        );
    }

    #[test]
    fn reading_stops_at_rayfile_end() {
        let (s, w) = scene(&format!(
            "{V02}#background 1 0 0\n#rayfile_end\n#background 0 1 0\nmore words\n"
        ));
        assert_eq!(s.background, Color::X);
        assert_eq!(w, ["text after `#rayfile_end` is ignored"]);
        let (_, w) = scene(&format!(
            "{V02}#rayfile_end\n// only a comment\n/* and another */\n"
        ));
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn stray_tokens_and_misplaced_directives_are_errors() {
        let (msg, under, line) = error(&format!("{V02}{MAT}#sphere -m m -- 0 0 0 1 2\n"));
        assert_eq!(msg, "unexpected `2`: expected a directive (`#...`)");
        assert_eq!((under.as_str(), line), ("2", 3));

        let (msg, under, _) = error(&format!(
            "{V02}#group_begin --\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n{MAT}#group_end\n"
        ));
        assert!(msg.contains("not allowed inside a group"), "{msg}");
        assert_eq!(under, "#material");

        let (msg, _, _) = error(&format!("{V02}#group_end\n"));
        assert_eq!(msg, "`#group_end` without a matching `#group_begin`");

        let (msg, _, _) = error(&format!(
            "{V05}#macro_begin -n a --\n#group_begin --\n#macro_end\n"
        ));
        assert_eq!(
            msg,
            "`#macro_end` while the `#group_begin` on line 3 is still open (it needs `#group_end` first)"
        );

        let (msg, _, _) = error(&format!("{V05}#translate 1 2 3\n"));
        assert!(
            msg.contains("only allowed right after the flags of `#group_begin`"),
            "{msg}"
        );
    }

    #[test]
    fn a_group_left_open_at_the_end_is_kept_with_a_warning() {
        let (s, w) = scene(&format!(
            "{V05}{MAT}#group_begin --\n#sphere -m m -- 0 0 0 1\n"
        ));
        let (_, children) = group(&top(&s)[0]);
        assert_eq!(children.len(), 1);
        assert_eq!(
            w,
            ["`#group_begin` without `#group_end`: the group ends at the end of the file"]
        );
    }

    #[test]
    fn deep_nesting_is_a_clear_error_not_a_crash() {
        let mut text = format!("{V05}{MAT}");
        for _ in 0..10_000 {
            text.push_str("#group_begin --\n");
        }
        let (msg, _, line) = error(&text);
        assert_eq!(msg, format!("groups nested more than {MAX_NESTING} deep"));
        assert_eq!(line, 3 + MAX_NESTING);
    }

    #[test]
    fn macros_are_copied_at_each_instance_even_before_their_definition() {
        let (s, _) = scene(&format!(
            "{V05}{MAT}#macro_instance pair\n#group_begin --\n#translate 5 0 0\n#macro_instance pair\n#group_end\n#macro_begin -n pair --\n#sphere -m m -- 0 0 0 1\n#triangle -m m -- 0 0 0 1 0 0 0 1 0\n#macro_end\n"
        ));
        let nodes = top(&s);
        assert_eq!(nodes.len(), 2);
        let (m, first) = group(&nodes[0]);
        assert_eq!(m, DMat4::IDENTITY);
        assert_eq!(first.len(), 2);
        let (_, translated) = group(&nodes[1]);
        let (_, second) = group(&translated[0]);
        assert_eq!(first, second);
        assert!(matches!(&second[1], Node::Triangles { tris, .. } if tris.len() == 1));
    }

    #[test]
    fn macro_errors_name_the_instance() {
        let (msg, under, _) = error(&format!("{V05}#macro_instance nothing\n"));
        assert!(msg.contains("no `#macro_begin -n nothing`"), "{msg}");
        assert_eq!(under, "nothing");

        let (msg, under, _) = error(&format!(
            "{V05}#macro_begin -n a --\n#macro_instance b\n#macro_end\n#macro_begin -n b --\n#macro_instance a\n#macro_end\n#macro_instance a\n"
        ));
        assert!(msg.contains("instances itself"), "{msg}");
        assert_eq!(under, "a");
    }

    #[test]
    fn exponential_macro_expansion_is_refused_quickly() {
        let mut text =
            format!("{V05}{MAT}#macro_begin -n m0 --\n#sphere -m m -- 0 0 0 1\n#macro_end\n");
        for i in 1..40 {
            let p = i - 1;
            text.push_str(&format!(
                "#macro_begin -n m{i} --\n#macro_instance m{p}\n#macro_instance m{p}\n#macro_end\n"
            ));
        }
        text.push_str("#macro_instance m39\n");
        let (msg, _, _) = error(&text);
        assert!(msg.contains("copy more than"), "{msg}");
    }

    #[test]
    fn shapes_without_t_get_an_untextured_copy_of_a_textured_material() {
        let (s, w) = scene(&format!(
            "{V02}#material -n tex -t missing.bmp -- 0 0 0 1 1 1 0 0 0 0 0 0 0 0 1\n#sphere -m tex -t -- 0 0 0 1\n#sphere -m tex -- 0 0 0 2\n#sphere -m tex -- 0 0 0 3\n"
        ));
        assert_eq!(
            w,
            ["texture `missing.bmp` not found; the material renders untextured"]
        );
        let ids: Vec<MaterialId> = top(&s).iter().map(|n| shape(n).1).collect();
        assert!(s.materials[ids[0] as usize].texture.is_some());
        assert_eq!(s.materials[ids[1] as usize].texture, None);
        assert_eq!(ids[1], ids[2]);
        assert_eq!(s.materials[ids[1] as usize].name, "tex");
    }

    #[test]
    fn bump_maps_and_perlin_noise_warn_once_per_file() {
        let (_, w) = scene(&format!(
            "{V02}#material -n a -u b.bmp -p -po 4 -pp 0.3 -- 0 0 0 1 1 1 0 0 0 0 0 0 0 0 1\n#material -n b -u c.bmp -- 0 0 0 1 1 1 0 0 0 0 0 0 0 0 1\n#sphere -m a -u 2 -- 0 0 0 1\n"
        ));
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].starts_with("bump maps"));
        assert!(w[1].starts_with("Perlin noise"));
    }

    #[test]
    fn numbers_with_trailing_garbage_read_like_atof() {
        assert_eq!(leading_number("1s.0"), Some((1.0, 1)));
        assert_eq!(leading_number("-.5e2x"), Some((-50.0, 5)));
        assert_eq!(leading_number("2e+"), Some((2.0, 1)));
        assert_eq!(leading_number("x1"), None);
        assert_eq!(leading_number("-."), None);
        let (s, w) = scene(&format!("{V02}#background 0.5, 1 0\n"));
        assert_eq!(s.background, Color::new(0.5, 1.0, 0.0));
        assert_eq!(
            w,
            ["`0.5,` is read as 0.5 (the reference's `atof` ignores the trailing `,`)"]
        );
        let (msg, under, _) = error(&format!("{V02}#background 1 1\n#sphere"));
        assert_eq!(
            msg,
            "`#background`: expected the background colour (a number), found `#sphere`"
        );
        assert_eq!(under, "#sphere");
    }

    #[cfg(not(target_os = "wasi"))]
    const VOCABULARY: &[&str] = &[
        "#background",
        "#ambient",
        "#camera",
        "#light_dir",
        "#light_point",
        "#light_spot",
        "#material",
        "#sphere",
        "#triangle",
        "#box",
        "#cylinder",
        "#cone",
        "#torus",
        "#group_begin",
        "#group_end",
        "#translate",
        "#rotate",
        "#scale",
        "#macro_begin",
        "#macro_end",
        "#macro_instance",
        "#rayfile_instance",
        "#rayfile_include",
        "#rayfile_end",
        "#camer",
        "#version",
        "-n",
        "-m",
        "-t",
        "-u",
        "-c",
        "-p",
        "-po",
        "-f",
        "--",
        "-x",
        "m",
        "a",
        "0",
        "1",
        "-1",
        "0.5",
        "90",
        "1e300",
        "1e39",
        "1s.0",
        "/*",
        "*/",
        "//",
        "\n",
        "/*/",
    ];

    #[cfg(not(target_os = "wasi"))]
    proptest::proptest! {
        #[test]
        fn arbitrary_directive_soup_never_panics(
            v2005 in proptest::bool::ANY,
            words in proptest::collection::vec(proptest::sample::select(VOCABULARY), 0..120),
        ) {
            let head = if v2005 { V05 } else { V02 };
            let text = format!("{head}{MAT}{}", words.join(" "));
            let l = load_text(&text);
            if let Err(e) = &l.result {
                proptest::prop_assert!(e.span.is_some(), "{}", e.message);
            }
        }
    }
}
