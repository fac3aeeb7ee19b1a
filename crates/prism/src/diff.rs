//! `prism diff A B [--tolerance N] [--min-within F] [--heatmap OUT] [--json]`,
//! or `prism diff MINE --scene SCENE [render options] [...]`, which renders
//! the reference and attributes the difference.

use crate::cli::DiffArgs;
use crate::write::Output;
use crate::Failure;
use prism_core::pipeline::SceneInput;
use prism_diff::attribute::attribute;
use prism_diff::heatmap::{heatmap, side_by_side};
use prism_diff::report::DiffReport;
use prism_diff::suspects::Suspects;
use prism_diff::{compare, Picture, Thresholds};

pub fn run(args: &DiffArgs) -> Result<(), Failure> {
    if !(0.0..=1.0).contains(&args.min_within) {
        return Err(bad(format!(
            "--min-within {} is not a fraction between 0 and 1",
            args.min_within
        )));
    }
    // Checked before any work, like `prism render`'s output.
    let heatmap_out = (args.heatmap.as_deref())
        .map(Output::open)
        .transpose()
        .map_err(bad)?;
    let (a_name, b_name, a, b, suspects) = match (&args.scene, &args.test) {
        (Some(_), Some(_)) => {
            return Err(bad(
                "with --scene give one image, yours: the reference is rendered from the scene"
                    .into(),
            ))
        }
        (None, None) => {
            return Err(bad(
                "give two images to compare, or one and --scene SCENE".into()
            ))
        }
        (Some(scene), None) => {
            let mine = Picture::open(&args.reference).map_err(|e| bad(e.to_string()))?;
            let mut settings = crate::render::settings(&args.options)?;
            settings.width.get_or_insert(mine.width);
            settings.height.get_or_insert(mine.height);
            let suspects = Suspects::new(&SceneInput::path(scene), &settings)
                .map_err(crate::render::report)?;
            let reference =
                Picture::from_rgb8(suspects.width, suspects.height, suspects.reference.clone())
                    .ok_or_else(|| Failure::Internal("a render of the wrong length".into()))?;
            let name = format!("{} (rendered)", scene.display());
            (
                name,
                args.reference.clone(),
                reference,
                mine,
                Some(suspects),
            )
        }
        (None, Some(test)) => {
            let a = Picture::open(&args.reference).map_err(|e| bad(e.to_string()))?;
            let b = Picture::open(test).map_err(|e| bad(e.to_string()))?;
            let name = args.reference.display().to_string();
            (name, test.clone(), a, b, None)
        }
    };
    let comparison = compare(&a, &b, args.tolerance).map_err(|e| {
        bad(format!(
            "the images differ in size: {a_name} is {}×{}, {} is {}×{}",
            e.a.0,
            e.a.1,
            b_name.display(),
            e.b.0,
            e.b.1
        ))
    })?;
    let thresholds = Thresholds {
        tolerance: args.tolerance,
        min_within: args.min_within,
    };
    let agree = comparison.metrics.agree(args.min_within);
    let attribution = match (&suspects, agree) {
        (_, true) => None,
        (Some(s), false) => s.attribution(&b.rgb8, args.tolerance),
        (None, false) => attribute(&a, &b, args.tolerance),
    };
    let report = DiffReport::new(
        &a_name,
        &b_name.display().to_string(),
        comparison.metrics.clone(),
        thresholds,
        attribution,
    );
    if let Some(out) = heatmap_out {
        let path = out.path().to_path_buf();
        let map = heatmap(&comparison.flip_map, a.width, a.height)
            .ok_or_else(|| Failure::Internal("the error map has the wrong size".into()))?;
        let picture = side_by_side(&[&a, &b, &map])
            .ok_or_else(|| Failure::Internal("cannot place the heatmap".into()))?;
        out.write_image(&picture.to_film())
            .map_err(|e| Failure::Internal(format!("cannot write {}: {e}", path.display())))?;
    }
    if args.json {
        crate::stdio::outln!("{}", report.json())?;
    } else {
        crate::stdio::out!("{}", report.text())?;
    }
    if agree {
        Ok(())
    } else {
        Err(Failure::Differ)
    }
}

fn bad(message: String) -> Failure {
    crate::stdio::errln!("prism: error: {message}");
    Failure::BadInput
}
