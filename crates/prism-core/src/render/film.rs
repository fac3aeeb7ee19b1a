//! The rendered image in linear RGB, and its quantisation to 8 bits
//! (SPEC section 5).

use crate::kernels::lanes::truncate_lanes;
use crate::scene::Color;
use glam::Vec4;

/// A `width × height` image of linear, unclamped RGB values; row 0 is the
/// top of the image, pixels left to right within a row.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` pixels, row-major from the top row: pixel `(x, y)`
    /// is at `y·width + x`.
    pub pixels: Vec<Color>,
}

impl Film {
    /// A black film. The caller checks the size first
    /// ([`super::RenderOptions::validate`]).
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![Color::ZERO; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y` counted from the top.
    pub fn get(&self, x: u32, y: u32) -> Color {
        self.pixels[self.index(x, y)]
    }

    /// Stores `c` at column `x`, row `y` counted from the top; panics
    /// outside the film, as [`Film::get`] does.
    pub fn set(&mut self, x: u32, y: u32, c: Color) {
        let i = self.index(x, y);
        self.pixels[i] = c;
    }

    fn index(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the film"
        );
        y as usize * self.width as usize + x as usize
    }

    /// 8-bit RGB bytes, row 0 first, each channel clamped to \[0,1\] and
    /// stored as `floor(255·c + 0.5)`, NaN as 0 (SPEC 5).
    pub fn to_rgb8(&self) -> Vec<u8> {
        quantize_all(&self.pixels)
    }
}

/// `pixels` as 8-bit RGB bytes, each channel [`quantize`]d.
pub fn quantize_all(pixels: &[Color]) -> Vec<u8> {
    // Sized up front and filled in place: growing a 4K frame's 25 MB by
    // doubling, or pushing three bytes at a time, cost more than the
    // quantising. Four channels at a time in vector lanes (`quantize4`):
    // one at a time, a 1920×1080 frame's 6.2 million channels took 30 ms of
    // CPU.
    let mut out = vec![0u8; 3 * pixels.len()];
    let mut runs = pixels.chunks_exact(4);
    let mut bytes = out.chunks_exact_mut(12);
    for (b, run) in (&mut bytes).zip(&mut runs) {
        let [p, q, r, s] = [0, 1, 2, 3].map(|k| run[k]);
        let lanes = [
            Vec4::new(p.x, p.y, p.z, q.x),
            Vec4::new(q.y, q.z, r.x, r.y),
            Vec4::new(r.z, s.x, s.y, s.z),
        ];
        for (b, v) in b.chunks_exact_mut(4).zip(lanes) {
            b.copy_from_slice(&quantize4(v));
        }
    }
    let rest = bytes.into_remainder().chunks_exact_mut(3);
    for (rgb, c) in rest.zip(runs.remainder()) {
        rgb.copy_from_slice(&c.to_array().map(quantize));
    }
    out
}

/// `quantize` of four channels: the same operations in vector lanes. The
/// vector `max` gives 0 for a NaN lane (SSE's and SIMD128's pseudo-maximum
/// return the second operand when the first is NaN, as `f32::max` does),
/// and the conversion truncates, which on [0.5, 255.5] is the floor.
fn quantize4(c: Vec4) -> [u8; 4] {
    let x = c.max(Vec4::ZERO).min(Vec4::ONE) * 255.0 + 0.5;
    truncate_lanes(x).map(|b| b as u8)
}

/// One channel to 8 bits: clamp to \[0,1\], then `floor(255·c + 0.5)` (halves
/// round up), no gamma curve (SPEC 5). NaN, which no correct scene makes,
/// becomes 0.
pub fn quantize(c: f32) -> u8 {
    // After the clamp `255·c + 0.5` lies in [0.5, 255.5], where the cast's
    // truncation is the floor; a NaN stays NaN through the clamp and casts
    // to 0. (`floor` itself is a library call on x86-64's baseline, which
    // has no rounding instruction.)
    (255.0 * c.clamp(0.0, 1.0) + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantize_all_keeps_the_pixel_and_channel_order() {
        let pixels = [
            Color::new(0.0, 0.5 / 255.0, 1.0),
            Color::new(-1.0, 2.0, f32::NAN),
            Color::new(0.2, 0.4, 0.6),
        ];
        assert_eq!(quantize_all(&pixels), [0, 1, 255, 0, 255, 0, 51, 102, 153]);
        assert!(quantize_all(&[]).is_empty());
    }

    #[test]
    fn quantize_clamps_and_rounds_halves_up() {
        assert_eq!(quantize(-0.5), 0);
        assert_eq!(quantize(0.0), 0);
        assert_eq!(quantize(1.0), 255);
        assert_eq!(quantize(7.0), 255);
        assert_eq!(quantize(f32::INFINITY), 255);
        assert_eq!(quantize(f32::NAN), 0);
        // 255·(0.5/255) + 0.5 = 1.0 exactly: the half rounds up to 1.
        assert_eq!(quantize(0.5 / 255.0), 1);
        // 0.5 · 255 = 127.5, + 0.5 = 128.
        assert_eq!(quantize(0.5), 128);
        // 0.2 · 255 = 51.0 (+0.5 floors to 51).
        assert_eq!(quantize(0.2), 51);
    }

    /// The cast, alone and in lanes, is the SPEC's `floor(255·c + 0.5)`,
    /// NaN as 0: at and a
    /// few ulps around every rounding boundary `(k + 0.5) / 255`, on a fine
    /// grid over [-0.5, 1.5], and at the special values.
    #[test]
    fn quantize_is_the_floor_of_the_spec() {
        let spec = |c: f32| {
            if c.is_nan() {
                0
            } else {
                (255.0 * c.clamp(0.0, 1.0) + 0.5).floor() as u8
            }
        };
        let near =
            |c: f32| (-8..=8).map(move |d: i32| f32::from_bits(c.to_bits().wrapping_add_signed(d)));
        let boundaries = (0..=256).flat_map(|k| near((k as f32 - 0.5) / 255.0));
        let grid = (0..=1 << 20).map(|i| -0.5 + 2.0 * i as f32 / (1 << 20) as f32);
        let special = [
            0.0,
            -0.0,
            1.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::MIN,
        ];
        for c in boundaries
            .chain(grid)
            .chain(special.into_iter().flat_map(near))
        {
            assert_eq!(quantize(c), spec(c), "{c:e} ({:#x})", c.to_bits());
            let lanes = quantize4(Vec4::new(c, 0.5, -c, f32::NAN));
            let expected = [spec(c), 128, spec(-c), 0];
            assert_eq!(lanes, expected, "{c:e} ({:#x})", c.to_bits());
        }
    }

    #[test]
    fn rows_are_stored_top_first() {
        let mut f = Film::new(2, 3);
        f.set(1, 0, Color::new(1.0, 0.0, 0.0));
        f.set(0, 2, Color::new(0.0, 0.0, 1.0));
        let b = f.to_rgb8();
        assert_eq!(b.len(), 2 * 3 * 3);
        assert_eq!(&b[3..6], &[255, 0, 0]);
        assert_eq!(&b[12..15], &[0, 0, 255]);
    }
}
