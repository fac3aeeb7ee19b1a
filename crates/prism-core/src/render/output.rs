//! Image files (SPEC section 5): the format comes from the file extension;
//! the bytes are made here, and whoever writes them to disk writes them
//! completely or not at all (the `prism` command writes a temporary file and
//! renames it).
//!
//! * `.png` (also a path without an extension), `.ppm` (binary P6), `.bmp`:
//!   8 bits per channel, quantised as [`Film::to_rgb8`](super::Film::to_rgb8) does;
//! * `.pfm` (little-endian, rows bottom to top as the format wants) and
//!   `.exr` (32-bit float RGB, lossless compression): the unclamped linear
//!   values.
//!
//! Any other extension is an error (a mistyped `.pgn` should not silently
//! become a PNG). Extensions are matched ignoring case.

use super::aov::{to_displayable, Aov};
use super::film::Film;
use image::ImageEncoder;
use std::io::{self, Cursor};
use std::path::Path;

/// An image file format prism writes (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileFormat {
    /// PNG, 8-bit RGB.
    Png,
    /// Binary PPM (P6), 8-bit RGB.
    Ppm,
    /// BMP, 8-bit RGB.
    Bmp,
    /// Portable float map: little-endian f32 RGB, rows bottom to top.
    Pfm,
    /// OpenEXR: 32-bit float RGB, lossless compression.
    Exr,
}

impl FileFormat {
    /// The format named by `path`'s extension.
    pub fn from_path(path: &Path) -> io::Result<FileFormat> {
        let Some(ext) = path.extension() else {
            return Ok(FileFormat::Png);
        };
        match ext.to_string_lossy().to_ascii_lowercase().as_str() {
            "png" => Ok(FileFormat::Png),
            "ppm" => Ok(FileFormat::Ppm),
            "bmp" => Ok(FileFormat::Bmp),
            "pfm" => Ok(FileFormat::Pfm),
            "exr" => Ok(FileFormat::Exr),
            other => Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("unknown image extension `.{other}`; use .png, .ppm, .bmp, .pfm or .exr"),
            )),
        }
    }

    /// Whether the format keeps linear floating-point values.
    pub fn is_float(self) -> bool {
        matches!(self, FileFormat::Pfm | FileFormat::Exr)
    }
}

/// The bytes of an auxiliary image: raw values in `.pfm`/`.exr`, the
/// [`to_displayable`] mapping in 8-bit formats.
pub fn encode_aov(film: &Film, aov: Aov, format: FileFormat) -> io::Result<Vec<u8>> {
    if format.is_float() {
        encode(film, format)
    } else {
        encode(&to_displayable(film, aov), format)
    }
}

/// The file's bytes.
pub fn encode(film: &Film, format: FileFormat) -> io::Result<Vec<u8>> {
    let mut out = Cursor::new(Vec::new());
    let (w, h) = (film.width, film.height);
    match format {
        FileFormat::Png => image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&film.to_rgb8(), w, h, image::ExtendedColorType::Rgb8)
            .map_err(io::Error::other)?,
        FileFormat::Ppm => image::codecs::pnm::PnmEncoder::new(&mut out)
            .with_subtype(image::codecs::pnm::PnmSubtype::Pixmap(
                image::codecs::pnm::SampleEncoding::Binary,
            ))
            .write_image(&film.to_rgb8(), w, h, image::ExtendedColorType::Rgb8)
            .map_err(io::Error::other)?,
        FileFormat::Bmp => image::codecs::bmp::BmpEncoder::new(&mut out)
            .write_image(&film.to_rgb8(), w, h, image::ExtendedColorType::Rgb8)
            .map_err(io::Error::other)?,
        FileFormat::Pfm => return Ok(encode_pfm(film)),
        FileFormat::Exr => encode_exr(film, &mut out)?,
    }
    Ok(out.into_inner())
}

