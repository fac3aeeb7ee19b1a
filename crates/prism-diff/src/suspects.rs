//! Why a student's image differs from the reference, found by rendering
//! the reference with one thing changed at a time and seeing which change
//! the student's image matches (`prism diff mine.png --scene scene.ray`).
//!
//! The changes are the mistakes course tracers make: one term of the
//! slides' formula missing or counted twice at every hit, no
//! shadows, too little recursion, the refractive index the wrong way up or
//! ignored, rows or columns mirrored, red and blue swapped, a gamma curve
//! applied or removed. Where the differing pixels lie is told by the
//! object-id AOV, by the directive (file:line) of each object.

use crate::attribute::storage_mistakes;
use crate::picture::Picture;
use prism_core::pipeline::{Prepared, RenderSettings, SceneInput};
use prism_core::reader::LoadOptions;
use prism_core::render::{Aov, Control, Term, TermChange};
use prism_core::scene::{Color, Scene};
use prism_core::Error;
use std::path::Path;

/// An image the student's tracer might have made, and what would make it.
#[derive(Clone, Debug, PartialEq)]
pub struct Suspect {
    /// The change, as a sentence ends: "with the specular term removed".
    pub change: String,
    /// Its 8-bit RGB pixels, row 0 at the top.
    pub rgb8: Vec<u8>,
}

/// The reference render, what can be changed about it, and the objects
/// behind its pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Suspects {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The reference's 8-bit pixels.
    pub reference: Vec<u8>,
    /// Each pixel's object (file order), `None` for the background.
    pub objects: Vec<Option<u32>>,
    /// Each object's description (`` `#shape_sphere` at scene.ray:14 ``),
    /// by object number.
    pub names: Vec<String>,
    /// The alternatives, in the order tried.
    pub suspects: Vec<Suspect>,
}

/// How one candidate image compares with the student's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// Fraction of pixels whose three channels are all within the tolerance.
    pub within: f64,
    /// Mean absolute difference, in levels, over all channels.
    pub mean: f64,
}

/// Compares two 8-bit RGB buffers of the same size.
pub fn fit(a: &[u8], b: &[u8], tolerance: u8) -> Fit {
    let pixels = (a.len() / 3).max(1);
    let mut within = 0usize;
    let mut total = 0u64;
    for (p, q) in a.chunks_exact(3).zip(b.chunks_exact(3)) {
        let d = [0, 1, 2].map(|c| p[c].abs_diff(q[c]));
        within += d.iter().all(|&d| d <= tolerance) as usize;
        total += d.iter().map(|&d| d as u64).sum::<u64>();
    }
    Fit {
        within: within as f64 / pixels as f64,
        mean: total as f64 / (3 * pixels) as f64,
    }
}

