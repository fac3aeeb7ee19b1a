//! Line-level scans of OBJ and MTL text: tobj reports errors without a
//! position, so these find the line a diagnostic should point at. They run
//! only when something needs a position (an error, a warning), never on the
//! normal path.

use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::reader::lexer::number_problem;
use crate::reader::toolkit::degenerate::triangle_is_degenerate;
use glam::Vec3;

/// Lines with their start offsets, without the `\n` / `\r\n`.
fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let mut start = 0;
    bytes.split(|&b| b == b'\n').map(move |line| {
        let at = start;
        start += line.len() + 1;
        (at, line.strip_suffix(b"\r").unwrap_or(line))
    })
}

fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
}

/// The span of a line's text without its leading blanks.
fn line_span(file: FileId, at: usize, line: &[u8]) -> Span {
    let lead = line.iter().take_while(|b| b.is_ascii_whitespace()).count();
    Span::new(file, at + lead, at + line.len())
}

fn rest_after_keyword(line: &[u8]) -> String {
    let text = String::from_utf8_lossy(line);
    let text = text.trim();
    text.split_once(char::is_whitespace)
        .map_or(String::new(), |(_, rest)| rest.trim().to_string())
}

fn parses_as_float(w: &[u8]) -> bool {
    std::str::from_utf8(w).is_ok_and(|s| s.parse::<f32>().is_ok())
}

/// The first line whose first word is `keyword` (and whose rest is `name`,
/// if given); the file's start when there is none.
pub(super) fn keyword_line(bytes: &[u8], file: FileId, keyword: &str, name: Option<&str>) -> Span {
    lines(bytes)
        .find(|(_, line)| {
            words(line).next() == Some(keyword.as_bytes())
                && name.is_none_or(|n| rest_after_keyword(line) == n)
        })
        .map_or(Span::new(file, 0, 0), |(at, line)| {
            line_span(file, at, line)
        })
}

/// The `o` or `g` line that starts group `name`.
pub(super) fn group_line(bytes: &[u8], file: FileId, name: &str) -> Span {
    let o = keyword_line(bytes, file, "o", Some(name));
    if o.end > 0 {
        o
    } else {
        keyword_line(bytes, file, "g", Some(name))
    }
}

/// Every `usemtl` line with the name it selects.
pub(super) fn usemtl_lines(bytes: &[u8], file: FileId) -> Vec<(Span, String)> {
    lines(bytes)
        .filter(|(_, line)| words(line).next() == Some(b"usemtl".as_slice()))
        .map(|(at, line)| (line_span(file, at, line), rest_after_keyword(line)))
        .collect()
}

/// The `keyword` line inside `newmtl material`'s block of an MTL file.
pub(super) fn material_line(mtl: &[u8], file: FileId, material: &str, keyword: &str) -> Span {
    let mut inside = false;
    for (at, line) in lines(mtl) {
        match words(line).next() {
            Some(b"newmtl") => inside = rest_after_keyword(line) == material,
            Some(w) if inside && w == keyword.as_bytes() => return line_span(file, at, line),
            _ => {}
        }
    }
    Span::new(file, 0, 0)
}

/// The first MTL line tobj would refuse (or, for colours with fewer than
/// three numbers, panic on), with what is wrong with it.
pub(super) fn mtl_problem(mtl: &[u8]) -> Option<(usize, usize, String)> {
    for (at, line) in lines(mtl) {
        let mut w = words(line);
        let Some(keyword) = w.next() else { continue };
        let args: Vec<&[u8]> = w.collect();
        let problem = match keyword {
            b"Ka" | b"Kd" | b"Ks" | b"Ke" => (args.len() < 3
                || !args[..3].iter().all(|a| parses_as_float(a)))
            .then_some("expected three numbers (r g b)"),
            b"Ns" | b"Ni" | b"d" => {
                (args.is_empty() || !parses_as_float(args[0])).then_some("expected a number")
            }
            b"newmtl" if args.is_empty() => Some("expected a material name"),
            k if k.starts_with(b"map_") && args.is_empty() => Some("expected a file name"),
            _ => None,
        };
        if let Some(p) = problem {
            let k = String::from_utf8_lossy(keyword);
            return Some((at, at + line.len(), format!("`{k}`: {p}")));
        }
    }
    None
}

/// Where an MTL file goes wrong (see [`mtl_problem`]); its start otherwise.
pub(super) fn mtl_error(mtl: &[u8], file: FileId) -> Span {
    mtl_problem(mtl).map_or(Span::new(file, 0, 0), |(s, e, _)| Span::new(file, s, e))
}

/// Counts of `v`, `vt`, `vn` read so far.
#[derive(Default)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
}

