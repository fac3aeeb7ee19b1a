//! `prism grade` on a generated class of 30 students: references rendered
//! through the pipeline, submissions made from them (exact copies, one level
//! of noise, other formats) with planted faults that must each be reported
//! as a failed cell with the right reason.

use prism_core::pipeline::{render_scene, RenderSettings, SceneInput};
use prism_core::render::output::{encode, FileFormat};
use prism_core::render::{Control, Film};
use prism_diff::grade::{self, FlipCells, GradeOptions, Outcome};
use prism_diff::html;
use std::fs;
use std::path::Path;

const TWO: &str = "#camera 0 0 5 0 0 -1 0 1 0 0.5\n#light_num 2\n#light_dir 1 0.9 0.8 1 -1 -1\n\
#light_dir 0.3 0.3 0.5 -1 0 -1\n#material_num 2\n\
#material 0 0 0 .1 .05 .02 .8 .4 .1 .5 .5 .5 20 0 0 0 1 -1 !m!\n\
#material 0 0 0 .02 .05 .1 .1 .5 .8 0 0 0 1 0 0 0 1 -1 !m!\n\
#shape_sphere 0 0.4 0.3 0 0.9\n#shape_sphere 1 -0.9 -0.7 0.5 0.4\n";

fn scenes() -> [(&'static str, String); 3] {
    [
        ("two", TWO.to_string()),
        ("left", TWO.replace("0.4 0.3 0 0.9", "-0.6 0.1 0 0.7")),
        (
            "lit",
            TWO.replace(
                "#light_dir 1 0.9 0.8 1 -1 -1",
                "#light_dir 0.9 1 0.6 -1 -1 -1",
            ),
        ),
    ]
}

fn film(path: &Path) -> Film {
    let settings = RenderSettings {
        width: Some(64),
        height: Some(48),
        ..RenderSettings::default()
    };
    render_scene(&SceneInput::path(path), &settings, &Control::default())
        .unwrap()
        .image
}

fn png(rgb8: &[u8], w: u32, h: u32) -> Vec<u8> {
    let mut out = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut out),
        rgb8,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .unwrap();
    out
}

/// A tiny deterministic generator for the noise.
fn noise(seed: u64, i: usize) -> i16 {
    let mut x = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x % 3) as i16 - 1
}

