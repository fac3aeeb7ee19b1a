//! `prism diff A B [--tolerance N] [--min-within F] [--heatmap OUT] [--json]`

use crate::cli::DiffArgs;
use crate::write::write_image;
use crate::Failure;
use prism_core::render::Film;
use prism_core::scene::Color;
use prism_diff::attribute::attribute;
use prism_diff::heatmap::{heatmap, side_by_side};
use prism_diff::report::DiffReport;
use prism_diff::{compare, Picture, Thresholds};

pub fn run(args: &DiffArgs) -> Result<(), Failure> {
    if !(0.0..=1.0).contains(&args.min_within) {
        return Err(bad(format!(
            "--min-within {} is not a fraction between 0 and 1",
            args.min_within
        )));
    }
    let a = Picture::open(&args.reference).map_err(|e| bad(e.to_string()))?;
    let b = Picture::open(&args.test).map_err(|e| bad(e.to_string()))?;
    let comparison = compare(&a, &b, args.tolerance).map_err(|e| {
        bad(format!(
            "the images differ in size: {} is {}×{}, {} is {}×{}",
            args.reference.display(),
            e.a.0,
            e.a.1,
            args.test.display(),
            e.b.0,
            e.b.1
        ))
    })?;
    let thresholds = Thresholds {
        tolerance: args.tolerance,
        min_within: args.min_within,
    };
    let agree = comparison.metrics.agree(args.min_within);
    let report = DiffReport::new(
        &args.reference.display().to_string(),
        &args.test.display().to_string(),
        comparison.metrics.clone(),
        thresholds,
        if agree {
            None
        } else {
            attribute(&a, &b, args.tolerance)
        },
    );
    if let Some(path) = &args.heatmap {
        let map = heatmap(&comparison.flip_map, a.width, a.height)
            .ok_or_else(|| Failure::Internal("the error map has the wrong size".into()))?;
        let picture = side_by_side(&[&a, &b, &map])
            .ok_or_else(|| Failure::Internal("cannot place the heatmap".into()))?;
        write_image(path, &film(&picture))
            .map_err(|e| Failure::Internal(format!("cannot write {}: {e}", path.display())))?;
    }
    if args.json {
        println!("{}", report.json());
    } else {
        print!("{}", report.text());
    }
    if agree {
        Ok(())
    } else {
        Err(Failure::Differ)
    }
}

/// An 8-bit picture as a film whose quantisation gives back its bytes
/// (`floor(255·v/255 + 0.5) = v`), so every format `prism render` writes
/// can hold the heatmap.
fn film(p: &Picture) -> Film {
    Film {
        width: p.width,
        height: p.height,
        pixels: p
            .rgb8
            .chunks_exact(3)
            .map(|c| Color::new(c[0] as f32, c[1] as f32, c[2] as f32) / 255.0)
            .collect(),
    }
}

fn bad(message: String) -> Failure {
    eprintln!("prism: error: {message}");
    Failure::BadInput
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_film_quantises_back_to_every_level() {
        let bytes: Vec<u8> = (0..=255u8).flat_map(|v| [v, 255 - v, v / 2]).collect();
        let p = Picture::from_rgb8(256, 1, bytes.clone()).unwrap();
        assert_eq!(film(&p).to_rgb8(), bytes);
    }
}
