//! Key-frame files (`.key`): ray-format.md section 8.

use super::LoadContext;
use crate::diagnostics::{Diagnostic, FileId};
use crate::scene::Animation;

pub fn read(ctx: &mut LoadContext, file: FileId) -> Result<Animation, Diagnostic> {
    let _ = (ctx, file);
    todo!("key-frame reader")
}
