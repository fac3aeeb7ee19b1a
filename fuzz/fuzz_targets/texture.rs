//! Texture decoding on any bytes: the format from the content, else from
//! the extension (TGA has no signature).
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::reader::decode_texture;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for name in ["t.tga", "t.bmp", "t.ppm"] {
        let _ = decode_texture(data, Path::new(name));
    }
});