/// The 0-based position a 1-based or negative (relative) OBJ index names
/// against `count` entries read so far, in range or not; `None` for an
/// empty index, `Err` for one that is not an integer.
fn index_position(text: &[u8], count: usize) -> Result<Option<i64>, ()> {
    if text.is_empty() {
        return Ok(None);
    }
    let i: i64 = std::str::from_utf8(text)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or(())?;
    Ok(Some(if i < 0 { count as i64 + i } else { i - 1 }))
}

/// Resolves an OBJ index against `count` entries read so far:
/// `usize::MAX` when it is out of range.
fn resolve_index(text: &[u8], count: usize) -> Result<Option<usize>, ()> {
    Ok(index_position(text, count)?.map(|p| {
        if (0..count as i64).contains(&p) {
            p as usize
        } else {
            usize::MAX
        }
    }))
}

/// What is wrong with one face corner `v[/vt[/vn]]`, if anything.
fn corner_problem(corner: &[u8], counts: &Counts) -> Option<String> {
    let parts: Vec<&[u8]> = corner.split(|&b| b == b'/').collect();
    let text = String::from_utf8_lossy(corner);
    if parts.len() > 3 || parts[0].is_empty() {
        return Some(format!(
            "bad face vertex `{text}`: expected v, v/vt, v//vn or v/vt/vn"
        ));
    }
    let names = [
        ("vertex", counts.v),
        ("texture coordinate", counts.vt),
        ("normal", counts.vn),
    ];
    for (part, (what, count)) in parts.iter().zip(names) {
        match resolve_index(part, count) {
            Err(()) => return Some(format!("bad face vertex `{text}`: `{}` is not an integer", String::from_utf8_lossy(part))),
            Ok(Some(usize::MAX)) => {
                return Some(format!(
                    "face index out of range in `{text}`: the file defines {count} {what}(s) up to this line"
                ))
            }
            _ => {}
        }
    }
    None
}

/// The first OBJ line with a problem tobj refuses, and what it is.
fn obj_problem(obj: &[u8]) -> Option<(usize, usize, String)> {
    let mut counts = Counts::default();
    for (at, line) in lines(obj) {
        let fail = |msg: String| Some((at, at + line.len(), msg));
        if std::str::from_utf8(line).is_err() {
            return fail("this line is not valid UTF-8 text".into());
        }
        let mut w = words(line);
        let Some(keyword) = w.next() else { continue };
        let args: Vec<&[u8]> = w.collect();
        let numbers = args.iter().take_while(|a| parses_as_float(a)).count();
        match keyword {
            b"v" => {
                counts.v += 1;
                let w_zero = args.len() == 4
                    && std::str::from_utf8(args[3])
                        .ok()
                        .and_then(|s| s.parse::<f32>().ok())
                        == Some(0.0);
                if numbers < 3
                    || !(args.len() == 3 || args.len() == 4 || args.len() == 6)
                    || numbers < args.len()
                {
                    return fail(
                        "bad `v` line: expected x y z, optionally followed by w or r g b".into(),
                    );
                }
                if w_zero {
                    return fail("bad `v` line: w is 0".into());
                }
            }
            b"vt" => {
                counts.vt += 1;
                if numbers < 2 {
                    return fail("bad `vt` line: expected u v".into());
                }
            }
            b"vn" => {
                counts.vn += 1;
                if numbers < 3 {
                    return fail("bad `vn` line: expected nx ny nz".into());
                }
            }
            b"f" | b"l" => {
                if let Some(p) = args.iter().find_map(|c| corner_problem(c, &counts)) {
                    return fail(p);
                }
            }
            b"usemtl" if args.is_empty() => return fail("`usemtl` without a material name".into()),
            _ => {}
        }
    }
    None
}

/// What one pass over an OBJ file finds before tobj reads it.
pub(super) struct Scan {
    /// A face that tobj must not see: its texture-coordinate or normal
    /// index lies before the first entry (0, or relative past the start) or
    /// past 2^32 in a file that has entries of that kind. tobj turns such
    /// an index into a huge offset whose arithmetic overflows (a panic
    /// where overflow checks are on); no reading of the file can use it.
    pub refused: Option<(Span, String)>,
    /// What tobj accepts without a word (see [`scan`]), as warnings.
    pub warnings: Vec<(Span, String)>,
}

