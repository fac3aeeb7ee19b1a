//! `prism info FILE`

use crate::check::print_diagnostics;
use crate::cli::InfoArgs;
use crate::stdio::{err, out, outln};
use crate::Failure;
use prism_core::geometry::World;
use prism_core::pipeline::{automatic_light, extentless_shapes};
use prism_core::reader::{load, LoadOptions};
use prism_core::scene::{FileRole, Scene, Summary};

pub fn run(args: &InfoArgs) -> Result<(), Failure> {
    let loaded = load(
        &args.file,
        &LoadOptions {
            strict: args.strict,
            max_file_bytes: args.max_input_size,
        },
    );
    print_diagnostics(&loaded);
    let scene = loaded.result.as_ref().map_err(|_| Failure::BadInput)?;
    out!("{}", describe(scene))?;
    match World::build(scene, 0.0) {
        Ok(world) => {
            if let Some(d) = extentless_shapes(&world, args.strict) {
                err!("{}", loaded.sources.render(&d));
                if args.strict {
                    return Err(Failure::BadInput);
                }
            }
            let b = world.bounds();
            outln!(
                "bounds:     ({}) .. ({})",
                v3(b.min.as_dvec3()),
                v3(b.max.as_dvec3())
            )?;
            let triangles = world.triangle_count();
            outln!(
                "world:      {} triangles, {} other shapes, {} BVH nodes, {}{}",
                triangles,
                world.shape_count(),
                world.bvh_node_count(),
                bytes(world.memory_bytes()),
                per_triangle(world.memory_bytes(), &world)
            )?;
            // `prism render` frees the loaded geometry once the world is built.
            let rendering = world.memory_bytes() + scene.memory_bytes() - scene.geometry_bytes();
            outln!(
                "rendering:  {} held while rendering (world + materials, lights, textures){}",
                bytes(rendering),
                per_triangle(rendering, &world)
            )?;
            Ok(())
        }
        Err(e) => {
            err!("{}", loaded.sources.render(&e));
            Err(Failure::BadInput)
        }
    }
}

fn describe(scene: &Scene) -> String {
    use std::fmt::Write as _;
    let s = Summary::of(scene);
    let mut out = String::new();
    let _ = writeln!(out, "format:     {}", scene.format.name());
    match &scene.camera {
        Some(c) => {
            let _ = writeln!(
                out,
                "camera:     eye ({}) direction ({}) up ({}) half-angle {:.4} rad ({:.2}°)",
                v3(c.position),
                v3(c.direction),
                v3(c.up),
                c.half_angle,
                c.half_angle.to_degrees()
            );
        }
        None => {
            let _ = writeln!(
                out,
                "camera:     none (an automatic camera frames the scene)"
            );
        }
    }
    if let Some((w, h)) = scene.resolution {
        let _ = writeln!(out, "resolution: {w}×{h}");
    }
    let c = |v: glam::Vec3| format!("{} {} {}", v.x, v.y, v.z);
    let _ = writeln!(out, "background: {}", c(scene.background));
    let _ = writeln!(out, "ambient:    {}", c(scene.ambient));
    if automatic_light(scene).is_some() {
        let _ = writeln!(
            out,
            "lights:     1 (the automatic directional light of a mesh file, SPEC 6)"
        );
    } else {
        let _ = writeln!(
            out,
            "lights:     {}{}",
            scene.lights.len(),
            by_kind(&s.lights)
        );
    }
    let _ = writeln!(out, "materials:  {}", s.materials);
    let _ = writeln!(out, "textures:   {}", s.textures);
    let _ = writeln!(out, "shapes:     {}{}", s.shape_count(), by_kind(&s.shapes));
    let _ = writeln!(out, "triangles:  {}", s.triangles);
    let _ = writeln!(out, "vertices:   {}", s.vertices);
    let _ = writeln!(
        out,
        "structure:  {} groups, {} instances, {} CSG nodes",
        s.groups, s.instances, s.csg
    );
    let _ = writeln!(out, "files:");
    for f in &scene.files {
        let role = match f.role {
            FileRole::Scene(_) => "scene",
            FileRole::Include(_) => "include",
            FileRole::KeyFrames => "key frames",
            FileRole::Texture => "texture",
            FileRole::MaterialLibrary => "materials",
        };
        let _ = writeln!(
            out,
            "  {:<10} {} ({} bytes)",
            role,
            f.path.display(),
            f.bytes
        );
    }
    let missing: Vec<_> = scene
        .textures
        .iter()
        .filter(|t| t.image.is_none())
        .collect();
    for t in missing {
        let _ = writeln!(
            out,
            "  {:<10} {} (missing: rendered untextured)",
            "texture",
            t.path.display()
        );
    }
    let _ = writeln!(out, "memory:     {}", bytes(scene.memory_bytes()));
    out
}

/// " (N bytes per triangle)" when triangles are what the memory is
/// for; nothing for a scene of analytic shapes, where the figure would be
/// the other shapes' memory divided among a few triangles.
fn per_triangle(memory: usize, world: &World) -> String {
    let triangles = world.triangle_count();
    if triangles > 0 && world.shape_count() == 0 {
        format!(
            " ({:.1} bytes per triangle)",
            memory as f64 / triangles as f64
        )
    } else {
        String::new()
    }
}

fn by_kind(m: &std::collections::BTreeMap<&'static str, usize>) -> String {
    if m.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = m.iter().map(|(k, n)| format!("{n} {k}")).collect();
    format!(" ({})", parts.join(", "))
}

fn v3(v: glam::DVec3) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn bytes(n: usize) -> String {
    if n >= 1 << 20 {
        format!("{:.1} MiB ({n} bytes)", n as f64 / (1 << 20) as f64)
    } else {
        format!("{:.1} KiB ({n} bytes)", n as f64 / 1024.0)
    }
}
