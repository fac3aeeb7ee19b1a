//! Compiler-style diagnostics: `file:line:col: error|warning: message`, the
//! offending source line and a caret under the column (SPEC section 6).
//!
//! Readers record positions as byte spans into a [`SourceMap`]; line and
//! column are only computed when a diagnostic is printed, so the hot parsing
//! loops never count lines.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Index of a file in a [`SourceMap`].
pub type FileId = u32;

/// A byte range inside one source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// The file, in the load's [`SourceMap`].
    pub file: FileId,
    /// Offset of the first byte.
    pub start: u32,
    /// Offset one past the last byte (`start` for an empty span).
    pub end: u32,
}

impl Span {
    /// The bytes `start..end` of `file`; offsets beyond `u32::MAX` are
    /// clamped, and an `end` before `start` becomes `start`.
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        let clamp = |v: usize| v.min(u32::MAX as usize) as u32;
        Span {
            file,
            start: clamp(start),
            end: clamp(end.max(start)),
        }
    }
}

/// How bad a [`Diagnostic`] is; errors sort after warnings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// The input was read, with something skipped or assumed (an error
    /// under `--strict`).
    Warning,
    /// The input cannot be used.
    Error,
}

impl Severity {
    /// `"warning"` or `"error"`, as the compiler-style text spells it.
    pub fn label(self) -> &'static str {
        match self {
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

/// One problem found in the input. `span` is `None` for problems that belong
/// to a whole file or to no file (a missing top-level file, say).
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// Warning or error.
    pub severity: Severity,
    /// What is wrong, one line, without the `file:line:col` prefix.
    pub message: String,
    /// Where in which file, if the problem has a place.
    pub span: Option<Span>,
    /// Path shown when there is no span (e.g. a file that could not be read).
    pub path: Option<PathBuf>,
    /// Further lines, printed as `= note: …` under the message.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            message: message.into(),
            span: Some(span),
            path: None,
            notes: Vec::new(),
        }
    }

    /// A warning at `span`.
    pub fn warning(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(span, message)
        }
    }

    /// An error about a whole file (cannot be read, unknown format, ...).
    pub fn file_error(path: &Path, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            message: message.into(),
            span: None,
            path: Some(path.to_path_buf()),
            notes: Vec::new(),
        }
    }

    /// `self` with `note` added to its notes.
    pub fn with_note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }
}

/// A loaded source file. Binary files (PLY) are kept as bytes too; their
/// diagnostics show a byte offset's line lossily. Clones share the bytes.
#[derive(Clone)]
pub struct SourceFile {
    /// The path it was read from, as diagnostics print it.
    pub path: PathBuf,
    /// Its content, as read.
    pub bytes: Arc<[u8]>,
}

/// Where a diagnostic points, in parts, for front ends that show it their
/// own way (the Python package's exceptions, the browser page's list).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// The file it is about: its span's file, or the path of a problem
    /// with no place in a file; `None` for a problem of no file.
    pub path: Option<PathBuf>,
    /// 1-based line and column (in characters) of the span's start.
    pub line: Option<usize>,
    /// See `line`.
    pub column: Option<usize>,
    /// The text of that line, without its line break or trailing blanks.
    pub source_line: Option<String>,
}

/// All files read while loading one scene, so spans can be printed later.
#[derive(Clone, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl std::fmt::Debug for SourceMap {
    /// The files' paths and sizes (their text would drown everything else).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(
                self.files
                    .iter()
                    .map(|s| (s.path.display().to_string(), s.bytes.len())),
            )
            .finish()
    }
}

impl SourceMap {
    /// Adds a file and returns the id its spans use.
    pub fn add(&mut self, path: PathBuf, bytes: Arc<[u8]>) -> FileId {
        self.files.push(SourceFile { path, bytes });
        (self.files.len() - 1) as FileId
    }

    /// The file `id`; panics if there is none.
    pub fn file(&self, id: FileId) -> &SourceFile {
        &self.files[id as usize]
    }

