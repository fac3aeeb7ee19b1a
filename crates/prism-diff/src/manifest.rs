//! The grading manifest: which scenes, at what size and options, how close
//! a submission must be and what it is worth.
//!
//! ```toml
//! # Defaults for every scene (each may be left out).
//! width = 320
//! height = 240
//! tolerance = 2        # levels a channel may be off
//! min_within = 0.995   # fraction of pixels that must be within
//! points = 10          # for a passing image, 0 otherwise
//!
//! [[scene]]
//! path = "scenes/spheres.ray"   # relative to the manifest
//! # name = "spheres"            # default: the file stem; the submission
//! #                             # is <name>.png (or .ppm, .bmp, ...)
//! points = 20
//! depth = 3                     # render options, as `prism render` has them
//! shadows = false
//! ```
//!
//! Unknown keys are errors, so a misspelt option is not silently ignored.

use prism_core::pipeline::RenderSettings;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The manifest as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Default image width.
    pub width: Option<u32>,
    /// Default image height.
    pub height: Option<u32>,
    /// Default tolerance in levels.
    pub tolerance: Option<u8>,
    /// Default fraction of pixels within the tolerance to pass.
    pub min_within: Option<f64>,
    /// Default points of a passing image.
    pub points: Option<f64>,
    /// The scenes, in report order.
    #[serde(default, rename = "scene")]
    pub scenes: Vec<SceneEntry>,
}

/// One `[[scene]]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneEntry {
    /// The scene file, relative to the manifest.
    pub path: PathBuf,
    /// The name submissions use; default the file stem.
    pub name: Option<String>,
    /// Image width.
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
    /// Tolerance in levels.
    pub tolerance: Option<u8>,
    /// Fraction of pixels within the tolerance to pass.
    pub min_within: Option<f64>,
    /// Points of a passing image.
    pub points: Option<f64>,
    /// Samples per pixel.
    pub samples: Option<u32>,
    /// Recursion depth.
    pub depth: Option<u32>,
    /// Weight cut-off.
    pub cutoff: Option<f32>,
    /// Whether shadows are traced.
    pub shadows: Option<bool>,
    /// Shadow rays per sphere light.
    pub light_samples: Option<u32>,
    /// Time of key-framed scenes.
    pub time: Option<f64>,
}

/// A scene with every default applied and its path resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct GradedScene {
    /// The name submissions use.
    pub name: String,
    /// The scene file.
    pub path: PathBuf,
    /// The scene file as the manifest names it (what the report shows).
    pub file: PathBuf,
    /// How the reference is rendered.
    pub settings: RenderSettings,
    /// Tolerance in levels.
    pub tolerance: u8,
    /// Fraction needed to pass.
    pub min_within: f64,
    /// Points of a passing image.
    pub points: f64,
}

/// A manifest that cannot be used.
#[derive(Debug)]
pub struct ManifestError {
    /// The manifest file.
    pub path: PathBuf,
    /// What is wrong.
    pub reason: String,
}

impl std::fmt::Display for ManifestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for ManifestError {}

/// Reads the manifest at `path` and settles every scene.
pub fn read(path: &Path) -> Result<Vec<GradedScene>, ManifestError> {
    let err = |reason: String| ManifestError {
        path: path.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
    parse(&text, path.parent().unwrap_or(Path::new("."))).map_err(err)
}

/// The scenes of manifest text whose relative paths start at `base`.
pub fn parse(text: &str, base: &Path) -> Result<Vec<GradedScene>, String> {
    let m: Manifest = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
    if m.scenes.is_empty() {
        return Err("no [[scene]] entries".into());
    }
    let mut out: Vec<GradedScene> = Vec::with_capacity(m.scenes.len());
    for s in &m.scenes {
        let name = match &s.name {
            Some(n) => n.clone(),
            None => s
                .path
                .file_stem()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(format!(
                "scene `{}`: the name `{name}` cannot name a file",
                s.path.display()
            ));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(format!("two scenes are named `{name}`; give one a `name`"));
        }
        let min_within = s.min_within.or(m.min_within).unwrap_or(0.995);
        if !(0.0..=1.0).contains(&min_within) {
            return Err(format!(
                "scene `{name}`: min_within {min_within} is not between 0 and 1"
            ));
        }
        let points = s.points.or(m.points).unwrap_or(1.0);
        if !(points.is_finite() && points >= 0.0) {
            return Err(format!(
                "scene `{name}`: points {points} is not a number ≥ 0"
            ));
        }
        let d = RenderSettings::default();
        out.push(GradedScene {
            path: base.join(&s.path),
            file: s.path.clone(),
            settings: RenderSettings {
                width: s.width.or(m.width),
                height: s.height.or(m.height),
                samples: s.samples.unwrap_or(d.samples),
                depth: s.depth.unwrap_or(d.depth),
                cutoff: s.cutoff.unwrap_or(d.cutoff),
                shadows: s.shadows.unwrap_or(d.shadows),
                light_samples: s.light_samples.unwrap_or(d.light_samples),
                time: s.time.unwrap_or(d.time),
                ..d
            },
            name,
            tolerance: s.tolerance.or(m.tolerance).unwrap_or(2),
            min_within,
            points,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_apply_and_scenes_override() {
        let s = parse(
            "width = 64\nheight = 48\npoints = 5\n\
             [[scene]]\npath = \"a/b.ray\"\n\
             [[scene]]\npath = \"c.nff\"\nname = \"cee\"\nwidth = 32\ndepth = 1\nshadows = false\npoints = 7\ntolerance = 0\nmin_within = 1.0\n",
            Path::new("/m"),
        )
        .unwrap();
        assert_eq!(s[0].name, "b");
        assert_eq!(s[0].path, Path::new("/m/a/b.ray"));
        assert_eq!(
            (s[0].settings.width, s[0].settings.height),
            (Some(64), Some(48))
        );
        assert_eq!(
            (s[0].tolerance, s[0].min_within, s[0].points),
            (2, 0.995, 5.0)
        );
        assert_eq!(s[1].name, "cee");
        assert_eq!(s[1].settings.width, Some(32));
        assert_eq!((s[1].settings.depth, s[1].settings.shadows), (1, false));
        assert_eq!(
            (s[1].tolerance, s[1].min_within, s[1].points),
            (0, 1.0, 7.0)
        );
    }

    #[test]
    fn mistakes_are_reported() {
        let base = Path::new(".");
        for (text, words) in [
            ("", "no [[scene]]"),
            ("[[scene]]\npath = \"a.ray\"\ndeep = 3\n", "deep"),
            (
                "[[scene]]\npath = \"a.ray\"\n[[scene]]\npath = \"x/a.ray\"\n",
                "two scenes",
            ),
            (
                "[[scene]]\npath = \"a.ray\"\nmin_within = 2\n",
                "between 0 and 1",
            ),
            ("[[scene]]\npath = \"a.ray\"\npoints = -1\n", "points"),
            ("[[scene]]\npath = 3\n", "path"),
        ] {
            let e = parse(text, base).unwrap_err();
            assert!(e.contains(words), "{text:?}: {e}");
        }
    }
}
