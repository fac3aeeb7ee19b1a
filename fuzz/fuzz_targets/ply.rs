//! The Ply reader on any bytes (detection skipped), every diagnostic
//! rendered: an error or warnings, never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::reader::{load_as, LoadOptions, MemoryFiles};
use prism_core::scene::Format;
use std::path::Path;
use std::sync::Arc;

fuzz_target!(|data: &[u8]| {
    let loaded = load_as(
        Format::Ply,
        Path::new("fuzz.ply"),
        Arc::from(data),
        Arc::new(MemoryFiles::new()),
        &LoadOptions::default(),
    );
    for d in loaded.all_diagnostics() {
        let _ = loaded.sources.render(d);
    }
});
