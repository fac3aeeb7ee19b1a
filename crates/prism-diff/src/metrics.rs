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
//!   different; its per-pixel map is the heatmap. Each value of the map
//!   depends only on the two pictures within [`flip_radius`] pixels of it,
//!   so the map is computed only around the pixels that differ (see
//!   [`flip_map`]), with the same values the whole-picture computation
//!   gives.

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
    /// Mean ꟻLIP error, 0-1; `None` when it was not computed (`prism
    /// grade` computes it only for the images that fail, unless told
    /// `--flip all`), serialised as `null`.
    pub flip: Option<f64>,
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

/// Compares `test` with `reference`: every number and the ꟻLIP map. Fails
/// only when the sizes differ (pictures are never empty: the reader
/// refuses those, and so does this).
pub fn compare(
    reference: &Picture,
    test: &Picture,
    tolerance: u8,
) -> Result<Comparison, SizeMismatch> {
    let mut metrics = measure(reference, test, tolerance)?;
    let flip_map = flip_map(reference, test);
    // Without the `flip` feature the map is NaN wherever the pictures
    // differ: not a number to report.
    metrics.flip = cfg!(feature = "flip").then(|| flip_mean(&flip_map));
    Ok(Comparison { metrics, flip_map })
}

/// Every number of [`compare`] but ꟻLIP (`flip` is `None`): the part that
/// decides whether the images agree, at a fraction of the cost.
pub fn measure(
    reference: &Picture,
    test: &Picture,
    tolerance: u8,
) -> Result<Metrics, SizeMismatch> {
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
    if a.rgb8 == b.rgb8 {
        // What the sums below come to for equal pictures, without the
        // passes over them (half of a class's images are copies).
        let same = ChannelMetrics {
            within: 1.0,
            mean: 0.0,
            max: 0,
            psnr: f64::INFINITY,
            ssim: 1.0,
        };
        return Ok(Metrics {
            width: a.width,
            height: a.height,
            tolerance,
            channels: Channels {
                r: same,
                g: same,
                b: same,
            },
            overall: same,
            differing_pixels: 0,
            flip: None,
        });
    }
    Ok(measure_sums(a, b, tolerance))
}

/// [`measure`] of two pictures of one size, summed over every pixel.
fn measure_sums(a: &Picture, b: &Picture, tolerance: u8) -> Metrics {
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
                ssim_channel(&a.rgb8, &b.rgb8, c, w, h)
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
    Metrics {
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
        flip: None,
    }
}

