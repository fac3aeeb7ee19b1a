//! Where `prism grade`'s time goes, phase by phase, on one thread: the
//! steps of grading one image (as `grade::grade` takes them), each timed
//! over a whole class, and the per-scene renders of the attribution.
//!
//! `cargo run --release -p prism-diff --example grade_phases -- CLASS.toml SUBS [--flip-all] [--ab-ssim]`
//!
//! `bench/grade_class.py --keep DIR` leaves a class to run it on. The
//! suspects (the attribution's renders) are rendered here every time;
//! `prism grade` renders them once and keeps them in its cache. Every
//! compared image is timed the same way whatever the grade's `--flip`
//! would do, except ꟻLIP: for failing images only, or every differing
//! image with `--flip-all`. `--ab-ssim` also times SSIM as it was computed
//! before it went row by row (five whole planes blurred), for comparison.
use prism_core::pipeline::SceneInput;
use prism_diff::heatmap::{heatmap_thumbnail, thumbnail};
use prism_diff::manifest;
use prism_diff::metrics::{flip_map, measure};
use prism_diff::suspects::Suspects;
use prism_diff::Picture;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scenes = manifest::read(Path::new(&args[1])).unwrap();
    let subs = Path::new(&args[2]);
    let flip_all = args.iter().any(|a| a == "--flip-all");
    let ab_ssim = args.iter().any(|a| a == "--ab-ssim");
    let mut t: BTreeMap<&str, (f64, usize)> = BTreeMap::new();
    let mut add = |k: &'static str, s: Instant| {
        let e = t.entry(k).or_default();
        e.0 += s.elapsed().as_secs_f64();
        e.1 += 1;
    };
    let mut refs = Vec::new();
    for sc in &scenes {
        let s = Instant::now();
        let mut settings = sc.settings.clone();
        settings.execution = prism_core::render::Execution::CallerThread;
        let sus = Suspects::new(&SceneInput::path(&sc.path), &settings).unwrap();
        add("suspects render (per scene, cached)", s);
        let r = Picture::from_rgb8(sus.width, sus.height, sus.reference.clone()).unwrap();
        refs.push((sc, r, sus));
    }
    let mut students: Vec<_> = std::fs::read_dir(subs)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    students.sort();
    for st in &students {
        for (sc, r, sus) in &refs {
            let p = st.join(format!("{}.png", sc.name));
            let s = Instant::now();
            let Ok(b) = Picture::open(&p) else { continue };
            add("decode", s);
            if (b.width, b.height) != (r.width, r.height) {
                continue;
            }
            let s = Instant::now();
            let m = measure(r, &b, sc.tolerance).unwrap();
            let identical = b.rgb8 == r.rgb8;
            add(
                if identical {
                    "measure (identical)"
                } else {
                    "measure (differing)"
                },
                s,
            );
            if identical {
                continue;
            }
            if ab_ssim {
                let s = Instant::now();
                let _ = [0, 1, 2].map(|c| {
                    let w = r.width as usize;
                    let h = r.height as usize;
                    let plane = |p: &Picture| -> Vec<f64> {
                        p.rgb8[c..]
                            .iter()
                            .step_by(3)
                            .map(|&v| f64::from(v))
                            .collect()
                    };
                    old_ssim(&plane(r), &plane(&b), w, h)
                });
                add("ssim alone, whole planes (before)", s);
            }
            let pass = m.agree(sc.min_within);
            let s = Instant::now();
            let th = thumbnail(&b, 160, 120);
            let mut bytes = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)
                .encode(
                    &th.rgb8,
                    th.width,
                    th.height,
                    image::ExtendedColorType::Rgb8,
                )
                .unwrap();
            add("submission thumbnail + jpeg", s);
            if pass && !flip_all {
                continue;
            }
            let s = Instant::now();
            let map = flip_map(r, &b);
            add(
                if pass {
                    "flip map (passing)"
                } else {
                    "flip map (failing)"
                },
                s,
            );
            let s = Instant::now();
            let h = heatmap_thumbnail(&map, r.width, r.height, 160, 120).unwrap();
            let mut bytes = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut bytes),
                &h.rgb8,
                h.width,
                h.height,
                image::ExtendedColorType::Rgb8,
            )
            .unwrap();
            add("heatmap thumbnail + png", s);
            if !pass {
                let s = Instant::now();
                let _ = sus.attribution(&b.rgb8, sc.tolerance);
                add("attribution (suspects, per image)", s);
            }
        }
    }
    let mut sum = 0.0;
    for (k, (secs, n)) in &t {
        sum += secs;
        println!(
            "{k:36} {n:5} × {:8.2} ms = {secs:7.2} s",
            1e3 * secs / *n as f64
        );
    }
    println!("{:36} {:>27.2} s", "total", sum);
}

/// SSIM over whole planes, as `metrics` computed it before (for `--ab-ssim`).
fn old_ssim(x: &[f64], y: &[f64], w: usize, h: usize) -> f64 {
    const C1: f64 = (0.01 * 255.0) * (0.01 * 255.0);
    const C2: f64 = (0.03 * 255.0) * (0.03 * 255.0);
    let mut g = [0.0f64; 11];
    for (i, v) in g.iter_mut().enumerate() {
        let d = i as f64 - 5.0;
        *v = (-d * d / (2.0 * 1.5 * 1.5)).exp();
    }
    let sum: f64 = g.iter().sum();
    let g = g.map(|v| v / sum);
    let xx: Vec<f64> = x.iter().map(|v| v * v).collect();
    let yy: Vec<f64> = y.iter().map(|v| v * v).collect();
    let xy: Vec<f64> = x.iter().zip(y).map(|(a, b)| a * b).collect();
    let blur = |p: &[f64]| {
        let vw = w - 10;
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
        let vh = h - 10;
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
    };
    let [mx, my, sxx, syy, sxy] = [x, y, &xx[..], &yy[..], &xy[..]].map(blur);
    let n = (w - 10) * (h - 10);
    let mut total = 0.0f64;
    for i in 0..n {
        let (ux, uy) = (mx[i], my[i]);
        let (vx, vy, cxy) = (sxx[i] - ux * ux, syy[i] - uy * uy, sxy[i] - ux * uy);
        total +=
            ((2.0 * ux * uy + C1) * (2.0 * cxy + C2)) / ((ux * ux + uy * uy + C1) * (vx + vy + C2));
    }
    total / n as f64
}
