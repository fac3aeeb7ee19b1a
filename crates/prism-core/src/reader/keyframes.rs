//! Key-frame files (`.key`): docs/formats.md section 8.
//!
//! ```text
//! #DOFS n  name_1 ... name_n
//! #DURATION seconds
//! #FRAMES f
//! f × n matrices of 16 numbers, column by column, frame-major
//! ```
//!
//! The course writer breaks lines at arbitrary places, so the matrices are
//! read as one flat stream of numbers.

use super::lexer::{parse_number, Comments, Lexer, Token};
use super::LoadContext;
use crate::diagnostics::{Diagnostic, FileId};
use crate::scene::Animation;
use glam::DMat4;

pub fn read(ctx: &mut LoadContext, file: FileId) -> Result<Animation, Diagnostic> {
    let text = ctx.text(file);
    let mut lex = Lexer::new(&text, file, Comments::default());
    let dofs = header_count(&mut lex, "#DOFS", "the number of degrees of freedom")?;
    let parameters = names(&mut lex, dofs, text.len())?;
    keyword(&mut lex, "#DURATION")?;
    let duration_tok = lex.expect("the duration in seconds after `#DURATION`")?;
    let duration = parse_number(duration_tok.text).ok_or_else(|| {
        Diagnostic::error(
            duration_tok.span,
            format!(
                "`#DURATION` expects a number of seconds, found `{}`",
                duration_tok.text
            ),
        )
    })?;
    if duration <= 0.0 {
        ctx.warn(
            duration_tok.span,
            "`#DURATION` is not positive: the animation stays at its first frame",
        );
    }
    let frames = header_count(&mut lex, "#FRAMES", "the number of frames")?;
    let matrices = matrices(&mut lex, dofs, frames, text.len())?;
    if let Some(extra) = lex.next() {
        let more = 1 + std::iter::from_fn(|| lex.next()).count();
        ctx.warn(
            extra.span,
            format!(
                "{more} tokens after the last of the {} matrices ignored",
                matrices.len()
            ),
        );
    }
    Ok(Animation {
        parameters,
        duration,
        frames,
        matrices,
    })
}

fn keyword<'a>(lex: &mut Lexer<'a>, word: &str) -> Result<Token<'a>, Diagnostic> {
    let t = lex.expect(&format!("`{word}`"))?;
    if t.text != word {
        return Err(Diagnostic::error(
            t.span,
            format!("key-frame file: expected `{word}`, found `{}`", t.text),
        )
        .with_note("a key file starts `#DOFS n names... #DURATION seconds #FRAMES f`"));
    }
    Ok(t)
}

/// `#DOFS n` or `#FRAMES f`: a count of at least 1.
fn header_count(lex: &mut Lexer, word: &str, what: &str) -> Result<usize, Diagnostic> {
    keyword(lex, word)?;
    let t = lex.expect(&format!("{what} after `{word}`"))?;
    match t.text.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(usize::try_from(n).unwrap_or(usize::MAX)),
        _ => Err(Diagnostic::error(
            t.span,
            format!(
                "`{word}` expects {what} (an integer of at least 1), found `{}`",
                t.text
            ),
        )),
    }
}

fn names(lex: &mut Lexer, n: usize, file_bytes: usize) -> Result<Vec<String>, Diagnostic> {
    // Each name takes at least two bytes (a character and a separator).
    let mut names = Vec::with_capacity(n.min(file_bytes / 2));
    for i in 0..n {
        let Some(t) = lex.next() else {
            return Err(Diagnostic::error(
                lex.here(),
                format!("`#DOFS {n}` announces {n} parameter names, but the file ends after {i}"),
            ));
        };
        if t.text.starts_with('#') {
            return Err(Diagnostic::error(
                t.span,
                format!(
                    "`#DOFS {n}` announces {n} parameter names, but only {i} come before `{}`",
                    t.text
                ),
            ));
        }
        names.push(t.text.to_string());
    }
    Ok(names)
}

