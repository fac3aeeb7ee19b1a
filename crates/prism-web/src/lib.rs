//! prism in the browser. `web/` loads this crate's WebAssembly build in Web
//! Workers: each worker loads the scene the page sends, then renders the
//! tiles the page hands out, on its own thread (a worker is the caller's
//! thread: no pool, no big stack), and sends back 8-bit pixels, the same
//! bytes `prism render` writes for those pixels.
//!
//! A worker also compares a student's own image with the page's render
//! ([`compare`]: `prism diff`'s numbers and a difference map).
//!
//! The logic is plain Rust ([`session`], [`compare`]), tested natively; [`bindings`]
//! (wasm32 only) is the thin wasm-bindgen face the JavaScript sees.

pub mod compare;
pub mod session;

#[cfg(target_arch = "wasm32")]
mod bindings;