/// `PF`, `width height`, `-1.0` (negative: little-endian), then the rows
/// from the bottom of the image up, RGB f32 per pixel.
fn encode_pfm(film: &Film) -> Vec<u8> {
    let header = format!("PF\n{} {}\n-1.0\n", film.width, film.height);
    let mut out = Vec::with_capacity(header.len() + film.pixels.len() * 12);
    out.extend_from_slice(header.as_bytes());
    let w = film.width as usize;
    for row in film.pixels.chunks_exact(w.max(1)).rev() {
        for c in row {
            for v in c.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

fn encode_exr(film: &Film, out: &mut Cursor<Vec<u8>>) -> io::Result<()> {
    use exr::prelude::{Image, SpecificChannels, WritableImage};
    let w = film.width as usize;
    let channels = SpecificChannels::rgb(|pos: exr::math::Vec2<usize>| {
        let c = film.pixels[pos.y() * w + pos.x()];
        (c.x, c.y, c.z)
    });
    Image::from_channels((w, film.height as usize), channels)
        .write()
        .to_buffered(out)
        .map_err(io::Error::other)
}

/// Reads a PFM file made by [`encode`] (colour `PF`, either byte order).
pub fn decode_pfm(bytes: &[u8]) -> Result<Film, String> {
    let mut fields = Vec::new();
    let mut at = 0;
    // Three header fields separated by white space: "PF", "w h", scale.
    while fields.len() < 4 {
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        let start = at;
        while at < bytes.len() && !bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        if start == at {
            return Err("truncated PFM header".into());
        }
        fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
    }
    at += 1; // the single white-space byte before the data
    if fields[0] != "PF" {
        return Err(format!(
            "not a colour PFM file (starts with `{}`)",
            fields[0]
        ));
    }
    let parse = |s: &str| s.parse::<u32>().map_err(|_| format!("bad PFM size `{s}`"));
    let (w, h) = (parse(&fields[1])?, parse(&fields[2])?);
    let scale: f32 = fields[3]
        .parse()
        .map_err(|_| format!("bad PFM scale `{}`", fields[3]))?;
    let n = w as usize * h as usize;
    let data = bytes.get(at..).unwrap_or(&[]);
    if data.len() != n * 12 {
        return Err(format!(
            "PFM data is {} bytes, expected {}",
            data.len(),
            n * 12
        ));
    }
    let value = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if scale < 0.0 {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let mut film = Film::new(w, h);
    for (k, px) in data.chunks_exact(12).enumerate() {
        let (x, row_from_bottom) = (k % w as usize, k / w as usize);
        let c = glam::Vec3::new(value(&px[0..4]), value(&px[4..8]), value(&px[8..12]));
        film.set(x as u32, h - 1 - row_from_bottom as u32, c);
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Color;

    /// 2×2, unclamped values, top row distinct from the bottom one.
    fn film() -> Film {
        Film {
            width: 2,
            height: 2,
            pixels: vec![
                Color::new(1.5, -0.25, 0.5),
                Color::new(0.0, 1.0, 0.0),
                Color::new(f32::INFINITY, 2.0, 3.0),
                Color::new(0.125, 0.25, 1e-6),
            ],
        }
    }

    #[test]
    fn formats_from_extensions() {
        let f = |p: &str| FileFormat::from_path(Path::new(p));
        assert_eq!(f("a.png").unwrap(), FileFormat::Png);
        assert_eq!(f("a").unwrap(), FileFormat::Png);
        assert_eq!(f("dir/a.PPM").unwrap(), FileFormat::Ppm);
        assert_eq!(f("a.bmp").unwrap(), FileFormat::Bmp);
        assert_eq!(f("a.pfm").unwrap(), FileFormat::Pfm);
        assert_eq!(f("a.exr").unwrap(), FileFormat::Exr);
        assert!(f("a.jpg").unwrap_err().to_string().contains("`.jpg`"));
    }

    #[test]
    fn pfm_round_trip_keeps_raw_values_and_row_order() {
        let bytes = encode(&film(), FileFormat::Pfm).unwrap();
        assert!(bytes.starts_with(b"PF\n2 2\n-1.0\n"));
        // The first data row is the bottom of the image: pixel (0, 1) = (inf, 2, 3).
        let data = &bytes[b"PF\n2 2\n-1.0\n".len()..];
        assert_eq!(&data[0..4], &f32::INFINITY.to_le_bytes());
        assert_eq!(decode_pfm(&bytes).unwrap(), film());
    }

    #[test]
    fn exr_round_trip_keeps_raw_values() {
        let bytes = encode(&film(), FileFormat::Exr).unwrap();
        // The reader takes a path; the bytes go through a temporary file.
        let dir = crate::test_util::temp_dir("output-exr");
        let path = dir.join("f.exr");
        std::fs::write(&path, &bytes).unwrap();
        let read = exr::prelude::read_first_rgba_layer_from_file(
            &path,
            |res, _| vec![Color::ZERO; res.width() * res.height()],
            |px: &mut Vec<Color>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * 2 + pos.x()] = Color::new(r, g, b);
            },
        )
        .unwrap();
        assert_eq!(read.layer_data.channel_data.pixels, film().pixels);
    }

    #[test]
    fn eight_bit_formats_decode_to_the_quantised_bytes() {
        let expect = film().to_rgb8();
        // (1.5, -0.25, 0.5) -> (255, 0, 128); (0.125, 0.25, 1e-6) -> (32, 64, 0).
        assert_eq!(&expect[0..3], &[255, 0, 128]);
        assert_eq!(&expect[9..12], &[32, 64, 0]);
        for format in [FileFormat::Png, FileFormat::Ppm, FileFormat::Bmp] {
            let bytes = encode(&film(), format).unwrap();
            let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
            assert_eq!(img.as_raw(), &expect, "{format:?}");
        }
        assert!(encode(&film(), FileFormat::Ppm).unwrap().starts_with(b"P6"));
    }

    #[test]
    fn aov_files_are_raw_or_displayable() {
        let depth = Film {
            width: 2,
            height: 1,
            pixels: vec![Color::splat(1.0), Color::splat(f32::INFINITY)],
        };
        let pfm = encode_aov(&depth, Aov::Depth, FileFormat::Pfm).unwrap();
        assert_eq!(decode_pfm(&pfm).unwrap(), depth);
        let png = encode_aov(&depth, Aov::Depth, FileFormat::Png).unwrap();
        let shown = image::load_from_memory(&png).unwrap().to_rgb8();
        // One finite depth: white; the miss: black.
        assert_eq!(shown.as_raw(), &[255, 255, 255, 0, 0, 0]);
    }
}
