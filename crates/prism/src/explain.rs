//! `prism explain SCENE --pixel X,Y [options]`: one pixel's ray tree, term
//! by term, as indented text or `--json`.

use crate::cli::ExplainArgs;
use crate::render::{bad_option, print_all, report, settings};
use crate::Failure;
use prism_core::pipeline::{Prepared, SceneInput};
use prism_core::render::explain::{Child, HitNode, PixelExplanation, RayNode};
use prism_core::render::observe::Untraced;
use prism_core::scene::Color;
use serde_json::{json, Value};
use std::fmt::Write as _;

pub fn run(args: &ExplainArgs) -> Result<(), Failure> {
    let (x, y) = parse_pixel(&args.pixel).map_err(bad_option)?;
    let settings = settings(&args.options)?;
    let prepared = Prepared::new(&SceneInput::path(&args.scene), &settings).map_err(report)?;
    print_all(prepared.diagnostics(), prepared.sources());
    let explained = prepared.explain(x, y).map_err(report)?;
    let out = if args.json {
        let mut text = serde_json::to_string_pretty(&to_json(&prepared, &explained))
            .map_err(|e| Failure::Internal(e.to_string()))?;
        text.push('\n');
        text
    } else {
        to_text(&prepared, &explained)
    };
    crate::stdio::out!("{out}")
}

/// `"X,Y"`, both non-negative integers.
fn parse_pixel(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!("--pixel expects \"X,Y\" (column, row from the top-left, from 0), found `{text}`")
    };
    let (x, y) = text.split_once(',').ok_or_else(bad)?;
    let x = x.trim().parse().map_err(|_| bad())?;
    let y = y.trim().parse().map_err(|_| bad())?;
    Ok((x, y))
}

fn v3(v: glam::Vec3) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// Six significant digits, no trailing zeros: enough to compare by hand.
fn num(x: f32) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let s = format!(
        "{:.*}",
        (5 - x.abs().log10().floor() as i32).clamp(0, 9) as usize,
        x
    );
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn to_text(prepared: &Prepared, e: &PixelExplanation) -> String {
    let o = prepared.options();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "pixel {},{} of {}×{}, {} sample{}, depth {}",
        e.x,
        e.y,
        o.width,
        o.height,
        e.samples.len(),
        if e.samples.len() == 1 { "" } else { "s" },
        o.depth
    );
    for (k, s) in e.samples.iter().enumerate() {
        let _ = writeln!(
            out,
            "sample {} at ({}, {}) of the pixel",
            k + 1,
            num(s.offset.x),
            num(s.offset.y)
        );
        ray_text(prepared, &s.ray, 1, &mut out);
    }
    let _ = writeln!(
        out,
        "pixel value {} (the average of the samples), clamped {}, 8-bit ({}, {}, {})",
        v3(e.color),
        v3(e.clamped),
        e.rgb8[0],
        e.rgb8[1],
        e.rgb8[2]
    );
    out
}

fn ray_text(prepared: &Prepared, r: &RayNode, level: usize, out: &mut String) {
    let pad = "  ".repeat(level);
    let _ = writeln!(
        out,
        "{pad}{} ray from {} along {}, {} level{} left, weight {}",
        r.kind.name(),
        v3(r.origin),
        v3(r.direction),
        r.depth,
        if r.depth == 1 { "" } else { "s" },
        v3(r.weight)
    );
    match &r.hit {
        None => {
            let _ = writeln!(out, "{pad}  miss: background {}", v3(r.color));
        }
        Some(h) => hit_text(prepared, h, level + 1, out),
    }
    let _ = writeln!(out, "{pad}  = {}", v3(r.color));
}

fn hit_text(prepared: &Prepared, h: &HitNode, level: usize, out: &mut String) {
    let pad = "  ".repeat(level);
    let c = &h.colors;
    let _ = writeln!(
        out,
        "{pad}hit {} (object {}) at t = {}, point {}, normal {} ({} side, {})",
        prepared.object_source(h.object),
        h.object,
        num(h.t),
        v3(h.point),
        v3(h.normal),
        if h.front { "front" } else { "back" },
        if h.closed { "closed" } else { "thin" }
    );
    let name = if h.material_name.is_empty() {
        String::new()
    } else {
        format!(" `{}`", h.material_name)
    };
    let _ = writeln!(
        out,
        "{pad}  material {}{name}: Ka {} Kd {} Ks {} Kt {} Ke {} shininess {} ior {}",
        h.material,
        v3(c.ambient),
        v3(c.diffuse),
        v3(c.specular),
        v3(c.transmission),
        v3(c.emissive),
        num(c.shininess),
        num(h.ior)
    );
    if let Some(t) = h.texel {
        let _ = writeln!(
            out,
            "{pad}  texture colour {} (multiplies Ka and Kd)",
            v3(t)
        );
    }
    let _ = writeln!(out, "{pad}  emissive {}", v3(h.emissive));
    let _ = writeln!(out, "{pad}  ambient  {}", v3(h.ambient));
    for l in &h.lights {
        let t = &l.terms;
        let _ = write!(
            out,
            "{pad}  light {}: diffuse {} specular {}",
            l.light,
            v3(t.diffuse),
            v3(t.specular)
        );
        if c.transmission != Color::ZERO {
            let _ = write!(
                out,
                ", back diffuse {} back specular {} (× Kt)",
                v3(t.back_diffuse),
                v3(t.back_specular)
            );
        }
        let _ = writeln!(
            out,
            "; attenuation {} spot {} shadow {} -> {}",
            num(l.attenuation),
            num(l.spot),
            v3(l.shadow),
            v3(l.contribution)
        );
        for occ in &l.occluders {
            let _ = writeln!(
                out,
                "{pad}    shadow ray crosses {} at t = {} (Kt {})",
                prepared.object_source(occ.object),
                num(occ.t),
                v3(occ.transmission)
            );
        }
    }
    for (what, child, k) in [
        ("reflected", &h.reflected, c.specular),
        ("transmitted", &h.transmitted, c.transmission),
    ] {
        match child {
            Child::Traced(r) => {
                let _ = writeln!(
                    out,
                    "{pad}  {what}: {} × {} = {}",
                    v3(k),
                    v3(r.color),
                    v3(k * r.color)
                );
                ray_text(prepared, r, level + 2, out);
            }
            Child::Untraced(why) => {
                let _ = writeln!(out, "{pad}  {what}: none, {}", untraced_text(what, why));
            }
        }
    }
    if !h.closed && c.transmission != Color::ZERO {
        let _ = writeln!(
            out,
            "{pad}  (a thin surface: the transmitted ray goes on unbent)"
        );
    }
}

