//! Image files as the comparison sees them: 8-bit RGB, row 0 at the top.
//!
//! PNG, PPM/PGM, BMP, TGA and JPEG go through the `image` crate (grey is
//! spread to three channels, 16-bit samples are rounded to 8, alpha is
//! dropped: a tracer's output has no meaningful coverage). PFM and EXR hold
//! linear floating-point values; they are kept in [`Picture::linear`] and
//! quantised exactly as `prism render` quantises its film
//! ([`Film::to_rgb8`]), so `prism render -o x.pfm` and `-o x.png` of one
//! scene read as the same picture.
//!
//! The format is recognised from the bytes, not from the name (students'
//! files are not always named for what they hold); the extension only
//! rejects files that are no image at all. Every failure is a
//! [`ReadError`] naming the file; no input makes the reader panic.

use prism_core::render::Film;
use prism_core::scene::Color;
use std::fmt;
use std::io::{self, Cursor};
use std::path::{Path, PathBuf};

/// The file extensions `prism diff` and `prism grade` read, lower case.
pub const EXTENSIONS: &[&str] = &[
    "png", "ppm", "pgm", "pnm", "bmp", "tga", "jpg", "jpeg", "pfm", "exr",
];

/// Largest picture accepted, in pixels: a corrupt header announcing a
/// huge size must fail as corrupt, not as an allocation of gigabytes.
const MAX_PIXELS: u64 = 1 << 28;

/// An image as 8-bit RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 × width × height` bytes, RGB, row 0 at the top.
    pub rgb8: Vec<u8>,
    /// The linear values of a float file (PFM, EXR), same layout as
    /// `rgb8`; `None` for 8-bit formats.
    pub linear: Option<Vec<f32>>,
}

/// Why a picture could not be read.
#[derive(Debug)]
pub enum ReadErrorKind {
    /// There is no file at the path.
    Missing,
    /// The file exists but could not be read.
    Io(io::Error),
    /// The bytes are no image format this module reads.
    UnknownFormat,
    /// The file claims a format but its content is damaged or cut short.
    Corrupt(String),
}

/// A picture that could not be read, with its path.
#[derive(Debug)]
pub struct ReadError {
    /// The file (or the name given to in-memory bytes).
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ReadErrorKind,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match &self.kind {
            ReadErrorKind::Missing => write!(f, "{p}: no such file"),
            ReadErrorKind::Io(e) => write!(f, "{p}: cannot read: {e}"),
            ReadErrorKind::UnknownFormat => write!(
                f,
                "{p}: not an image prism reads (PNG, PPM, BMP, TGA, JPEG, PFM, EXR)"
            ),
            ReadErrorKind::Corrupt(why) => write!(f, "{p}: corrupt image: {why}"),
        }
    }
}

impl std::error::Error for ReadError {}

impl Picture {
    /// An 8-bit picture; `None` when `rgb8` is not `3 × width × height`
    /// bytes long.
    pub fn from_rgb8(width: u32, height: u32, rgb8: Vec<u8>) -> Option<Picture> {
        (rgb8.len() as u64 == 3 * width as u64 * height as u64).then_some(Picture {
            width,
            height,
            rgb8,
            linear: None,
        })
    }

    /// A picture of linear RGB values (RGB interleaved, row 0 at the top),
    /// quantised as the renderer quantises; `None` when the length is not
    /// `3 × width × height`.
    pub fn from_linear(width: u32, height: u32, linear: Vec<f32>) -> Option<Picture> {
        if linear.len() as u64 != 3 * width as u64 * height as u64 {
            return None;
        }
        let film = Film {
            width,
            height,
            pixels: linear
                .chunks_exact(3)
                .map(|c| Color::new(c[0], c[1], c[2]))
                .collect(),
        };
        Some(Picture {
            width,
            height,
            rgb8: film.to_rgb8(),
            linear: Some(linear),
        })
    }

    /// This picture's 8-bit values as a film whose quantisation gives them
    /// back (`floor(255·v/255 + 0.5) = v`), so every format `prism render`
    /// writes can hold the picture.
    pub fn to_film(&self) -> Film {
        Film {
            width: self.width,
            height: self.height,
            pixels: self
                .rgb8
                .chunks_exact(3)
                .map(|c| Color::new(c[0] as f32, c[1] as f32, c[2] as f32) / 255.0)
                .collect(),
        }
    }

    /// The number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Reads the image file at `path`.
    pub fn open(path: &Path) -> Result<Picture, ReadError> {
        let err = |kind| ReadError {
            path: path.to_path_buf(),
            kind,
        };
        let bytes = std::fs::read(path).map_err(|e| {
            if e.kind() == io::ErrorKind::NotFound {
                err(ReadErrorKind::Missing)
            } else {
                err(ReadErrorKind::Io(e))
            }
        })?;
        Picture::decode(&bytes, path)
    }

