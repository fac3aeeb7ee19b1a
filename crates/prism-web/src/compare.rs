//! "Compare with my image": a student's own render (any file `prism diff`
//! reads) against the page's current render, with `prism diff`'s numbers
//! (the same code, prism-diff's [`compare`](prism_diff::compare)) and a
//! difference map ([`prism_diff::magnitude`]; ꟻLIP, whose C++ does not
//! build for WebAssembly, is left to `prism diff`).

use prism_diff::attribute::attribute;
use prism_diff::magnitude::{magnitude_heatmap, magnitudes};
use prism_diff::report::DiffReport;
use prism_diff::{Picture, Thresholds};
use std::path::Path;

/// How the page's render is named in the report.
pub const REFERENCE_NAME: &str = "the page's render";

/// What replaces `prism diff`'s ꟻLIP line on the page.
pub const FLIP_LINE: &str = "FLIP  not computed in the browser (use `prism diff`)";

/// A comparison as the page shows it.
#[derive(Clone, Debug)]
pub struct Compared {
    /// The report `prism diff` makes of the two pictures (its ꟻLIP is not
    /// the page's: use [`Compared::text`] and [`Compared::json`]).
    pub report: DiffReport,
    /// `prism diff`'s table, with [`FLIP_LINE`] for its ꟻLIP line.
    pub text: String,
    /// `prism diff --json`'s object, with `"flip": null`.
    pub json: String,
    /// The difference map, RGBA8, row 0 at the top.
    pub heatmap: Vec<u8>,
    /// The student's picture as decoded, RGBA8.
    pub mine: Vec<u8>,
}

/// An RGBA8 frame (the page's canvas) as a picture; alpha is dropped.
pub fn rgba_picture(width: u32, height: u32, rgba: &[u8]) -> Option<Picture> {
    if rgba.len() as u64 != 4 * width as u64 * height as u64 {
        return None;
    }
    let rgb8 = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Picture::from_rgb8(width, height, rgb8)
}

