//! The Whitted renderer of SPEC sections 1, 3, 4 and 5.
//!
//! Front ends go through [`crate::pipeline`], which loads the scene, builds
//! the world and calls this module's renderer (`render`, crate-internal).
//!
//! The image is cut into 16×16 tiles rendered in parallel on a rayon pool
//! (or one after another on the caller's thread, [`Execution`]). Every pixel's samples come from a generator seeded by
//! the pixel's coordinates, and each pixel is computed by one thread in a
//! fixed order, so the bytes are the same for every thread count.

pub mod aov;
pub(crate) mod camera;
pub(crate) mod control;
pub mod default_scene;
pub mod explain;
pub(crate) mod film;
pub(crate) mod integrator;
pub(crate) mod light;
pub mod mesh_view;
pub mod observe;
pub(crate) mod options;
pub mod output;
pub(crate) mod sampler;
pub(crate) mod shading;
pub(crate) mod stats;
pub(crate) mod terms;
pub(crate) mod texture;

pub use aov::{Aov, Term};
pub use camera::CameraRays;
pub use control::{CancelToken, Control};
pub use explain::PixelExplanation;
pub use film::Film;
pub use options::{Execution, Region, RenderOptions};
pub use stats::RayStats;
pub use terms::TermChange;

use crate::error::Error;
use crate::geometry::{PacketSimd, Ray, SurfaceHit, World};
use crate::scene::{Color, Scene};
use glam::Vec2;
use integrator::{Occluders, PixelState, Whitted};
use observe::RayKind;
use rayon::prelude::*;
use sampler::{stratified, Rng};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use terms::TermRecorder;

/// Side of the square pixel blocks whose camera rays are intersected as one
/// packet (`World::intersect_packet` takes sixteen rays).
const BLOCK: u32 = 4;
const _: () = assert!((BLOCK * BLOCK) as usize == crate::accel::PACKET);

/// Side of the square tiles rendered as independent jobs.
const TILE: u32 = 16;
/// Stack of each worker thread: the recursion is one frame per level.
const WORKER_STACK: usize = 16 << 20;

/// A finished render.
#[derive(Clone, Debug)]
pub(crate) struct Rendered {
    /// Linear, unclamped RGB, row 0 at the top.
    pub image: Film,
    /// `image` as 8-bit RGB ([`Film::to_rgb8`]), made tile by tile on the
    /// render's threads rather than in a pass over the frame afterwards.
    pub rgb8: Vec<u8>,
    /// The auxiliary image asked for with [`RenderOptions::aov`] (raw values,
    /// see [`aov`]).
    pub aov: Option<Film>,
    pub stats: RayStats,
}

/// The checks `render` makes before tracing: the options, then the camera
/// (the scene's, or the automatic one framing `world`).
pub(crate) fn validate(scene: &Scene, world: &World, options: &RenderOptions) -> Result<(), Error> {
    validate_camera(scene, world, options).map(|_| ())
}

fn validate_camera(
    scene: &Scene,
    world: &World,
    options: &RenderOptions,
) -> Result<CameraRays, Error> {
    options.validate().map_err(Error::from_render)?;
    let (width, height) = (options.width, options.height);
    let camera = scene
        .camera
        .unwrap_or_else(|| mesh_view::auto_camera(world.bounds(), width as f64 / height as f64));
    CameraRays::new(&camera, width, height).map_err(Error::from_render)
}