    /// Decodes the bytes of an image file; `path` names it in errors.
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Picture, ReadError> {
        let corrupt = |why: String| ReadError {
            path: path.to_path_buf(),
            kind: ReadErrorKind::Corrupt(why),
        };
        if bytes.starts_with(b"PF") || bytes.starts_with(b"Pf") {
            return decode_pfm(bytes).map_err(corrupt);
        }
        if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
            return decode_exr(bytes).map_err(corrupt);
        }
        let format = match image::guess_format(bytes) {
            Ok(f) => f,
            // TGA has no magic number: only its name says what it is.
            Err(_) if has_extension(path, &["tga"]) => image::ImageFormat::Tga,
            Err(_) if has_extension(path, EXTENSIONS) && !bytes.is_empty() => {
                return Err(corrupt("the content matches no image format".into()))
            }
            Err(_) if bytes.is_empty() => return Err(corrupt("the file is empty".into())),
            Err(_) => {
                return Err(ReadError {
                    path: path.to_path_buf(),
                    kind: ReadErrorKind::UnknownFormat,
                })
            }
        };
        decode_8bit(bytes, format).map_err(corrupt)
    }
}

fn has_extension(path: &Path, list: &[&str]) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| list.contains(&e.as_str()))
}

fn check_size(width: u64, height: u64) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("empty image ({width}×{height})"));
    }
    if width.saturating_mul(height) > MAX_PIXELS {
        return Err(format!("{width}×{height} is larger than prism compares"));
    }
    Ok(())
}

fn decode_8bit(bytes: &[u8], format: image::ImageFormat) -> Result<Picture, String> {
    let mut reader = image::ImageReader::with_format(Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 16);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| e.to_string())?;
    check_size(decoded.width() as u64, decoded.height() as u64)?;
    let rgb = decoded.into_rgb8();
    let (w, h) = rgb.dimensions();
    Ok(Picture {
        width: w,
        height: h,
        rgb8: rgb.into_raw(),
        linear: None,
    })
}

/// `PF` (RGB) or `Pf` (grey), then width and height, then the scale whose
/// sign gives the byte order (negative: little-endian), one white-space
/// byte, and the rows from the bottom of the image up.
fn decode_pfm(bytes: &[u8]) -> Result<Picture, String> {
    let mut at = 0;
    let mut fields = Vec::with_capacity(4);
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
    let channels = match fields[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => return Err(format!("unknown PFM kind `{other}`")),
    };
    let size = |s: &str| s.parse::<u32>().map_err(|_| format!("bad PFM size `{s}`"));
    let (w, h) = (size(&fields[1])?, size(&fields[2])?);
    check_size(w as u64, h as u64)?;
    let scale: f32 = fields[3]
        .parse()
        .map_err(|_| format!("bad PFM scale `{}`", fields[3]))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(format!("bad PFM scale `{}`", fields[3]));
    }
    let little = scale < 0.0;
    // Exactly one white-space byte ends the header.
    let data = bytes.get(at + 1..).unwrap_or(&[]);
    let (wu, hu) = (w as usize, h as usize);
    let need = wu * hu * channels * 4;
    if data.len() < need {
        return Err(format!(
            "truncated PFM data: {} of {need} bytes",
            data.len()
        ));
    }
    let mut linear = vec![0.0f32; wu * hu * 3];
    for (row_from_bottom, row) in data[..need].chunks_exact(wu * channels * 4).enumerate() {
        let y = hu - 1 - row_from_bottom;
        for x in 0..wu {
            for c in 0..3 {
                let k = if channels == 3 { c } else { 0 };
                let b: [u8; 4] = row[(x * channels + k) * 4..][..4]
                    .try_into()
                    .map_err(|_| "truncated PFM data".to_string())?;
                let v = if little {
                    f32::from_le_bytes(b)
                } else {
                    f32::from_be_bytes(b)
                };
                linear[(y * wu + x) * 3 + c] = v;
            }
        }
    }
    Picture::from_linear(w, h, linear).ok_or_else(|| "inconsistent PFM size".into())
}

