//! Attribution: one line telling a student *why* their image differs from
//! the reference, when a cause can be named.
//!
//! This version knows only the pictures, not the scene, so it names the
//! mistakes that change where pixels go or how values are stored, not what
//! the tracer computed: rows written bottom to top, columns right to left,
//! both (a 180° turn), red and blue swapped (BGR output), and a gamma curve
//! of 2.2 applied where prism stores linear values (or undone where it
//! should not be). A hypothesis is named when the reference transformed by
//! it matches the submission (at least [`MATCHES`] of the pixels within the
//! tolerance) and matches better than the untransformed reference does, so
//! a symmetric scene that looks the same flipped is never called flipped.
//!
//! Hypotheses that need the renderer (a shading term removed or doubled,
//! no shadows, depth 1, a wrong index of refraction) come from renders of
//! the scene with the per-term images and are not decided here.

use crate::picture::Picture;

/// The fraction of pixels within the tolerance for a transformed
/// reference to count as matching the submission.
pub const MATCHES: f64 = 0.99;

/// The most likely geometric or storage mistake that turns `reference` into
/// `submission`, as a sentence addressed to the student; `None` when no
/// hypothesis fits (or the sizes differ).
pub fn attribute(reference: &Picture, submission: &Picture, tolerance: u8) -> Option<String> {
    if (reference.width, reference.height) != (submission.width, submission.height)
        || reference.rgb8.len() != submission.rgb8.len()
        || reference.pixel_count() == 0
    {
        return None;
    }
    let base = within(&reference.rgb8, &submission.rgb8, tolerance);
    if base >= MATCHES {
        return None;
    }
    let (w, h) = (reference.width as usize, reference.height as usize);
    storage_mistakes(&reference.rgb8, w, h)
        .into_iter()
        .map(|m| (within(&m.rgb8, &submission.rgb8, tolerance), m))
        .filter(|&(fit, _)| fit >= MATCHES && fit > base)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, m)| {
            format!(
                "your image matches the reference {}: {}",
                m.change, m.advice
            )
        })
}

/// A mistake in where pixels go or how values are stored, and the image
/// it makes of the reference.
pub struct StorageMistake {
    /// What it does, completing "your image matches the reference …".
    pub change: &'static str,
    /// What to do instead.
    pub advice: &'static str,
    /// The reference with the mistake made.
    pub rgb8: Vec<u8>,
}

/// Every storage mistake applied to `rgb8` (a `w × h` 8-bit RGB image).
pub fn storage_mistakes(rgb8: &[u8], w: usize, h: usize) -> Vec<StorageMistake> {
    let mistake = |change, advice, rgb8| StorageMistake {
        change,
        advice,
        rgb8,
    };
    vec![
        mistake(
            "flipped upside down",
            "write row 0 as the top of the image",
            flip(rgb8, w, h, false, true),
        ),
        mistake(
            "mirrored left to right",
            "column 0 is the left edge",
            flip(rgb8, w, h, true, false),
        ),
        mistake(
            "turned by 180°",
            "rows and columns are both reversed",
            flip(rgb8, w, h, true, true),
        ),
        mistake(
            "with red and blue swapped",
            "write RGB, not BGR",
            swap_red_blue(rgb8),
        ),
        mistake(
            "with gamma 2.2 applied",
            "store the linear values, no gamma curve",
            curve(rgb8, 1.0 / 2.2),
        ),
        mistake(
            "with gamma 2.2 undone (values raised to the power 2.2)",
            "store the linear values",
            curve(rgb8, 2.2),
        ),
    ]
}

/// Fraction of pixels whose three channels are all within `tolerance`.
fn within(a: &[u8], b: &[u8], tolerance: u8) -> f64 {
    crate::suspects::fit(a, b, tolerance).within
}

fn flip(p: &[u8], w: usize, h: usize, columns: bool, rows: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(p.len());
    for y in 0..h {
        let sy = if rows { h - 1 - y } else { y };
        for x in 0..w {
            let sx = if columns { w - 1 - x } else { x };
            let i = 3 * (sy * w + sx);
            out.extend_from_slice(&p[i..i + 3]);
        }
    }
    out
}

fn swap_red_blue(p: &[u8]) -> Vec<u8> {
    p.chunks_exact(3).flat_map(|c| [c[2], c[1], c[0]]).collect()
}

/// Every level `v` to `255·(v/255)^exponent`, rounded.
fn curve(p: &[u8], exponent: f64) -> Vec<u8> {
    let table: Vec<u8> = (0..=255u32)
        .map(|v| (255.0 * (f64::from(v) / 255.0).powf(exponent)).round() as u8)
        .collect();
    p.iter().map(|&v| table[v as usize]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A picture with no symmetry: every pixel different.
    fn scene(w: u32, h: u32) -> Picture {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                v.extend_from_slice(&[
                    (x * 20 + 10) as u8,
                    (y * 30 + 5) as u8,
                    ((x + y) * 9 + 60) as u8,
                ]);
            }
        }
        Picture::from_rgb8(w, h, v).unwrap()
    }

    fn transformed(p: &Picture, f: impl Fn(&[u8]) -> Vec<u8>) -> Picture {
        Picture::from_rgb8(p.width, p.height, f(&p.rgb8)).unwrap()
    }

    #[test]
    fn names_each_storage_mistake() {
        let r = scene(8, 6);
        let cases: [(Picture, &str); 6] = [
            (
                transformed(&r, |p| flip(p, 8, 6, false, true)),
                "upside down",
            ),
            (
                transformed(&r, |p| flip(p, 8, 6, true, false)),
                "left to right",
            ),
            (transformed(&r, |p| flip(p, 8, 6, true, true)), "180°"),
            (transformed(&r, swap_red_blue), "red and blue swapped"),
            (
                transformed(&r, |p| curve(p, 1.0 / 2.2)),
                "gamma 2.2 applied",
            ),
            (transformed(&r, |p| curve(p, 2.2)), "gamma 2.2 undone"),
        ];
        for (sub, words) in cases {
            let line = attribute(&r, &sub, 2).unwrap_or_default();
            assert!(line.contains(words), "{words}: {line:?}");
        }
    }

    #[test]
    fn says_nothing_without_a_fitting_cause() {
        let r = scene(8, 6);
        assert_eq!(attribute(&r, &r, 2), None);
        // Noise of one level: the submission matches already.
        let noisy = transformed(&r, |p| p.iter().map(|v| v.saturating_add(1)).collect());
        assert_eq!(attribute(&r, &noisy, 2), None);
        // A different picture altogether.
        let other = transformed(&r, |p| p.iter().map(|v| v.wrapping_mul(7)).collect());
        assert_eq!(attribute(&r, &other, 2), None);
        // A symmetric picture is not called flipped.
        let flat = Picture::from_rgb8(4, 4, vec![80; 48]).unwrap();
        assert_eq!(attribute(&flat, &flat, 0), None);
        assert_eq!(attribute(&r, &scene(6, 8), 2), None);
    }
}
