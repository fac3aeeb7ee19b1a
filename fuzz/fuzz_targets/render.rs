//! Load (format detected), world build and a tiny render of any bytes: a
//! scene that loads must build and render, or fail with an error.
#![no_main]
use libfuzzer_sys::fuzz_target;
use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::reader::MemoryFiles;
use prism_core::render::{Control, Execution};

fuzz_target!(|data: &[u8]| {
    // The first byte picks the name the text goes by (its extension is a
    // detection hint).
    let Some((&pick, text)) = data.split_first() else {
        return;
    };
    let name = ["s.ray", "s.nff", "s.obj", "s.ply"][pick as usize % 4];
    let settings = RenderSettings {
        width: Some(8),
        height: Some(6),
        depth: 3,
        execution: Execution::CallerThread,
        ..RenderSettings::default()
    };
    let input = SceneInput::text(name, text.to_vec(), MemoryFiles::new());
    if let Ok(prepared) = Prepared::new(&input, &settings) {
        let _ = prepared.render(&Control::default());
    }
});