/// The mean of a ꟻLIP map, the number reported.
pub fn flip_mean(map: &[f32]) -> f64 {
    map.iter().map(|&v| f64::from(v)).sum::<f64>() / map.len().max(1) as f64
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

const C1: f64 = (0.01 * 255.0) * (0.01 * 255.0);
const C2: f64 = (0.03 * 255.0) * (0.03 * 255.0);

/// The SSIM index of one window from its means, variances and covariance.
#[inline(always)]
fn ssim_index(mx: f64, my: f64, sxx: f64, syy: f64, sxy: f64) -> f64 {
    ((2.0 * mx * my + C1) * (2.0 * sxy + C2)) / ((mx * mx + my * my + C1) * (sxx + syy + C2))
}

/// One uniform window over the whole picture, for pictures too small for
/// 11×11.
fn ssim_small(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (&a, &b) in x.iter().zip(y) {
        let (da, db) = (a - mx, b - my);
        sxx += da * da;
        syy += db * db;
        sxy += da * db;
    }
    ssim_index(mx, my, sxx / n, syy / n, sxy / n)
}

/// Mean SSIM of channel `c` of two `w × h` interleaved 8-bit RGB pictures,
/// in f64 throughout: variances are differences of large means
/// (E[x²] − E[x]²), and f32 rounding would show in the fourth decimal.
///
/// The five Gaussian-weighted means (x, y, x², y², xy) of every window
/// inside the picture (MATLAB's `filter2(w, x, 'valid')`) are computed
/// separably, rows then columns, a row of windows at a time from the 11
/// rows it covers (kept in a ring, so the working set stays in cache
/// rather than five whole-picture planes). A row of windows over rows
/// equal in both pictures is not computed: each of its windows has equal
/// means, variances and covariance, so its index is (A·B)/(A·B) = 1
/// exactly, which is added as computed. The sums run in the same order as
/// the plain whole-plane computation, so the result is the same to the bit
/// (the tests check it against that computation).
fn ssim_channel(a: &[u8], b: &[u8], c: usize, w: usize, h: usize) -> f64 {
    if w < WINDOW || h < WINDOW {
        return ssim_small(&plane(a, c), &plane(b, c));
    }
    let g = gaussian();
    let (vw, vh) = (w - WINDOW + 1, h - WINDOW + 1);
    let differs: Vec<bool> = (0..h)
        .map(|y| {
            let (ra, rb) = (
                &a[3 * w * y..3 * w * (y + 1)],
                &b[3 * w * y..3 * w * (y + 1)],
            );
            ra[c..].iter().step_by(3).ne(rb[c..].iter().step_by(3))
        })
        .collect();
    // Ring slot s holds the row-filtered x, y, x², y², xy of input row
    // `held[s]`, each `vw` long.
    let mut ring = vec![0.0f64; WINDOW * 5 * vw];
    let mut held = [usize::MAX; WINDOW];
    let mut line = vec![0.0f64; 5 * w];
    let mut sums = vec![0.0f64; 5 * vw];
    let mut total = 0.0f64;
    for y in 0..vh {
        if !differs[y..y + WINDOW].iter().any(|&d| d) {
            for _ in 0..vw {
                total += 1.0;
            }
            continue;
        }
        for r in y..y + WINDOW {
            let s = r % WINDOW;
            if held[s] != r {
                let (ra, rb) = (
                    &a[3 * w * r..3 * w * (r + 1)],
                    &b[3 * w * r..3 * w * (r + 1)],
                );
                let (x, rest) = line.split_at_mut(w);
                let (yv, rest) = rest.split_at_mut(w);
                let (xx, rest) = rest.split_at_mut(w);
                let (yy, xy) = rest.split_at_mut(w);
                for i in 0..w {
                    let (p, q) = (f64::from(ra[3 * i + c]), f64::from(rb[3 * i + c]));
                    x[i] = p;
                    yv[i] = q;
                    xx[i] = p * p;
                    yy[i] = q * q;
                    xy[i] = p * q;
                }
                let slot = &mut ring[s * 5 * vw..(s + 1) * 5 * vw];
                filter_rows(&line, w, slot, vw, &g);
                held[s] = r;
            }
        }
        filter_columns(&ring, vw, y, &mut sums, &g);
        let (mx, rest) = sums.split_at(vw);
        let (my, rest) = rest.split_at(vw);
        let (sxx, rest) = rest.split_at(vw);
        let (syy, sxy) = rest.split_at(vw);
        for i in 0..vw {
            let (ux, uy) = (mx[i], my[i]);
            total += ssim_index(ux, uy, sxx[i] - ux * ux, syy[i] - uy * uy, sxy[i] - ux * uy);
        }
    }
    total / (vw * vh) as f64
}

/// The row pass: each of the five `w`-long rows of `line` filtered into
/// `vw` values of `out`, `out[i] = Σₖ g[k]·row[i + k]` summed in k order.
fn filter_rows(line: &[f64], w: usize, out: &mut [f64], vw: usize, g: &[f64; WINDOW]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { filter_rows_avx2(line, w, out, vw, g) };
    }
    filter_rows_plain(line, w, out, vw, g)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn filter_rows_avx2(line: &[f64], w: usize, out: &mut [f64], vw: usize, g: &[f64; WINDOW]) {
    filter_rows_plain(line, w, out, vw, g)
}

#[inline(always)]
fn filter_rows_plain(line: &[f64], w: usize, out: &mut [f64], vw: usize, g: &[f64; WINDOW]) {
    for (src, dst) in line.chunks_exact(w).zip(out.chunks_exact_mut(vw)) {
        dst.fill(0.0);
        for (k, &gk) in g.iter().enumerate() {
            for (d, s) in dst.iter_mut().zip(&src[k..k + vw]) {
                *d += gk * s;
            }
        }
    }
}

/// The column pass for the row of windows starting at input row `y`:
/// `sums[q][i] = Σₖ g[k]·ring[row y + k][q][i]`, summed in k order.
fn filter_columns(ring: &[f64], vw: usize, y: usize, sums: &mut [f64], g: &[f64; WINDOW]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { filter_columns_avx2(ring, vw, y, sums, g) };
    }
    filter_columns_plain(ring, vw, y, sums, g)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn filter_columns_avx2(
    ring: &[f64],
    vw: usize,
    y: usize,
    sums: &mut [f64],
    g: &[f64; WINDOW],
) {
    filter_columns_plain(ring, vw, y, sums, g)
}

#[inline(always)]
fn filter_columns_plain(ring: &[f64], vw: usize, y: usize, sums: &mut [f64], g: &[f64; WINDOW]) {
    sums.fill(0.0);
    for (k, &gk) in g.iter().enumerate() {
        let s = (y + k) % WINDOW;
        let slot = &ring[s * 5 * vw..(s + 1) * 5 * vw];
        for (d, v) in sums.iter_mut().zip(slot) {
            *d += gk * v;
        }
    }
}

/// The pixels per degree ꟻLIP is computed at: the reference code's default
/// (a 0.7 m wide 4K monitor seen from 0.7 m).
#[cfg(feature = "flip")]
const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;
/// The same value where the reference code is not built.
#[cfg(not(feature = "flip"))]
const PIXELS_PER_DEGREE: f32 = 67.0;

/// How far ꟻLIP's filters reach at the pixels per degree in use: each value
/// of its map depends only on the two pictures' pixels at most this many
/// columns and rows away (10 at 67 pixels per degree).
pub fn flip_radius() -> usize {
    flip_radius_at(PIXELS_PER_DEGREE)
}

/// The reach of the larger of ꟻLIP's two separable filters, as its
/// reference code sizes them (`calculateSpatialFilterRadius` and
/// `setFeatureFilter`, in `f32` as there): the colour filter from the
/// largest Gaussian scale parameter (b = 0.04), the edge and point filter
/// from three standard deviations of 0.5 · 0.082 degrees. The two work on
/// the input pictures side by side (the edge filter does not read the
/// colour filter's output), so the reach is the larger, not the sum.
fn flip_radius_at(ppd: f32) -> usize {
    // The reference code's `PI` is the f32 3.14159265358979f, which is
    // this constant.
    let pi_sq = std::f32::consts::PI * std::f32::consts::PI;
    let spatial = (3.0f32 * (0.04f32 / (2.0f32 * pi_sq)).sqrt() * ppd).ceil();
    let feature = (3.0f32 * (0.5f32 * 0.082f32 * ppd)).ceil();
    spatial.max(feature) as usize
}

/// Side of the square tiles in which [`flip_map`] looks for differing
/// pixels.
const TILE: usize = 32;

/// A rectangle of pixels, `x0..x1` × `y0..y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Rect {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Rect {
    fn width(self) -> usize {
        self.x1 - self.x0
    }

    fn area(self) -> usize {
        self.width() * (self.y1 - self.y0)
    }

    /// Grown by `by` pixels on every side, clipped to a `w × h` picture.
    fn grow(self, by: usize, w: usize, h: usize) -> Rect {
        Rect {
            x0: self.x0.saturating_sub(by),
            y0: self.y0.saturating_sub(by),
            x1: (self.x1 + by).min(w),
            y1: (self.y1 + by).min(h),
        }
    }

    fn union(self, o: Rect) -> Rect {
        Rect {
            x0: self.x0.min(o.x0),
            y0: self.y0.min(o.y0),
            x1: self.x1.max(o.x1),
            y1: self.y1.max(o.y1),
        }
    }

    fn overlaps_columns(self, o: Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1
    }
}

