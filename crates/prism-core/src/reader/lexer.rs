//! A whitespace token cursor shared by the text readers. It never copies:
//! tokens are slices of the source with their byte span, and numbers are
//! parsed only when a reader asks for one.

use crate::diagnostics::{Diagnostic, FileId, Span};

/// Which comment syntaxes the cursor skips between tokens.
#[derive(Clone, Copy, Debug, Default)]
pub struct Comments {
    /// `//` to the end of the line (dialects c, d).
    pub slash_slash: bool,
    /// `/* ... */` (dialect d).
    pub slash_star: bool,
    /// `#` followed by white space, to the end of the line (NFF).
    pub hash_space: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Token<'a> {
    pub text: &'a str,
    pub span: Span,
}

pub struct Lexer<'a> {
    src: &'a [u8],
    text: &'a str,
    pos: usize,
    file: FileId,
    pub comments: Comments,
    peeked: Option<Option<Token<'a>>>,
}

impl<'a> Lexer<'a> {
    /// `text` must be the whole file (spans are offsets into it).
    pub fn new(text: &'a str, file: FileId, comments: Comments) -> Lexer<'a> {
        Lexer {
            src: text.as_bytes(),
            text,
            pos: 0,
            file,
            comments,
            peeked: None,
        }
    }

    pub fn file(&self) -> FileId {
        self.file
    }

    /// Byte offset just after the last token taken (or peeked).
    pub fn offset(&self) -> usize {
        self.pos
    }

    /// An empty span at the current position (for "unexpected end of file").
    pub fn here(&self) -> Span {
        Span::new(self.file, self.pos, self.pos)
    }

    pub fn span(&self, start: usize, end: usize) -> Span {
        Span::new(self.file, start, end)
    }

    fn skip_blank(&mut self) {
        let src = self.src;
        loop {
            while self.pos < src.len() && src[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            let rest = &src[self.pos..];
            if self.comments.slash_slash && rest.starts_with(b"//") {
                self.skip_to_line_end();
            } else if self.comments.slash_star && rest.starts_with(b"/*") {
                match find(&rest[2..], b"*/") {
                    Some(p) => self.pos += 2 + p + 2,
                    None => self.pos = src.len(),
                }
            } else if self.comments.hash_space
                && rest.first() == Some(&b'#')
                && rest.get(1).is_none_or(|c| c.is_ascii_whitespace())
            {
                self.skip_to_line_end();
            } else {
                return;
            }
        }
    }

    fn skip_to_line_end(&mut self) {
        match self.src[self.pos..].iter().position(|&b| b == b'\n') {
            Some(p) => self.pos += p + 1,
            None => self.pos = self.src.len(),
        }
    }

    fn scan(&mut self) -> Option<Token<'a>> {
        self.skip_blank();
        let start = self.pos;
        let src = self.src;
        while self.pos < src.len() && !src[self.pos].is_ascii_whitespace() {
            if self.comments.slash_star && src[self.pos..].starts_with(b"/*") && self.pos > start {
                break;
            }
            if self.comments.slash_slash && src[self.pos..].starts_with(b"//") && self.pos > start {
                break;
            }
            self.pos += 1;
        }
        if self.pos == start {
            return None;
        }
        // Token boundaries are ASCII white space or comment starts, so they
        // are always char boundaries.
        Some(Token {
            text: &self.text[start..self.pos],
            span: Span::new(self.file, start, self.pos),
        })
    }

    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Token<'a>> {
        match self.peeked.take() {
            Some(t) => t,
            None => self.scan(),
        }
    }

    pub fn peek(&mut self) -> Option<Token<'a>> {
        if self.peeked.is_none() {
            let t = self.scan();
            self.peeked = Some(t);
        }
        self.peeked.unwrap()
    }

    /// Skips the rest of the current line (after the last token taken).
    pub fn skip_line(&mut self) {
        if let Some(Some(t)) = self.peeked.take() {
            self.pos = t.span.start as usize;
        }
        self.skip_to_line_end();
    }

    /// The next token, or an error naming what was expected.
    pub fn expect(&mut self, what: &str) -> Result<Token<'a>, Diagnostic> {
        self.next().ok_or_else(|| {
            Diagnostic::error(
                self.here(),
                format!("unexpected end of file, expected {what}"),
            )
        })
    }

    /// The next token as a number (C `%lg` syntax: also `inf`, `nan` are
    /// refused as scene values).
    pub fn number(&mut self, what: &str) -> Result<f64, Diagnostic> {
        let t = self.expect(what)?;
        parse_number(t.text).ok_or_else(|| match number_problem(t.text) {
            Some(problem) => Diagnostic::error(t.span, format!("{what}: {problem}")),
            None => Diagnostic::error(t.span, format!("expected {what}, found `{}`", t.text)),
        })
    }

    /// `n` numbers in a row.
    pub fn numbers<const N: usize>(&mut self, what: &str) -> Result<[f64; N], Diagnostic> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.number(what)?;
        }
        Ok(out)
    }

    pub fn vec3(&mut self, what: &str) -> Result<glam::DVec3, Diagnostic> {
        let [x, y, z] = self.numbers::<3>(what)?;
        Ok(glam::DVec3::new(x, y, z))
    }
}

