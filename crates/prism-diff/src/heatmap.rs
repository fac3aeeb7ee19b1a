//! Difference pictures: the ꟻLIP error map in ꟻLIP's own magma colour map
//! (black: no visible difference; through purple and orange to pale
//! yellow: the largest), alone or beside the two compared pictures, and
//! small thumbnails of them for the grading report.

use crate::picture::Picture;
use image::RgbImage;
use std::sync::OnceLock;

/// ꟻLIP's magma map, 256 RGB entries, as its reference code colours.
fn magma() -> &'static [u8] {
    static LUT: OnceLock<Vec<u8>> = OnceLock::new();
    LUT.get_or_init(|| nv_flip::magma_lut().to_vec())
}

/// The colour of an error value `v` (0-1), as ꟻLIP's tool maps it.
fn colour(v: f32) -> [u8; 3] {
    let i = ((v.clamp(0.0, 1.0) * 255.0).round() as usize).min(255);
    let lut = magma();
    [lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]]
}

/// The error map `map` (`width × height` values, row 0 at the top) as a
/// colour picture; `None` when the length does not match.
pub fn heatmap(map: &[f32], width: u32, height: u32) -> Option<Picture> {
    if map.len() != width as usize * height as usize {
        return None;
    }
    Picture::from_rgb8(width, height, map.iter().flat_map(|&v| colour(v)).collect())
}

/// Pictures of one height placed left to right with a 4-pixel grey gutter
/// between them; `None` when the heights differ or there is none.
pub fn side_by_side(pictures: &[&Picture]) -> Option<Picture> {
    const GUTTER: u32 = 4;
    let first = pictures.first()?;
    let h = first.height;
    if pictures.iter().any(|p| p.height != h) {
        return None;
    }
    let w = pictures.iter().map(|p| p.width).sum::<u32>() + GUTTER * (pictures.len() as u32 - 1);
    let mut out = Vec::with_capacity(3 * w as usize * h as usize);
    for y in 0..h as usize {
        for (i, p) in pictures.iter().enumerate() {
            if i > 0 {
                out.extend(std::iter::repeat_n(96u8, 3 * GUTTER as usize));
            }
            let row = 3 * p.width as usize;
            out.extend_from_slice(&p.rgb8[y * row..(y + 1) * row]);
        }
    }
    Picture::from_rgb8(w, h, out)
}

/// The size a thumbnail at most `max_w × max_h` of a `w × h` picture
/// takes, keeping its aspect; never larger than the picture.
pub fn thumbnail_size(w: u32, h: u32, max_w: u32, max_h: u32) -> (u32, u32) {
    let s = (max_w as f64 / w as f64)
        .min(max_h as f64 / h as f64)
        .min(1.0);
    (
        ((w as f64 * s).round() as u32).max(1),
        ((h as f64 * s).round() as u32).max(1),
    )
}

/// A picture scaled down to fit `max_w × max_h` (area-averaged, the
/// `image` crate's fast integer thumbnail: a class's report makes
/// thousands).
pub fn thumbnail(p: &Picture, max_w: u32, max_h: u32) -> Picture {
    let (tw, th) = thumbnail_size(p.width, p.height, max_w, max_h);
    if (tw, th) == (p.width, p.height) {
        return Picture {
            linear: None,
            ..p.clone()
        };
    }
    match RgbImage::from_raw(p.width, p.height, p.rgb8.clone()) {
        Some(img) => {
            let small = image::imageops::thumbnail(&img, tw, th);
            Picture {
                width: tw,
                height: th,
                rgb8: small.into_raw(),
                linear: None,
            }
        }
        // A picture whose bytes do not fill it (none the reader makes).
        None => Picture {
            linear: None,
            ..p.clone()
        },
    }
}

/// A thumbnail of the error map: each thumbnail pixel takes the largest
/// error of the pixels it covers, so one wrong pixel of a 640×480 image
/// still shows in a 160×120 thumbnail (averaging would dilute it to
/// nothing).
pub fn heatmap_thumbnail(
    map: &[f32],
    width: u32,
    height: u32,
    max_w: u32,
    max_h: u32,
) -> Option<Picture> {
    if map.len() != width as usize * height as usize || width == 0 || height == 0 {
        return None;
    }
    let (tw, th) = thumbnail_size(width, height, max_w, max_h);
    let mut small = vec![0.0f32; tw as usize * th as usize];
    for y in 0..height as usize {
        let ty = y * th as usize / height as usize;
        for x in 0..width as usize {
            let tx = x * tw as usize / width as usize;
            let cell = &mut small[ty * tw as usize + tx];
            *cell = cell.max(map[y * width as usize + x]);
        }
    }
    heatmap(&small, tw, th)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_error_is_black_and_full_error_is_bright() {
        let p = heatmap(&[0.0, 1.0], 2, 1).unwrap();
        assert_eq!(&p.rgb8[..3], &[0, 0, 4]);
        assert!(p.rgb8[3] > 240 && p.rgb8[4] > 240, "{:?}", &p.rgb8[3..]);
        assert!(heatmap(&[0.0], 2, 1).is_none());
    }

    #[test]
    fn panels_sit_left_to_right_with_a_gutter() {
        let a = Picture::from_rgb8(1, 1, vec![1, 2, 3]).unwrap();
        let b = Picture::from_rgb8(2, 1, vec![4, 5, 6, 7, 8, 9]).unwrap();
        let s = side_by_side(&[&a, &b]).unwrap();
        assert_eq!((s.width, s.height), (7, 1));
        assert_eq!(&s.rgb8[..3], &[1, 2, 3]);
        assert_eq!(&s.rgb8[3..6], &[96, 96, 96]);
        assert_eq!(&s.rgb8[15..], &[4, 5, 6, 7, 8, 9]);
        let tall = Picture::from_rgb8(1, 2, vec![0; 6]).unwrap();
        assert!(side_by_side(&[&a, &tall]).is_none());
    }

    #[test]
    fn a_single_error_survives_the_thumbnail() {
        let mut map = vec![0.0f32; 640 * 480];
        map[200 * 640 + 333] = 0.9;
        let t = heatmap_thumbnail(&map, 640, 480, 160, 120).unwrap();
        assert_eq!((t.width, t.height), (160, 120));
        let bright = t.rgb8.chunks_exact(3).filter(|c| c[0] > 100).count();
        assert_eq!(bright, 1);
        assert_eq!(thumbnail_size(64, 48, 160, 120), (64, 48));
        assert_eq!(thumbnail_size(1000, 100, 160, 120), (160, 16));
    }
}
