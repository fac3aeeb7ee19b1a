//! Texture images (BMP, PNG, JPEG, PPM, TGA) decoded with the `image` crate
//! into linear RGB floats, row 0 at the top.

use crate::scene::TextureImage;
use std::path::Path;

/// Largest texture accepted (pixels), so a corrupt header cannot make us
/// allocate gigabytes.
const MAX_TEXELS: u64 = 1 << 26;

pub fn decode(path: &Path) -> Result<TextureImage, String> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| e.to_string())?
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let (w, h) = reader.into_dimensions().map_err(|e| e.to_string())?;
    if w as u64 * h as u64 > MAX_TEXELS {
        return Err(format!(
            "{w}×{h} is larger than the {MAX_TEXELS}-texel limit"
        ));
    }
    let img = image::ImageReader::open(path)
        .map_err(|e| e.to_string())?
        .with_guessed_format()
        .map_err(|e| e.to_string())?
        .decode()
        .map_err(|e| e.to_string())?
        .to_rgb8();
    let texels = img
        .pixels()
        .map(|p| {
            [
                p[0] as f32 / 255.0,
                p[1] as f32 / 255.0,
                p[2] as f32 / 255.0,
            ]
        })
        .collect();
    Ok(TextureImage {
        width: img.width(),
        height: img.height(),
        texels,
    })
}
