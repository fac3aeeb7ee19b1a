//! The PLY header: `ply`, `format`, `element` and `property` lines up to
//! `end_header`.

use crate::diagnostics::{Diagnostic, FileId, Span};

/// A scalar type of the PLY header, under either of its names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PropertyType {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
pub struct Property {
    pub name: String,
    pub ty: PropertyType,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Element {
    pub name: String,
    pub count: u64,
    pub properties: Vec<Property>,
    pub span: Span,
}

impl Element {
    pub fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }

    /// The fewest bytes one record can take in a binary file.
    pub fn min_binary_bytes(&self) -> u64 {
        self.properties
            .iter()
            .map(|p| match p.ty {
                PropertyType::Scalar(s) => s.size() as u64,
                PropertyType::List { count, .. } => count.size() as u64,
            })
            .sum()
    }

    /// The record size when it has no lists (then every record is alike).
    pub fn fixed_binary_bytes(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.ty {
                PropertyType::Scalar(s) => Some(s.size()),
                PropertyType::List { .. } => None,
            })
            .sum()
    }
}

#[derive(Clone, Debug)]
pub struct Header {
    pub encoding: Encoding,
    pub elements: Vec<Element>,
    /// Offset of the first data byte, just after `end_header`'s line break.
    pub data_start: usize,
}

/// Header lines are short; a "header" longer than this is not one.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// Parses the header; also returns warnings (span, message).
pub fn parse(bytes: &[u8], file: FileId) -> Result<(Header, Vec<(Span, String)>), Diagnostic> {
    let mut warnings = Vec::new();
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut pos = 0;
    let mut first = true;
    loop {
        if pos >= bytes.len() || pos > MAX_HEADER_BYTES {
            return Err(Diagnostic::error(
                Span::new(file, pos.min(bytes.len()), pos.min(bytes.len())),
                "PLY header has no `end_header` line",
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |p| pos + p);
        let raw = &bytes[pos..end];
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let line_span = Span::new(file, pos, pos + raw.len());
        let next = end + 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| Diagnostic::error(line_span, "PLY header line is not text"))?;
        let mut words = line.split_ascii_whitespace();
        let keyword = words.next();
        if first {
            if line.trim() != "ply" {
                return Err(Diagnostic::error(
                    line_span,
                    "a PLY file starts with a `ply` line",
                ));
            }
            first = false;
            pos = next;
            continue;
        }
        let bad = |msg: String| Err(Diagnostic::error(line_span, msg));
        match keyword {
            None | Some("comment") | Some("obj_info") => {}
            Some("end_header") => break,
            Some("format") => {
                if encoding.is_some() {
                    return bad("second `format` line in the PLY header".into());
                }
                encoding = Some(match words.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::BinaryLittleEndian,
                    Some("binary_big_endian") => Encoding::BinaryBigEndian,
                    other => {
                        return bad(format!(
                            "unknown PLY format `{}`: expected ascii, binary_little_endian or binary_big_endian",
                            other.unwrap_or("")
                        ))
                    }
                });
                if words.next() != Some("1.0") {
                    warnings.push((
                        line_span,
                        "PLY format version is not 1.0; reading it as 1.0".into(),
                    ));
                }
            }
            Some("element") => {
                let (Some(name), Some(count)) = (words.next(), words.next()) else {
                    return bad("expected `element <name> <count>`".into());
                };
                let Ok(count) = count.parse::<u64>() else {
                    return bad(format!(
                        "element `{name}`: expected a count, found `{count}`"
                    ));
                };
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    span: line_span,
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return bad("`property` before any `element` line".into());
                };
                let property = parse_property(&mut words, line_span)?;
                element.properties.push(property);
            }
            Some(other) => return bad(format!("unknown PLY header line `{other}`")),
        }
        pos = next;
    }
    let end_line = bytes[pos..].iter().position(|&b| b == b'\n');
    let data_start = end_line.map_or(bytes.len(), |p| pos + p + 1);
    let encoding = encoding.ok_or_else(|| {
        Diagnostic::error(Span::new(file, 0, 3), "PLY header has no `format` line")
    })?;
    Ok((
        Header {
            encoding,
            elements,
            data_start,
        },
        warnings,
    ))
}

fn parse_property(
    words: &mut std::str::SplitAsciiWhitespace,
    span: Span,
) -> Result<Property, Diagnostic> {
    let bad_type = |t: &str| {
        Diagnostic::error(span, format!("unknown PLY property type `{t}`"))
            .with_note("types: char uchar short ushort int uint float double (or int8 ... float64)")
    };
    let scalar = |t: Option<&str>| {
        let t = t.unwrap_or("");
        Scalar::parse(t).ok_or_else(|| bad_type(t))
    };
    let first = words.next();
    let ty = if first == Some("list") {
        let count = scalar(words.next())?;
        let item = scalar(words.next())?;
        if !count.is_integer() {
            return Err(Diagnostic::error(
                span,
                "a list's count type must be an integer type",
            ));
        }
        PropertyType::List { count, item }
    } else {
        PropertyType::Scalar(scalar(first)?)
    };
    let name = words
        .next()
        .ok_or_else(|| Diagnostic::error(span, "`property` line without a name"))?;
    Ok(Property {
        name: name.to_string(),
        ty,
        span,
    })
}
