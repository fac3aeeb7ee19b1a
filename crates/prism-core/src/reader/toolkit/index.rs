//! Indices into a file's own tables (materials, vertices, included files):
//! the entry, or an error at the index naming how many entries the file
//! declares, worded alike for every table.

use crate::diagnostics::{Diagnostic, Span};

/// A table's name in a message: the index's noun ("material index 3") and
/// the entries' singular and plural ("1 material", "2 materials").
#[derive(Clone, Copy)]
pub(crate) struct TableNoun {
    index: &'static str,
    one: &'static str,
    many: &'static str,
}

impl TableNoun {
    pub(crate) const fn new(index: &'static str, one: &'static str, many: &'static str) -> Self {
        TableNoun { index, one, many }
    }
}

/// "this file declares N entries (indices 0 to N-1)".
pub(crate) fn declared(n: usize, noun: TableNoun) -> String {
    match n {
        0 => format!("this file declares no {}", noun.many),
        1 => format!("this file declares 1 {} (index 0)", noun.one),
        n => format!(
            "this file declares {n} {} (indices 0 to {})",
            noun.many,
            n - 1
        ),
    }
}

/// The error for index `i` read at `span` when the table has `len` entries.
pub(crate) fn out_of_range(i: i64, len: usize, span: Span, noun: TableNoun) -> Diagnostic {
    Diagnostic::error(
        span,
        format!(
            "{} index {i} is out of range: {}",
            noun.index,
            declared(len, noun)
        ),
    )
}

/// Entry `i` of `table`, or the out-of-range error at `span`.
pub(crate) fn entry<T: Copy>(
    table: &[T],
    i: i64,
    span: Span,
    noun: TableNoun,
) -> Result<T, Diagnostic> {
    usize::try_from(i)
        .ok()
        .and_then(|i| table.get(i))
        .copied()
        .ok_or_else(|| out_of_range(i, table.len(), span, noun))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MATERIAL: TableNoun = TableNoun::new("material", "material", "materials");

    #[test]
    fn entries_in_range_and_errors_naming_the_table() {
        let at = Span::new(0, 4, 5);
        assert_eq!(entry(&[7, 8], 1, at, MATERIAL).unwrap(), 8);
        let e = entry(&[7, 8], 2, at, MATERIAL).unwrap_err();
        assert_eq!(
            e.message,
            "material index 2 is out of range: this file declares 2 materials (indices 0 to 1)"
        );
        assert_eq!(e.span, Some(at));
        assert_eq!(
            entry(&[7], -1, at, MATERIAL).unwrap_err().message,
            "material index -1 is out of range: this file declares 1 material (index 0)"
        );
        assert_eq!(
            entry::<u32>(&[], 0, at, MATERIAL).unwrap_err().message,
            "material index 0 is out of range: this file declares no materials"
        );
    }
}