/// A picture as RGBA8 (alpha 255).
pub fn picture_rgba(p: &Picture) -> Vec<u8> {
    p.rgb8
        .chunks_exact(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect()
}

/// Decodes the student's file `name` (PNG, PPM, BMP, TGA, JPEG, PFM, EXR;
/// recognised from its bytes) as `prism diff` reads it; the error is the
/// CLI's message.
pub fn decode(name: &str, bytes: &[u8]) -> Result<Picture, String> {
    Picture::decode(bytes, Path::new(name)).map_err(|e| format!("prism: error: {e}\n"))
}

/// Compares the student's file `name` (its bytes `mine`) with the page's
/// render `reference`, as `prism diff REFERENCE MINE` with `thresholds`
/// would. Fails with the message to show when the file cannot be read or
/// the sizes differ.
pub fn compare(
    reference: &Picture,
    name: &str,
    mine: &[u8],
    thresholds: Thresholds,
) -> Result<Compared, String> {
    let picture = decode(name, mine)?;
    let tolerance = thresholds.tolerance;
    let comparison = prism_diff::compare(reference, &picture, tolerance).map_err(|e| {
        format!(
            "prism: error: the images differ in size: {REFERENCE_NAME} is {}×{}, {name} is {}×{}; \
             set Width and Height to {} and {} to render at your image's size\n",
            e.a.0, e.a.1, e.b.0, e.b.1, e.b.0, e.b.1
        )
    })?;
    let agree = comparison.metrics.agree(thresholds.min_within);
    let hint = if agree {
        None
    } else {
        attribute(reference, &picture, tolerance)
    };
    let report = DiffReport::new(REFERENCE_NAME, name, comparison.metrics, thresholds, hint);
    let text = report
        .text()
        .lines()
        .map(|l| if l.starts_with("FLIP") { FLIP_LINE } else { l })
        .fold(String::new(), |s, l| s + l + "\n");
    let mut json = serde_json::to_value(&report).unwrap_or_default();
    if let Some(o) = json.as_object_mut() {
        o.insert("flip".into(), serde_json::Value::Null);
    }
    let map = magnitudes(reference, &picture)
        .ok()
        .and_then(|m| magnitude_heatmap(&m, picture.width, picture.height, tolerance))
        .map(|p| picture_rgba(&p))
        .unwrap_or_default();
    Ok(Compared {
        report,
        text,
        json: serde_json::to_string_pretty(&json).unwrap_or_default(),
        heatmap: map,
        mine: picture_rgba(&picture),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use prism_core::render::output::{encode, FileFormat};

    /// A picture with structure in every channel.
    fn gradient(w: u32, h: u32) -> Picture {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                v.extend_from_slice(&[
                    ((x * 7 + y * 3) % 200 + 20) as u8,
                    ((x * 2 + y * 11) % 180 + 40) as u8,
                    (((x ^ y) * 5) % 150 + 50) as u8,
                ]);
            }
        }
        Picture::from_rgb8(w, h, v).unwrap()
    }

    /// The file of `p` in `format`, as `prism render` writes it.
    fn file(p: &Picture, format: FileFormat) -> Vec<u8> {
        encode(&p.to_film(), format).unwrap()
    }

    /// The reference with a few pixels changed, one by a single level.
    fn mine(reference: &Picture) -> Picture {
        let mut m = reference.clone();
        m.rgb8[0] += 1;
        m.rgb8[3 * 37 + 1] -= 30;
        m.rgb8[3 * 200 + 2] += 90;
        m
    }

    #[test]
    fn numbers_are_prism_diffs() {
        let reference = gradient(24, 18);
        let mine = mine(&reference);
        let c = compare(
            &reference,
            "mine.png",
            &file(&mine, FileFormat::Png),
            Thresholds::default(),
        )
        .unwrap();
        let want = prism_diff::compare(&reference, &mine, 2).unwrap().metrics;
        let got = &c.report.metrics;
        assert_eq!(got.channels, want.channels);
        assert_eq!(got.overall, want.overall);
        assert_eq!(got.differing_pixels, 2);
        assert_eq!(got.differing_pixels, want.differing_pixels);
        // 2 of 432 pixels differ: 99.537 % within, enough to agree.
        assert!(c.report.agree);
        // The CLI's table, line for line, but for its ꟻLIP.
        let cli = DiffReport::new(
            REFERENCE_NAME,
            "mine.png",
            want,
            Thresholds::default(),
            attribute(&reference, &mine, 2),
        )
        .text();
        for (page, cli) in c.text.lines().zip(cli.lines()) {
            if cli.starts_with("FLIP") {
                assert_eq!(page, FLIP_LINE);
            } else {
                assert_eq!(page, cli);
            }
        }
        assert_eq!(c.text.lines().count(), cli.lines().count());
        assert!(c
            .text
            .starts_with("the page's render vs mine.png: 24×18, tolerance 2 levels\n"));
        let j: serde_json::Value = serde_json::from_str(&c.json).unwrap();
        assert_eq!(j["flip"], serde_json::Value::Null);
        assert_eq!(j["differing_pixels"], 2);
        assert_eq!(j["channels"]["r"]["max"], 1);
        assert_eq!(j["channels"]["g"]["max"], 30);
        assert_eq!(j["agree"], true);
        // The map: black where identical, brighter where different.
        assert_eq!(c.heatmap.len(), 4 * 24 * 18);
        assert_eq!(&c.heatmap[4..8], &[0, 0, 0, 255]);
        assert_eq!(&c.heatmap[..4], &[24, 44, 120, 255]);
        assert!(c.heatmap[4 * 200] > 200, "{:?}", &c.heatmap[800..804]);
        assert_eq!(c.mine, picture_rgba(&mine));
    }

    #[test]
    fn identical_pictures_agree() {
        let reference = gradient(12, 12);
        let c = compare(
            &reference,
            "same.ppm",
            &file(&reference, FileFormat::Ppm),
            Thresholds::default(),
        )
        .unwrap();
        assert!(c.report.agree);
        assert_eq!(c.report.metrics.differing_pixels, 0);
        assert!(c
            .text
            .contains("\nall    100.000 %    0.000    0       inf   1.0000\n"));
        assert!(
            c.text.contains("agree: 0 of 144 pixels differ"),
            "{}",
            c.text
        );
        assert!(c.heatmap.chunks_exact(4).all(|p| p == [0, 0, 0, 255]));
    }

    #[test]
    fn sizes_that_differ_are_a_message() {
        let e = compare(
            &gradient(8, 6),
            "big.png",
            &file(&gradient(16, 12), FileFormat::Png),
            Thresholds::default(),
        )
        .unwrap_err();
        assert_eq!(
            e,
            "prism: error: the images differ in size: the page's render is 8×6, big.png is 16×12; \
             set Width and Height to 16 and 12 to render at your image's size\n"
        );
    }

    #[test]
    fn png_ppm_and_bmp_decode_to_the_same_bytes() {
        let p = gradient(7, 5);
        for (format, name) in [
            (FileFormat::Png, "a.png"),
            (FileFormat::Ppm, "a.ppm"),
            (FileFormat::Bmp, "a.bmp"),
        ] {
            let d = decode(name, &file(&p, format)).unwrap();
            assert_eq!((d.width, d.height), (7, 5), "{name}");
            assert_eq!(d.rgb8, p.rgb8, "{name}");
        }
        let e = decode("notes.txt", b"hello").unwrap_err();
        assert!(
            e.starts_with("prism: error: notes.txt: not an image"),
            "{e}"
        );
        let e = decode("cut.png", &file(&p, FileFormat::Png)[..20]).unwrap_err();
        assert!(e.starts_with("prism: error: cut.png: corrupt image"), "{e}");
    }

    #[test]
    fn canvas_frames_convert_both_ways() {
        let p = gradient(3, 2);
        let rgba = picture_rgba(&p);
        assert_eq!(rgba_picture(3, 2, &rgba).unwrap(), p);
        assert!(rgba_picture(3, 3, &rgba).is_none());
    }
}
