//! The ray sets of `shared/peers/RAYS.md`, shared by the benchmark binaries
//! (`prism-raycast` through prism's world, `obvhs-raycast` through the
//! `obvhs` crate), so both cast exactly the rays the Embree benchmark casts.

use glam::{DVec3, Vec3};
use std::path::PathBuf;

/// `MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5]
/// [--sets primary,incoherent,…]`
pub struct Args {
    pub mesh: PathBuf,
    pub width: usize,
    pub height: usize,
    pub eye: DVec3,
    pub look: DVec3,
    pub up: DVec3,
    pub vhalf_deg: f64,
    pub threads: Vec<usize>,
    pub repeats: usize,
    /// Names of the ray sets to cast; empty for all.
    pub sets: Vec<String>,
}

pub fn parse_args() -> Result<Args, String> {
    let mut pos = Vec::new();
    let mut threads = vec![1, 2];
    let mut repeats = 5;
    let mut sets = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--threads" => {
                threads = it
                    .next()
                    .ok_or("--threads needs a list")?
                    .split(',')
                    .map(|t| t.parse().map_err(|_| format!("bad thread count `{t}`")))
                    .collect::<Result<_, _>>()?
            }
            "--repeats" => {
                repeats = it
                    .next()
                    .and_then(|r| r.parse().ok())
                    .ok_or("--repeats needs a number")?
            }
            "--sets" => {
                let list = it.next().ok_or("--sets needs a list")?;
                sets = list.split(',').map(String::from).collect();
            }
            _ => pos.push(a),
        }
    }
    if pos.len() != 13 {
        return Err(
            "usage: MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5] [--sets primary,incoherent,...]"
                .into(),
        );
    }
    let n = |i: usize| -> Result<f64, String> {
        pos[i]
            .parse()
            .map_err(|_| format!("bad number `{}`", pos[i]))
    };
    Ok(Args {
        mesh: PathBuf::from(&pos[0]),
        width: n(1)? as usize,
        height: n(2)? as usize,
        eye: DVec3::new(n(3)?, n(4)?, n(5)?),
        look: DVec3::new(n(6)?, n(7)?, n(8)?),
        up: DVec3::new(n(9)?, n(10)?, n(11)?),
        vhalf_deg: n(12)?,
        threads,
        repeats: repeats.max(1),
        sets,
    })
}

/// RAYS.md "Primary rays": row-major from the top-left pixel.
pub fn primary_rays(a: &Args) -> Vec<(Vec3, Vec3)> {
    let fwd = (a.look - a.eye).normalize();
    let right = fwd.cross(a.up).normalize();
    let up = right.cross(fwd);
    let t = a.vhalf_deg.to_radians().tan();
    let aspect = a.width as f64 / a.height as f64;
    let mut rays = Vec::with_capacity(a.width * a.height);
    for y in 0..a.height {
        for x in 0..a.width {
            let px = (2.0 * (x as f64 + 0.5) / a.width as f64 - 1.0) * t * aspect;
            let py = (1.0 - 2.0 * (y as f64 + 0.5) / a.height as f64) * t;
            let d = (fwd + px * right + py * up).normalize();
            rays.push((a.eye.as_vec3(), d.as_vec3()));
        }
    }
    rays
}

fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    z ^ (z >> 31)
}