/// One pass over the lines: the face tobj must not see ([`Scan::refused`]),
/// and what tobj accepts without a word: faces of fewer than three corners
/// (dropped), texture-coordinate or normal indices out of range (tobj's
/// attributes for them are dropped or wrong), vertex coordinates that are
/// not finite 32-bit numbers (the triangles using them are dropped). One
/// warning per kind, at its first line, with the count. Numbers are parsed
/// only where a word could be non-finite.
pub(super) fn scan(obj: &[u8], file: FileId) -> Scan {
    #[derive(Default)]
    struct Seen {
        first: Option<(Span, String)>,
        count: usize,
    }
    impl Seen {
        fn add(&mut self, span: Span, what: impl FnOnce() -> String) {
            self.count += 1;
            if self.first.is_none() {
                self.first = Some((span, what()));
            }
        }
    }
    let mut counts = Counts::default();
    let (mut short, mut index, mut nonfinite) = (Seen::default(), Seen::default(), Seen::default());
    // The first impossible texture-coordinate and normal index.
    let mut impossible: [Option<(Span, String)>; 2] = [None, None];
    for (at, line) in lines(obj) {
        let mut w = words(line);
        match w.next() {
            Some(b"v") => {
                counts.v += 1;
                for word in w.take(3) {
                    let suspicious = word.len() > 38
                        || word
                            .iter()
                            .any(|b| matches!(b, b'n' | b'N' | b'i' | b'I' | b'e' | b'E'));
                    let problem = suspicious
                        .then(|| std::str::from_utf8(word).ok().and_then(number_problem))
                        .flatten();
                    if let Some(p) = problem {
                        let n = counts.v;
                        nonfinite.add(line_span(file, at, line), || {
                            format!("vertex {n}: {p}; the triangles that use it are dropped")
                        });
                        break;
                    }
                }
            }
            Some(b"vt") => counts.vt += 1,
            Some(b"vn") => counts.vn += 1,
            Some(b"f") => {
                let corners: Vec<&[u8]> = w.collect();
                if corners.len() < 3 {
                    let n = corners.len();
                    short.add(line_span(file, at, line), || {
                        format!("a face needs 3 vertices, this one has {n}: it is skipped")
                    });
                }
                for corner in corners {
                    let parts: Vec<&[u8]> = corner.split(|&b| b == b'/').collect();
                    let attributes = [("texture coordinate", counts.vt), ("normal", counts.vn)];
                    for (k, (part, (what, count))) in
                        parts.iter().skip(1).zip(attributes).enumerate()
                    {
                        let Ok(Some(position)) = index_position(part, count) else {
                            continue;
                        };
                        if (0..count as i64).contains(&position) {
                            continue;
                        }
                        // Before the first entry, or past any table a file
                        // within the size cap can hold.
                        let impossible_here = !(0..1 << 32).contains(&position);
                        if impossible[k].is_none() && impossible_here {
                            impossible[k] = corner_problem(corner, &counts)
                                .map(|message| (line_span(file, at, line), message));
                        }
                        index.add(line_span(file, at, line), || {
                            let text = String::from_utf8_lossy(corner);
                            format!("{what} index out of range in `{text}`: the file defines {count} {what}(s) up to this line; ignored")
                        });
                    }
                }
            }
            _ => {}
        }
    }
    let [vt, vn] = impossible;
    let refused = vt
        .filter(|_| counts.vt > 0)
        .or(vn.filter(|_| counts.vn > 0));
    let more = |s: Seen| {
        s.first.map(|(span, msg)| match s.count {
            1 => (span, msg),
            n => (span, format!("{msg} ({n} in all; this is the first)")),
        })
    };
    Scan {
        refused,
        warnings: [more(short), more(index), more(nonfinite)]
            .into_iter()
            .flatten()
            .collect(),
    }
}

/// A diagnostic for a tobj error, pointing at the line that caused it.
pub(super) fn tobj_error(file: FileId, obj: &[u8], e: tobj::LoadError) -> Diagnostic {
    match obj_problem(obj) {
        Some((start, end, msg)) => Diagnostic::error(Span::new(file, start, end), msg),
        None => Diagnostic::error(
            Span::new(file, 0, 0),
            format!("cannot read this OBJ file: {e}"),
        ),
    }
}

/// The first face line whose fan triangulation has a zero-area triangle.
pub(super) fn degenerate_face(obj: &[u8], file: FileId) -> Span {
    let mut positions: Vec<Vec3> = Vec::new();
    for (at, line) in lines(obj) {
        let mut w = words(line);
        match w.next() {
            Some(b"v") => {
                let xyz: Vec<f32> = w
                    .take(3)
                    .filter_map(|a| std::str::from_utf8(a).ok()?.parse().ok())
                    .collect();
                positions.push(Vec3::from_slice(&[xyz.as_slice(), &[0.0; 3]].concat()[..3]));
            }
            Some(b"f") => {
                let corners: Vec<Vec3> = w
                    .filter_map(|c| {
                        let v = c.split(|&b| b == b'/').next()?;
                        let i = resolve_index(v, positions.len()).ok()??;
                        positions.get(i).copied()
                    })
                    .collect();
                let fan_has_degenerate = corners.len() >= 3
                    && (1..corners.len() - 1)
                        .any(|i| triangle_is_degenerate(corners[0], corners[i], corners[i + 1]));
                if fan_has_degenerate {
                    return line_span(file, at, line);
                }
            }
            _ => {}
        }
    }
    Span::new(file, 0, 0)
}