/// The largest magnitude a number in a scene may have: the world's
/// geometry is stored in 32-bit floats, where anything larger is infinite.
pub const MAX_MAGNITUDE: f64 = f32::MAX as f64;

/// A finite decimal number as C's `strtod` reads it, at most
/// [`MAX_MAGNITUDE`] in size; `None` for anything else.
pub fn parse_number(text: &str) -> Option<f64> {
    let first = *text.as_bytes().first()?;
    if !(first.is_ascii_digit() || first == b'-' || first == b'+' || first == b'.') {
        return None;
    }
    let v: f64 = text.parse().ok()?;
    (v.is_finite() && v.abs() <= MAX_MAGNITUDE).then_some(v)
}

/// Why `text`, which reads as a number, is not accepted as one (`nan`,
/// `inf`, `1e400`, `1e39`); `None` when it is fine or not a number at all.
pub fn number_problem(text: &str) -> Option<String> {
    let v: f64 = text.parse().ok()?;
    if v.is_nan() || text.trim_start_matches(['+', '-']).starts_with(['i', 'I']) {
        Some(format!("`{text}` is not a finite number"))
    } else if v.is_infinite() {
        Some(format!(
            "`{text}` overflows: it is beyond the range of numbers"
        ))
    } else if v.abs() > MAX_MAGNITUDE {
        Some(format!(
            "`{text}` is out of range: the largest magnitude is 3.4e38 (geometry is stored in 32-bit floats)"
        ))
    } else {
        None
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(text: &str, c: Comments) -> Vec<String> {
        let mut l = Lexer::new(text, 0, c);
        std::iter::from_fn(|| l.next().map(|t| t.text.to_string())).collect()
    }

    #[test]
    fn splits_on_white_space_including_cr() {
        assert_eq!(
            tokens("#camera 1\r\n2\t3", Comments::default()),
            ["#camera", "1", "2", "3"]
        );
    }

    #[test]
    fn skips_configured_comments() {
        let c = Comments {
            slash_slash: true,
            slash_star: true,
            hash_space: false,
        };
        assert_eq!(
            tokens("a // b c\nd /* e\n f */ g/*x*/h", c),
            ["a", "d", "g", "h"]
        );
        let nff = Comments {
            hash_space: true,
            ..Comments::default()
        };
        assert_eq!(tokens("# comment\nv\n#x y", nff), ["v", "#x", "y"]);
    }

    #[test]
    fn non_finite_and_out_of_range_numbers_are_named() {
        let problem = |t: &str| number_problem(t).unwrap_or_default();
        assert!(problem("nan").contains("not a finite number"));
        assert!(problem("-inf").contains("not a finite number"));
        assert!(problem("1e400").contains("overflows"));
        assert!(problem("1e308").contains("out of range"));
        assert!(problem("-1e39").contains("out of range"));
        assert_eq!(number_problem("3e38"), None);
        assert_eq!(number_problem("x"), None);
        assert_eq!(parse_number("1e39"), None);
        let mut l = Lexer::new("s 0 0 0 1e308", 0, Comments::default());
        l.next();
        let e = l.numbers::<4>("the sphere").unwrap_err();
        assert_eq!(e.span.unwrap().start, 8);
        assert!(
            e.message.contains("`1e308` is out of range"),
            "{}",
            e.message
        );
    }

    #[test]
    fn numbers_report_the_offending_token() {
        let mut l = Lexer::new("1.5 -2e3 abc", 0, Comments::default());
        assert_eq!(l.number("x").unwrap(), 1.5);
        assert_eq!(l.number("x").unwrap(), -2000.0);
        let e = l.number("the radius").unwrap_err();
        assert_eq!(e.message, "expected the radius, found `abc`");
        assert_eq!(e.span.unwrap().start, 9);
    }

    #[test]
    fn rejects_non_finite_and_words() {
        assert_eq!(parse_number("inf"), None);
        assert_eq!(parse_number("nan"), None);
        assert_eq!(parse_number("1e999"), None);
        assert_eq!(parse_number("#shape"), None);
        assert_eq!(parse_number(".5"), Some(0.5));
    }
}
