use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId};

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part, Diagnostic> {
    let _ = (ctx, file, role);
    todo!("ray_d reader")
}
