//! The numbers of a comparison, per channel and overall, all on 8-bit
//! levels (0-255), the values image files store:
//!
//! * `within`: the fraction of pixels whose channel differs by at most the
//!   tolerance (overall: all three channels within);
//! * `mean` and `max`: the absolute difference in levels;
//! * PSNR in dB, `10·log10(255² / MSE)`; identical images have an infinite
//!   PSNR (printed `inf`, `null` in JSON);
//! * SSIM as Wang, Bovik, Sheikh and Simoncelli (2004) define it: an 11×11
//!   Gaussian window of σ = 1.5, K1 = 0.01, K2 = 0.03, L = 255, averaged
//!   over every window that lies inside the image (pictures narrower or
//!   lower than 11 pixels use one window over the whole picture); overall
//!   is the mean of the channels;
//! * ꟻLIP (Andersson et al. 2020), NVIDIA's LDR perceptual difference, from
//!   its reference C++ implementation (the `nv-flip` crate) at 67 pixels per
//!   degree: 0 for identical, towards 1 for what an observer sees as most
//!   different; its per-pixel map is the heatmap.

use crate::picture::Picture;
use serde::{Serialize, Serializer};
use std::fmt;

/// A comparison's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Levels a channel may differ by and still count as within.
    pub tolerance: u8,
    /// Fraction of pixels that must be within for the images to agree.
    pub min_within: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            tolerance: 2,
            min_within: 0.995,
        }
    }
}

/// The numbers of one channel, or of all three together.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ChannelMetrics {
    /// Fraction of pixels within the tolerance, 0-1.
    pub within: f64,
    /// Mean absolute difference in levels.
    pub mean: f64,
    /// Largest absolute difference in levels.
    pub max: u8,
    /// Peak signal-to-noise ratio in dB; infinite when identical.
    #[serde(rename = "psnr_db", serialize_with = "finite_or_null")]
    pub psnr: f64,
    /// Structural similarity, 1 for identical.
    pub ssim: f64,
}

/// Everything a comparison measures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Picture width.
    pub width: u32,
    /// Picture height.
    pub height: u32,
    /// The tolerance `within` counts with.
    pub tolerance: u8,
    /// R, G and B.
    pub channels: Channels,
    /// All three channels.
    pub overall: ChannelMetrics,
    /// Pixels with at least one channel outside the tolerance.
    pub differing_pixels: u64,
    /// Mean ꟻLIP error, 0-1.
    pub flip: f64,
}

/// Per-channel numbers, serialised as `{"r": …, "g": …, "b": …}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Channels {
    /// Red.
    pub r: ChannelMetrics,
    /// Green.
    pub g: ChannelMetrics,
    /// Blue.
    pub b: ChannelMetrics,
}

impl Channels {
    /// The three, in R, G, B order, with their names.
    pub fn named(&self) -> [(&'static str, &ChannelMetrics); 3] {
        [("R", &self.r), ("G", &self.g), ("B", &self.b)]
    }
}

impl Metrics {
    /// Whether enough pixels are within the tolerance.
    pub fn agree(&self, min_within: f64) -> bool {
        self.overall.within >= min_within
    }
}

/// Two pictures that cannot be compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SizeMismatch {
    /// The first picture's width and height.
    pub a: (u32, u32),
    /// The second's.
    pub b: (u32, u32),
}

impl fmt::Display for SizeMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the images differ in size: {}×{} and {}×{}",
            self.a.0, self.a.1, self.b.0, self.b.1
        )
    }
}

impl std::error::Error for SizeMismatch {}

/// A comparison's numbers and its per-pixel ꟻLIP error map (row 0 at the
/// top, one value 0-1 per pixel), which the heatmap draws.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The numbers.
    pub metrics: Metrics,
    /// ꟻLIP error per pixel.
    pub flip_map: Vec<f32>,
}