fn untraced_text(what: &str, why: &Untraced) -> String {
    match why {
        Untraced::NoCoefficient if what == "reflected" => "the surface has no Ks".into(),
        Untraced::NoCoefficient => "the surface has no Kt".into(),
        Untraced::Depth => "no recursion depth left".into(),
        Untraced::Cutoff { weight, cutoff } => format!(
            "its weight {} is below the cut-off {}",
            num(*weight),
            num(*cutoff)
        ),
        Untraced::TotalInternalReflection => "total internal reflection".into(),
    }
}

fn c3(c: Color) -> Value {
    json!([c.x, c.y, c.z])
}

fn to_json(prepared: &Prepared, e: &PixelExplanation) -> Value {
    let o = prepared.options();
    json!({
        "pixel": [e.x, e.y],
        "width": o.width,
        "height": o.height,
        "depth": o.depth,
        "samples": e.samples.iter().map(|s| json!({
            "offset": [s.offset.x, s.offset.y],
            "ray": ray_json(prepared, &s.ray),
        })).collect::<Vec<_>>(),
        "color": c3(e.color),
        "clamped": c3(e.clamped),
        "rgb8": e.rgb8,
    })
}

fn ray_json(prepared: &Prepared, r: &RayNode) -> Value {
    json!({
        "kind": r.kind.name(),
        "origin": c3(r.origin),
        "direction": c3(r.direction),
        "depth": r.depth,
        "weight": c3(r.weight),
        "hit": r.hit.as_ref().map(|h| hit_json(prepared, h)),
        "color": c3(r.color),
    })
}

fn child_json(prepared: &Prepared, what: &str, child: &Child) -> Value {
    match child {
        Child::Traced(r) => ray_json(prepared, r),
        Child::Untraced(why) => json!({ "untraced": untraced_text(what, why) }),
    }
}

fn hit_json(prepared: &Prepared, h: &HitNode) -> Value {
    let src = prepared.object_source(h.object);
    let c = &h.colors;
    json!({
        "object": h.object,
        "source": src.to_string(),
        "path": src.path.as_ref().map(|p| p.display().to_string()),
        "line": src.line,
        "t": h.t,
        "point": c3(h.point),
        "normal": c3(h.normal),
        "geometric_normal": c3(h.geometric_normal),
        "front": h.front,
        "closed": h.closed,
        "material": {
            "index": h.material,
            "name": h.material_name,
            "ambient": c3(c.ambient),
            "diffuse": c3(c.diffuse),
            "specular": c3(c.specular),
            "transmission": c3(c.transmission),
            "emissive": c3(c.emissive),
            "shininess": c.shininess,
            "ior": h.ior,
        },
        "texture": h.texel.map(c3),
        "emissive": c3(h.emissive),
        "ambient": c3(h.ambient),
        "lights": h.lights.iter().map(|l| json!({
            "light": l.light,
            "direction": c3(l.l),
            "distance": if l.distance.is_finite() { json!(l.distance) } else { Value::Null },
            "attenuation": l.attenuation,
            "spot": l.spot,
            "diffuse": c3(l.terms.diffuse),
            "specular": c3(l.terms.specular),
            "back_diffuse": c3(l.terms.back_diffuse),
            "back_specular": c3(l.terms.back_specular),
            "shadow": c3(l.shadow),
            "occluders": l.occluders.iter().map(|o| json!({
                "object": o.object,
                "source": prepared.object_source(o.object).to_string(),
                "t": o.t,
                "transmission": c3(o.transmission),
            })).collect::<Vec<_>>(),
            "contribution": c3(l.contribution),
        })).collect::<Vec<_>>(),
        "reflected": child_json(prepared, "reflected", &h.reflected),
        "transmitted": child_json(prepared, "transmitted", &h.transmitted),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_parse_and_bad_ones_say_the_form() {
        assert_eq!(parse_pixel("3,4"), Ok((3, 4)));
        assert_eq!(parse_pixel(" 10 , 0"), Ok((10, 0)));
        for bad in ["3", "-1,2", "a,b", "3,4,5"] {
            assert!(parse_pixel(bad).unwrap_err().contains("X,Y"), "{bad}");
        }
    }

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.1234567), "0.123457");
        assert_eq!(num(1234.5678), "1234.57");
        assert_eq!(num(-2.5), "-2.5");
        assert_eq!(num(f32::INFINITY), "inf");
    }
}