/// The first layer with R, G and B channels (any sample type, as f32).
fn decode_exr(bytes: &[u8]) -> Result<Picture, String> {
    use exr::prelude::{read, ReadChannels, ReadLayers};
    struct Pixels {
        width: usize,
        values: Vec<f32>,
        too_large: bool,
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| {
                let (w, h) = (size.width(), size.height());
                let too_large = check_size(w as u64, h as u64).is_err();
                Pixels {
                    width: w,
                    values: if too_large {
                        Vec::new()
                    } else {
                        vec![0.0; w * h * 3]
                    },
                    too_large,
                }
            },
            |p: &mut Pixels, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = (pos.y() * p.width + pos.x()) * 3;
                if let Some(dst) = p.values.get_mut(i..i + 3) {
                    dst.copy_from_slice(&[r, g, b]);
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    let pixels = image.layer_data.channel_data.pixels;
    if pixels.too_large {
        check_size(size.width() as u64, size.height() as u64)?;
    }
    Picture::from_linear(size.width() as u32, size.height() as u32, pixels.values)
        .ok_or_else(|| "inconsistent EXR size".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use prism_core::render::output::{encode, FileFormat};

    fn film() -> Film {
        // Values that quantise with rounding, clamping and NaN.
        Film {
            width: 3,
            height: 2,
            pixels: vec![
                Color::new(0.5, 0.2, 1.5),
                Color::new(-1.0, 0.5 / 255.0, f32::NAN),
                Color::new(0.1, 0.9, 0.33),
                Color::new(1.0, 0.0, 0.75),
                Color::new(0.002, 0.998, 0.5),
                Color::new(0.25, 0.125, 0.0625),
            ],
        }
    }

    #[test]
    fn the_film_quantises_back_to_every_level() {
        let bytes: Vec<u8> = (0..=255u8).flat_map(|v| [v, 255 - v, v / 2]).collect();
        let p = Picture::from_rgb8(256, 1, bytes.clone()).unwrap();
        let film = p.to_film();
        assert_eq!((film.width, film.height), (256, 1));
        assert_eq!(film.to_rgb8(), bytes);
    }

    fn decoded(format: FileFormat, name: &str) -> Picture {
        Picture::decode(&encode(&film(), format).unwrap(), Path::new(name)).unwrap()
    }

    #[test]
    fn float_files_quantise_like_the_png_of_the_same_film() {
        let png = decoded(FileFormat::Png, "a.png");
        assert_eq!(png.rgb8, film().to_rgb8());
        assert_eq!(png.linear, None);
        for (format, name) in [(FileFormat::Pfm, "a.pfm"), (FileFormat::Exr, "a.exr")] {
            let p = decoded(format, name);
            assert_eq!((p.width, p.height), (3, 2));
            assert_eq!(p.rgb8, png.rgb8, "{name}");
            let linear = p.linear.unwrap();
            assert_eq!(linear[0..3], [0.5, 0.2, 1.5]);
        }
        for (format, name) in [(FileFormat::Ppm, "a.ppm"), (FileFormat::Bmp, "a.bmp")] {
            assert_eq!(decoded(format, name).rgb8, png.rgb8, "{name}");
        }
    }

    #[test]
    fn pfm_big_endian_grey_and_bottom_up_rows() {
        // 1×2 grey, big-endian (positive scale): the first row stored is the
        // bottom one.
        let mut bytes = b"Pf\n1 2\n1.0\n".to_vec();
        bytes.extend_from_slice(&0.0f32.to_be_bytes());
        bytes.extend_from_slice(&1.0f32.to_be_bytes());
        let p = Picture::decode(&bytes, Path::new("g.pfm")).unwrap();
        assert_eq!(p.rgb8, vec![255, 255, 255, 0, 0, 0]);
    }

    #[test]
    fn tga_and_jpeg_read() {
        let rgb =
            image::RgbImage::from_fn(4, 2, |x, y| image::Rgb([x as u8 * 60, y as u8 * 100, 7]));
        let mut tga = Cursor::new(Vec::new());
        rgb.write_to(&mut tga, image::ImageFormat::Tga).unwrap();
        let p = Picture::decode(tga.get_ref(), Path::new("t.tga")).unwrap();
        assert_eq!(p.rgb8, rgb.as_raw().clone());
        let mut jpg = Cursor::new(Vec::new());
        rgb.write_to(&mut jpg, image::ImageFormat::Jpeg).unwrap();
        let p = Picture::decode(jpg.get_ref(), Path::new("t.jpg")).unwrap();
        assert_eq!((p.width, p.height), (4, 2));
    }

    #[test]
    fn damaged_files_are_errors_naming_the_file() {
        let png = encode(&film(), FileFormat::Png).unwrap();
        let pfm = encode(&film(), FileFormat::Pfm).unwrap();
        let exr = encode(&film(), FileFormat::Exr).unwrap();
        let cases: Vec<(&str, Vec<u8>)> = vec![
            ("cut.png", png[..png.len() / 2].to_vec()),
            ("cut.pfm", pfm[..pfm.len() - 1].to_vec()),
            ("head.pfm", b"PF\n3".to_vec()),
            ("scale.pfm", b"PF\n1 1\n0\n............".to_vec()),
            ("huge.pfm", b"PF\n99999999 99999999\n-1\n".to_vec()),
            ("cut.exr", exr[..exr.len() / 2].to_vec()),
            ("empty.png", Vec::new()),
            ("text.png", b"hello, not a picture".to_vec()),
        ];
        for (name, bytes) in cases {
            let e = Picture::decode(&bytes, Path::new(name)).unwrap_err();
            assert!(matches!(e.kind, ReadErrorKind::Corrupt(_)), "{name}: {e:?}");
            assert!(e.to_string().starts_with(name), "{e}");
        }
        let e = Picture::decode(b"hello", Path::new("notes.txt")).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::UnknownFormat), "{e:?}");
        let e = Picture::open(Path::new("/no/such/file.png")).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Missing), "{e:?}");
        assert_eq!(e.to_string(), "/no/such/file.png: no such file");
    }

    #[test]
    fn constructors_check_the_length() {
        assert!(Picture::from_rgb8(2, 2, vec![0; 12]).is_some());
        assert!(Picture::from_rgb8(2, 2, vec![0; 11]).is_none());
        assert!(Picture::from_linear(1, 1, vec![0.0; 2]).is_none());
    }
}