/// ꟻLIP's per-pixel error map of `a` against `b` (same size), from NVIDIA's
/// reference code, computed only where it can be other than 0.
///
/// A value of the map depends only on the pixels within [`flip_radius`]
/// R of it (both filters are separable, clamp at the picture's edges and
/// work on the pictures pixel by pixel converted). Where the two pictures
/// are equal over that window every term is a difference of equal numbers,
/// and the value is exactly 0. So the map is 0 farther than R from every
/// differing pixel, and a pixel within R of one is computed, bit for bit as
/// on the whole picture, from a crop reaching R beyond it (or to the
/// picture's edge, where the crop's clamping is the picture's). The
/// differing pixels are gathered into rectangles of 32×32 tiles; each is
/// computed on a crop 2R larger on every side and its values up to R
/// beyond it are kept. When the crops would together cover as much as the
/// picture (differences everywhere), the whole picture is computed once.
/// The tests check the result against the whole-picture computation bit
/// for bit.
pub fn flip_map(a: &Picture, b: &Picture) -> Vec<f32> {
    let (w, h) = (a.width as usize, a.height as usize);
    let r = flip_radius();
    match flip_regions(&a.rgb8, &b.rgb8, w, h, r) {
        None => flip_map_whole(a.width, a.height, &a.rgb8, &b.rgb8),
        Some(cores) => {
            let mut map = vec![0.0f32; w * h];
            for core in cores {
                let crop = core.grow(2 * r, w, h);
                let keep = core.grow(r, w, h);
                let part = flip_map_whole(
                    crop.width() as u32,
                    (crop.y1 - crop.y0) as u32,
                    &cut(&a.rgb8, w, crop),
                    &cut(&b.rgb8, w, crop),
                );
                for y in keep.y0..keep.y1 {
                    let from = (y - crop.y0) * crop.width() + (keep.x0 - crop.x0);
                    map[y * w + keep.x0..y * w + keep.x1]
                        .copy_from_slice(&part[from..from + keep.width()]);
                }
            }
            map
        }
    }
}