    /// How many files it holds.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether it holds no file.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, span: Span) -> (usize, usize) {
        let bytes = &self.file(span.file).bytes;
        let at = (span.start as usize).min(bytes.len());
        let (line_start, _) = line_around(bytes, at);
        let line = 1 + bytes[..line_start].iter().filter(|&&b| b == b'\n').count();
        let col = 1 + String::from_utf8_lossy(&bytes[line_start..at])
            .chars()
            .count();
        (line, col)
    }

    /// The span of `d` if it points into one of these files (a span from
    /// another map is shown as if it had none).
    fn span_of(&self, d: &Diagnostic) -> Option<Span> {
        d.span.filter(|s| (s.file as usize) < self.files.len())
    }

    /// Where `d` points: the parts of the first line of `render`.
    pub fn locate(&self, d: &Diagnostic) -> Location {
        let Some(span) = self.span_of(d) else {
            return Location {
                path: d.path.clone(),
                ..Location::default()
            };
        };
        let file = self.file(span.file);
        let (line, column) = self.line_col(span);
        let (start, end) = line_around(&file.bytes, (span.start as usize).min(file.bytes.len()));
        // An empty last line (after the file's final line break) is no line.
        let source_line = (start < file.bytes.len()).then(|| {
            String::from_utf8_lossy(&file.bytes[start..end])
                .trim_end()
                .to_owned()
        });
        Location {
            path: Some(file.path.clone()),
            line: Some(line),
            column: Some(column),
            source_line,
        }
    }

    /// Formats a diagnostic as a compiler would:
    ///
    /// ```text
    /// scene.ray:12:5: error: expected a number for the sphere radius, found `#group_end`
    ///    12 | #shape_sphere 0 1 2 3 #group_end
    ///       |                       ^^^^^^^^^^
    /// ```
    pub fn render(&self, d: &Diagnostic) -> String {
        let mut out = String::new();
        match self.span_of(d) {
            Some(span) => {
                let file = self.file(span.file);
                let (line, col) = self.line_col(span);
                let _ = writeln!(
                    out,
                    "{}:{}:{}: {}: {}",
                    file.path.display(),
                    line,
                    col,
                    d.severity.label(),
                    d.message
                );
                let _ = write!(out, "{}", excerpt(&file.bytes, span, line, col));
            }
            None => {
                let path = d
                    .path
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "prism".into());
                let _ = writeln!(out, "{}: {}: {}", path, d.severity.label(), d.message);
            }
        }
        for note in &d.notes {
            let _ = writeln!(out, "  = note: {note}");
        }
        out
    }
}

/// Characters of a source line shown in an excerpt; a longer line is cut
/// to a window around the column, marked with `…` where it was cut.
const EXCERPT_CHARS: usize = 120;
/// How much of the line before the column a cut excerpt keeps.
const EXCERPT_BEFORE: usize = 40;

/// The bytes of the line holding offset `at` (at most `bytes.len()`), as
/// a range without its `\n`.
fn line_around(bytes: &[u8], at: usize) -> (usize, usize) {
    let start = bytes[..at]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let end = bytes[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |p| at + p);
    (start, end)
}

/// The source line of `span` (at `line`, `col`) and a caret line under
/// it: ` 12 | text` and `    |   ^^^`.
fn excerpt(bytes: &[u8], span: Span, line: usize, col: usize) -> String {
    let start = (span.start as usize).min(bytes.len());
    let (line_start, line_end) = line_around(bytes, start);
    let text: Vec<char> = String::from_utf8_lossy(&bytes[line_start..line_end])
        .trim_end_matches('\r')
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let end = (span.end as usize).clamp(start, line_end);
    let width = String::from_utf8_lossy(&bytes[start..end])
        .chars()
        .count()
        .max(1);
    // `col` counts from 1; at the end of the line it is one past the text.
    let at = (col - 1).min(text.len());
    let (from, to) = if text.len() <= EXCERPT_CHARS {
        (0, text.len())
    } else {
        let from = at.saturating_sub(EXCERPT_BEFORE);
        let to = (from + EXCERPT_CHARS).min(text.len());
        (to.saturating_sub(EXCERPT_CHARS).min(from), to)
    };
    let mut shown: String = text[from..to].iter().collect();
    let mut pad = at - from;
    if from > 0 {
        shown.insert(0, '…');
        pad += 1;
    }
    if to < text.len() {
        shown.push('…');
    }
    let carets = width.min(to.saturating_sub(at)).max(1);
    let gutter = line.to_string().len();
    format!(
        " {line} | {shown}\n {} | {}{}\n",
        " ".repeat(gutter),
        " ".repeat(pad),
        "^".repeat(carets)
    )
}

