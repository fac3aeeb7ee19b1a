//! What a caller can do while a render runs: follow its progress and stop
//! it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A flag that stops a render: set it from any thread (a Ctrl-C handler, a
/// browser's Stop button) and the render stops within one tile's time,
/// returning [`crate::Error::Cancelled`] instead of an image. Clones share
/// the flag.
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not yet cancelled.
    pub fn new() -> CancelToken {
        CancelToken::default()
    }

    /// Asks every render watching this token to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`CancelToken::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The caller's hooks into a running render.
#[derive(Clone, Copy)]
pub struct Control<'a> {
    /// Called after each tile with (pixels done, pixels in the image), from
    /// whichever thread rendered the tile.
    pub progress: &'a (dyn Fn(u64, u64) + Sync),
    /// Checked before each tile.
    pub cancel: Option<&'a CancelToken>,
}

fn no_progress(_done: u64, _total: u64) {}

impl Default for Control<'_> {
    /// No progress reports, no cancellation.
    fn default() -> Self {
        Control {
            progress: &no_progress,
            cancel: None,
        }
    }
}

impl Control<'_> {
    pub(crate) fn cancelled(&self) -> bool {
        self.cancel.is_some_and(CancelToken::is_cancelled)
    }
}