/// The rectangles holding every pixel where `a` and `b` differ, `None`
/// when computing ꟻLIP on their crops (2 `r` larger) would cost as much as
/// the whole picture. No rectangles for identical pictures.
fn flip_regions(a: &[u8], b: &[u8], w: usize, h: usize, r: usize) -> Option<Vec<Rect>> {
    let (tw, th) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let mut marked = vec![false; tw * th];
    for y in 0..h {
        let (ra, rb) = (
            &a[3 * w * y..3 * w * (y + 1)],
            &b[3 * w * y..3 * w * (y + 1)],
        );
        if ra == rb {
            continue;
        }
        for tx in 0..tw {
            let m = &mut marked[(y / TILE) * tw + tx];
            let span = 3 * tx * TILE..3 * ((tx + 1) * TILE).min(w);
            *m = *m || ra[span.clone()] != rb[span];
        }
    }
    let cost = |c: Rect| c.grow(2 * r, w, h).area();
    // Joined when one crop costs no more than two.
    let joins = |p: Rect, q: Rect| cost(p.union(q)) <= cost(p) + cost(q);
    // Runs of marked tiles along each row of tiles, then downwards: a run
    // joins the rectangles of the row above that it overlaps.
    let (mut done, mut open) = (Vec::new(), Vec::<Rect>::new());
    for ty in 0..th {
        let mut runs: Vec<Rect> = Vec::new();
        for tx in (0..tw).filter(|&tx| marked[ty * tw + tx]) {
            let tile = Rect {
                x0: tx * TILE,
                y0: ty * TILE,
                x1: ((tx + 1) * TILE).min(w),
                y1: ((ty + 1) * TILE).min(h),
            };
            match runs.last_mut() {
                Some(last) if joins(*last, tile) => *last = last.union(tile),
                _ => runs.push(tile),
            }
        }
        let mut below = Vec::with_capacity(runs.len());
        for mut run in runs {
            open.retain(|&o| {
                let join = o.overlaps_columns(run) && joins(o, run);
                if join {
                    run = run.union(o);
                }
                !join
            });
            below.push(run);
        }
        done.append(&mut open);
        open = below;
    }
    done.append(&mut open);
    let total: usize = done.iter().map(|&c| cost(c)).sum();
    (total < w * h).then_some(done)
}

/// The pixels of `rect` of a `w`-wide 8-bit RGB picture.
fn cut(rgb8: &[u8], w: usize, rect: Rect) -> Vec<u8> {
    let mut out = Vec::with_capacity(3 * rect.area());
    for y in rect.y0..rect.y1 {
        out.extend_from_slice(&rgb8[3 * (y * w + rect.x0)..3 * (y * w + rect.x1)]);
    }
    out
}

