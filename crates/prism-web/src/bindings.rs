//! The JavaScript face of [`crate::session`] and [`crate::compare`] (wasm32
//! only): `Files`, `Scene`, `Tile`, `aovPicture` and `comparePictures`, as
//! `web/src/worker.js` uses them.

use crate::session::{self, Failure, Note, Options, Session};
use js_sys::{Array, Function, Object, Reflect, Uint8Array};
use prism_core::reader::MemoryFiles;
use prism_core::render::{Aov, Region};
use wasm_bindgen::prelude::*;

/// The files a scene may name (includes, textures, MTL, PLY), by the
/// relative names the scene uses.
#[wasm_bindgen]
#[derive(Default)]
pub struct Files(MemoryFiles);

#[wasm_bindgen]
impl Files {
    /// No files.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Files {
        Files::default()
    }

    /// Adds (or replaces) the file `name`.
    pub fn add(&mut self, name: &str, bytes: Vec<u8>) {
        self.0.insert(name, bytes);
    }
}

fn set(o: &Object, key: &str, value: impl Into<JsValue>) {
    // Setting a property of a fresh plain object cannot fail.
    let _ = Reflect::set(o, &key.into(), &value.into());
}

fn note_object(n: &Note) -> JsValue {
    let o = Object::new();
    set(&o, "severity", n.severity);
    set(&o, "message", n.message.as_str());
    set(&o, "path", n.path.clone());
    set(&o, "line", n.line.map(|l| l as u32));
    set(&o, "column", n.column.map(|c| c as u32));
    set(&o, "text", n.text.as_str());
    o.into()
}

fn notes_array(notes: &[Note]) -> Array {
    notes.iter().map(note_object).collect()
}

/// A failure as the object the page shows: `{ text, diagnostics }`.
fn failure_object(f: Failure) -> JsValue {
    let o = Object::new();
    set(&o, "text", f.text);
    set(&o, "diagnostics", notes_array(&f.notes));
    o.into()
}

fn parse_aov(name: &str) -> Result<Option<Aov>, JsValue> {
    if name.is_empty() {
        return Ok(None);
    }
    Aov::parse(name).map(Some).map_err(|m| {
        failure_object(Failure {
            text: format!("prism: error: {m}\n"),
            notes: Vec::new(),
        })
    })
}

/// A loaded and built scene in this worker.
#[wasm_bindgen]
pub struct Scene(Session);

/// The progress callback, held where the renderer wants a `Sync` closure.
struct Progress<'a>(Option<&'a Function>);

// SAFETY: this module is built only for wasm32 without the `atomics`
// feature (see the `compile_error!` below), where a module instance has one
// thread, so no other thread can ever see the function.
unsafe impl Sync for Progress<'_> {}

#[cfg(target_feature = "atomics")]
compile_error!("prism-web's bindings assume a single-threaded wasm module");

impl Progress<'_> {
    /// `false` when the callback returned `false` (stop).
    fn report(&self, done: u64, total: u64) -> bool {
        match self.0 {
            None => true,
            Some(f) => f
                .call2(
                    &JsValue::NULL,
                    &(done as f64).into(),
                    &(total as f64).into(),
                )
                .map(|v| v.as_bool() != Some(false))
                .unwrap_or(false),
        }
    }
}

