//! Texture lookup (SPEC section 3): bilinear, wrapping around at the edges,
//! texture coordinate `(0,0)` at the bottom-left corner of the image.

use crate::scene::{Color, TextureImage};
use glam::Vec2;

/// The texel colour at `uv`. Texel `(col, row)` (row 0 at the top of the
/// image) covers `u ∈ [col/w, (col+1)/w)`, `v ∈ [1-(row+1)/h, 1-row/h)` and
/// is exact at its centre; between centres the four nearest texels are
/// blended, and the neighbours of an edge texel are those of the opposite
/// edge (wrap-around). Non-finite coordinates read as 0.
pub fn sample(image: &TextureImage, uv: Vec2) -> Color {
    let (w, h) = (image.width as i64, image.height as i64);
    if w == 0 || h == 0 || image.texels.len() < (w * h) as usize {
        return Color::ONE;
    }
    let finite = |a: f32| if a.is_finite() { a as f64 } else { 0.0 };
    // Continuous texel coordinates, texel centres at integers.
    let x = finite(uv.x) * w as f64 - 0.5;
    let y = (1.0 - finite(uv.y)) * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let texel = |cx: f64, cy: f64| {
        let col = (cx as i64).rem_euclid(w);
        let row = (cy as i64).rem_euclid(h);
        Color::from_array(image.texels[(row * w + col) as usize])
    };
    let top = texel(x0, y0).lerp(texel(x0 + 1.0, y0), fx);
    let bottom = texel(x0, y0 + 1.0).lerp(texel(x0 + 1.0, y0 + 1.0), fx);
    top.lerp(bottom, fy)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2×2: top row red, green; bottom row blue, white.
    fn image() -> TextureImage {
        TextureImage {
            width: 2,
            height: 2,
            texels: vec![
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
        }
    }

    #[test]
    fn texel_centres_are_exact_and_origin_is_bottom_left() {
        let img = image();
        // Bottom-left texel (blue) has its centre at uv (0.25, 0.25).
        assert_eq!(
            sample(&img, Vec2::new(0.25, 0.25)),
            Color::new(0.0, 0.0, 1.0)
        );
        // Top-right texel (green) at (0.75, 0.75).
        assert_eq!(
            sample(&img, Vec2::new(0.75, 0.75)),
            Color::new(0.0, 1.0, 0.0)
        );
    }

    #[test]
    fn bilinear_blend_and_wrap() {
        let img = image();
        // Midway between the two bottom texels: (blue + white)/2.
        assert_eq!(
            sample(&img, Vec2::new(0.5, 0.25)),
            Color::new(0.5, 0.5, 1.0)
        );
        // u = 0 on the bottom row lies between the right edge's white and the left's blue.
        assert_eq!(
            sample(&img, Vec2::new(0.0, 0.25)),
            Color::new(0.5, 0.5, 1.0)
        );
        // Whole-number shifts wrap around.
        assert_eq!(
            sample(&img, Vec2::new(3.25, -1.75)),
            Color::new(0.0, 0.0, 1.0)
        );
        // The centre of the image blends all four: (1+0+0+1, 0+1+0+1, 0+0+1+1)/4.
        assert_eq!(sample(&img, Vec2::new(0.5, 0.5)), Color::new(0.5, 0.5, 0.5));
    }
}
