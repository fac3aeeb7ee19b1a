//! The Ply reader on any bytes (detection skipped), every diagnostic
//! rendered: an error or warnings, never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::scene::Format;

mod read_as;

fuzz_target!(|data: &[u8]| read_as::read_as(Format::Ply, "fuzz.ply", data));