impl Suspects {
    /// Renders the reference of `input` with `settings` (and its object
    /// ids, in the same render), then each changed render: about twenty.
    pub fn new(input: &SceneInput, settings: &RenderSettings) -> Result<Suspects, Error> {
        let control = Control::default();
        let with_ids = RenderSettings {
            aov: Some(Aov::Id),
            ..settings.clone()
        };
        let reference = Prepared::new(input, &with_ids)?;
        let rendered = reference.render(&control)?;
        let (width, height) = (rendered.image.width, rendered.image.height);
        let ids = rendered.aov.map(|(_, f)| f).ok_or(Error::Render {
            message: "the renderer returned no object ids".into(),
            notes: Vec::new(),
        })?;
        let objects: Vec<Option<u32>> = (ids.pixels.iter())
            .map(|c| (c.x >= 0.0).then_some(c.x as u32))
            .collect();
        let count = objects.iter().flatten().max().map_or(0, |&m| m + 1);
        let names = (0..count)
            .map(|o| reference.object_source(o).to_string())
            .collect();

        let reference_rgb8 = rendered.rgb8;
        // Loaded once; each changed render builds its own world from a copy.
        let scene = load(input, settings)?;
        let render = |scene: Scene, s: &RenderSettings| -> Result<Vec<u8>, Error> {
            Ok(Prepared::from_scene(scene, s)?.render(&control)?.rgb8)
        };
        let mut suspects = Vec::new();
        for (term, name) in [
            (Term::Emissive, "emissive"),
            (Term::Ambient, "ambient"),
            (Term::Diffuse, "diffuse"),
            (Term::Specular, "specular"),
            (Term::Reflected, "reflected"),
            (Term::Transmitted, "transmitted"),
        ] {
            for (factor, how) in [(0.0, "removed"), (2.0, "counted twice")] {
                let s = RenderSettings {
                    term_change: Some(TermChange { term, factor }),
                    ..settings.clone()
                };
                let rgb8 = render(scene.clone(), &s)?;
                // A term the scene does not have changes nothing.
                if rgb8 == reference_rgb8 {
                    break;
                }
                suspects.push(Suspect {
                    change: format!("with the {name} term {how}"),
                    rgb8,
                });
            }
        }
        // Shadows, recursion depth and the index.
        if settings.shadows {
            let s = RenderSettings {
                shadows: false,
                ..settings.clone()
            };
            suspects.push(Suspect {
                change: "without shadows".into(),
                rgb8: render(scene.clone(), &s)?,
            });
        }
        for depth in 0..settings.depth.min(3) {
            let s = RenderSettings {
                depth,
                ..settings.clone()
            };
            suspects.push(Suspect {
                change: format!("with recursion depth {depth}"),
                rgb8: render(scene.clone(), &s)?,
            });
        }
        let refracts = |m: &prism_core::scene::Material| {
            m.transmission != Color::ZERO && m.ior > 0.0 && m.ior != 1.0
        };
        if scene.materials.iter().any(refracts) {
            for (change, f) in [
                (
                    "with the refractive index the wrong way up (n₂/n₁ for n₁/n₂)",
                    (|n: f32| 1.0 / n) as fn(f32) -> f32,
                ),
                ("without refraction (index 1)", |_| 1.0),
            ] {
                let mut changed = scene.clone();
                for m in changed.materials.iter_mut().filter(|m| refracts(m)) {
                    m.ior = f(m.ior);
                }
                suspects.push(Suspect {
                    change: change.into(),
                    rgb8: render(changed, settings)?,
                });
            }
        }
        let reference = reference_rgb8;
        suspects.extend(storage_suspects(&reference, width, height));
        Ok(Suspects {
            width,
            height,
            reference,
            objects,
            names,
            suspects,
        })
    }

    /// The best explanation of `student` (same size as the reference), if
    /// one change makes the reference match it far better than it does
    /// unchanged.
    pub fn best_change(&self, student: &[u8], tolerance: u8) -> Option<(&Suspect, Fit)> {
        let plain = fit(&self.reference, student, tolerance);
        // The first of equally good fits wins: the list goes from the
        // simpler mistakes to the rarer ones.
        let mut best: Option<(&Suspect, Fit)> = None;
        for s in &self.suspects {
            let f = fit(&s.rgb8, student, tolerance);
            if best.is_none_or(|(_, b)| (f.within, -f.mean) > (b.within, -b.mean)) {
                best = Some((s, f));
            }
        }
        let (best, f) = best?;
        // Most of what differs must go away: three quarters of the pixels
        // that were out of tolerance come within it, and the mean error at
        // least halves.
        let closes = f.within - plain.within >= 0.75 * (1.0 - plain.within);
        (closes && f.mean <= 0.5 * plain.mean && plain.within < 1.0).then_some((best, f))
    }

    /// The objects under the pixels where `student` differs from the
    /// reference beyond `tolerance`, most first: (description, share of
    /// the differing pixels). The background is named "the background".
    pub fn differing_objects(&self, student: &[u8], tolerance: u8) -> Vec<(String, f64)> {
        let mut counts = std::collections::HashMap::<Option<u32>, usize>::new();
        let mut differing = 0usize;
        for ((p, q), object) in (self.reference.chunks_exact(3))
            .zip(student.chunks_exact(3))
            .zip(&self.objects)
        {
            if (0..3).any(|c| p[c].abs_diff(q[c]) > tolerance) {
                differing += 1;
                *counts.entry(*object).or_default() += 1;
            }
        }
        let mut out: Vec<(String, f64)> = counts
            .into_iter()
            .map(|(object, n)| {
                let name = match object {
                    Some(o) => (self.names.get(o as usize).cloned())
                        .unwrap_or_else(|| format!("object {o}")),
                    None => "the background".into(),
                };
                (name, n as f64 / differing.max(1) as f64)
            })
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        out
    }