/// ꟻLIP's per-pixel error over the whole of two `w × h` pictures, from
/// NVIDIA's reference code. The sizes were checked by the callers, so the
/// crate's size assertions cannot fire.
fn flip_map_whole(w: u32, h: u32, a: &[u8], b: &[u8]) -> Vec<f32> {
    #[cfg(all(test, feature = "flip"))]
    FLIP_WORK.with(|c| {
        let (calls, pixels) = c.get();
        c.set((calls + 1, pixels + w as usize * h as usize));
    });
    #[cfg(feature = "flip")]
    {
        let fa = nv_flip::FlipImageRgb8::with_data(w, h, a);
        let fb = nv_flip::FlipImageRgb8::with_data(w, h, b);
        nv_flip::flip(fa, fb, PIXELS_PER_DEGREE).to_vec()
    }
    // Without the `flip` feature (the WebAssembly build) there is no
    // reference code to call: the map is NaN, and `compare` reports no ꟻLIP.
    #[cfg(not(feature = "flip"))]
    {
        let _ = (a, b);
        vec![f32::NAN; w as usize * h as usize]
    }
}

#[cfg(all(test, feature = "flip"))]
thread_local! {
    /// The calls into nv-flip on this thread and the pixels they computed.
    static FLIP_WORK: std::cell::Cell<(usize, usize)> = const { std::cell::Cell::new((0, 0)) };
}

