//! The harness the readers' unit tests share: read one text as one format
//! and look at the part, the error or the warnings.

use super::{LoadContext, Part};
use crate::diagnostics::{Diagnostic, FileId};
use crate::scene::{Material, MaterialId, Node, Shape};
use std::path::Path;
use std::sync::Arc;

pub struct Read {
    pub result: Result<Part, Diagnostic>,
    pub ctx: LoadContext,
}

/// A load of the file `path` whose text is `text`, before any reading.
pub fn context_with(path: &Path, text: &str) -> (LoadContext, FileId) {
    let mut ctx = LoadContext::new(
        path,
        Arc::new(crate::reader::DiskFiles),
        crate::reader::MAX_FILE_BYTES,
    );
    let file = ctx
        .sources
        .add(path.to_path_buf(), Arc::from(text.as_bytes()));
    (ctx, file)
}

/// Reads `text` as if it were the file `path`, with `reader`.
pub fn read_text(
    path: &Path,
    text: &str,
    reader: impl FnOnce(&mut LoadContext, FileId) -> Result<Part, Diagnostic>,
) -> Read {
    let (mut ctx, file) = context_with(path, text);
    let result = reader(&mut ctx, file);
    Read { result, ctx }
}

impl Read {
    pub fn part(&self) -> &Part {
        match &self.result {
            Ok(p) => p,
            Err(e) => panic!("unexpected error: {}", self.ctx.sources.render(e)),
        }
    }

    pub fn error(&self) -> &Diagnostic {
        self.result.as_ref().expect_err("expected an error")
    }

    pub fn warnings(&self) -> Vec<&str> {
        self.ctx
            .diags
            .items
            .iter()
            .map(|d| d.message.as_str())
            .collect()
    }

    /// The 1-based line of a diagnostic with a span.
    pub fn line(&self, d: &Diagnostic) -> usize {
        self.ctx.sources.line_col(d.span.unwrap()).0
    }

    pub fn material(&self, id: MaterialId) -> &Material {
        &self.ctx.scene.materials[id as usize]
    }

    /// The top-level analytic shapes with their materials.
    pub fn shapes(&self) -> Vec<(&Shape, MaterialId)> {
        self.part()
            .shapes
            .iter()
            .filter_map(|n| match n {
                Node::Shape {
                    shape, material, ..
                } => Some((shape, *material)),
                _ => None,
            })
            .collect()
    }
}