#[wasm_bindgen]
impl Scene {
    /// Loads the scene text `text` named `name` (an empty name: the
    /// built-in scene), its names read from `files`. `width`/`height` 0:
    /// the scene's own size; `aov` empty: none. Throws `{ text,
    /// diagnostics }` for a bad scene or option.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        text: &[u8],
        files: Files,
        width: u32,
        height: u32,
        samples: u32,
        depth: u32,
        shadows: bool,
        aov: &str,
    ) -> Result<Scene, JsValue> {
        let options = Options {
            width: (width > 0).then_some(width),
            height: (height > 0).then_some(height),
            samples,
            depth,
            shadows,
            aov: parse_aov(aov)?,
        };
        let name = (!name.is_empty()).then_some(name);
        Session::open(name, text, files.0, &options)
            .map(Scene)
            .map_err(failure_object)
    }

    /// The image width the render settled on.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.0.size().0
    }

    /// The image height the render settled on.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.0.size().1
    }

    /// The load's warnings, as the objects of a failure's `diagnostics`.
    pub fn warnings(&self) -> Array {
        notes_array(&self.0.warnings())
    }

    /// Renders `[x0, x1) × [y0, y1)` on this thread. `progress(done,
    /// total)`, if given, is called after each 16×16 tile; returning
    /// `false` stops the render (it throws `{ text: "...cancelled..." }`).
    pub fn render(
        &self,
        x0: u32,
        y0: u32,
        x1: u32,
        y1: u32,
        progress: Option<Function>,
    ) -> Result<Tile, JsValue> {
        let p = Progress(progress.as_ref());
        let pixels = self
            .0
            .render(Region { x0, y0, x1, y1 }, &|d, t| p.report(d, t))
            .map_err(failure_object)?;
        Ok(Tile(pixels))
    }
}

/// A rendered region.
#[wasm_bindgen]
pub struct Tile(session::Pixels);

#[wasm_bindgen]
impl Tile {
    /// RGBA8 pixels, row 0 at the top (alpha 255).
    pub fn rgba(&self) -> Vec<u8> {
        self.0.rgba.clone()
    }

    /// Raw AOV values, RGB per pixel; empty without an AOV.
    pub fn aov(&self) -> Vec<f32> {
        self.0.aov.clone()
    }

    /// Rays traced: `[camera, shadow, reflected, transmitted]`.
    pub fn rays(&self) -> Vec<f64> {
        let s = self.0.stats;
        [s.camera, s.shadow, s.reflected, s.transmitted]
            .map(|n| n as f64)
            .to_vec()
    }
}

/// The frame's raw AOV values (every tile's, assembled) as the 8-bit RGBA
/// picture `prism render` writes for that AOV.
#[wasm_bindgen(js_name = aovPicture)]
pub fn aov_picture(kind: &str, width: u32, height: u32, raw: &[f32]) -> Result<Vec<u8>, JsValue> {
    let kind = parse_aov(kind)?.ok_or_else(|| JsValue::from_str("no AOV named"))?;
    session::aov_picture(kind, width, height, raw)
        .ok_or_else(|| JsValue::from_str("the AOV values do not fill the frame"))
}

/// Compares the student's file `name` (its bytes `mine`) with the page's
/// render (`reference`, RGBA8, `width × height`) as `prism diff` does, at
/// its default tolerance and fraction. Returns `{ text, json, width,
/// height, heatmap, mine }` (the two pictures RGBA8); throws `{ text,
/// diagnostics }` for an unreadable file or sizes that differ.
#[wasm_bindgen(js_name = comparePictures)]
pub fn compare_pictures(
    reference: &[u8],
    width: u32,
    height: u32,
    name: &str,
    mine: &[u8],
) -> Result<Object, JsValue> {
    let fail = |text: String| {
        failure_object(Failure {
            text,
            notes: Vec::new(),
        })
    };
    let reference = crate::compare::rgba_picture(width, height, reference)
        .ok_or_else(|| fail("prism: error: the page's render does not fill its frame\n".into()))?;
    let c = crate::compare::compare(&reference, name, mine, prism_diff::Thresholds::default())
        .map_err(fail)?;
    let o = Object::new();
    set(&o, "text", c.text);
    set(&o, "json", c.json);
    set(&o, "width", width);
    set(&o, "height", height);
    set(&o, "heatmap", Uint8Array::from(&c.heatmap[..]));
    set(&o, "mine", Uint8Array::from(&c.mine[..]));
    Ok(o)
}