    /// One line for a student: where the differences lie and what explains
    /// them; `None` when the images agree within `tolerance`.
    pub fn attribution(&self, student: &[u8], tolerance: u8) -> Option<String> {
        let objects = self.differing_objects(student, tolerance);
        let (top, share) = objects.first()?;
        let mut line = format!("{:.0} % of differing pixels lie on {top}", 100.0 * share);
        if let Some((second, share)) = objects.get(1).filter(|(_, s)| *s >= 0.1) {
            line += &format!(", {:.0} % on {second}", 100.0 * share);
        }
        match self.best_change(student, tolerance) {
            Some((s, f)) => line += &format!(
                "; your image matches the reference {} ({:.1} % of pixels within {tolerance} levels)",
                s.change,
                100.0 * f.within
            ),
            None => line += "; no single change to the reference explains the difference",
        }
        Some(line)
    }
}

/// The suspects made from the reference's pixels alone (no render): the
/// storage mistakes, last in the list.
fn storage_suspects(reference: &[u8], width: u32, height: u32) -> impl Iterator<Item = Suspect> {
    storage_mistakes(reference, width as usize, height as usize)
        .into_iter()
        .map(|m| Suspect {
            change: format!("{} ({})", m.change, m.advice),
            rgb8: m.rgb8,
        })
}

/// The first bytes of [`Suspects::to_bytes`].
const MAGIC: &[u8] = b"prism suspects 1\n";

impl Suspects {
    /// The suspects as bytes, for `prism grade`'s cache: the pictures
    /// rendered (the reference and each changed render, as PNG), the object
    /// of each pixel (run-length coded) and the objects' names. The
    /// storage mistakes are not stored: [`Suspects::from_bytes`] makes them
    /// again from the reference.
    pub fn to_bytes(&self) -> Vec<u8> {
        // The storage mistakes come last (`new` and `from_bytes` put them
        // there); their number does not depend on the picture.
        let storage = storage_mistakes(&[], 0, 0).len();
        let rendered = &self.suspects[..self.suspects.len().saturating_sub(storage)];
        let mut out = MAGIC.to_vec();
        let u32s = |out: &mut Vec<u8>, v: u32| out.extend_from_slice(&v.to_le_bytes());
        let blob = |out: &mut Vec<u8>, b: &[u8]| {
            u32s(out, b.len() as u32);
            out.extend_from_slice(b);
        };
        u32s(&mut out, self.width);
        u32s(&mut out, self.height);
        blob(&mut out, &png(&self.reference, self.width, self.height));
        let mut runs: Vec<(u32, u32)> = Vec::new();
        for o in &self.objects {
            let v = o.map_or(0, |o| o + 1);
            match runs.last_mut() {
                Some((last, n)) if *last == v => *n += 1,
                _ => runs.push((v, 1)),
            }
        }
        u32s(&mut out, runs.len() as u32);
        for (v, n) in runs {
            u32s(&mut out, v);
            u32s(&mut out, n);
        }
        u32s(&mut out, self.names.len() as u32);
        for n in &self.names {
            blob(&mut out, n.as_bytes());
        }
        u32s(&mut out, rendered.len() as u32);
        for s in rendered {
            blob(&mut out, s.change.as_bytes());
            blob(&mut out, &png(&s.rgb8, self.width, self.height));
        }
        out
    }