/// What the nv-flip calls of `f` on this thread came to: (calls, pixels).
#[cfg(all(test, feature = "flip"))]
pub(crate) fn flip_work<T>(f: impl FnOnce() -> T) -> (T, (usize, usize)) {
    let before = FLIP_WORK.with(|c| c.get());
    let out = f();
    let after = FLIP_WORK.with(|c| c.get());
    (out, (after.0 - before.0, after.1 - before.1))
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
        // Without the `flip` feature ꟻLIP is never computed.
        let flip = if cfg!(feature = "flip") {
            Some(0.0)
        } else {
            None
        };
        assert_eq!(m.flip, flip);
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["overall"]["psnr_db"], serde_json::Value::Null);
        // The shortcut for equal pictures gives what the sums give.
        assert_eq!(measure(&a, &a, 2).unwrap(), measure_sums(&a, &a, 2));
    }

    /// SSIM as first written here: five whole planes, each blurred over
    /// the whole picture, then the mean index; what [`ssim_channel`] must
    /// equal to the bit.
    fn ssim_planes(x: &[f64], y: &[f64], w: usize, h: usize) -> f64 {
        if w < WINDOW || h < WINDOW {
            return ssim_small(x, y);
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
            total += ssim_index(ux, uy, sxx[i] - ux * ux, syy[i] - uy * uy, sxy[i] - ux * uy);
        }
        total / (vw * vh) as f64
    }

    /// MATLAB's `filter2(w, x, 'valid')`, rows then columns.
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

    /// `ssim_channel` against the whole-plane computation, every channel,
    /// bit for bit; returns the three values.
    fn check_ssim(a: &Picture, b: &Picture) -> [f64; 3] {
        let (w, h) = (a.width as usize, a.height as usize);
        [0, 1, 2].map(|c| {
            let got = ssim_channel(&a.rgb8, &b.rgb8, c, w, h);
            let want = ssim_planes(&plane(&a.rgb8, c), &plane(&b.rgb8, c), w, h);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "channel {c}: {got} against {want}"
            );
            got
        })
    }

    #[test]
    fn ssim_of_identical_is_one_through_the_windowed_formula() {
        // The whole-plane computation, without any shortcut: exactly 1,
        // which is what ssim_channel adds for rows of equal windows.
        let a = gradient(30, 20);
        let p = plane(&a.rgb8, 1);
        assert_eq!(ssim_planes(&p, &p, 30, 20), 1.0);
        assert_eq!(ssim_channel(&a.rgb8, &a.rgb8, 1, 30, 20), 1.0);
        assert!(close(ssim_planes(&p[..25], &p[..25], 5, 5), 1.0, 1e-12));
    }

    #[test]
    fn row_by_row_ssim_equals_the_whole_plane_computation() {
        let a = textured(97, 61);
        // Differences everywhere (no row skipped): noise on every seventh
        // sample, as the grading benchmark's noisy class.
        let mut noisy = a.clone();
        for v in noisy.rgb8.iter_mut().step_by(7) {
            *v = v.saturating_add(1);
        }
        let s = check_ssim(&a, &noisy);
        assert!(s.iter().all(|&v| v < 1.0 && v > 0.9), "{s:?}");
        // A wrong patch in the middle, rows at the top and bottom edges
        // and single pixels: most rows of windows equal, skipped.
        let mut patch = a.clone();
        for y in 30..36 {
            for x in 40..52 {
                patch.rgb8[3 * (y * 97 + x)] ^= 0x5a;
            }
        }
        let s = check_ssim(&a, &patch);
        assert!(s[0] < 1.0 && s[1] == 1.0 && s[2] == 1.0, "{s:?}");
        let edges = with_pixel(&with_pixel(&a, 0, 0, [0, 0, 0]), 96, 60, [255, 255, 255]);
        let s = check_ssim(&a, &edges);
        assert!(s.iter().all(|&v| v < 1.0), "{s:?}");
        let mut far = with_pixel(&a, 5, 11, [1, 2, 3]);
        far = with_pixel(&far, 90, 49, [200, 100, 0]);
        check_ssim(&a, &far);
        // Unrelated pictures, the gradient against the texture.
        check_ssim(&gradient(97, 61), &a);
        // The smallest sizes with windows (one row or column of them), and
        // ones too small for a window.
        for (w, h) in [
            (11, 11),
            (11, 40),
            (40, 11),
            (12, 13),
            (10, 30),
            (30, 10),
            (3, 2),
        ] {
            let (p, q) = (textured(w, h), gradient(w, h));
            check_ssim(&p, &q);
            check_ssim(
                &p,
                &with_pixel(&p, w as usize / 2, h as usize - 1, [9, 9, 9]),
            );
        }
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
        if cfg!(feature = "flip") {
            let flip = m.flip.unwrap();
            assert!(flip > 0.0 && flip < 0.05, "{flip}");
        } else {
            assert_eq!(m.flip, None);
        }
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
        if !cfg!(feature = "flip") {
            return;
        }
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
        if cfg!(feature = "flip") {
            assert!(m.flip.unwrap() > 0.3, "{:?}", m.flip);
        }
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(&gradient(4, 4), &gradient(4, 5), 2).unwrap_err();
        assert_eq!(e.to_string(), "the images differ in size: 4×4 and 4×5");
    }

    #[test]
    #[cfg(feature = "flip")]
    fn flip_matches_the_reference_tools_mean_on_its_test_pair() {
        // NVIDIA's ꟻLIP tool gives a mean of 0.133285 for this pair (the
        // value the nv-flip crate's own test checks against the tool).
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let r = Picture::open(&dir.join("tree-ref.png")).unwrap();
        let t = Picture::open(&dir.join("tree-test.png")).unwrap();
        let m = compare(&r, &t, 2).unwrap().metrics;
        let flip = m.flip.unwrap();
        assert!(close(flip, 0.133_285, 1e-4), "{flip}");
    }

    #[test]
    fn measure_is_compare_without_flip() {
        let a = gradient(40, 30);
        let mut b = a.clone();
        b.rgb8[3 * (7 * 40 + 9) + 1] ^= 0x40;
        let full = compare(&a, &b, 2).unwrap().metrics;
        let m = measure(&a, &b, 2).unwrap();
        assert_eq!(m.flip, None);
        assert_eq!(
            Metrics {
                flip: full.flip,
                ..m
            },
            full
        );
    }

    /// A picture with detail everywhere and no two neighbours alike
    /// (a gradient and a hash), so ꟻLIP's filters see structure.
    fn textured(w: u32, h: u32) -> Picture {
        picture(w, h, |x, y| {
            let n = x.wrapping_mul(0x9E37_79B9) ^ y.wrapping_mul(0x85EB_CA6B);
            let n = n ^ (n >> 15);
            [
                ((x * 3 + y) % 180) as u8 + (n % 60) as u8,
                ((y * 2) % 200) as u8 + ((n >> 8) % 50) as u8,
                (((x ^ y) * 5) % 160) as u8 + ((n >> 16) % 90) as u8,
            ]
        })
    }

    /// `a` with pixel (x, y) set to `v`.
    fn with_pixel(a: &Picture, x: usize, y: usize, v: [u8; 3]) -> Picture {
        let mut b = a.clone();
        let i = 3 * (y * a.width as usize + x);
        b.rgb8[i..i + 3].copy_from_slice(&v);
        b
    }

    #[cfg(feature = "flip")]
    fn whole(a: &Picture, b: &Picture) -> Vec<f32> {
        flip_map_whole(a.width, a.height, &a.rgb8, &b.rgb8)
    }

    #[test]
    #[cfg(feature = "flip")]
    fn flip_reaches_exactly_its_radius() {
        // One pixel changed on grey, computed on the whole picture: the map
        // is nonzero on the (2R + 1)² square around it and 0 everywhere
        // else, so R is the reach of NVIDIA's filters, not a guess.
        let r = flip_radius();
        assert_eq!(r, 10, "at 67 pixels per degree");
        assert_eq!(flip_radius_at(134.0), 19);
        let a = picture(61, 57, |_, _| [128, 128, 128]);
        let (cx, cy) = (30usize, 26usize);
        let b = with_pixel(&a, cx, cy, [255, 40, 200]);
        let map = whole(&a, &b);
        for y in 0..57usize {
            for x in 0..61usize {
                let near = x.abs_diff(cx) <= r && y.abs_diff(cy) <= r;
                let v = map[y * 61 + x];
                assert_eq!(v != 0.0, near, "({x}, {y}): {v}");
            }
        }
    }

    /// The cropped map equals the whole picture's bit for bit, and so does
    /// the mean; `cropped` says whether crops were used (rather than the
    /// whole picture, when differences are everywhere).
    #[cfg(feature = "flip")]
    fn check_cropped(a: &Picture, b: &Picture, cropped: bool) {
        let (w, h) = (a.width as usize, a.height as usize);
        assert_eq!(
            flip_regions(&a.rgb8, &b.rgb8, w, h, flip_radius()).is_some(),
            cropped
        );
        check_flip_map(a, b, cropped);
    }

    /// `flip_map` equals the whole picture's map bit for bit; `cropped`:
    /// computed on crops (or the whole picture once).
    #[cfg(feature = "flip")]
    fn check_flip_map(a: &Picture, b: &Picture, cropped: bool) {
        let (w, h) = (a.width as usize, a.height as usize);
        let expected = whole(a, b);
        assert!(expected.iter().any(|&v| v > 0.0), "nothing to compare");
        let (got, (calls, pixels)) = flip_work(|| flip_map(a, b));
        if cropped {
            // Crops, together smaller than the picture.
            assert!(
                calls >= 1 && pixels < w * h,
                "{calls} calls, {pixels} pixels"
            );
        } else {
            assert_eq!((calls, pixels), (1, w * h));
        }
        assert_eq!(got.len(), expected.len());
        for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(g.to_bits(), e.to_bits(), "pixel ({}, {})", i % w, i / w);
        }
        assert_eq!(flip_mean(&got).to_bits(), flip_mean(&expected).to_bits());
        assert_eq!(
            compare(a, b, 2).unwrap().metrics.flip,
            Some(flip_mean(&expected))
        );
    }

    #[test]
    #[cfg(feature = "flip")]
    fn cropped_flip_equals_the_whole_picture_for_a_local_difference() {
        // A wrong 23×17 patch inside the picture, one at a corner, one on
        // an edge.
        let a = textured(230, 170);
        for (x0, y0) in [(101, 64), (0, 0), (207, 77), (50, 153)] {
            let mut b = a.clone();
            for y in y0..(y0 + 17).min(170) {
                for x in x0..(x0 + 23).min(230) {
                    let i = 3 * (y * 230 + x);
                    b.rgb8[i] = b.rgb8[i].wrapping_add(37);
                    b.rgb8[i + 2] = 255 - b.rgb8[i + 2];
                }
            }
            check_cropped(&a, &b, true);
        }
    }

    #[test]
    #[cfg(feature = "flip")]
    fn cropped_flip_equals_the_whole_picture_for_scattered_differences() {
        // Single pixels far apart and close together, at the corners, on
        // the edges, on tile boundaries (multiples of 32) and just off
        // them; one off by a level, others by a lot.
        let a = textured(300, 200);
        let mut b = a.clone();
        for (k, &(x, y)) in [
            (0, 0),
            (299, 199),
            (299, 0),
            (0, 199),
            (31, 31),
            (32, 32),
            (63, 100),
            (64, 101),
            (150, 0),
            (0, 90),
            (200, 150),
            (203, 152),
            (250, 60),
        ]
        .iter()
        .enumerate()
        {
            let i = 3 * (y * 300 + x);
            b.rgb8[i + k % 3] = if k % 2 == 0 {
                b.rgb8[i + k % 3].wrapping_add(1)
            } else {
                255 - b.rgb8[i + k % 3]
            };
        }
        check_cropped(&a, &b, true);
        // A diagonal line across the picture, and two distant blobs.
        let mut line = a.clone();
        for t in 0..200 {
            line.rgb8[3 * (t * 300 + t * 3 / 2)] ^= 0x80;
        }
        check_cropped(&a, &line, true);
        let mut blobs = with_pixel(&a, 10, 10, [0, 0, 0]);
        for (x, y) in [(280, 180), (281, 181), (282, 182), (11, 12)] {
            blobs = with_pixel(&blobs, x, y, [255, 255, 255]);
        }
        check_cropped(&a, &blobs, true);
    }

    #[test]
    #[cfg(feature = "flip")]
    fn differences_everywhere_compute_the_whole_picture() {
        // One level on every seventh sample, as the grading benchmark's
        // noisy class: every tile differs, so one whole-picture call.
        let a = textured(150, 110);
        let mut b = a.clone();
        for v in b.rgb8.iter_mut().step_by(7) {
            *v = v.saturating_add(1);
        }
        check_cropped(&a, &b, false);
        // Identical: no regions at all, a map of zeros.
        assert_eq!(
            flip_regions(&a.rgb8, &a.rgb8, 150, 110, flip_radius()),
            Some(Vec::new())
        );
        // ... computed without nv-flip.
        let (map, work) = flip_work(|| flip_map(&a, &a));
        assert_eq!(work, (0, 0));
        assert_eq!(map.len(), 150 * 110);
        assert!(map.iter().all(|&v| v == 0.0));
    }

    #[test]
    #[cfg(feature = "flip")]
    fn cropped_flip_equals_the_whole_picture_for_random_clusters() {
        // Clusters of wrong pixels of random sizes at random places on a
        // picture whose sides are no multiple of the tile (partial tiles
        // at the right and bottom), from one cluster to many: crops that
        // join, overlap or stay apart.
        let (w, h) = (257usize, 191usize);
        let a = textured(w as u32, h as u32);
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = |n: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n as u64) as usize
        };
        let mut crops = 0;
        for clusters in [1, 2, 3, 5, 8, 12] {
            let mut b = a.clone();
            for _ in 0..clusters {
                let (cw, ch) = (1 + next(14), 1 + next(14));
                let (x0, y0) = (next(w), next(h));
                for y in y0..(y0 + ch).min(h) {
                    for x in x0..(x0 + cw).min(w) {
                        let i = 3 * (y * w + x) + next(3);
                        b.rgb8[i] = b.rgb8[i].wrapping_add(1 + next(200) as u8);
                    }
                }
            }
            let cropped = flip_regions(&a.rgb8, &b.rgb8, w, h, flip_radius()).is_some();
            crops += usize::from(cropped);
            check_flip_map(&a, &b, cropped);
        }
        // Not all of them fell back to the whole picture.
        assert!(crops >= 4, "{crops}");
    }

    #[test]
    #[cfg(feature = "flip")]
    fn regions_hold_every_differing_pixel() {
        // Whatever the pattern, each differing pixel lies in a region (the
        // property the exactness rests on), tested on random patterns.
        let (w, h) = (200usize, 130usize);
        let a = vec![7u8; 3 * w * h];
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        for round in 0..200 {
            let mut b = a.clone();
            let count = 1 + round % 40;
            let mut spots = Vec::new();
            for _ in 0..count {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let (x, y) = (
                    (seed % w as u64) as usize,
                    ((seed >> 32) % h as u64) as usize,
                );
                b[3 * (y * w + x) + (round % 3)] = 9;
                spots.push((x, y));
            }
            if let Some(regions) = flip_regions(&a, &b, w, h, 10) {
                for (x, y) in spots {
                    assert!(
                        regions
                            .iter()
                            .any(|r| (r.x0..r.x1).contains(&x) && (r.y0..r.y1).contains(&y)),
                        "round {round}: ({x}, {y}) outside {regions:?}"
                    );
                }
            }
        }
    }
}
