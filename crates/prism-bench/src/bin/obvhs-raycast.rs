//! `obvhs-raycast MESH W H EX EY EZ LX LY LZ UX UY UZ VHALF_DEG [--threads 1,2] [--repeats 5]`
//!
//! The same ray sets and JSON lines as `prism-raycast`, traced through the
//! `obvhs` crate's compressed wide BVH (CWBVH; build preset from `OBVHS_BUILD`, default `fast_build`)
//! and its triangle test: the measurement behind the "write the BVH or use
//! obvhs" decision in BENCHMARKS.md.

use glam::{vec3a, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use prism_bench::{incoherent_rays, parse_args, primary_rays, run};
use prism_core::pipeline::SceneInput;
use prism_core::reader::LoadOptions;
use prism_core::scene::Node;
use std::time::Duration;

/// `OBVHS_BUILD=fast|medium|slow` picks obvhs's build preset (default fast).
fn params() -> BvhBuildParams {
    match std::env::var("OBVHS_BUILD").as_deref() {
        Ok("medium") => BvhBuildParams::medium_build(),
        Ok("slow") => BvhBuildParams::slow_build(),
        _ => BvhBuildParams::fast_build(),
    }
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("obvhs-raycast: {e}");
        std::process::exit(2)
    });
    let loaded = SceneInput::path(&args.mesh).load(&LoadOptions::default());
    let scene = loaded.result.unwrap_or_else(|e| {
        eprint!("{}", loaded.sources.render(&e));
        std::process::exit(2)
    });
    let mut tris = Vec::new();
    scene.root.visit(&mut |n| {
        if let Node::Triangles { mesh, tris: t, .. } = n {
            let p = &scene.meshes[*mesh as usize].positions;
            let v = |i: u32| Vec3A::from_array(p[i as usize].to_array());
            tris.extend(t.iter().map(|t| Triangle {
                v0: v(t.v[0]),
                v1: v(t.v[1]),
                v2: v(t.v[2]),
            }));
        }
    });
    let (lo, hi) = tris.iter().fold(
        (
            glam::Vec3::splat(f32::INFINITY),
            glam::Vec3::splat(f32::NEG_INFINITY),
        ),
        |(lo, hi), t| {
            let (a, b) = [t.v0, t.v1, t.v2].iter().fold((lo, hi), |(lo, hi), v| {
                let v = glam::Vec3::from_array(v.to_array());
                (lo.min(v), hi.max(v))
            });
            (a, b)
        },
    );
    let to_rays = |v: Vec<(glam::Vec3, glam::Vec3)>| -> Vec<Ray> {
        v.into_iter()
            .map(|(o, d)| Ray::new_inf(vec3a(o.x, o.y, o.z), vec3a(d.x, d.y, d.z)))
            .collect()
    };
    let primary = to_rays(primary_rays(&args));
    let incoherent = to_rays(incoherent_rays(args.width * args.height, lo, hi));
    run(
        &args,
        "obvhs 0.3.1 cwbvh",
        &primary,
        &incoherent,
        || build_cwbvh_from_tris(&tris, params(), &mut Duration::default()),
        |bvh, r| {
            let mut hit = RayHit::none();
            bvh.ray_traverse(*r, &mut hit, |ray, id| {
                tris[bvh.primitive_indices[id] as usize].intersect(ray)
            })
            .then_some(hit.t)
        },
    );
}
