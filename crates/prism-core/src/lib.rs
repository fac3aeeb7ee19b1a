//! prism-core: the scene model, the scene-file readers, geometry, acceleration
//! structures and the Whitted-style renderer behind the `prism` command.
//!
//! The rendering contract is `docs/spec.md`; module docs cite its sections as "SPEC n".

pub mod accel;
pub mod diagnostics;
pub mod error;
pub mod geometry;
pub(crate) mod kernels;
pub mod pipeline;
pub mod reader;
pub mod render;
pub mod scene;
#[cfg(test)]
mod test_util;

pub use diagnostics::{Diagnostic, Diagnostics, Severity, SourceMap, Span};
pub use error::Error;
pub use scene::Scene;
