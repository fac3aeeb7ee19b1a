//! Format detection on any bytes, under each extension it gives hints for.
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::reader::detect_format;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for name in ["f.ray", "f.nff", "f.obj", "f.ply", "f"] {
        let _ = detect_format(data, Path::new(name));
    }
});
