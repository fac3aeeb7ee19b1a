//! Input kind from the content, not the extension (SPEC section 6,
//! docs/formats.md section 0).

use crate::scene::Format;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detected {
    Format(Format),
    /// A known format prism does not read (named in the message).
    Refused(&'static str),
    Unknown,
}

/// How much of a file the `.ray` dialect rules look at. Dialect markers sit
/// in the first directives; scanning a 50 MB mesh file whole would waste time.
const SCAN_BYTES: usize = 1 << 20;

#[cfg(test)]
pub fn detect(bytes: &[u8], path: &Path) -> Detected {
    detect_with_hint(bytes, path, None)
}

/// Like [`detect`], for a file included by a file of format `hint`: a `.ray`
/// file with nothing that tells a dialect apart (no counts, no materials, no
/// dialect-c directive) takes the dialect of the file that includes it.
pub fn detect_with_hint(bytes: &[u8], path: &Path, hint: Option<Format>) -> Detected {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Detected::Format(Format::Ply);
    }
    let head = &bytes[..bytes.len().min(SCAN_BYTES)];
    let text = String::from_utf8_lossy(head);
    let mut tokens = text.split_ascii_whitespace();
    let first = match tokens.next() {
        Some(t) => t,
        None => {
            return match extension(path).as_str() {
                "ray" => Detected::Format(ray_hint(hint)),
                "nff" => Detected::Format(Format::Nff),
                "obj" => Detected::Format(Format::Obj),
                _ => Detected::Unknown,
            }
        }
    };
    if first == "SBT-raytracer" {
        return Detected::Refused("an SBT ray tracer scene (`SBT-raytracer 1.0`)");
    }
    if text.contains("#version") && text.contains("HMCCS155") {
        return Detected::Format(Format::RayD);
    }
    if looks_like_rayshade(&text) {
        return Detected::Refused("a Rayshade scene");
    }
    if is_ray_directive_file(&text) {
        return Detected::Format(ray_dialect(&text, hint));
    }
    if looks_like_nff(&text) {
        return Detected::Format(Format::Nff);
    }
    if looks_like_obj(&text) {
        return Detected::Format(Format::Obj);
    }
    match extension(path).as_str() {
        "nff" => Detected::Format(Format::Nff),
        "obj" => Detected::Format(Format::Obj),
        "ray" => Detected::Format(ray_dialect(&text, hint)),
        _ => Detected::Unknown,
    }
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

fn is_ray_directive_file(text: &str) -> bool {
    text.split_ascii_whitespace()
        .take(64)
        .any(|t| t.len() > 1 && t.starts_with('#') && t.as_bytes()[1].is_ascii_alphabetic())
        && text.split_ascii_whitespace().any(|t| {
            t.starts_with("#camera")
                || t.starts_with("#shape_")
                || t.starts_with("#material")
                || t.starts_with("#light_")
                || t.starts_with("#vertex")
                || t.starts_with("#ray_file")
                || t.starts_with("#group_begin")
                || t.starts_with("#background")
                || t.starts_with("#ambient")
                || t.starts_with("#texture")
                || t.starts_with("#key_file")
        })
}

const C_MARKERS: &[&str] = &[
    "#static_affine",
    "#dynamic_affine",
    "#shape_list_begin",
    "#shape_triangles",
    "#shape_union",
    "#shape_intersection",
    "#shape_difference",
    "#shape_torus",
    "#light_sphere",
    "#shader",
];

fn ray_hint(hint: Option<Format>) -> Format {
    match hint {
        Some(f @ (Format::RayA1 | Format::RayA2 | Format::RayB | Format::RayC)) => f,
        _ => Format::RayA2,
    }
}

/// Rules 2-4 of docs/formats.md section 0, with the light arity weighed
/// before `//` (an a2 notes file with `//` lines and 9-number point lights
/// is a2), and materials without counts read as c: a2 and a1 need
/// `#material_num` before any material, c has no counts.
fn ray_dialect(text: &str, hint: Option<Format>) -> Format {
    let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
    if tokens.iter().any(|t| C_MARKERS.contains(t)) {
        return Format::RayC;
    }
    // Lights: c has three colours (15 / 12 / 20 numbers), the others one.
    let mut light_says_c = None;
    for (directive, c_arity) in [
        ("#light_point", 15),
        ("#light_dir", 12),
        ("#light_spot", 20),
    ] {
        if let Some(n) = first_arity(&tokens, directive) {
            light_says_c.get_or_insert(n == c_arity);
        }
    }
    if light_says_c == Some(true) {
        return Format::RayC;
    }
    let counts = tokens
        .iter()
        .any(|t| t.ends_with("_num") && t.starts_with('#'));
    let matrix_group = tokens.iter().enumerate().any(|(i, t)| {
        *t == "#group_begin"
            && tokens[i + 1..]
                .iter()
                .take(16)
                .filter(|x| super::lexer::parse_number(x).is_some())
                .count()
                == 16
    });
    // Numbers after `#material`, the texture index included: a1 and b have
    // 15 + 1, a2 and c 17 + 1.
    let material = first_arity(&tokens, "#material");
    if counts || matrix_group {
        return match material {
            Some(16) => Format::RayA1,
            _ => Format::RayA2,
        };
    }
    if light_says_c.is_none() && text.contains("//") {
        return Format::RayC;
    }
    match material {
        Some(18) => Format::RayC,
        Some(_) => Format::RayB,
        None if first_arity(&tokens, "#shape_cylinder") == Some(9) => Format::RayB,
        None => ray_hint(hint),
    }
}

/// The number of numeric tokens after the first occurrence of `directive`.
fn first_arity(tokens: &[&str], directive: &str) -> Option<usize> {
    let at = tokens.iter().position(|t| *t == directive)?;
    Some(
        tokens[at + 1..]
            .iter()
            .take_while(|t| super::lexer::parse_number(t).is_some())
            .count(),
    )
}

fn looks_like_rayshade(text: &str) -> bool {
    let words: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("/*") && !l.starts_with('*'))
        .filter_map(|l| l.split_ascii_whitespace().next())
        .take(20)
        .collect();
    let rayshade = [
        "eyep",
        "lookp",
        "up",
        "fov",
        "screen",
        "surface",
        "applysurf",
        "light",
        "background",
        "sphere",
        "maxdepth",
    ];
    words.iter().any(|w| *w == "eyep" || *w == "lookp")
        && words.iter().filter(|w| rayshade.contains(w)).count() >= 2
}

