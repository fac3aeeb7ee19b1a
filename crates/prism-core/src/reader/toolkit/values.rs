//! Colours and vectors from numbers: the same conversion (each `f64`
//! narrowed to the `f32` a colour holds) wherever a reader meets `r g b`.

use crate::diagnostics::Diagnostic;
use crate::reader::lexer::Lexer;
use crate::scene::Color;
use glam::DVec3;

/// The colour of the first three of `v`, black when there are fewer.
pub(crate) fn rgb(v: &[f64]) -> Color {
    match v {
        [r, g, b, ..] => Color::new(*r as f32, *g as f32, *b as f32),
        _ => Color::ZERO,
    }
}

/// The vector of the first three of `v`, zero when there are fewer.
pub(crate) fn vec3(v: &[f64]) -> DVec3 {
    match v {
        [x, y, z, ..] => DVec3::new(*x, *y, *z),
        _ => DVec3::ZERO,
    }
}

/// Three numbers read as a colour; `what` names them in the lexer's
/// diagnostics.
pub(crate) fn read_colour(lex: &mut Lexer, what: &str) -> Result<Color, Diagnostic> {
    Ok(rgb(&lex.numbers::<3>(what)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::lexer::Comments;

    #[test]
    fn the_first_three_numbers_count() {
        assert_eq!(rgb(&[0.5, 0.25, 1.0, 9.0]), Color::new(0.5, 0.25, 1.0));
        assert_eq!(vec3(&[1.0, -2.0, 3.0, 9.0]), DVec3::new(1.0, -2.0, 3.0));
        assert_eq!(rgb(&[1.0]), Color::ZERO);
        assert_eq!(vec3(&[]), DVec3::ZERO);
    }

    #[test]
    fn a_colour_is_narrowed_to_f32() {
        // 0.1 is not exact in either precision; the colour holds the f32.
        assert_eq!(rgb(&[0.1, 0.0, 0.0]).x, 0.1f32);
    }

    #[test]
    fn read_colour_reports_with_the_given_words() {
        let mut lex = Lexer::new("0.5 1 x", 0, Comments::default());
        let e = read_colour(&mut lex, "the colour").unwrap_err();
        assert_eq!(e.message, "expected the colour, found `x`");
        let mut lex = Lexer::new("0.5 1 0", 0, Comments::default());
        assert_eq!(
            read_colour(&mut lex, "c").unwrap(),
            Color::new(0.5, 1.0, 0.0)
        );
    }
}
