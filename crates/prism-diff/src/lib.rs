//! Image comparison for prism: how far a student's image is from the
//! reference, where, and (when it can tell) why.
//!
//! * [`picture`]: reading PNG, PPM, BMP, TGA, JPEG, PFM and EXR as 8-bit RGB;
//! * [`metrics`]: within-tolerance fractions, mean and max difference,
//!   PSNR, SSIM and ꟻLIP, per channel and overall;
//! * [`heatmap`]: the ꟻLIP error map as a picture;
//! * [`magnitude`]: a difference map needing no ꟻLIP (the largest channel
//!   difference of each pixel), as a picture;
//! * [`attribute`]: the likely cause of a difference, as one sentence;
//! * [`suspects`]: the causes only a render of the scene can tell (a term
//!   of the formula, shadows, depth, the refractive index), and where the
//!   differing pixels lie, by object;
//! * [`report`]: `prism diff`'s text and JSON;
//! * [`manifest`], [`grade`], [`html`]: `prism grade` for a whole class.
//!
//! The `prism` command is a thin layer over this crate.
//!
//! ꟻLIP, [`heatmap`], [`grade`] and [`html`] need the `flip` feature (on by
//! default; its C++ does not build for WebAssembly). Without it ꟻLIP is not
//! computed: [`Metrics::flip`] is `None`.

#![deny(missing_docs)]

pub mod attribute;
#[cfg(feature = "flip")]
pub mod grade;
#[cfg(feature = "flip")]
pub mod heatmap;
#[cfg(feature = "flip")]
pub mod html;
pub mod magnitude;
pub mod manifest;
pub mod metrics;
pub mod picture;
pub mod report;
pub mod suspects;

pub use metrics::{compare, Comparison, Metrics, Thresholds};
pub use picture::{Picture, ReadError};
