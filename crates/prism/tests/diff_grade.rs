//! `prism diff` and `prism grade` as a user runs them: the printed numbers
//! on hand-made images, every exit status, the files written.

mod common;

use common::{prism, stderr, stdout, temp_dir};
use std::path::Path;

/// A binary PPM of `w × h` pixels made by `f`.
fn ppm(dir: &Path, name: &str, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) {
    let mut bytes = format!("P6\n{w} {h}\n255\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            bytes.extend_from_slice(&f(x, y));
        }
    }
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// 20×10 with structure in every channel, no channel above 250.
fn base(x: u32, y: u32) -> [u8; 3] {
    [
        (x * 12 + 10) as u8,
        (y * 20 + 30) as u8,
        ((x + y) * 7 + 40) as u8,
    ]
}

fn class(dir: &Path) {
    ppm(dir, "ref.ppm", 20, 10, base);
    ppm(dir, "same.ppm", 20, 10, base);
    ppm(dir, "shift.ppm", 20, 10, |x, y| base(x, y).map(|v| v + 1));
    ppm(dir, "onebad.ppm", 20, 10, |x, y| {
        let mut p = base(x, y);
        if (x, y) == (7, 3) {
            p[1] += 100;
        }
        p
    });
    ppm(dir, "bgr.ppm", 20, 10, |x, y| {
        let [r, g, b] = base(x, y);
        [b, g, r]
    });
    ppm(dir, "small.ppm", 10, 10, base);
}

