//! prism-core: the scene model, the scene-file readers, geometry, acceleration
//! structures and the Whitted-style renderer behind the `prism` command.
//!
//! The rendering contract is `docs/spec.md`; module docs cite its sections as "SPEC n".
//!
//! Front ends go through [`pipeline`] (load, build, render); the other
//! public modules hold what its inputs and results are made of:
//!
//! * [`scene`]: the scene model every reader produces;
//! * [`reader`]: loading scene files ([`reader::load`]) and the file sources
//!   a load reads from ([`reader::DiskFiles`], [`reader::MemoryFiles`]);
//! * [`geometry`]: the built [`geometry::World`] and its ray queries;
//! * [`render`]: options, execution control, the film, auxiliary outputs,
//!   image encoding and the automatic mesh view;
//! * [`accel`]: only the packet width of the BVH's packet queries.
//!
//! Problems with the input are [`Diagnostic`]s printed through a
//! [`SourceMap`]; every failure of the pipeline is an [`Error`].

#![deny(missing_docs)]

pub mod accel;
pub(crate) mod clock;
pub(crate) mod diagnostics;
pub(crate) mod error;
pub mod geometry;
pub(crate) mod kernels;
pub mod pipeline;
pub mod reader;
pub mod render;
pub mod scene;
#[cfg(test)]
mod test_util;

pub use diagnostics::{Diagnostic, FileId, Location, Severity, SourceFile, SourceMap, Span};
pub use error::Error;
pub use scene::Scene;