/// Collects the warnings of a load. Errors end a load and travel as `Err`.
#[derive(Default)]
pub struct Diagnostics {
    pub items: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn push(&mut self, d: Diagnostic) {
        self.items.push(d);
    }

    pub fn warn(&mut self, span: Span, message: impl Into<String>) {
        self.items.push(Diagnostic::warning(span, message));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(text: &str) -> SourceMap {
        let mut m = SourceMap::default();
        m.add(PathBuf::from("s.ray"), Arc::from(text.as_bytes()));
        m
    }

    #[test]
    fn renders_file_line_column_and_caret() {
        let m = map("#camera 0 0 0\r\n#shape_sphere 0 x 0 0 1\r\n");
        let d = Diagnostic::error(Span::new(0, 31, 32), "expected a number, found `x`");
        let text = m.render(&d);
        assert_eq!(
            text,
            "s.ray:2:17: error: expected a number, found `x`\n 2 | #shape_sphere 0 x 0 0 1\n   |                 ^\n"
        );
    }

    #[test]
    fn a_location_is_the_rendered_first_line_in_parts() {
        let m = map("#camera 0 0 0\r\n#shape_sphere 0 x 0 0 1  \r\n");
        let d = Diagnostic::warning(Span::new(0, 31, 32), "odd");
        assert!(m.render(&d).starts_with("s.ray:2:17: warning: odd\n"));
        assert_eq!(
            m.locate(&d),
            Location {
                path: Some(PathBuf::from("s.ray")),
                line: Some(2),
                column: Some(17),
                source_line: Some("#shape_sphere 0 x 0 0 1".into()),
            }
        );
        // No span: only the path; a span into another map counts as none.
        let file = Diagnostic::file_error(Path::new("gone.ray"), "not found");
        assert_eq!(
            m.locate(&file),
            Location {
                path: Some(PathBuf::from("gone.ray")),
                ..Location::default()
            }
        );
        let elsewhere = Diagnostic::error(Span::new(3, 0, 1), "elsewhere");
        assert_eq!(m.locate(&elsewhere), Location::default());
        assert_eq!(m.render(&elsewhere), "prism: error: elsewhere\n");
    }

    #[test]
    fn long_lines_are_windowed_around_the_column() {
        // An NFF-like file with its newlines turned into spaces: the error
        // is far past column 65,536 (a width `format!` cannot pad to).
        let mut text = "v 1 2 3 ".repeat(10_000);
        let at = text.len();
        text.push_str("oops 4 5");
        let m = map(&text);
        let d = Diagnostic::error(Span::new(0, at, at + 4), "unknown directive `oops`");
        let out = m.render(&d);
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(
            lines[0],
            format!("s.ray:1:{}: error: unknown directive `oops`", at + 1)
        );
        let source = lines[1].strip_prefix(" 1 | ").unwrap();
        let caret = lines[2].strip_prefix("   | ").unwrap();
        assert!(source.starts_with('…'), "{source}");
        assert!(source.chars().count() <= EXCERPT_CHARS + 2);
        let under: String = source.chars().skip(caret.len() - 4).take(4).collect();
        assert_eq!(under, "oops", "{out}");
        assert!(caret.ends_with("^^^^"));
    }

    #[test]
    fn invalid_bytes_count_as_one_column_and_never_shift_lines() {
        let m = SourceMap {
            files: vec![SourceFile {
                path: PathBuf::from("s.nff"),
                bytes: Arc::from(&b"v\xff\xfe\n\xc0 x\nb 1 2 3\nbad\n"[..]),
            }],
        };
        let d = Diagnostic::error(Span::new(0, 16, 19), "unknown `bad`");
        assert!(
            m.render(&d).starts_with("s.nff:4:1: error"),
            "{}",
            m.render(&d)
        );
        let d = Diagnostic::error(Span::new(0, 6, 7), "x");
        assert!(
            m.render(&d).starts_with("s.nff:2:3: error"),
            "{}",
            m.render(&d)
        );
    }

    #[test]
    fn span_at_end_of_file_has_a_caret() {
        let m = map("#camera");
        let d = Diagnostic::warning(Span::new(0, 7, 7), "unexpected end of file");
        let text = m.render(&d);
        assert!(text.starts_with("s.ray:1:8: warning: unexpected end of file\n"));
        assert!(text.ends_with("|        ^\n"), "{text}");
    }
}