fn uniform(seed: u64, k: u64) -> f64 {
    let z = mix64((seed << 32).wrapping_add((k + 1).wrapping_mul(0x9E3779B97F4A7C15)));
    (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// RAYS.md "Incoherent rays": origins uniform in the mesh's vertex box,
/// directions uniform on the sphere, seed 1.
pub fn incoherent_rays(n: usize, lo: Vec3, hi: Vec3) -> Vec<(Vec3, Vec3)> {
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    (0..n as u64)
        .map(|i| {
            let u: Vec<f64> = (0..5).map(|j| uniform(1, 6 * i + j)).collect();
            let o = lo + DVec3::new(u[0], u[1], u[2]) * (hi - lo);
            let z = 1.0 - 2.0 * u[3];
            let phi = 2.0 * std::f64::consts::PI * u[4];
            let r = (1.0 - z * z).max(0.0).sqrt();
            let d = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            (o.as_vec3(), d.as_vec3())
        })
        .collect()
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The primary rays' order of the Embree benchmark's packets
/// (`embree3_rays.c`, `intersect16c`): 4×4 pixel tiles, tiles row-major,
/// row-major inside a tile (partial tiles at the edges hold fewer pixels).
pub fn tile_order(width: usize, height: usize) -> Vec<usize> {
    let mut order = Vec::with_capacity(width * height);
    for ty in (0..height).step_by(4) {
        for tx in (0..width).step_by(4) {
            for y in ty..(ty + 4).min(height) {
                order.extend((tx..(tx + 4).min(width)).map(|x| y * width + x));
            }
        }
    }
    order
}

/// Hit count and sum of hit distances of a chunk of rays.
pub type Cast<'a, R, W> = &'a (dyn Fn(&W, &[R]) -> (usize, f64) + Sync);

/// One ray set to time: its JSON name, the rays, how a chunk is cast.
pub struct RaySet<'a, R, W> {
    pub name: &'a str,
    pub rays: &'a [R],
    pub cast: Cast<'a, R, W>,
}

/// `(hits, sum of distances)` of `rays`, one `hit` query per ray.
pub fn per_ray<W, R>(world: &W, rays: &[R], hit: impl Fn(&W, &R) -> Option<f32>) -> (usize, f64) {
    rays.iter()
        .filter_map(|r| hit(world, r))
        .fold((0, 0.0), |(n, s), t| (n + 1, s + t as f64))
}

/// `run_sets` with the two ray sets of RAYS.md cast one ray at a time.
pub fn run<R: Sync, W: Send + Sync>(
    args: &Args,
    peer: &str,
    primary: &[R],
    incoherent: &[R],
    build: impl Fn() -> W + Sync,
    hit: impl Fn(&W, &R) -> Option<f32> + Sync,
) {
    let cast = |w: &W, rays: &[R]| per_ray(w, rays, &hit);
    let sets = [
        RaySet {
            name: "primary",
            rays: primary,
            cast: &cast,
        },
        RaySet {
            name: "incoherent",
            rays: incoherent,
            cast: &cast,
        },
    ];
    run_sets(args, peer, &sets, build)
}

/// Seconds the calling thread has run on a CPU (Linux's
/// `/proc/thread-self/schedstat`), or `None` where that is not available.
/// `run_sets` reads it on the pool's worker that runs the trace: at one
/// thread that is all of the trace's work, so `cpu_s` leaves out the time
/// other processes on the shared machine held the core (at two threads or
/// more it covers that one worker only).
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = stat.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Builds the acceleration structure (`build`, timed up to three times) and
/// casts every ray set `args.repeats` times on a pool of each thread count
/// of `args` (chunks of 4096 rays, a multiple of any packet size), printing
/// one JSON line per (ray set, thread count) with `peer` as its name.
pub fn run_sets<R: Sync, W: Send + Sync>(
    args: &Args,
    peer: &str,
    sets: &[RaySet<R, W>],
    build: impl Fn() -> W + Sync,
) {
    use rayon::prelude::*;
    use std::time::Instant;
    for &threads in &args.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let mut builds = Vec::new();
            let mut built = None;
            for _ in 0..args.repeats.min(3) {
                let t0 = Instant::now();
                let w = build();
                builds.push(t0.elapsed().as_secs_f64());
                built = Some(w);
            }
            let world = built.expect("built at least once");
            let wanted = |s: &&RaySet<R, W>| args.sets.is_empty() || args.sets.iter().any(|n| n == s.name);
            for set in sets.iter().filter(wanted) {
                let (name, rays) = (set.name, set.rays);
                let (mut times, mut cpu) = (Vec::new(), Vec::new());
                let mut result = (0usize, 0.0f64);
                for _ in 0..args.repeats {
                    let (t0, c0) = (Instant::now(), thread_cpu_s());
                    result = rays
                        .par_chunks(4096)
                        // Each chunk stealable (as Embree's benchmark's
                        // dynamic schedule): see `render::render`.
                        .with_max_len(1)
                        .map(|chunk| (set.cast)(&world, chunk))
                        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
                    times.push(t0.elapsed().as_secs_f64());
                    cpu.push(thread_cpu_s().zip(c0).map_or(f64::NAN, |(c1, c0)| c1 - c0));
                }
                let t = median(times);
                println!(
                    "{{\"peer\":\"{peer}\",\"mesh\":\"{}\",\"rays\":\"{name}\",\"threads\":{threads},\"n\":{},\"build_s\":{:.4},\"trace_s\":{:.4},\"cpu_s\":{:.4},\"mrays\":{:.2},\"hits\":{},\"tsum\":{:.4}}}",
                    args.mesh.display(),
                    rays.len(),
                    median(builds.clone()),
                    t,
                    median(cpu),
                    rays.len() as f64 / t / 1e6,
                    result.0,
                    result.1
                );
            }
        });
    }
}
