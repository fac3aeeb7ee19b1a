//! A difference map that needs no ꟻLIP (so it is in every build, the
//! WebAssembly one included): each pixel's largest channel difference in
//! levels, drawn in this module's own colours:
//!
//! * black: identical;
//! * dark blue: different, but within the tolerance;
//! * beyond the tolerance, on a logarithmic scale of the difference: dark
//!   red just outside it, through orange, to pale yellow at 255 levels.
//!
//! It shows *where* the pictures differ and by how many levels, not how
//! visible the difference is (that is ꟻLIP's heatmap, [`crate::heatmap`]).

use crate::metrics::SizeMismatch;
use crate::picture::Picture;

/// The colour of identical pixels.
pub const IDENTICAL: [u8; 3] = [0, 0, 0];
/// The colour of pixels that differ by at most the tolerance.
pub const WITHIN: [u8; 3] = [24, 44, 120];

/// Each pixel's largest channel difference between `a` and `b`, in levels
/// (`width × height` values, row 0 at the top).
pub fn magnitudes(a: &Picture, b: &Picture) -> Result<Vec<u8>, SizeMismatch> {
    if (a.width, a.height) != (b.width, b.height)
        || a.rgb8.len() != 3 * a.pixel_count()
        || b.rgb8.len() != 3 * b.pixel_count()
    {
        return Err(SizeMismatch {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    Ok(a.rgb8
        .chunks_exact(3)
        .zip(b.rgb8.chunks_exact(3))
        .map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0))
        .collect())
}

/// The colour of a difference of `d` levels under `tolerance`.
pub fn colour(d: u8, tolerance: u8) -> [u8; 3] {
    if d == 0 {
        return IDENTICAL;
    }
    if d <= tolerance {
        return WITHIN;
    }
    // 0 just outside the tolerance, 1 at 255 levels.
    let low = (f64::from(tolerance) + 1.0).ln();
    let span = 255f64.ln() - low;
    let s = if span > 0.0 {
        ((f64::from(d).ln() - low) / span).clamp(0.0, 1.0)
    } else {
        1.0
    };
    const STOPS: [[f64; 3]; 3] = [
        [150.0, 0.0, 0.0],
        [255.0, 140.0, 0.0],
        [255.0, 255.0, 200.0],
    ];
    let (from, to, t) = if s < 0.5 {
        (STOPS[0], STOPS[1], 2.0 * s)
    } else {
        (STOPS[1], STOPS[2], 2.0 * s - 1.0)
    };
    [0, 1, 2].map(|c| (from[c] + (to[c] - from[c]) * t).round() as u8)
}

/// The map `map` (`width × height` differences, row 0 at the top) as a
/// colour picture; `None` when the length does not match.
pub fn magnitude_heatmap(map: &[u8], width: u32, height: u32, tolerance: u8) -> Option<Picture> {
    if map.len() != width as usize * height as usize {
        return None;
    }
    let rgb8 = map.iter().flat_map(|&d| colour(d, tolerance)).collect();
    Picture::from_rgb8(width, height, rgb8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_channel_difference_per_pixel() {
        let a = Picture::from_rgb8(2, 1, vec![10, 20, 30, 0, 0, 0]).unwrap();
        let b = Picture::from_rgb8(2, 1, vec![12, 15, 30, 0, 0, 255]).unwrap();
        assert_eq!(magnitudes(&a, &b).unwrap(), vec![5, 255]);
        let c = Picture::from_rgb8(1, 2, vec![0; 6]).unwrap();
        assert_eq!(
            magnitudes(&a, &c).unwrap_err().to_string(),
            "the images differ in size: 2×1 and 1×2"
        );
    }

    #[test]
    fn colours_grow_with_the_difference() {
        assert_eq!(colour(0, 2), IDENTICAL);
        assert_eq!(colour(2, 2), WITHIN);
        assert_eq!(colour(3, 2), [150, 0, 0]);
        assert_eq!(colour(255, 2), [255, 255, 200]);
        assert_eq!(colour(255, 255), WITHIN);
        assert_eq!(colour(1, 0), [150, 0, 0]);
        // Brighter (in the sum of channels) as the difference grows.
        let sum = |d| colour(d, 2).iter().map(|&v| u32::from(v)).sum::<u32>();
        assert!((3..255).all(|d| sum(d) <= sum(d + 1)));
        let p = magnitude_heatmap(&[0, 1, 200], 3, 1, 2).unwrap();
        assert_eq!(&p.rgb8[..6], &[0, 0, 0, 24, 44, 120]);
        assert!(magnitude_heatmap(&[0], 2, 1, 2).is_none());
    }
}
