//! `prism-raycast MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5]`
//!
//! Casts exactly the ray sets of `shared/peers/RAYS.md` (primary pinhole
//! rays and seeded incoherent rays) through prism's world/BVH and prints one
//! JSON line per (ray set, thread count): build time, median trace time,
//! Mrays/s, hit count and the sum of hit distances, to compare with the
//! Embree benchmark's figures in the same run.

use glam::Vec3;
use prism_bench::{incoherent_rays, median, parse_args, primary_rays};
use prism_core::geometry::{Ray, World};
use prism_core::reader::{load, LoadOptions};
use rayon::prelude::*;
use std::time::Instant;

fn trace(world: &World, rays: &[Ray]) -> (usize, f64) {
    rays.par_chunks(4096)
        .map(|chunk| {
            let mut hits = 0;
            let mut tsum = 0.0;
            for r in chunk {
                if let Some(h) = world.intersect(r, f32::INFINITY) {
                    hits += 1;
                    tsum += h.t as f64;
                }
            }
            (hits, tsum)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("prism-raycast: {e}");
            std::process::exit(2);
        }
    };
    let loaded = load(&args.mesh, &LoadOptions::default());
    let scene = match loaded.result {
        Ok(s) => s,
        Err(e) => {
            eprint!("{}", loaded.sources.render(&e));
            std::process::exit(2);
        }
    };
    let (lo, hi) = scene.meshes.iter().flat_map(|m| m.positions.iter()).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let to_rays =
        |v: Vec<(Vec3, Vec3)>| -> Vec<Ray> { v.into_iter().map(|(o, d)| Ray::new(o, d)).collect() };
    let primary = to_rays(primary_rays(&args));
    let incoherent = to_rays(incoherent_rays(args.width * args.height, lo, hi));
    for &threads in &args.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let mut builds = Vec::new();
            let mut world = None;
            for _ in 0..args.repeats.min(3) {
                let t0 = Instant::now();
                let w = World::build(&scene, 0.0).expect("world");
                builds.push(t0.elapsed().as_secs_f64());
                world = Some(w);
            }
            let world = world.expect("built");
            for (name, rays) in [("primary", &primary), ("incoherent", &incoherent)] {
                let mut times = Vec::new();
                let mut result = (0, 0.0);
                for _ in 0..args.repeats {
                    let t0 = Instant::now();
                    result = trace(&world, rays);
                    times.push(t0.elapsed().as_secs_f64());
                }
                let t = median(times);
                println!(
                    "{{\"mesh\":\"{}\",\"rays\":\"{name}\",\"threads\":{threads},\"n\":{},\"build_s\":{:.4},\"trace_s\":{:.4},\"mrays\":{:.2},\"hits\":{},\"tsum\":{:.4}}}",
                    args.mesh.display(),
                    rays.len(),
                    median(builds.clone()),
                    t,
                    rays.len() as f64 / t / 1e6,
                    result.0,
                    result.1
                );
            }
        });
    }
}