#[test]
fn a_class_of_thirty_with_planted_faults() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let mut manifest = String::from("width = 64\nheight = 48\npoints = 10\n");
    let mut refs = Vec::new();
    for (name, text) in scenes() {
        let path = root.join(format!("{name}.ray"));
        fs::write(&path, text).unwrap();
        manifest.push_str(&format!("[[scene]]\npath = \"{name}.ray\"\n"));
        refs.push((name, film(&path)));
    }
    fs::write(root.join("class.toml"), &manifest).unwrap();

    let subs = root.join("subs");
    for s in 0..30 {
        let dir = subs.join(format!("s{s:02}"));
        fs::create_dir_all(&dir).unwrap();
        for (k, (name, f)) in refs.iter().enumerate() {
            let rgb = f.to_rgb8();
            let (w, h) = (f.width as usize, f.height as usize);
            let file = |ext: &str| dir.join(format!("{name}.{ext}"));
            let fault = match (s, k) {
                (20, 0) => "flip",
                (21, 1) => "swap",
                (22, 2) => "missing",
                (23, 0) => "corrupt",
                (24, 1) => "small",
                (25, 2) => "two files",
                (26, 0) => "gamma",
                (27, 1) => "mirror",
                _ => "",
            };
            match fault {
                "flip" => {
                    let rows: Vec<u8> = rgb.chunks(3 * w).rev().flatten().copied().collect();
                    fs::write(file("png"), png(&rows, w as u32, h as u32)).unwrap();
                }
                "mirror" => {
                    let m: Vec<u8> = rgb
                        .chunks(3 * w)
                        .flat_map(|row| row.chunks(3).rev().flatten().copied().collect::<Vec<_>>())
                        .collect();
                    fs::write(file("png"), png(&m, w as u32, h as u32)).unwrap();
                }
                "swap" => {
                    let m: Vec<u8> = rgb.chunks(3).flat_map(|c| [c[2], c[1], c[0]]).collect();
                    fs::write(file("png"), png(&m, w as u32, h as u32)).unwrap();
                }
                "gamma" => {
                    let m: Vec<u8> = rgb
                        .iter()
                        .map(|&v| (255.0 * (v as f64 / 255.0).powf(1.0 / 2.2)).round() as u8)
                        .collect();
                    fs::write(file("png"), png(&m, w as u32, h as u32)).unwrap();
                }
                "missing" => {}
                "corrupt" => {
                    let bytes = png(&rgb, w as u32, h as u32);
                    fs::write(file("png"), &bytes[..bytes.len() / 3]).unwrap();
                }
                "small" => {
                    fs::write(file("png"), png(&rgb[..3 * 32 * 24], 32, 24)).unwrap();
                }
                "two files" => {
                    fs::write(file("png"), png(&rgb, w as u32, h as u32)).unwrap();
                    fs::write(file("ppm"), encode(f, FileFormat::Ppm).unwrap()).unwrap();
                }
                // Students 15-19: one level of noise; 10-12 in float and
                // other 8-bit formats; everyone else an exact PNG.
                _ if (15..20).contains(&s) => {
                    let m: Vec<u8> = rgb
                        .iter()
                        .enumerate()
                        .map(|(i, &v)| (v as i16 + noise(s as u64, i)).clamp(0, 255) as u8)
                        .collect();
                    fs::write(file("png"), png(&m, w as u32, h as u32)).unwrap();
                }
                _ if s == 10 => {
                    fs::write(file("pfm"), encode(f, FileFormat::Pfm).unwrap()).unwrap()
                }
                _ if s == 11 => {
                    fs::write(file("exr"), encode(f, FileFormat::Exr).unwrap()).unwrap()
                }
                _ if s == 12 => {
                    fs::write(file("bmp"), encode(f, FileFormat::Bmp).unwrap()).unwrap()
                }
                _ => fs::write(file("png"), png(&rgb, w as u32, h as u32)).unwrap(),
            }
        }
    }
    // Not students: a file beside the folders and a hidden folder.
    fs::write(subs.join("README.txt"), "hand-in instructions").unwrap();
    fs::create_dir_all(subs.join(".git")).unwrap();

    let options = GradeOptions {
        threads: Some(2),
        cache_dir: root.join("cache"),
        flip: FlipCells::Failing,
    };
    let g = grade::grade(&root.join("class.toml"), &subs, &options).unwrap();
    assert_eq!(g.students.len(), 30);
    assert_eq!(g.cells.len(), 90);
    assert!(g.references.iter().all(|r| !r.from_cache));
    // The attribution's renders, for the two scenes with differing images
    // ("lit" has none), rendered and cached beside the references.
    let suspects = |g: &grade::Grades| -> Vec<Option<bool>> {
        g.references.iter().map(|r| r.suspects_from_cache).collect()
    };
    assert_eq!(suspects(&g), [Some(false), Some(false), None]);
    let cached_suspects: Vec<_> = fs::read_dir(root.join("cache"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "suspects"))
        .collect();
    assert_eq!(cached_suspects.len(), 2, "{cached_suspects:?}");

    let cell = |s: usize, scene: &str| {
        g.cells
            .iter()
            .find(|c| c.student == format!("s{s:02}") && c.scene == scene)
            .unwrap()
    };
    let faults = [
        (
            20,
            "two",
            Outcome::Differs,
            "differs: ",
            Some("upside down"),
        ),
        (
            21,
            "left",
            Outcome::Differs,
            "differs: ",
            Some("red and blue swapped"),
        ),
        (22, "lit", Outcome::Missing, "missing: no lit.png", None),
        (23, "two", Outcome::Unreadable, "corrupt: ", None),
        (
            24,
            "left",
            Outcome::WrongSize,
            "wrong size: 32×24, the scene is 64×48",
            None,
        ),
        (
            25,
            "lit",
            Outcome::Ambiguous,
            "ambiguous: 2 images for one scene (s25/lit.png, s25/lit.ppm)",
            None,
        ),
        (
            26,
            "two",
            Outcome::Differs,
            "differs: ",
            Some("gamma 2.2 applied"),
        ),
        (
            27,
            "left",
            Outcome::Differs,
            "differs: ",
            Some("mirrored left to right"),
        ),
    ];
    for (s, scene, outcome, reason, attribution) in faults {
        let c = cell(s, scene);
        assert_eq!(c.outcome, outcome, "s{s} {scene}: {c:?}");
        // A failing image that was compared gets ꟻLIP and its heatmap.
        if outcome == Outcome::Differs {
            let flip = c.metrics.as_ref().unwrap().flip.unwrap();
            assert!(flip > 0.0, "s{s} {scene}: {flip}");
            assert!(c.thumbnails.heatmap.is_some());
        }
        assert_eq!(c.points, 0.0);
        let r = c.reason.as_deref().unwrap_or_default();
        assert!(r.starts_with(reason), "s{s} {scene}: {r}");
        match attribution {
            Some(words) => assert!(
                c.attribution.as_deref().unwrap_or_default().contains(words),
                "s{s} {scene}: {:?}",
                c.attribution
            ),
            None => assert_eq!(c.attribution, None),
        }
    }
    // Every other cell passes: copies, one-level noise, PFM, EXR, BMP.
    let planted: Vec<(String, &str)> = faults
        .iter()
        .map(|f| (format!("s{:02}", f.0), f.1))
        .collect();
    for c in &g.cells {
        if planted
            .iter()
            .any(|(s, n)| *s == c.student && *n == c.scene)
        {
            continue;
        }
        assert_eq!(
            c.outcome,
            Outcome::Pass,
            "{} {}: {:?}",
            c.student,
            c.scene,
            c.reason
        );
        assert_eq!(c.points, 10.0);
        let m = c.metrics.as_ref().unwrap();
        if (15..20).any(|s| c.student == format!("s{s:02}")) {
            assert!(!c.thumbnails.identical && m.overall.max == 1, "{m:?}");
            // Passing, so ꟻLIP is not computed by default: no number, no
            // heatmap.
            assert_eq!(m.flip, None);
            assert!(c.thumbnails.heatmap.is_none());
        } else {
            assert!(c.thumbnails.identical, "{} {}", c.student, c.scene);
            assert!(m.overall.psnr.is_infinite());
            assert_eq!(m.flip, Some(0.0));
        }
    }
    assert_eq!(g.total("s00"), (30.0, 30.0));
    assert_eq!(g.total("s25"), (20.0, 30.0));

    let csv = grade::csv(&g);
    assert_eq!(csv.lines().count(), 91);
    assert!(
        csv.contains("\ns22,lit,missing,0,10,,,,,,,,\"missing: no lit.png"),
        "{csv}"
    );
    assert!(
        csv.contains("\ns23,two,unreadable,0,10,,,,,,,s23/two.png,corrupt: "),
        "{csv}"
    );
    assert!(csv.contains("\ns24,left,wrong size,0,10,,,,,,,"), "{csv}");
    // The noisy passing images say so, in words, where ꟻLIP would be.
    let noisy = csv
        .lines()
        .find(|l| l.starts_with("s15,two,pass,"))
        .unwrap();
    assert_eq!(
        noisy.split(',').nth(10),
        Some(grade::NOT_COMPUTED),
        "{noisy}"
    );
    let copy = csv
        .lines()
        .find(|l| l.starts_with("s00,two,pass,"))
        .unwrap();
    assert_eq!(copy.split(',').nth(10), Some("0.000000"), "{copy}");
    let page = html::report(&g);
    assert_eq!(page.matches("<tr class=\"fail\">").count(), 8);
    assert_eq!(page.matches("<tr class=\"pass\">").count(), 82);
    assert!(page.contains("id=\"flip-legend\""));
    // Five noisy students × three scenes: FLIP and heatmap both "—"; a
    // heatmap for each of the four compared failing images only.
    assert_eq!(page.matches(">—</td>").count(), 2 * 15);
    assert_eq!(page.matches("alt=\"heatmap\"").count(), 4);

    // `--flip all`: the same grades, and the noisy images get their ꟻLIP
    // and heatmap (small: one level of noise).
    let all = grade::grade(
        &root.join("class.toml"),
        &subs,
        &GradeOptions {
            flip: FlipCells::All,
            ..options.clone()
        },
    )
    .unwrap();
    assert_eq!(suspects(&all), [Some(true), Some(true), None]);
    let mut computed = 0;
    for (c, d) in g.cells.iter().zip(&all.cells) {
        assert_eq!(
            (&c.student, &c.scene, c.outcome, &c.attribution),
            (&d.student, &d.scene, d.outcome, &d.attribution)
        );
        let (m, n) = (c.metrics.as_ref(), d.metrics.as_ref());
        assert_eq!(m.map(|m| m.overall), n.map(|n| n.overall));
        match m.map(|m| m.flip) {
            Some(None) => {
                let f = n.unwrap().flip.unwrap();
                assert!(f > 0.0 && f < 0.05, "{f}");
                assert!(d.thumbnails.heatmap.is_some());
                computed += 1;
            }
            _ => assert_eq!(m.map(|m| m.flip), n.map(|n| n.flip)),
        }
    }
    assert_eq!(computed, 15);
    let all_csv = grade::csv(&all);
    assert!(!all_csv.contains(grade::NOT_COMPUTED));
    let noisy = all_csv
        .lines()
        .find(|l| l.starts_with("s15,two,pass,"))
        .unwrap();
    let f: f64 = noisy.split(',').nth(10).unwrap().parse().unwrap();
    assert!(f > 0.0 && f < 0.05, "{noisy}");
    let all_page = html::report(&all);
    assert!(!all_page.contains("id=\"flip-legend\""));
    assert_eq!(all_page.matches(">—</td>").count(), 0);
    assert_eq!(all_page.matches("alt=\"heatmap\"").count(), 4 + 15);

    // Again: every reference from the cache, the same outcomes.
    let again = grade::grade(&root.join("class.toml"), &subs, &options).unwrap();
    assert!(again.references.iter().all(|r| r.from_cache));
    assert_eq!(suspects(&again), [Some(true), Some(true), None]);
    assert_eq!(grade::csv(&again), csv);
    // A damaged cache of the attribution's renders is rendered anew (and
    // mended), with the same attributions.
    for p in &cached_suspects {
        let bytes = fs::read(p).unwrap();
        fs::write(p, &bytes[..bytes.len() / 2]).unwrap();
    }
    let mended = grade::grade(&root.join("class.toml"), &subs, &options).unwrap();
    assert_eq!(suspects(&mended), [Some(false), Some(false), None]);
    assert_eq!(grade::csv(&mended), csv);
    let again = grade::grade(&root.join("class.toml"), &subs, &options).unwrap();
    assert_eq!(suspects(&again), [Some(true), Some(true), None]);
    // A changed scene renders anew.
    fs::write(
        root.join("lit.ray"),
        scenes()[2].1.replace("0.5 0.4", "0.5 0.45"),
    )
    .unwrap();
    let changed = grade::grade(&root.join("class.toml"), &subs, &options).unwrap();
    let from_cache: Vec<bool> = changed.references.iter().map(|r| r.from_cache).collect();
    assert_eq!(from_cache, [true, true, false]);
}