/// Compares `test` with `reference`. Fails only when the sizes differ
/// (pictures are never empty: the reader refuses those, and so does this).
pub fn compare(
    reference: &Picture,
    test: &Picture,
    tolerance: u8,
) -> Result<Comparison, SizeMismatch> {
    let (a, b) = (reference, test);
    if (a.width, a.height) != (b.width, b.height)
        || a.pixel_count() == 0
        || a.rgb8.len() != 3 * a.pixel_count()
        || b.rgb8.len() != 3 * b.pixel_count()
    {
        return Err(SizeMismatch {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    let (w, h) = (a.width as usize, a.height as usize);
    let n = (w * h) as f64;
    let identical = a.rgb8 == b.rgb8;

    let mut channel = [ChannelMetrics {
        within: 0.0,
        mean: 0.0,
        max: 0,
        psnr: 0.0,
        ssim: 0.0,
    }; 3];
    let mut sq_total = 0u64;
    for (c, m) in channel.iter_mut().enumerate() {
        let (mut within, mut sum, mut sq, mut max) = (0u64, 0u64, 0u64, 0u8);
        for (pa, pb) in a.rgb8[c..]
            .iter()
            .step_by(3)
            .zip(b.rgb8[c..].iter().step_by(3))
        {
            let d = pa.abs_diff(*pb);
            within += u64::from(d <= tolerance);
            sum += u64::from(d);
            sq += u64::from(d) * u64::from(d);
            max = max.max(d);
        }
        sq_total += sq;
        *m = ChannelMetrics {
            within: within as f64 / n,
            mean: sum as f64 / n,
            max,
            psnr: psnr(sq as f64 / n),
            // Identical planes give exactly 1 from the formula; skipping
            // the filtering saves most of the time of a correct submission.
            ssim: if identical {
                1.0
            } else {
                ssim(&plane(&a.rgb8, c), &plane(&b.rgb8, c), w, h)
            },
        };
    }
    let differing = a
        .rgb8
        .chunks_exact(3)
        .zip(b.rgb8.chunks_exact(3))
        .filter(|(pa, pb)| (0..3).any(|c| pa[c].abs_diff(pb[c]) > tolerance))
        .count() as u64;
    let overall = ChannelMetrics {
        within: 1.0 - differing as f64 / n,
        mean: channel.iter().map(|m| m.mean).sum::<f64>() / 3.0,
        max: channel.iter().map(|m| m.max).max().unwrap_or(0),
        psnr: psnr(sq_total as f64 / (3.0 * n)),
        ssim: channel.iter().map(|m| m.ssim).sum::<f64>() / 3.0,
    };
    // ꟻLIP of identical pictures is 0 everywhere (every term is a
    // difference); the reference implementation costs tens of
    // milliseconds a picture, so it runs only where there is something
    // to see.
    let flip_map = if identical {
        vec![0.0; w * h]
    } else {
        flip_map(a, b)
    };
    let flip = flip_map.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    Ok(Comparison {
        metrics: Metrics {
            width: a.width,
            height: a.height,
            tolerance,
            channels: Channels {
                r: channel[0],
                g: channel[1],
                b: channel[2],
            },
            overall,
            differing_pixels: differing,
            flip,
        },
        flip_map,
    })
}

fn psnr(mse: f64) -> f64 {
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

fn finite_or_null<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

fn plane(rgb8: &[u8], c: usize) -> Vec<f64> {
    rgb8[c..].iter().step_by(3).map(|&v| f64::from(v)).collect()
}

/// Side of the SSIM window and its Gaussian's standard deviation.
const WINDOW: usize = 11;
const SIGMA: f64 = 1.5;

fn gaussian() -> [f64; WINDOW] {
    let r = (WINDOW / 2) as f64;
    let mut g = [0.0f64; WINDOW];
    for (i, v) in g.iter_mut().enumerate() {
        let d = i as f64 - r;
        *v = (-d * d / (2.0 * SIGMA * SIGMA)).exp();
    }
    let sum: f64 = g.iter().sum();
    g.map(|v| v / sum)
}

/// Mean SSIM of two planes of levels.
/// In f64 throughout: variances are differences of large means
/// (E[x²] − E[x]²), and f32 rounding would show in the fourth decimal.
fn ssim(x: &[f64], y: &[f64], w: usize, h: usize) -> f64 {
    const C1: f64 = (0.01 * 255.0) * (0.01 * 255.0);
    const C2: f64 = (0.03 * 255.0) * (0.03 * 255.0);
    let index = |mx: f64, my: f64, sxx: f64, syy: f64, sxy: f64| {
        ((2.0 * mx * my + C1) * (2.0 * sxy + C2)) / ((mx * mx + my * my + C1) * (sxx + syy + C2))
    };
    if w < WINDOW || h < WINDOW {
        // One uniform window over the whole picture: too small for 11×11.
        let n = (w * h) as f64;
        let mx = x.iter().sum::<f64>() / n;
        let my = y.iter().sum::<f64>() / n;
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        for (&a, &b) in x.iter().zip(y) {
            let (da, db) = (a - mx, b - my);
            sxx += da * da;
            syy += db * db;
            sxy += da * db;
        }
        return index(mx, my, sxx / n, syy / n, sxy / n);
    }
    let g = gaussian();
    let xx: Vec<f64> = x.iter().map(|v| v * v).collect();
    let yy: Vec<f64> = y.iter().map(|v| v * v).collect();
    let xy: Vec<f64> = x.iter().zip(y).map(|(a, b)| a * b).collect();
    let [mx, my, sxx, syy, sxy] =
        [x, y, &xx[..], &yy[..], &xy[..]].map(|p| blur_valid(p, w, h, &g));
    let (vw, vh) = (w - WINDOW + 1, h - WINDOW + 1);
    let mut total = 0.0f64;
    for i in 0..vw * vh {
        let (ux, uy) = (mx[i], my[i]);
        total += index(ux, uy, sxx[i] - ux * ux, syy[i] - uy * uy, sxy[i] - ux * uy);
    }
    total / (vw * vh) as f64
}

/// The Gaussian-weighted mean of every window inside the plane (MATLAB's
/// `filter2(w, x, 'valid')`), separably: rows, then columns.
fn blur_valid(p: &[f64], w: usize, h: usize, g: &[f64; WINDOW]) -> Vec<f64> {
    let vw = w - WINDOW + 1;
    let mut rows = vec![0.0f64; vw * h];
    for y in 0..h {
        let src = &p[y * w..(y + 1) * w];
        let dst = &mut rows[y * vw..(y + 1) * vw];
        for (k, &gk) in g.iter().enumerate() {
            for (d, s) in dst.iter_mut().zip(&src[k..k + vw]) {
                *d += gk * s;
            }
        }
    }
    let vh = h - WINDOW + 1;
    let mut out = vec![0.0f64; vw * vh];
    for y in 0..vh {
        let dst = &mut out[y * vw..(y + 1) * vw];
        for (k, &gk) in g.iter().enumerate() {
            let src = &rows[(y + k) * vw..(y + k + 1) * vw];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += gk * s;
            }
        }
    }
    out
}

/// ꟻLIP's per-pixel error, from NVIDIA's reference code. The sizes were
/// checked by the caller, so the crate's size assertions cannot fire.
#[cfg(feature = "flip")]
fn flip_map(a: &Picture, b: &Picture) -> Vec<f32> {
    let fa = nv_flip::FlipImageRgb8::with_data(a.width, a.height, &a.rgb8);
    let fb = nv_flip::FlipImageRgb8::with_data(b.width, b.height, &b.rgb8);
    nv_flip::flip(fa, fb, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
}

/// Without the `flip` feature ꟻLIP is not computed: NaN everywhere.
#[cfg(not(feature = "flip"))]
fn flip_map(a: &Picture, _: &Picture) -> Vec<f32> {
    vec![f32::NAN; a.pixel_count()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn picture(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Picture {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                v.extend_from_slice(&f(x, y));
            }
        }
        Picture::from_rgb8(w, h, v).unwrap()
    }

    /// A picture with structure in every channel.
    fn gradient(w: u32, h: u32) -> Picture {
        picture(w, h, |x, y| {
            [
                (x * 7 + y * 3) as u8 % 200 + 20,
                (x * 2 + y * 11) as u8 % 180 + 40,
                ((x ^ y) * 5) as u8 % 150 + 50,
            ]
        })
    }

    fn close(a: f64, b: f64, eps: f64) -> bool {
        (a - b).abs() <= eps
    }

    #[test]
    fn identical_pictures() {
        let a = gradient(20, 16);
        let m = compare(&a, &a, 2).unwrap().metrics;
        for (_, c) in m.channels.named() {
            assert_eq!((c.within, c.mean, c.max, c.ssim), (1.0, 0.0, 0, 1.0));
            assert!(c.psnr.is_infinite());
        }
        assert_eq!(m.overall.within, 1.0);
        assert_eq!(m.differing_pixels, 0);
        assert_eq!(m.flip, 0.0);
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["overall"]["psnr_db"], serde_json::Value::Null);
    }

    #[test]
    fn ssim_of_identical_is_one_through_the_windowed_formula() {
        // The shortcut for identical pictures is not taken here.
        let a = gradient(30, 20);
        let p = plane(&a.rgb8, 1);
        assert!(close(ssim(&p, &p, 30, 20), 1.0, 1e-6));
        assert!(close(ssim(&p[..25], &p[..25], 5, 5), 1.0, 1e-12));
    }

    #[test]
    fn one_level_shift() {
        // Every channel one level up: mean 1, max 1, MSE 1, so PSNR is
        // 20·log10(255) = 48.1308 dB; all within a tolerance of 2, none
        // within 0.
        let a = gradient(16, 12);
        let b = picture(16, 12, |x, y| {
            let i = 3 * (y * 16 + x) as usize;
            [a.rgb8[i] + 1, a.rgb8[i + 1] + 1, a.rgb8[i + 2] + 1]
        });
        let m = compare(&a, &b, 2).unwrap().metrics;
        for (_, c) in m.channels.named().into_iter().chain([("all", &m.overall)]) {
            assert_eq!((c.within, c.mean, c.max), (1.0, 1.0, 1));
            assert!(close(c.psnr, 48.130_803_6, 1e-6), "{}", c.psnr);
            assert!(c.ssim > 0.99 && c.ssim < 1.0, "{}", c.ssim);
        }
        let m0 = compare(&a, &b, 0).unwrap().metrics;
        assert_eq!(m0.overall.within, 0.0);
        assert_eq!(m0.differing_pixels, 16 * 12);
        assert!(m.flip > 0.0 && m.flip < 0.05, "{}", m.flip);
    }

    #[test]
    fn ssim_of_a_flat_shift_is_its_luminance_term() {
        // Flat 100 against flat 101 (both over 11×11 windows): variances and
        // covariance are 0, so SSIM = (2·100·101 + C1) / (100² + 101² + C1)
        // with C1 = 2.55² = 6.5025: 20206.5025 / 20207.5025.
        let a = picture(12, 11, |_, _| [100, 100, 100]);
        let b = picture(12, 11, |_, _| [101, 101, 101]);
        let m = compare(&a, &b, 2).unwrap().metrics;
        let expected = 20_206.502_5 / 20_207.502_5;
        assert!(close(m.overall.ssim, expected, 1e-9), "{}", m.overall.ssim);
    }

    #[test]
    fn a_single_bad_pixel() {
        // 10×10, pixel (3, 4) off by 100 in red: 99 of 100 within; red mean
        // 100/100 = 1, max 100, MSE 10000/100 so PSNR = 10·log10(650.25) =
        // 28.1308; overall MSE 10000/300: 10·log10(1950.75) = 32.9020 (to four places).
        let a = gradient(10, 10);
        let mut b = a.clone();
        let i = 3 * (4 * 10 + 3);
        b.rgb8[i] = a.rgb8[i] + 100;
        let m = compare(&a, &b, 2).unwrap().metrics;
        assert_eq!(m.channels.r.within, 0.99);
        assert_eq!((m.channels.r.mean, m.channels.r.max), (1.0, 100));
        assert!(close(m.channels.r.psnr, 28.130_803_6, 1e-6));
        assert_eq!(m.channels.g.within, 1.0);
        assert!(m.channels.g.psnr.is_infinite());
        assert_eq!(m.overall.within, 0.99);
        assert_eq!(m.differing_pixels, 1);
        assert!(close(m.overall.mean, 1.0 / 3.0, 1e-12));
        assert_eq!(m.overall.max, 100);
        assert!(
            close(m.overall.psnr, 32.902_016, 1e-5),
            "{}",
            m.overall.psnr
        );
        assert!(m.agree(0.99) && !m.agree(0.995));
        // The error map is largest at the bad pixel.
        let c = compare(&a, &b, 2).unwrap();
        let worst = (0..100)
            .max_by(|&p, &q| c.flip_map[p].total_cmp(&c.flip_map[q]))
            .unwrap();
        assert_eq!(worst, 4 * 10 + 3);
    }

    #[test]
    fn swapped_red_and_blue() {
        // R = 200 and B = 50 everywhere, swapped: R and B differ by 150 at
        // every pixel, G not at all.
        let a = picture(12, 12, |_, _| [200, 90, 50]);
        let b = picture(12, 12, |_, _| [50, 90, 200]);
        let m = compare(&a, &b, 2).unwrap().metrics;
        assert_eq!(
            (m.channels.r.within, m.channels.r.mean, m.channels.r.max),
            (0.0, 150.0, 150)
        );
        assert_eq!(
            (m.channels.b.within, m.channels.b.mean, m.channels.b.max),
            (0.0, 150.0, 150)
        );
        assert_eq!((m.channels.g.within, m.channels.g.max), (1.0, 0));
        assert_eq!(m.overall.within, 0.0);
        assert!(close(m.overall.mean, 100.0, 1e-12));
        // MSE (2·150²)/3 = 15000: 10·log10(65025/15000) = 6.36989 dB.
        assert!(close(m.overall.psnr, 6.369_891, 1e-5), "{}", m.overall.psnr);
        assert!(m.flip > 0.3, "{}", m.flip);
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(&gradient(4, 4), &gradient(4, 5), 2).unwrap_err();
        assert_eq!(e.to_string(), "the images differ in size: 4×4 and 4×5");
    }

    #[test]
    fn flip_matches_the_reference_tools_mean_on_its_test_pair() {
        // NVIDIA's ꟻLIP tool gives a mean of 0.133285 for this pair (the
        // value the nv-flip crate's own test checks against the tool).
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let r = Picture::open(&dir.join("tree-ref.png")).unwrap();
        let t = Picture::open(&dir.join("tree-test.png")).unwrap();
        let m = compare(&r, &t, 2).unwrap().metrics;
        assert!(close(m.flip, 0.133_285, 1e-4), "{}", m.flip);
    }
}
