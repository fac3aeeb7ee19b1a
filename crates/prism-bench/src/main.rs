//! `prism-raycast MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5]`
//!
//! Casts exactly the ray sets of `shared/peers/RAYS.md` (primary pinhole
//! rays and seeded incoherent rays) through prism's world/BVH and prints one
//! JSON line per (ray set, thread count): build time, median trace time,
//! Mrays/s, hit count and the sum of hit distances, to compare with the
//! Embree benchmark's figures in the same run.

use glam::Vec3;
use prism_bench::{incoherent_rays, parse_args, primary_rays, run};
use prism_core::geometry::{Ray, World};
use prism_core::reader::{load, LoadOptions};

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
    run(
        &args,
        "prism",
        &primary,
        &incoherent,
        || World::build(&scene, 0.0).expect("world"),
        |world, r| world.intersect(r, f32::INFINITY).map(|h| h.t),
    );
}