#[test]
fn identical_images_agree_with_infinite_psnr() {
    let d = temp_dir("same");
    class(d.path());
    let o = prism(&["diff", "ref.ppm", "same.ppm"], d.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = stdout(&o);
    assert!(
        t.starts_with("ref.ppm vs same.ppm: 20×10, tolerance 2 levels\n"),
        "{t}"
    );
    assert!(
        t.contains("\nall    100.000 %    0.000    0       inf   1.0000\n"),
        "{t}"
    );
    assert!(t.contains("\nFLIP  0.0000\n"), "{t}");
    assert!(t.contains("agree: 0 of 200 pixels differ"), "{t}");
}

#[test]
fn a_one_level_shift_agrees_within_two_levels_and_not_within_zero() {
    let d = temp_dir("shift");
    class(d.path());
    let o = prism(&["diff", "ref.ppm", "shift.ppm"], d.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Mean 1, max 1, PSNR 20·log10(255) = 48.13 dB in every channel.
    let t = stdout(&o);
    for ch in ["R", "G", "B", "all"] {
        let row = format!("\n{ch:<5}  100.000 %    1.000    1     48.13 ");
        assert!(t.contains(&row), "{row:?} in {t}");
    }
    let o = prism(
        &["diff", "ref.ppm", "shift.ppm", "--tolerance", "0"],
        d.path(),
    );
    assert_eq!(o.status.code(), Some(3));
    let t = stdout(&o);
    assert!(
        t.contains("\nall      0.000 %    1.000    1     48.13 "),
        "{t}"
    );
    assert!(
        t.contains("differ: 200 of 200 pixels differ by more than 0"),
        "{t}"
    );
}

#[test]
fn a_single_bad_pixel_differs_when_every_pixel_must_agree() {
    let d = temp_dir("onebad");
    class(d.path());
    let o = prism(
        &["diff", "ref.ppm", "onebad.ppm", "--min-within", "1"],
        d.path(),
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let t = stdout(&o);
    // 199 of 200 within. Green: mean 100/200 = 0.5, max 100, MSE
    // 10000/200 = 50: 10·log10(65025/50) = 31.14 dB. Overall: mean
    // 100/600, MSE 10000/600: 35.91 dB.
    assert!(
        t.contains("\nR      100.000 %    0.000    0       inf   1.0000\n"),
        "{t}"
    );
    assert!(
        t.contains("\nG       99.500 %    0.500  100     31.14 "),
        "{t}"
    );
    assert!(
        t.contains("\nall     99.500 %    0.167  100     35.91 "),
        "{t}"
    );
    assert!(
        t.contains(
            "differ: 1 of 200 pixels differ by more than 2 (needs at least 100.000 % within)"
        ),
        "{t}"
    );
    // 199/200 is exactly the default 99.5 %: that agrees.
    let o = prism(&["diff", "ref.ppm", "onebad.ppm"], d.path());
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    // A tolerance above the error: every pixel within.
    let o = prism(
        &[
            "diff",
            "ref.ppm",
            "onebad.ppm",
            "--tolerance",
            "100",
            "--min-within",
            "1",
        ],
        d.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

#[test]
fn swapped_channels_differ_and_are_named() {
    let d = temp_dir("bgr");
    class(d.path());
    let o = prism(&["diff", "ref.ppm", "bgr.ppm", "--json"], d.path());
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let j = stdout(&o);
    assert!(j.contains("\"agree\": false"), "{j}");
    assert!(j.contains("red and blue swapped"), "{j}");
    // Green is untouched: within 1, PSNR infinite (null).
    let g = &j[j.find("\"g\": {").unwrap()..];
    assert!(g.starts_with("\"g\": {\n      \"within\": 1.0,\n      \"mean\": 0.0,\n      \"max\": 0,\n      \"psnr_db\": null,"), "{g}");
    let o = prism(&["diff", "ref.ppm", "bgr.ppm"], d.path());
    assert!(
        stdout(&o).contains("\nhint: your image matches the reference with red and blue swapped"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let d = temp_dir("bad");
    class(d.path());
    std::fs::write(d.path().join("cut.ppm"), b"P6\n20 10\n255\nabc").unwrap();
    for (args, words) in [
        (
            vec!["diff", "ref.ppm", "small.ppm"],
            "the images differ in size: ref.ppm is 20×10, small.ppm is 10×10",
        ),
        (
            vec!["diff", "ref.ppm", "none.png"],
            "none.png: no such file",
        ),
        (vec!["diff", "ref.ppm", "cut.ppm"], "cut.ppm: corrupt image"),
        (
            vec!["diff", "ref.ppm", "same.ppm", "--min-within", "2"],
            "--min-within 2 is not a fraction",
        ),
    ] {
        let o = prism(&args, d.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(words), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty());
    }
}

#[test]
fn the_heatmap_shows_both_images_and_the_error_map() {
    let d = temp_dir("heat");
    class(d.path());
    let o = prism(
        &[
            "diff",
            "ref.ppm",
            "onebad.ppm",
            "--min-within",
            "1",
            "--heatmap",
            "h.png",
        ],
        d.path(),
    );
    assert_eq!(o.status.code(), Some(3));
    let p = prism_diff::Picture::open(&d.path().join("h.png")).unwrap();
    // Three 20-pixel panels and two 4-pixel gutters.
    assert_eq!((p.width, p.height), (68, 10));
    let at = |x: u32, y: u32| {
        let i = 3 * (y * 68 + x) as usize;
        [p.rgb8[i], p.rgb8[i + 1], p.rgb8[i + 2]]
    };
    assert_eq!(at(0, 0), base(0, 0));
    // The error map is brightest at the bad pixel.
    let brightest = (0..20)
        .flat_map(|x| (0..10).map(move |y| (x, y)))
        .max_by_key(|&(x, y)| at(48 + x, y).iter().map(|&v| v as u32).sum::<u32>())
        .unwrap();
    assert_eq!(brightest, (7, 3));
}

const SPHERE: &str = "#camera 0 0 5 0 0 -1 0 1 0 0.5\n#light_num 1\n#light_dir 1 1 1 0 0 -1\n\
#material_num 1\n#material 0 0 0 .1 .1 .1 .5 .5 .5 0 0 0 1 0 0 0 1 -1 !m!\n#shape_sphere 0 0 0 0 1\n";

#[test]
fn grade_writes_the_grades_and_reports_broken_scenes_before_grading() {
    let d = temp_dir("grade");
    let dir = d.path();
    std::fs::write(dir.join("ball.ray"), SPHERE).unwrap();
    std::fs::write(
        dir.join("class.toml"),
        "width = 32\nheight = 24\npoints = 4\n[[scene]]\npath = \"ball.ray\"\n",
    )
    .unwrap();
    let o = prism(
        &[
            "render", "ball.ray", "-o", "ball.png", "--width", "32", "--height", "24", "-q",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for s in ["ann", "bob"] {
        std::fs::create_dir_all(dir.join("subs").join(s)).unwrap();
    }
    std::fs::copy(dir.join("ball.png"), dir.join("subs/ann/ball.png")).unwrap();
    let o = prism(
        &["grade", "class.toml", "subs", "-o", "out", "--threads", "2"],
        dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 students × 1 scenes, 1 of 2 images pass; 1 references rendered"),
        "{}",
        stderr(&o)
    );
    let csv = std::fs::read_to_string(dir.join("out/grades.csv")).unwrap();
    assert!(csv.contains("\nann,ball,pass,4,4,1.000000,"), "{csv}");
    assert!(csv.contains("\nbob,ball,missing,0,4,"), "{csv}");
    let totals = std::fs::read_to_string(dir.join("out/totals.csv")).unwrap();
    assert_eq!(
        totals,
        "student,points,max_points,passed,scenes\nann,4,4,1,1\nbob,0,4,0,1\n"
    );
    assert!(std::fs::read_to_string(dir.join("out/report.html"))
        .unwrap()
        .contains("<table"));
    // A second run takes the reference from the cache.
    let o = prism(&["grade", "class.toml", "subs", "-o", "out"], dir);
    assert!(
        stderr(&o).contains("0 references rendered, 1 from the cache"),
        "{}",
        stderr(&o)
    );

    // A broken scene: its diagnostic, exit 2, and nothing graded.
    std::fs::write(
        dir.join("ball.ray"),
        SPHERE.replace("0 0 0 0 1", "0 0 0 zero 1"),
    )
    .unwrap();
    let o = prism(&["grade", "class.toml", "subs", "-o", "out2"], dir);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("ball.ray:6:21: error: "), "{e}");
    assert!(e.contains("no image was graded"), "{e}");
    assert!(!dir.join("out2/grades.csv").exists());
    // A bad manifest or submissions folder: exit 2 with the reason.
    std::fs::write(
        dir.join("bad.toml"),
        "[[scene]]\npath = \"ball.ray\"\ndepht = 2\n",
    )
    .unwrap();
    let o = prism(&["grade", "bad.toml", "subs"], dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("depht"), "{}", stderr(&o));
    let o = prism(&["grade", "class.toml", "nobody"], dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nobody: cannot list"), "{}", stderr(&o));
}

#[test]
fn grade_computes_flip_for_failing_images_unless_told_all() {
    let d = temp_dir("grade-flip");
    let dir = d.path();
    std::fs::write(dir.join("ball.ray"), SPHERE).unwrap();
    std::fs::write(
        dir.join("class.toml"),
        "width = 32\nheight = 24\n[[scene]]\npath = \"ball.ray\"\n",
    )
    .unwrap();
    let o = prism(
        &[
            "render", "ball.ray", "-o", "ball.ppm", "--width", "32", "--height", "24", "-q",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let reference = std::fs::read(dir.join("ball.ppm")).unwrap();
    let pixels = reference.len() - 3 * 32 * 24;
    // ann: a copy; ben: one level of noise on every fifth sample (passes);
    // cat: everything 40 levels brighter (fails).
    for (student, change) in [("ann", 0u8), ("ben", 1), ("cat", 40)] {
        let mut bytes = reference.clone();
        for (i, v) in bytes[pixels..].iter_mut().enumerate() {
            if change == 40 || (change == 1 && i % 5 == 0) {
                *v = v.saturating_add(change);
            }
        }
        std::fs::create_dir_all(dir.join("subs").join(student)).unwrap();
        std::fs::write(dir.join("subs").join(student).join("ball.ppm"), bytes).unwrap();
    }
    let flip_column = |out: &str| -> Vec<String> {
        let csv = std::fs::read_to_string(dir.join(out).join("grades.csv")).unwrap();
        assert!(csv.starts_with(
            "student,scene,result,points,max_points,within,mean,max,psnr_db,ssim,flip,"
        ));
        csv.lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{} {} {}", f[0], f[2], f[10])
            })
            .collect()
    };
    let o = prism(&["grade", "class.toml", "subs", "-o", "failing"], dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = flip_column("failing");
    assert_eq!(rows[0], "ann pass 0.000000");
    assert_eq!(rows[1], "ben pass not computed");
    assert!(rows[2].starts_with("cat differs 0."), "{rows:?}");
    let page = std::fs::read_to_string(dir.join("failing/report.html")).unwrap();
    assert!(page.contains("id=\"flip-legend\""));
    assert_eq!(page.matches("alt=\"heatmap\"").count(), 1);

    let o = prism(
        &["grade", "class.toml", "subs", "-o", "all", "--flip", "all"],
        dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let all = flip_column("all");
    assert_eq!((&all[0], &all[2]), (&rows[0], &rows[2]));
    let ben: f64 = all[1].strip_prefix("ben pass ").unwrap().parse().unwrap();
    assert!(ben > 0.0 && ben < 0.05, "{all:?}");
    let page = std::fs::read_to_string(dir.join("all/report.html")).unwrap();
    assert!(!page.contains("id=\"flip-legend\""));
    assert_eq!(page.matches("alt=\"heatmap\"").count(), 2);

    let o = prism(&["grade", "class.toml", "subs", "--flip", "some"], dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = prism(&["grade", "--help"], dir);
    let help = stdout(&o);
    assert!(help.contains("--flip <FLIP>"), "{help}");
    assert!(help.contains("not computed"), "{help}");
}
