//! The argument cursor of the `.ray` dialects whose directives have fixed
//! layouts (a1, a2, b): it reads a directive's arguments one by one and,
//! when one is missing or malformed, names it from the layout string
//! (`r g b  px py pz ...`), so every such reader words its errors alike.

use crate::diagnostics::{Diagnostic, Span};
use crate::reader::lexer::{number_problem, parse_number, Lexer, Token};

/// Reads the arguments of one directive, naming the argument that is
/// missing or malformed from the directive's layout.
pub(crate) struct Args<'t> {
    tok: Token<'t>,
    layout: &'static str,
    index: usize,
    last: Span,
}

impl<'t> Args<'t> {
    pub(crate) fn new(tok: Token<'t>, layout: &'static str) -> Args<'t> {
        Args {
            tok,
            layout,
            index: 0,
            last: tok.span,
        }
    }

    /// The same cursor with the `index`th word of the layout next, for a
    /// directive whose first arguments were read another way.
    pub(crate) fn starting_at(self, index: usize) -> Args<'t> {
        Args { index, ..self }
    }

    /// Span of the last argument read.
    pub(crate) fn last_span(&self) -> Span {
        self.last
    }

    /// From the directive to the last argument read.
    pub(crate) fn whole_span(&self) -> Span {
        Span {
            end: self.last.end,
            ..self.tok.span
        }
    }

    fn arg_name(&self) -> &'static str {
        self.layout
            .split_ascii_whitespace()
            .nth(self.index)
            .unwrap_or("its next argument")
    }

    fn layout_note(&self) -> String {
        format!("`{}` takes: {}", self.tok.text, self.layout)
    }

    fn token(&mut self, lex: &mut Lexer<'t>, kind: &str) -> Result<Token<'t>, Diagnostic> {
        lex.next().ok_or_else(|| {
            Diagnostic::error(
                self.tok.span,
                format!(
                    "the file ends inside `{}`: expected {kind} for `{}`",
                    self.tok.text,
                    self.arg_name()
                ),
            )
            .with_note(self.layout_note())
        })
    }

    fn wrong(&self, t: Token<'t>, kind: &str) -> Diagnostic {
        Diagnostic::error(
            t.span,
            format!(
                "`{}` expects {kind} for `{}`, found `{}`",
                self.tok.text,
                self.arg_name(),
                t.text
            ),
        )
        .with_note(self.layout_note())
    }

    fn accept(&mut self, t: Token<'t>) {
        self.index += 1;
        self.last = t.span;
    }

    pub(crate) fn number(&mut self, lex: &mut Lexer<'t>) -> Result<f64, Diagnostic> {
        let t = self.token(lex, "a number")?;
        match parse_number(t.text) {
            Some(v) => {
                self.accept(t);
                Ok(v)
            }
            None => Err(match number_problem(t.text) {
                Some(problem) => Diagnostic::error(
                    t.span,
                    format!(
                        "`{}` expects a number for `{}`: {problem}",
                        self.tok.text,
                        self.arg_name()
                    ),
                )
                .with_note(self.layout_note()),
                None => self.wrong(t, "a number"),
            }),
        }
    }

    pub(crate) fn numbers<const N: usize>(
        &mut self,
        lex: &mut Lexer<'t>,
    ) -> Result<[f64; N], Diagnostic> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.number(lex)?;
        }
        Ok(out)
    }

    pub(crate) fn integer(&mut self, lex: &mut Lexer<'t>) -> Result<i64, Diagnostic> {
        let t = self.token(lex, "an integer")?;
        match t.text.parse::<i64>() {
            Ok(v) => {
                self.accept(t);
                Ok(v)
            }
            Err(_) => Err(self.wrong(t, "an integer")),
        }
    }

    /// The next argument if it is an integer; otherwise it stays unread.
    pub(crate) fn integer_if_any(&mut self, lex: &mut Lexer<'t>) -> Option<i64> {
        let t = lex.peek()?;
        let v = t.text.parse::<i64>().ok()?;
        lex.next();
        self.accept(t);
        Some(v)
    }

    /// Any token (a file or parameter name).
    pub(crate) fn word(&mut self, lex: &mut Lexer<'t>) -> Result<Token<'t>, Diagnostic> {
        let t = self.token(lex, "a name")?;
        self.accept(t);
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::lexer::Comments;

    fn directive<'t>(lex: &mut Lexer<'t>) -> Token<'t> {
        lex.next().expect("a directive")
    }

    #[test]
    fn numbers_and_spans() {
        let mut lex = Lexer::new("#p 1 -2.5 3e1", 0, Comments::default());
        let tok = directive(&mut lex);
        let mut args = Args::new(tok, "x y z");
        assert_eq!(args.numbers::<3>(&mut lex).unwrap(), [1.0, -2.5, 30.0]);
        // `3e1` is bytes 10..13; the whole directive 0..13.
        assert_eq!((args.last_span().start, args.last_span().end), (10, 13));
        assert_eq!((args.whole_span().start, args.whole_span().end), (0, 13));
    }

    #[test]
    fn a_malformed_argument_is_named_from_the_layout() {
        let mut lex = Lexer::new("#p 1 oops", 0, Comments::default());
        let tok = directive(&mut lex);
        let e = Args::new(tok, "x y z").numbers::<3>(&mut lex).unwrap_err();
        assert_eq!(e.message, "`#p` expects a number for `y`, found `oops`");
        assert_eq!(e.notes, ["`#p` takes: x y z"]);
    }

    #[test]
    fn the_end_of_the_file_names_the_missing_argument() {
        let mut lex = Lexer::new("#p", 0, Comments::default());
        let tok = directive(&mut lex);
        let e = Args::new(tok, "x y z")
            .starting_at(2)
            .word(&mut lex)
            .unwrap_err();
        assert_eq!(
            e.message,
            "the file ends inside `#p`: expected a name for `z`"
        );
    }

    #[test]
    fn integer_if_any_leaves_a_non_integer_unread() {
        let mut lex = Lexer::new("#t 4 x", 0, Comments::default());
        let tok = directive(&mut lex);
        let mut args = Args::new(tok, "a b");
        assert_eq!(args.integer_if_any(&mut lex), Some(4));
        assert_eq!(args.integer_if_any(&mut lex), None);
        assert_eq!(lex.next().map(|t| t.text), Some("x"));
    }
}
