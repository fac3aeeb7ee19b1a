//! What the reader targets share: one format's reader on any bytes
//! (detection skipped), every diagnostic rendered: an error or warnings,
//! never a panic or a hang.

use prism_core::reader::{load_as, LoadOptions, MemoryFiles};
use prism_core::scene::Format;
use std::path::Path;
use std::sync::Arc;

/// Reads `data` as the file `name` in `format` and renders what it reports.
pub fn read_as(format: Format, name: &str, data: &[u8]) {
    let loaded = load_as(
        format,
        Path::new(name),
        Arc::from(data),
        Arc::new(MemoryFiles::new()),
        &LoadOptions::default(),
    );
    for d in loaded.all_diagnostics() {
        let _ = loaded.sources.render(d);
    }
}
