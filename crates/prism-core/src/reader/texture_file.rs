//! Texture images (BMP, PNG, JPEG, PPM, TGA) decoded with the `image` crate
//! into linear RGB floats, row 0 at the top.

use crate::scene::TextureImage;
use std::path::Path;

/// Largest texture accepted (pixels), so a corrupt header cannot make us
/// allocate gigabytes.
const MAX_TEXELS: u64 = 1 << 26;

/// Decodes the bytes of the texture file `path`: the format from the
/// content where it has a signature, else from the extension (TGA has no
/// signature).
pub fn decode(bytes: &[u8], path: &Path) -> Result<TextureImage, String> {
    let reader = || {
        let mut r = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| e.to_string())?;
        if r.format().is_none() {
            r.set_format(image::ImageFormat::from_path(path).map_err(|e| e.to_string())?);
        }
        Ok::<_, String>(r)
    };
    let (w, h) = reader()?.into_dimensions().map_err(|e| e.to_string())?;
    if w as u64 * h as u64 > MAX_TEXELS {
        return Err(format!(
            "{w}×{h} is larger than the {MAX_TEXELS}-texel limit"
        ));
    }
    let img = reader()?.decode().map_err(|e| e.to_string())?.to_rgb8();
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
