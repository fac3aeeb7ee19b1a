//! The worker's logic, natively: tiles put together give the bytes of a
//! whole-frame render through the pipeline (what `prism render` writes),
//! the AOV picture is the CLI's, and a bad scene reports the CLI's text
//! with its line and column.

use prism_core::pipeline::{render_scene, RenderSettings, SceneInput};
use prism_core::reader::MemoryFiles;
use prism_core::render::{aov, Aov, Control, Region};
use prism_web::session::{aov_picture, Options, Session};

const SCENE: &str = "#background 0.1 0.2 0.3\n#ambient 0.2 0.2 0.2\n\
#camera 0 0 5  0 0 -1  0 1 0  0.5\n\
#ray_file_num 1\n#ray_file ball.ray\n\
#light_num 1\n#light_point\n 1 1 1\n 2 3 4\n 1 0 0\n";
const MATERIAL: &str = "#material_num 1\n#material\n 0.1 0.1 0.1\n 0.8 0.2 0.2\n 0.5 0.5 0.5\n 1 1 1 20\n 0 0 0\n 1.05\n -1\n !!\n";
const BALLS: &str = "#shape_sphere 0  0 0 0  1\n#shape_sphere 0  1.2 0.8 -1  0.6\n";

fn files() -> MemoryFiles {
    MemoryFiles::new().with("ball.ray", format!("{MATERIAL}{BALLS}").into_bytes())
}

fn options() -> Options {
    Options {
        width: Some(53),
        height: Some(37),
        samples: 2,
        ..Options::default()
    }
}

fn reference(aov: Option<Aov>) -> prism_core::pipeline::Rendered {
    let settings = RenderSettings {
        width: Some(53),
        height: Some(37),
        samples: 2,
        aov,
        ..RenderSettings::default()
    };
    let input = SceneInput::text("main.ray", SCENE.as_bytes().to_vec(), files());
    render_scene(&input, &settings, &Control::default()).expect("the reference renders")
}

/// Renders the frame in 20×16 tiles (not a multiple of the renderer's
/// own) and puts them together as the page does.
fn tiled(session: &Session) -> (Vec<u8>, Vec<f32>) {
    let (w, h) = session.size();
    let mut rgba = vec![0u8; 4 * (w * h) as usize];
    let mut raw = vec![0f32; 3 * (w * h) as usize];
    for y0 in (0..h).step_by(16) {
        for x0 in (0..w).step_by(20) {
            let (x1, y1) = ((x0 + 20).min(w), (y0 + 16).min(h));
            let tile = session
                .render(Region { x0, y0, x1, y1 }, &|_, _| true)
                .expect("a tile renders");
            let tw = (x1 - x0) as usize;
            for row in 0..(y1 - y0) as usize {
                let at = (y0 as usize + row) * w as usize + x0 as usize;
                rgba[4 * at..4 * (at + tw)]
                    .copy_from_slice(&tile.rgba[4 * row * tw..4 * (row + 1) * tw]);
                if !tile.aov.is_empty() {
                    raw[3 * at..3 * (at + tw)]
                        .copy_from_slice(&tile.aov[3 * row * tw..3 * (row + 1) * tw]);
                }
            }
        }
    }
    (rgba, raw)
}

fn rgb_of(rgba: &[u8]) -> Vec<u8> {
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255));
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

#[test]
fn tiles_put_together_are_the_whole_frame() {
    let session = Session::open(Some("main.ray"), SCENE.as_bytes(), files(), &options()).unwrap();
    assert_eq!(session.size(), (53, 37));
    let (rgba, _) = tiled(&session);
    assert_eq!(rgb_of(&rgba), reference(None).rgb8);
}

#[test]
fn the_aov_picture_is_the_clis() {
    let options = Options {
        aov: Some(Aov::Depth),
        ..options()
    };
    let session = Session::open(Some("main.ray"), SCENE.as_bytes(), files(), &options).unwrap();
    let (_, raw) = tiled(&session);
    let picture = aov_picture(Aov::Depth, 53, 37, &raw).unwrap();
    let (_, film) = reference(Some(Aov::Depth)).aov.unwrap();
    assert_eq!(
        rgb_of(&picture),
        aov::to_displayable(&film, Aov::Depth).to_rgb8()
    );
    assert_eq!(aov_picture(Aov::Depth, 53, 36, &raw), None);
}

#[test]
fn the_built_in_scene_opens_without_a_name() {
    let session = Session::open(None, b"", MemoryFiles::new(), &Options::default()).unwrap();
    assert_eq!(session.size(), (640, 480));
    assert!(session.warnings().is_empty());
}

#[test]
fn a_progress_callback_returning_false_stops_the_render() {
    let session = Session::open(Some("main.ray"), SCENE.as_bytes(), files(), &options()).unwrap();
    let whole = Region {
        x0: 0,
        y0: 0,
        x1: 53,
        y1: 37,
    };
    let failure = session.render(whole, &|_, _| false).unwrap_err();
    assert_eq!(failure.text, "prism: error: the render was cancelled\n");
}

#[test]
fn a_bad_scene_reports_the_cli_text_with_line_and_column() {
    let text = format!(
        "#background 0 0 0\n#camera 0 0 5  0 0 -1  0 1 0  0.5\n{MATERIAL}#shape_sphere 0 0 0 zero 1\n"
    );
    let failure = match Session::open(
        Some("bad.ray"),
        text.as_bytes(),
        MemoryFiles::new(),
        &options(),
    ) {
        Err(f) => f,
        Ok(_) => panic!("the scene has an error"),
    };
    let first = &failure.notes[0];
    assert_eq!(first.severity, "error");
    assert_eq!(first.path.as_deref(), Some("bad.ray"));
    assert_eq!(first.line, Some(13));
    assert_eq!(first.column, Some(21));
    assert!(
        first.text.starts_with("bad.ray:13:21: error: "),
        "{}",
        first.text
    );
    assert!(failure.text.starts_with(&first.text));
}

#[test]
fn a_missing_include_names_the_file() {
    let failure = match Session::open(
        Some("main.ray"),
        SCENE.as_bytes(),
        MemoryFiles::new(),
        &options(),
    ) {
        Err(f) => f,
        Ok(_) => panic!("ball.ray is missing"),
    };
    assert!(failure.text.contains("ball.ray"), "{}", failure.text);
}
