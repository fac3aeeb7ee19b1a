//! `prism-raycast MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5]`
//!
//! Casts exactly the ray sets of `shared/peers/RAYS.md` (primary pinhole
//! rays and seeded incoherent rays) through prism's world/BVH and prints one
//! JSON line per (ray set, thread count): build time, median trace time,
//! Mrays/s, hit count and the sum of hit distances, to compare with the
//! Embree benchmark's figures in the same run. `primary` and `incoherent`
//! time `World::closest_hit` (distance, primitive, barycentrics: what
//! Embree's `rtcIntersect1` returns); `primary_full` and `incoherent_full`
//! time `World::intersect`, which also builds the renderer's hit record
//! (point, interpolated normal, texture coordinate, error bound, material).
//! `primary_packets` casts the primary rays in 4×4 pixel tiles through
//! `World::closest_hit_packet` (sixteen rays a packet), as Embree's
//! `rtcIntersect16` coherent packets do; `primary_packets_full` through
//! `World::intersect_packet`, with the renderer's hit records.

use glam::Vec3;
use prism_bench::{
    incoherent_rays, parse_args, per_ray, primary_rays, run_sets, tile_order, RaySet,
};
use prism_core::accel::PACKET;
use prism_core::geometry::{Hit, Ray, SurfaceHit, World};
use prism_core::pipeline::SceneInput;
use prism_core::reader::LoadOptions;

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("prism-raycast: {e}");
            std::process::exit(2);
        }
    };
    let loaded = SceneInput::path(&args.mesh).load(&LoadOptions::default());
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
    let tiled: Vec<Ray> = tile_order(args.width, args.height)
        .into_iter()
        .map(|i| primary[i])
        .collect();
    let lean = |w: &World, rays: &[Ray]| {
        per_ray(w, rays, |w, r| w.closest_hit(r, f32::INFINITY).map(|h| h.t))
    };
    let full = |w: &World, rays: &[Ray]| {
        per_ray(w, rays, |w, r| w.intersect(r, f32::INFINITY).map(|h| h.t))
    };
    let packets_lean = |w: &World, rays: &[Ray]| {
        per_packet(
            rays,
            |p, out| w.closest_hit_packet(p, f32::INFINITY, out),
            |h: &Hit| h.t,
        )
    };
    let packets_full = |w: &World, rays: &[Ray]| {
        per_packet(
            rays,
            |p, out| w.intersect_packet(p, f32::INFINITY, out),
            |h: &SurfaceHit| h.t,
        )
    };
    let sets = [
        RaySet {
            name: "primary",
            rays: &primary,
            cast: &lean,
        },
        RaySet {
            name: "incoherent",
            rays: &incoherent,
            cast: &lean,
        },
        RaySet {
            name: "primary_full",
            rays: &primary,
            cast: &full,
        },
        RaySet {
            name: "incoherent_full",
            rays: &incoherent,
            cast: &full,
        },
        RaySet {
            name: "primary_packets",
            rays: &tiled,
            cast: &packets_lean,
        },
        RaySet {
            name: "primary_packets_full",
            rays: &tiled,
            cast: &packets_full,
        },
    ];
    // The timed build is the world alone, the counterpart of Embree's
    // scene commit (the pipeline's `Prepared` would time a copy of the
    // scene with it).
    run_sets(&args, "prism", &sets, || {
        World::build(&scene, 0.0).expect("world")
    });
}

/// `(hits, sum of distances)` of `rays` cast sixteen at a time by `query`.
fn per_packet<A: Copy>(
    rays: &[Ray],
    query: impl Fn(&[Ray], &mut [Option<A>]),
    t: impl Fn(&A) -> f32,
) -> (usize, f64) {
    let mut out: [Option<A>; PACKET] = [None; PACKET];
    let mut sum = (0, 0.0);
    for packet in rays.chunks(PACKET) {
        let out = &mut out[..packet.len()];
        query(packet, out);
        for h in out.iter().flatten() {
            sum = (sum.0 + 1, sum.1 + t(h) as f64);
        }
    }
    sum
}