/// Renders `scene` (flattened into `world`) with `options`. The camera is
/// the scene's, or when it has none the automatic mesh camera of SPEC 6
/// ([`mesh_view::auto_camera`]) framing `world.bounds()`. `control`'s
/// progress is called after each tile; its cancel token is checked before
/// each, and a cancelled render returns [`Error::Cancelled`], no image.
pub(crate) fn render(
    scene: &Scene,
    world: &World,
    options: &RenderOptions,
    control: &Control,
) -> Result<Rendered, Error> {
    let rays = validate_camera(scene, world, options)?;
    let tracer = Whitted::new(scene, world, options);

    let region = options.region();
    let image = Mutex::new(Film::new(region.width(), region.height()));
    let rgb8 = Mutex::new(vec![0u8; 3 * region.pixels() as usize]);
    let aov = Mutex::new(
        options
            .aov
            .map(|_| Film::new(region.width(), region.height())),
    );
    let total = region.pixels();
    let done = AtomicU64::new(0);
    let job = TileJob {
        tracer: &tracer,
        world,
        rays: &rays,
        options,
    };
    let tiles: Vec<Tile> = tiles(region).collect();
    // `None` for a tile skipped because the render was cancelled.
    let render_tile = |&tile: &Tile| {
        if control.cancelled() {
            return None;
        }
        let out = job.render(tile);
        let bytes = film::quantize_all(&out.pixels);
        store(&image, region, tile, &out.pixels);
        copy_tile_bytes(&mut lock(&rgb8), region, tile, &bytes);
        if let Some(film) = lock(&aov).as_mut() {
            copy_tile(film, region, tile, &out.aov);
        }
        let now = done.fetch_add(tile.pixels(), Ordering::Relaxed) + tile.pixels();
        (control.progress)(now, total);
        Some(out.stats)
    };
    let stats = match options.execution {
        Execution::CallerThread => tiles.iter().map(render_tile).sum::<Option<RayStats>>(),
        Execution::Pool { threads } => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .stack_size(WORKER_STACK)
                .build()
                .map_err(|e| Error::Render {
                    message: format!("cannot start the render threads: {e}"),
                    notes: Vec::new(),
                })?;
            pool.install(|| {
                tiles
                    .par_iter()
                    // Every tile a job of its own that an idle thread can
                    // steal: rayon's default stops splitting after a few
                    // halvings and renders the rest of a range in one go,
                    // so a thread that is slowed (costly glass tiles, or a
                    // vCPU the host takes away) left the other idle for up
                    // to a third of a render.
                    .with_max_len(1)
                    .map(render_tile)
                    .sum::<Option<RayStats>>()
            })
        }
    };
    let stats = stats.ok_or(Error::Cancelled)?;
    Ok(Rendered {
        image: image.into_inner().unwrap_or_else(|e| e.into_inner()),
        rgb8: rgb8.into_inner().unwrap_or_else(|e| e.into_inner()),
        aov: aov.into_inner().unwrap_or_else(|e| e.into_inner()),
        stats,
    })
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)`, rows counted from the top.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

impl Tile {
    fn pixels(&self) -> u64 {
        (self.x1 - self.x0) as u64 * (self.y1 - self.y0) as u64
    }
}

/// The tiles of a `width × height` image, row by row.
fn tiles(r: Region) -> impl Iterator<Item = Tile> {
    (r.y0 / TILE..r.y1.div_ceil(TILE)).flat_map(move |ty| {
        (r.x0 / TILE..r.x1.div_ceil(TILE)).map(move |tx| Tile {
            x0: (tx * TILE).max(r.x0),
            y0: (ty * TILE).max(r.y0),
            x1: ((tx + 1) * TILE).min(r.x1),
            y1: ((ty + 1) * TILE).min(r.y1),
        })
    })
}

struct TileJob<'a> {
    tracer: &'a Whitted<'a>,
    world: &'a World,
    rays: &'a CameraRays,
    options: &'a RenderOptions,
}

/// The buffers `TileJob::block` fills for a block's pixels.
#[derive(Default)]
struct BlockScratch {
    rngs: Vec<Rng>,
    sums: Vec<Color>,
    rays: Vec<Ray>,
    hits: Vec<Option<SurfaceHit>>,
}

/// One tile's pixels (row-major within the tile) and counters.
struct TileOutput {
    pixels: Vec<Color>,
    aov: Vec<Color>,
    stats: RayStats,
}

impl TileJob<'_> {
    fn render(&self, tile: Tile) -> TileOutput {
        let n = tile.pixels() as usize;
        let tw = tile.x1 - tile.x0;
        let mut out = TileOutput {
            pixels: vec![Color::ZERO; n],
            aov: Vec::with_capacity(if self.options.aov.is_some() { n } else { 0 }),
            stats: RayStats::default(),
        };
        let mut occluders = Occluders::default();
        // One set of a block's buffers for the whole tile: allocated per
        // block, they were six allocations per 16 pixels.
        let mut scratch = BlockScratch::default();
        let mut block = Vec::with_capacity((BLOCK * BLOCK) as usize);
        for by in (tile.y0..tile.y1).step_by(BLOCK as usize) {
            for bx in (tile.x0..tile.x1).step_by(BLOCK as usize) {
                block.clear();
                block.extend(
                    (by..(by + BLOCK).min(tile.y1))
                        .flat_map(|y| (bx..(bx + BLOCK).min(tile.x1)).map(move |x| (x, y))),
                );
                let colors = self.block(&block, &mut scratch, &mut out.stats, &mut occluders);
                for (&(x, y), &c) in block.iter().zip(colors) {
                    out.pixels[((y - tile.y0) * tw + (x - tile.x0)) as usize] = c;
                }
            }
        }
        if let Some(kind) = self.options.aov {
            for y in tile.y0..tile.y1 {
                for x in tile.x0..tile.x1 {
                    out.aov.push(self.aov_pixel(kind, x, y, &mut out.stats));
                }
            }
        }
        out
    }

    /// The average of each pixel's `samples` stratified samples, for the
    /// (at most `BLOCK`²) pixels of a block. Sample `k` of all of them is
    /// intersected as one packet; each pixel keeps its own generator, used
    /// in the same order as when pixels were traced one by one, so the
    /// image does not depend on the grouping.
    fn block<'s>(
        &self,
        pixels: &[(u32, u32)],
        scratch: &'s mut BlockScratch,
        stats: &mut RayStats,
        occluders: &mut Occluders,
    ) -> &'s [Color] {
        let samples = self.options.samples;
        let BlockScratch {
            rngs,
            sums,
            rays,
            hits,
        } = scratch;
        rngs.clear();
        rngs.extend(pixels.iter().map(|&(x, y)| Rng::for_pixel(x, y)));
        sums.clear();
        sums.resize(pixels.len(), Color::ZERO);
        hits.clear();
        hits.resize(pixels.len(), None);
        for k in 0..samples {
            rays.clear();
            for (&(x, y), rng) in pixels.iter().zip(rngs.iter_mut()) {
                rays.push(self.rays.ray(x, y, stratified(k, samples, rng)));
            }
            stats.camera += pixels.len() as u64;
            // AVX2 packets even where the CPU has AVX-512: see `PacketSimd`.
            (self.world).intersect_packet_with(PacketSimd::Avx2, rays, f32::INFINITY, hits);
            for ((ray, hit), (rng, sum)) in rays
                .iter()
                .zip(hits.iter())
                .zip(rngs.iter_mut().zip(sums.iter_mut()))
            {
                let mut st = PixelState {
                    rng,
                    stats,
                    occluders,
                };
                *sum += self.tracer.trace_from(
                    ray,
                    hit.as_ref(),
                    self.options.depth,
                    Color::ONE,
                    &mut st,
                );
            }
        }
        for s in sums.iter_mut() {
            *s /= samples as f32;
        }
        sums
    }

    /// The AOV value of the pixel: a fact of its centre ray's hit, or a
    /// term of its colour (`term_pixel`).
    fn aov_pixel(&self, kind: Aov, x: u32, y: u32, stats: &mut RayStats) -> Color {
        if let Aov::Term(term) = kind {
            return self.term_pixel(term, x, y, stats);
        }
        let ray = self.rays.ray(x, y, Vec2::splat(0.5));
        stats.camera += 1;
        let hit = self.world.intersect(&ray, f32::INFINITY);
        kind.value(ray.dir, hit.as_ref()).unwrap_or(Color::ZERO)
    }

    /// `term` of the pixel's colour: its samples traced again, as `block`
    /// traces them, with the term recorder listening.
    fn term_pixel(&self, term: Term, x: u32, y: u32, stats: &mut RayStats) -> Color {
        let samples = self.options.samples;
        let mut rng = Rng::for_pixel(x, y);
        let mut occluders = Occluders::default();
        let mut sum = Color::ZERO;
        for k in 0..samples {
            let ray = self.rays.ray(x, y, stratified(k, samples, &mut rng));
            stats.camera += 1;
            let hit = self.world.intersect(&ray, f32::INFINITY);
            let mut recorder = TermRecorder::default();
            let mut st = PixelState {
                rng: &mut rng,
                stats,
                occluders: &mut occluders,
            };
            let depth = self.options.depth;
            let kind = RayKind::Camera;
            (self.tracer).trace_observed(
                &ray,
                hit.as_ref(),
                kind,
                depth,
                Color::ONE,
                &mut st,
                &mut recorder,
            );
            sum += recorder.terms.get(term);
        }
        sum / samples as f32
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn store(film: &Mutex<Film>, region: Region, tile: Tile, pixels: &[Color]) {
    copy_tile(&mut lock(film), region, tile, pixels);
}

/// Copies a tile's pixels into `film`, which holds `region` of the image.
fn copy_tile(film: &mut Film, region: Region, tile: Tile, pixels: &[Color]) {
    let tw = (tile.x1 - tile.x0) as usize;
    for (row, src) in (tile.y0..tile.y1).zip(pixels.chunks_exact(tw)) {
        let start =
            (row - region.y0) as usize * film.width as usize + (tile.x0 - region.x0) as usize;
        film.pixels[start..start + tw].copy_from_slice(src);
    }
}

/// `copy_tile` for the 8-bit image: three bytes per pixel.
fn copy_tile_bytes(bytes: &mut [u8], region: Region, tile: Tile, tile_bytes: &[u8]) {
    let tw = 3 * (tile.x1 - tile.x0) as usize;
    let width = 3 * region.width() as usize;
    for (row, src) in (tile.y0..tile.y1).zip(tile_bytes.chunks_exact(tw)) {
        let start = (row - region.y0) as usize * width + 3 * (tile.x0 - region.x0) as usize;
        bytes[start..start + tw].copy_from_slice(src);
    }
}

#[cfg(test)]
mod render_tests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_image_once() {
        let whole = Region {
            x0: 0,
            y0: 0,
            x1: 40,
            y1: 17,
        };
        let all: Vec<Tile> = tiles(whole).collect();
        // 3 columns (16, 16, 8) × 2 rows (16, 1).
        assert_eq!(all.len(), 6);
        assert_eq!(all.iter().map(Tile::pixels).sum::<u64>(), 40 * 17);
        assert_eq!(
            all[5],
            Tile {
                x0: 32,
                y0: 16,
                x1: 40,
                y1: 17
            }
        );
    }

    #[test]
    fn tiles_of_a_region_follow_the_image_grid_clipped_to_it() {
        let r = Region {
            x0: 10,
            y0: 20,
            x1: 40,
            y1: 33,
        };
        let all: Vec<Tile> = tiles(r).collect();
        // Columns [10, 16) [16, 32) [32, 40) × rows [20, 32) [32, 33).
        assert_eq!(all.len(), 6);
        assert_eq!(all.iter().map(Tile::pixels).sum::<u64>(), r.pixels());
        let first = Tile {
            x0: 10,
            y0: 20,
            x1: 16,
            y1: 32,
        };
        assert_eq!(all[0], first);
    }
}
