//! The rendered image in linear RGB, and its quantisation to 8 bits
//! (SPEC section 5).

use crate::scene::Color;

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
    // quantising.
    let mut out = vec![0u8; 3 * pixels.len()];
    for (rgb, c) in out.chunks_exact_mut(3).zip(pixels) {
        rgb.copy_from_slice(&[quantize(c.x), quantize(c.y), quantize(c.z)]);
    }
    out
}

/// One channel to 8 bits: clamp to \[0,1\], then `floor(255·c + 0.5)` (halves
/// round up), no gamma curve (SPEC 5). NaN, which no correct scene makes,
/// becomes 0.
pub fn quantize(c: f32) -> u8 {
    if c.is_nan() {
        return 0;
    }
    (255.0 * c.clamp(0.0, 1.0) + 0.5).floor() as u8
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
