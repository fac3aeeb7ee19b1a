//! The diagnostics renderer on any file bytes and any span: the first 8
//! bytes choose the span's start and end, the rest is the file.
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::{Diagnostic, SourceMap, Span};
use std::path::PathBuf;
use std::sync::Arc;

fuzz_target!(|data: &[u8]| {
    if data.len() < 8 {
        return;
    }
    let word = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
    let (start, end) = (word(&data[0..4]), word(&data[4..8]));
    let text = &data[8..];
    let mut sources = SourceMap::default();
    let file = sources.add(PathBuf::from("f.ray"), Arc::from(text));
    // Spans inside the text, at its end, and past it.
    let len = text.len() + 2;
    let span = Span::new(file, start % len, end % (len + 1));
    let _ = sources.render(&Diagnostic::error(span, "fuzz").with_note("note"));
    let _ = sources.line_col(span);
});
