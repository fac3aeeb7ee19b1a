//! What a render is asked to do, and the limits checked before anything is
//! allocated (SPEC section 6, last point).

use super::aov::Aov;
use super::camera::render_error;
use super::terms::TermChange;
use crate::diagnostics::Diagnostic;

/// Rendering parameters; `Default` gives the course defaults
/// (640×480, depth 5, cut-off 1e-4, shadows on, one sample).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels (at least 1).
    pub width: u32,
    /// Image height in pixels (at least 1).
    pub height: u32,
    /// Samples per pixel (SPEC 1); 1 is the pixel centre.
    pub samples: u32,
    /// Depth of the ray from the eye (SPEC 4); 0 adds no recursive terms.
    pub depth: u32,
    /// Branches whose weight's largest channel is below this are not traced.
    pub cutoff: f32,
    /// `false` is `--no-shadows`: every shadow factor is 1.
    pub shadows: bool,
    /// Shadow rays per sphere light and shaded point; 1 aims at the centre
    /// (a hard shadow).
    pub light_samples: u32,
    /// Which threads render the tiles.
    pub execution: Execution,
    /// Also produce this auxiliary image.
    pub aov: Option<Aov>,
    /// Largest number of bytes the render may allocate for images.
    pub memory_limit: u64,
    /// Render only this rectangle of the `width × height` image (its pixels
    /// are exactly those of the whole image there); `None`: all of it.
    pub region: Option<Region>,
    /// Scale one term of the formula at every hit (a deliberately wrong
    /// render, to compare a student's image with); `None`: the formula.
    pub term_change: Option<TermChange>,
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)`, rows counted from the top.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Region {
    /// Columns in the rectangle.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows in the rectangle.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels in the rectangle.
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
}

/// Which threads render a frame's tiles. Either way the image is the same
/// bytes (SPEC 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Execution {
    /// A pool of worker threads started for the render, `threads` of them,
    /// or one per core when `None`.
    Pool {
        /// Worker count (at least 1).
        threads: Option<usize>,
    },
    /// The calling thread alone, tile after tile, with no pool (a browser's
    /// worker, a caller that runs its own threads). The recursion then runs
    /// on the caller's stack: a few kilobytes per level of depth.
    CallerThread,
}

impl Default for Execution {
    fn default() -> Self {
        Execution::Pool { threads: None }
    }
}

/// Deepest recursion allowed: every level is a stack frame of the tracer.
pub const MAX_DEPTH: u32 = 256;
/// Most samples per pixel, and most shadow rays per sphere light.
pub const MAX_SAMPLES: u32 = 1 << 16;
/// Default [`RenderOptions::memory_limit`]: 4 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 4 << 30;

/// Bytes per pixel of one linear film (three f32).
const FILM_BYTES: u64 = 12;
/// Bytes per pixel of the 8-bit copy a writer makes.
const RGB8_BYTES: u64 = 3;

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 480,
            samples: 1,
            depth: 5,
            cutoff: 1e-4,
            shadows: true,
            light_samples: 1,
            execution: Execution::default(),
            aov: None,
            memory_limit: DEFAULT_MEMORY_LIMIT,
            term_change: None,
            region: None,
        }
    }
}

impl RenderOptions {
    /// The rectangle rendered: [`RenderOptions::region`], or the whole image.
    pub fn region(&self) -> Region {
        self.region.unwrap_or(Region {
            x0: 0,
            y0: 0,
            x1: self.width,
            y1: self.height,
        })
    }

    /// Bytes the render and the writing of its images need: one linear film
    /// (plus one for an AOV) and an 8-bit copy of each (saturating at
    /// `u64::MAX`). Samples are averaged as they are traced, so their number
    /// costs time, not memory.
    pub fn memory_needed(&self) -> u64 {
        let films = if self.aov.is_some() { 2 } else { 1 };
        let pixels = self.region().pixels();
        pixels.saturating_mul(films * (FILM_BYTES + RGB8_BYTES))
    }

    /// Checks every limit before anything is allocated.
    pub fn validate(&self) -> Result<(), Diagnostic> {
        if self.width == 0 || self.height == 0 {
            return Err(render_error(format!(
                "the image size {}×{} is empty; width and height must be at least 1",
                self.width, self.height
            )));
        }
        if let Some(r) = self.region {
            if r.width() == 0 || r.height() == 0 || r.x1 > self.width || r.y1 > self.height {
                return Err(render_error(format!(
                    "the region [{}, {}) × [{}, {}) is empty or not inside the {}×{} image",
                    r.x0, r.x1, r.y0, r.y1, self.width, self.height
                )));
            }
        }
        let need = self.memory_needed();
        if need > self.memory_limit {
            return Err(render_error(format!(
                "a {}×{} image needs {} of memory, more than the limit of {}",
                self.width,
                self.height,
                bytes_text(need),
                bytes_text(self.memory_limit)
            )));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(render_error(format!(
                "{} samples per pixel: the count must be between 1 and {MAX_SAMPLES}",
                self.samples
            )));
        }
        if self.light_samples == 0 || self.light_samples > MAX_SAMPLES {
            return Err(render_error(format!(
                "{} light samples: the count must be between 1 and {MAX_SAMPLES}",
                self.light_samples
            )));
        }
        if self.depth > MAX_DEPTH {
            return Err(render_error(format!(
                "recursion depth {} is more than the maximum {MAX_DEPTH}",
                self.depth
            )));
        }
        if !(self.cutoff.is_finite() && self.cutoff >= 0.0) {
            return Err(render_error(format!(
                "the cut-off {} must be a finite number ≥ 0",
                self.cutoff
            )));
        }
        if self.execution == (Execution::Pool { threads: Some(0) }) {
            return Err(render_error("the thread count must be at least 1"));
        }
        Ok(())
    }
}

/// `1536` -> "1.5 KiB", binary units.
fn bytes_text(b: u64) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{b} bytes")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(
            RenderOptions::default().validate().map_err(|e| e.message),
            Ok(())
        );
    }

    #[test]
    fn huge_images_say_how_much_memory_they_need() {
        // 100000² pixels × 15 bytes = 1.5e11 bytes = 139.7 GiB.
        let o = RenderOptions {
            width: 100_000,
            height: 100_000,
            ..Default::default()
        };
        let e = o.validate().unwrap_err();
        assert_eq!(
            e.message,
            "a 100000×100000 image needs 139.7 GiB of memory, more than the limit of 4.0 GiB"
        );
        // The largest u32 sizes do not overflow.
        let o = RenderOptions {
            width: u32::MAX,
            height: u32::MAX,
            aov: Some(Aov::Depth),
            ..Default::default()
        };
        // (2^32-1)² × 30 bytes saturates at u64::MAX = 16 EiB.
        assert!(o.validate().unwrap_err().message.contains("16.0 EiB"));
    }

    #[test]
    fn counts_and_depth_are_bounded() {
        let bad = [
            RenderOptions {
                samples: 0,
                ..Default::default()
            },
            RenderOptions {
                samples: MAX_SAMPLES + 1,
                ..Default::default()
            },
            RenderOptions {
                light_samples: 0,
                ..Default::default()
            },
            RenderOptions {
                depth: MAX_DEPTH + 1,
                ..Default::default()
            },
            RenderOptions {
                cutoff: f32::NAN,
                ..Default::default()
            },
            RenderOptions {
                execution: Execution::Pool { threads: Some(0) },
                ..Default::default()
            },
            RenderOptions {
                width: 0,
                ..Default::default()
            },
            RenderOptions {
                region: Some(Region {
                    x0: 10,
                    y0: 0,
                    x1: 10,
                    y1: 5,
                }),
                ..Default::default()
            },
            RenderOptions {
                region: Some(Region {
                    x0: 0,
                    y0: 0,
                    x1: 641,
                    y1: 5,
                }),
                ..Default::default()
            },
        ];
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }

    #[test]
    fn byte_units() {
        assert_eq!(bytes_text(12), "12 bytes");
        assert_eq!(bytes_text(1536), "1.5 KiB");
        assert_eq!(bytes_text(4 << 30), "4.0 GiB");
    }
}
