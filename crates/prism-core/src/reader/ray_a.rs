//! `.ray` dialects a1 (Princeton COS426) and a2 (Kazhdan JHU/UVA):
//! ray-format.md sections 3 and 4.

use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId};
use crate::scene::Format;

pub fn read(
    ctx: &mut LoadContext,
    file: FileId,
    role: Role,
    format: Format,
) -> Result<Part, Diagnostic> {
    let _ = (ctx, file, role, format);
    todo!("a1/a2 reader")
}