fn matrices(
    lex: &mut Lexer,
    dofs: usize,
    frames: usize,
    file_bytes: usize,
) -> Result<Vec<DMat4>, Diagnostic> {
    let Some(total) = dofs.checked_mul(frames) else {
        return Err(Diagnostic::error(
            lex.here(),
            format!("{dofs} parameters × {frames} frames is more matrices than any file holds"),
        ));
    };
    // A matrix takes at least 32 bytes (16 one-digit numbers and blanks).
    let mut out = Vec::with_capacity(total.min(file_bytes / 32));
    let mut m = [0.0f64; 16];
    for k in 0..total {
        for (j, slot) in m.iter_mut().enumerate() {
            let Some(t) = lex.next() else {
                return Err(Diagnostic::error(
                    lex.here(),
                    format!(
                        "the key file ends after {k} of its {total} matrices \
                         ({dofs} parameters × {frames} frames)"
                    ),
                ));
            };
            *slot = parse_number(t.text).ok_or_else(|| {
                Diagnostic::error(
                    t.span,
                    format!(
                        "expected number {} of matrix {} of {total} (frame {}, parameter {}), found `{}`",
                        j + 1,
                        k + 1,
                        k / dofs + 1,
                        k % dofs + 1,
                        t.text
                    ),
                )
            })?;
        }
        // Column by column, unlike `#group_begin` (docs/formats.md 8).
        out.push(DMat4::from_cols_array(&m));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec3, DVec4};
    use std::path::Path;

    fn key(text: &str) -> (Result<Animation, Diagnostic>, LoadContext) {
        let (mut ctx, file) = crate::reader::test_read::context_with(Path::new("t.key"), text);
        (read(&mut ctx, file), ctx)
    }

    fn message(text: &str) -> String {
        key(text).0.expect_err("expected an error").message
    }

    #[test]
    fn matrices_are_column_major_and_frame_major() {
        // Line breaks in the middle of matrices, as the course writer makes them.
        let (a, ctx) = key("#DOFS 2 Root\r\n Arm\n#DURATION 4\n#FRAMES 2\n\
             1 0 0 0 0 1 0 0 0 0 1 0 1 2 3 1 2 0 0 0 0 2\n0 0 0 0 2 0 0 0 0 1\n\
             1 0 0 0 0 1 0 0 0 0 1 0 7 8 9 1  1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
        let a = a.unwrap();
        assert!(ctx.diags.items.is_empty());
        assert_eq!(a.parameters, ["Root", "Arm"]);
        assert_eq!(a.duration, 4.0);
        assert_eq!(a.frames, 2);
        assert_eq!(a.matrices.len(), 4);
        assert_eq!(a.matrices[0].w_axis, DVec4::new(1.0, 2.0, 3.0, 1.0));
        assert_eq!(
            a.matrices[1].transform_point3(DVec3::ONE),
            DVec3::splat(2.0)
        );
        assert_eq!(a.matrices[2].w_axis, DVec4::new(7.0, 8.0, 9.0, 1.0));
        assert_eq!(a.matrices[3], DMat4::IDENTITY);
        assert_eq!(a.parameter("arm"), Some(1));
    }

    #[test]
    fn course_key_file_loads() {
        let path = &crate::test_util::shared_path("scenes/public/szhang37__Homework4/test.key");
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (mut ctx, file) = crate::reader::test_read::context_with(path, &text);
        let a = read(&mut ctx, file).unwrap();
        assert_eq!((a.parameters.len(), a.frames, a.duration), (18, 20, 10.0));
        assert_eq!(a.matrices.len(), 360);
        assert!(ctx.diags.items.is_empty());
    }

    #[test]
    fn header_errors() {
        assert_eq!(
            message("#DOF 2 a b"),
            "key-frame file: expected `#DOFS`, found `#DOF`"
        );
        assert_eq!(
            message("#DOFS 3 a b #DURATION 1 #FRAMES 1"),
            "`#DOFS 3` announces 3 parameter names, but only 2 come before `#DURATION`"
        );
        assert_eq!(
            message("#DOFS 1 a #DURATION x"),
            "`#DURATION` expects a number of seconds, found `x`"
        );
        assert_eq!(
            message("#DOFS 1 a #DURATION 1 #FRAMES 0"),
            "`#FRAMES` expects the number of frames (an integer of at least 1), found `0`"
        );
    }

    #[test]
    fn short_or_malformed_data_is_an_error() {
        assert_eq!(
            message("#DOFS 1 a #DURATION 1 #FRAMES 2 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 1 0"),
            "the key file ends after 1 of its 2 matrices (1 parameters × 2 frames)"
        );
        assert_eq!(
            message("#DOFS 1 a #DURATION 1 #FRAMES 1 1 0 0 0 0 1 0 q"),
            "expected number 8 of matrix 1 of 1 (frame 1, parameter 1), found `q`"
        );
    }

    #[test]
    fn huge_counts_fail_fast_without_allocating() {
        assert_eq!(
            message("#DOFS 4000000000 a"),
            "`#DOFS 4000000000` announces 4000000000 parameter names, but the file ends after 1"
        );
    }

    #[test]
    fn trailing_tokens_and_zero_duration_warn() {
        let (a, ctx) = key("#DOFS 1 a #DURATION 0 #FRAMES 1 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 9 9");
        assert_eq!(a.unwrap().matrices.len(), 1);
        let w: Vec<&str> = ctx.diags.items.iter().map(|d| d.message.as_str()).collect();
        assert_eq!(
            w,
            [
                "`#DURATION` is not positive: the animation stays at its first frame",
                "2 tokens after the last of the 1 matrices ignored"
            ]
        );
    }
}