    /// The suspects stored by [`Suspects::to_bytes`]; `None` for anything
    /// else (another version, a truncated or damaged file), never a panic.
    pub fn from_bytes(bytes: &[u8]) -> Option<Suspects> {
        let mut r = Reader(bytes.strip_prefix(MAGIC)?);
        let (width, height) = (r.u32()?, r.u32()?);
        let pixels = (width as usize).checked_mul(height as usize)?;
        let reference = r.picture(width, height)?;
        let mut objects = Vec::with_capacity(pixels);
        for _ in 0..r.u32()? {
            let (v, n) = (r.u32()?, r.u32()? as usize);
            if n > pixels - objects.len() {
                return None;
            }
            objects.extend(std::iter::repeat_n(v.checked_sub(1), n));
        }
        if objects.len() != pixels {
            return None;
        }
        let names = (0..r.u32()?)
            .map(|_| r.text())
            .collect::<Option<Vec<_>>>()?;
        let mut suspects = (0..r.u32()?)
            .map(|_| {
                Some(Suspect {
                    change: r.text()?,
                    rgb8: r.picture(width, height)?,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        if !r.0.is_empty() {
            return None;
        }
        suspects.extend(storage_suspects(&reference, width, height));
        Some(Suspects {
            width,
            height,
            reference,
            objects,
            names,
            suspects,
        })
    }
}

/// Fields of [`Suspects::to_bytes`] read in turn.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn u32(&mut self) -> Option<u32> {
        let (v, rest) = self.0.split_first_chunk::<4>()?;
        self.0 = rest;
        Some(u32::from_le_bytes(*v))
    }

    fn blob(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()? as usize;
        (n <= self.0.len()).then(|| {
            let (b, rest) = self.0.split_at(n);
            self.0 = rest;
            b
        })
    }

    fn text(&mut self) -> Option<String> {
        String::from_utf8(self.blob()?.to_vec()).ok()
    }

    /// A PNG of exactly `width × height`.
    fn picture(&mut self, width: u32, height: u32) -> Option<Vec<u8>> {
        let p = Picture::decode(self.blob()?, Path::new("suspects.png")).ok()?;
        ((p.width, p.height) == (width, height)).then_some(p.rgb8)
    }
}

/// An 8-bit RGB picture as a PNG, compressed fast: the cache's format.
fn png(rgb8: &[u8], width: u32, height: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    // Writing to memory fails only for a wrong length, which none has.
    let _ = image::ImageEncoder::write_image(
        encoder,
        rgb8,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    );
    out
}

/// The scene as loaded, before the world is built (its meshes intact), so
/// changed copies can be built.
fn load(input: &SceneInput, settings: &RenderSettings) -> Result<Scene, Error> {
    let loaded = input.load(&LoadOptions {
        strict: settings.strict,
        max_file_bytes: settings.max_input_bytes,
    });
    loaded.result.map_err(|e| Error::Scene {
        diagnostics: vec![e],
        sources: loaded.sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_counts_pixels_within_and_the_mean_level() {
        let a = [10, 10, 10, 200, 0, 0];
        let b = [12, 10, 10, 190, 0, 0];
        // Pixel 0 within 2; pixel 1 off by 10 in red: within 1/2; mean (2 + 10)/6.
        let f = fit(&a, &b, 2);
        assert_eq!(f.within, 0.5);
        assert!((f.mean - 2.0).abs() < 1e-12);
        assert_eq!(fit(&a, &a, 0).within, 1.0);
    }

    #[test]
    fn suspects_survive_the_cache_format() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("two.ray");
        std::fs::write(
            &path,
            "#camera 0 0 5 0 0 -1 0 1 0 0.5\n#light_num 1\n#light_dir 1 0.9 0.8 1 -1 -1\n\
             #material_num 2\n\
             #material 0 0 0 .1 .05 .02 .8 .4 .1 .5 .5 .5 20 0 0 0 1 -1 !m!\n\
             #material 0 0 0 .02 .05 .1 .1 .5 .8 0 0 0 1 0 0 0 1 -1 !m!\n\
             #shape_sphere 0 0.4 0.3 0 0.9\n#shape_sphere 1 -0.9 -0.7 0.5 0.4\n",
        )
        .unwrap();
        let settings = RenderSettings {
            width: Some(24),
            height: Some(18),
            ..RenderSettings::default()
        };
        let s = Suspects::new(&SceneInput::path(&path), &settings).unwrap();
        // Rendered suspects besides the storage mistakes, two objects and
        // the background: every part of the format is exercised.
        let storage = storage_mistakes(&[], 0, 0).len();
        assert!(s.suspects.len() > storage + 3, "{}", s.suspects.len());
        assert_eq!(s.names.len(), 2);
        assert!(s.objects.contains(&None) && s.objects.contains(&Some(1)));
        let bytes = s.to_bytes();
        assert_eq!(Suspects::from_bytes(&bytes).as_ref(), Some(&s));
        // Damage is refused, never a panic: every truncation, a byte
        // changed in the header, another version.
        for n in (0..bytes.len())
            .step_by(5)
            .chain(bytes.len() - 3..bytes.len())
        {
            assert_eq!(Suspects::from_bytes(&bytes[..n]), None, "{n} bytes");
        }
        let mut wider = bytes.clone();
        wider[MAGIC.len()] ^= 1;
        assert_eq!(Suspects::from_bytes(&wider), None);
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(Suspects::from_bytes(&longer), None);
        assert_eq!(Suspects::from_bytes(b"prism suspects 2\n"), None);
    }
}