fn looks_like_nff(text: &str) -> bool {
    let mut it = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    match it.next() {
        Some(l) => {
            let w = l.split_ascii_whitespace().next().unwrap_or("");
            match w {
                "v" => l == "v" && text.contains("from"),
                "b" | "l" | "f" | "s" | "c" => {
                    text.lines().any(|l| l.trim() == "v") || l.split_ascii_whitespace().count() >= 4
                }
                "p" | "pp" => true,
                _ => false,
            }
        }
        None => false,
    }
}

fn looks_like_obj(text: &str) -> bool {
    text.lines().map(str::trim).any(|l| {
        let w = l.split_ascii_whitespace().next().unwrap_or("");
        matches!(w, "v" | "vn" | "vt" | "f" | "mtllib" | "usemtl" | "o" | "g")
            && l.split_ascii_whitespace().count() >= 2
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(text: &str) -> Detected {
        detect(text.as_bytes(), Path::new("x.ray"))
    }

    #[test]
    fn detects_each_dialect() {
        assert_eq!(
            d("SBT-raytracer 1.0\ncamera {}"),
            Detected::Refused("an SBT ray tracer scene (`SBT-raytracer 1.0`)")
        );
        assert_eq!(
            d("#version HMCCS155FALL2005\n#camera 0 0 0 0 0 -1 0 1 0 30"),
            Detected::Format(Format::RayD)
        );
        assert_eq!(d("#camera 0 0 0 0 0 1 0 1 0 .5\n#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 #shape_sphere 0 0 0 0 1"), Detected::Format(Format::RayC));
        assert_eq!(
            d("#material_num 1\n#material 1 1 1 1 1 1 1 1 1 1 1 1 0.5 0 1 -1 !m!"),
            Detected::Format(Format::RayA1)
        );
        assert_eq!(
            d("#material_num 1\n#material 0 0 0 1 1 1 1 1 1 1 1 1 64 0 0 0 1 -1 !m!"),
            Detected::Format(Format::RayA2)
        );
        assert_eq!(
            d("#material 1 1 1 1 1 1 1 1 1 1 1 1 10 0 1 -1 m\n#shape_cylinder 0 0 0 0 0 1 0 1 1"),
            Detected::Format(Format::RayB)
        );
        // Course c sub-files have no c-only directive, but materials without
        // counts, which a2 refuses.
        assert_eq!(
            d("#camera 0 0 0 0 0 0 0 0 0 0\n#material 0 0 0 .1 .1 .1 1 1 1 0 0 0 1 0 0 0 1 -1 !s!\n#shape_sphere 0 0 0 0 1"),
            Detected::Format(Format::RayC)
        );
        // `//` lines in an a2 notes file do not make it c: its lights say a2.
        assert_eq!(
            d("#light_point 1 1 1 0 5 0 1 0 0\n// #camera 0 0 0\n"),
            Detected::Format(Format::RayA2)
        );
    }

    #[test]
    fn featureless_includes_take_the_includers_dialect() {
        let text = b"#ray_file_instance 0\n#shape_sphere 0 0 0 0 1";
        let p = Path::new("sub.ray");
        assert_eq!(
            detect_with_hint(text, p, Some(Format::RayC)),
            Detected::Format(Format::RayC)
        );
        assert_eq!(
            detect_with_hint(text, p, Some(Format::RayA1)),
            Detected::Format(Format::RayA1)
        );
        assert_eq!(
            detect_with_hint(text, p, Some(Format::Nff)),
            Detected::Format(Format::RayA2)
        );
    }

    #[test]
    fn detects_mesh_and_nff() {
        assert_eq!(
            detect(b"ply\nformat ascii 1.0\n", Path::new("m")),
            Detected::Format(Format::Ply)
        );
        assert_eq!(
            detect(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", Path::new("m")),
            Detected::Format(Format::Obj)
        );
        assert_eq!(
            detect(
                b"b 0 0 0\nv\nfrom 0 0 1\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 4 4\n",
                Path::new("m")
            ),
            Detected::Format(Format::Nff)
        );
    }
}
