//! Golden images of scene TEXT: every shape kind, transform and light the
//! readers produce, read from a small inline scene in each dialect (or from a
//! course file that isolates the feature) and rendered the way the CLI
//! renders it. References live in `tests/golden/scenes/<name>.png`;
//! `PRISM_BLESS=1 cargo test --test golden_scenes` rewrites them (look at
//! them before committing). Tolerance: one 8-bit level per channel; on a
//! mismatch the actual image goes to the system temp folder.
//!
//! Pixel coordinates in the comments are (column, row) from the top left.

mod common;

use common::shared;
use glam::DVec3;
use prism_core::pipeline::{CameraChoice, Prepared, RenderSettings, SceneInput};
use prism_core::reader::DiskFiles;
use prism_core::render::{Control, Film};
use prism_core::scene::Camera;
use std::sync::Arc;

fn check(name: &str, film: &Film) {
    common::check_golden("scenes", name, film);
}

/// Renders `input` as `prism render` does, through the library's one entry
/// point; a load with errors (or, when `clean`, with warnings too: the
/// inline scenes are written to be clean) panics showing every diagnostic.
fn render(input: SceneInput, settings: &RenderSettings, clean: bool) -> Film {
    let prepared = Prepared::new(&input, settings).unwrap_or_else(|e| panic!("{e}"));
    let shown: Vec<String> = (prepared.diagnostics().iter())
        .map(|d| prepared.sources().render(d))
        .collect();
    assert!(!clean || shown.is_empty(), "{}", shown.concat());
    let image = prepared.render(&Control::default()).expect("render").image;
    common::assert_explained(&prepared, &image);
    image
}

fn opts(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width: Some(width),
        height: Some(height),
        ..Default::default()
    }
}

/// `text` read as if it were the file `file` in a scratch folder.
fn golden_text(name: &str, file: &str, text: &str, settings: &RenderSettings) {
    let input = SceneInput::Text {
        name: std::env::temp_dir().join("prism-golden-scenes").join(file),
        text: Arc::from(text.as_bytes()),
        files: Arc::new(DiskFiles),
    };
    check(name, &render(input, settings, true));
}

/// A file of the shared corpus (warnings allowed: course files have known
/// defects, listed in PROVENANCE.md).
fn golden_file(name: &str, relative: &str, settings: &RenderSettings) {
    let input = SceneInput::path(shared().join(relative));
    check(name, &render(input, settings, false));
}

// ---------------------------------------------------------------- a1 / a2

const A2_PRIMITIVES: &str = "
#camera 0 4 9  0 -4 -9  0 1 0  0.6
#background 0.1 0.1 0.2
#ambient 0.2 0.2 0.2
#light_num 1
#light_dir 1 1 1  1 -1.5 -1
#material_num 1
#material 0 0 0  0.8 0.6 0.3  0.8 0.6 0.3  0.3 0.3 0.3 30  0 0 0  1  -1 !gold!
#shape_sphere 0  -3.3 0 0  1
#shape_box 0  -1.1 0 0  1.4 1.4 1.4
#shape_cylinder 0  1.1 0 0  0.7 2
#shape_cone 0  3.3 0 0  0.8 2
";

#[test]
fn a2_sphere_box_cylinder_cone() {
    // Left to right: sphere (r 1), box (side 1.4), cylinder (r 0.7, full
    // height 2: y from -1 to 1, its top cap an ellipse), cone (base r 0.8 at
    // y = -1, apex up at y = +1), seen from 24° above; a directional light
    // from the upper left front (l = (-1, 1.5, 1)/2.06), highlight on the
    // sphere's upper left. Depth 0 (no mirror terms). Checked: background
    // (0.1, 0.1, 0.2) -> (26, 26, 51) at (0, 0); the box top (52, 25) is
    // Ia·Ka + Kd·(n·l = 0.728) = (0.742, 0.557, 0.278) -> (189, 142, 71)
    // (no highlight: v·R < 0), its front (52, 35) n·l = 0.485 ->
    // (140, 105, 52).
    let options = RenderSettings {
        depth: 0,
        ..opts(128, 64)
    };
    golden_text("a2_primitives", "primitives.ray", A2_PRIMITIVES, &options);
}

const A1_SMOOTH_FLAT: &str = "
#camera 0 0 6  0 0 -1  0 1 0  0.3
#background 0 0 0
#ambient 0.1 0.1 0.1
#light_num 1
#light_dir 1 1 1  1 0 -1
#material_num 1
#material 0.5 0.5 0.5  0.9 0.9 0.9  0 0 0  0 0 0  0 0 1  -1 !matte!
#vertex_num 12
#vertex -2.3 -1 -0.3  0 0 0  0 0
#vertex -1.3 -1 0.5   0 0 0  0 0
#vertex -0.3 -1 -0.3  0 0 0  0 0
#vertex -2.3 1 -0.3   0 0 0  0 0
#vertex -1.3 1 0.5    0 0 0  0 0
#vertex -0.3 1 -0.3   0 0 0  0 0
#vertex 0.3 -1 -0.3   -0.8 0 1  0 0
#vertex 1.3 -1 0.5    0 0 1     0 0
#vertex 2.3 -1 -0.3   0.8 0 1   0 0
#vertex 0.3 1 -0.3    -0.8 0 1  0 0
#vertex 1.3 1 0.5     0 0 1     0 0
#vertex 2.3 1 -0.3    0.8 0 1   0 0
#shape_triangle 0  0 1 4
#shape_triangle 0  0 4 3
#shape_triangle 0  1 2 5
#shape_triangle 0  1 5 4
#shape_triangle 0  6 7 10
#shape_triangle 0  6 10 9
#shape_triangle 0  7 8 11
#shape_triangle 0  7 11 10
";

#[test]
fn a1_flat_vs_smooth_triangles() {
    // Dialect a1 (15-number materials, half-angle camera). Two identical
    // tents (two panels folded along a vertical ridge toward the camera),
    // light from the left front (l = (-1, 0, 1)/√2). Left: zero vertex
    // normals, so each panel is flat, with a hard crease at the ridge: the
    // left panel (n = (-0.8, 0, 1)/1.28, n·l = 0.994) is
    // 0.1·0.5 + 0.9·0.994 = 0.945 -> 241 at (25, 24), the right one
    // (n·l = 0.110) 0.149 -> 38 at (35, 24). Right: per-vertex normals (the
    // face normal at the outer edges, +z on the ridge), one smooth ramp from
    // 232 at (55, 24) through 209 at the ridge (60, 24) to 129 at (70, 24).
    golden_text(
        "a1_smooth_flat",
        "smooth_flat.ray",
        A1_SMOOTH_FLAT,
        &opts(96, 48),
    );
}

const A2_ELLIPSOID: &str = "
#camera 0.5 -0.2 8  0 0 -1  0 1 0  0.5
#background 0 0 0
#ambient 0.1 0.1 0.1
#light_num 1
#light_dir 1 1 1  -1 -1 -1
#material_num 1
#material 0 0 0  0.3 0.3 0.8  0.3 0.3 0.8  0.6 0.6 0.6 40  0 0 0  1  -1 !blue!
#group_begin
  2 0 0 0.5
  0 0.8 0 -0.2
  0 0 1 0
  0 0 0 1
  #shape_sphere 0  0 0 0  1
#group_end
";

#[test]
fn a2_row_major_group_makes_an_ellipsoid() {
    // The unit sphere under the row-major matrix diag(2, 0.8, 1) with the
    // translation (0.5, -0.2, 0) as the 4th number of rows 1-3: an ellipsoid
    // 4 wide and 1.6 tall, centred in the view because the camera sits at
    // (0.5, -0.2, 8): row 32 is covered from column 16 to 79 (±2 at depth 8
    // is ±31 pixels), column 48 from row 19 to 44 (±0.8 -> ±12.5 pixels).
    // Light from (1, 1, 1)/√3: the highlight sits where the true normal
    // (inverse transpose, n ∝ (x/4, y/0.64, z)) bisects l and v; for this
    // view that is the object point (0.92, 0.19, 0.86), projected at
    // (64.1, 28.6); the brightest pixel is (64, 28), (224, 224, 255).
    golden_text("a2_ellipsoid", "ellipsoid.ray", A2_ELLIPSOID, &opts(96, 64));
}

const A2_MIRROR: &str = "
#camera 0 0 7  0 0 -1  0 1 0  0.6
#background 0.2 0.4 0.8
#ambient 1 1 1
#light_num 1
#light_dir 1 1 1  -1 -1 -1
#material_num 3
#material 0 0 0  0 0 0  0 0 0  0.5 0.5 0.5 100  0 0 0  1  -1 !mirror!
#material 0 0 0  0.8 0.1 0.1  0 0 0  0 0 0 1  0 0 0  1  -1 !red!
#material 0 0 0  0.8 0.8 0.1  0 0 0  0 0 0 1  0 0 0  1  -1 !yellow!
#shape_sphere 0  0 0 0  1.2
#shape_sphere 1  -1.8 0 2  0.5
#shape_sphere 2  1.8 0 2  0.5
";

#[test]
fn a2_mirror_reflection_weighted_by_ks() {
    // A black mirror sphere (Ka = Kd = 0, Ks 0.5) with a red and a yellow
    // sphere in front of it to the sides, lit by Ia = 1 only (Ka = colour,
    // Kd = 0: flat discs). The convex mirror shows each small and on its own
    // side, and the background, all at half strength: the red sphere is
    // (0.8, 0.1, 0.1) -> (204, 26, 26) at (10, 32), its reflection
    // (102, 13, 13) at (38, 32); the yellow reflection (102, 102, 13) at
    // (57, 32); background (0.2, 0.4, 0.8) -> (51, 102, 204) at (0, 0) and
    // reflected (26, 51, 102) at (48, 20). The highlight of the light
    // (from (1, 1, 1)) is at the upper right of the centre, (54, 25).
    golden_text("a2_mirror", "mirror.ray", A2_MIRROR, &opts(96, 64));
}

#[test]
fn a2_course_test_ray() {
    // The course test.ray (identical blob in two student repositories): the
    // transparent unit sphere (Kd 0.25, Ks 1, Kt 0.75, ir 1.05) squashed by
    // (0.5, 1, 0.5) and lifted 2.5 (an upright ellipsoid above the square),
    // the 4×4 square (Kd (0.1, 0.1, 0.5), Ks 1: a mirror) under the rows
    // (1 0 1 0 / 0 1 0 0 / -1 0 1 0), i.e. √2 × a 45° turn about y: a diamond
    // with corners on the axes at ±4, seen from (0, 10, 10). The ellipsoid's
    // shadow falls to the left (the light travels (-1, -1, 0)) and is light
    // (Kt 0.75 twice); the square mirrors the ellipsoid below it. The
    // ellipsoid itself saturates to white: Ks = 1 plus Kt = 0.75 with
    // reflections traced inside glass too (SPEC 4, no Fresnel) add up past
    // 1, e.g. (48, 15) is (255, 255, 255). Background 0.2 -> 51 at (0, 0).
    golden_file(
        "a2_course_test",
        "scenes/public/ijt3cd__4810Assignment3/test.ray",
        &opts(96, 72),
    );
}

// ---------------------------------------------------------------- b

const B_AXIS_SHAPES: &str = "
#camera 0 0 8  0 0 -1  0 1 0  0.35
#light_dir 1 1 1  1 -1 -1
#material 0.2 0.2 0.2  0.2 0.7 0.3  0.3 0.3 0.3  0 0 0  30 0 1  -1 green
#shape_cylinder 0  -1.5 0 0  0.707107 0.707107 0  0.4 1
#shape_cone 0  1.5 0 0  -0.6 0.8 0  0.7 1.2
";

#[test]
fn b_arbitrary_axis_half_height_cylinder_and_cone() {
    // Dialect b: the cylinder (r 0.4) on the unit axis (1, 1, 0)/√2 with
    // half height 1 spans from c - a to c + a (length 2, rising to the
    // right, capped); the cone (base r 0.7) on the axis (-0.6, 0.8, 0) with
    // half height 1.2 has its base at c - 1.2a = (2.22, -0.96, 0) (lower
    // right) and its apex at c + 1.2a = (0.78, 0.96, 0) (upper left). No
    // background directive in b: black at (0, 0).
    golden_text("b_axis_shapes", "axis.ray", B_AXIS_SHAPES, &opts(96, 64));
}

// ---------------------------------------------------------------- c

const C_TORUS: &str = "
#camera 0 3 4  0 -0.6 -0.8  0 0.8 -0.6  0.7
#light_dir 0.1 0.1 0.1  0.9 0.9 0.9  0.5 0.5 0.5  -0.5 -1 -0.5
#material 0 0 0  1 0.6 0.2  1 0.6 0.2  0.4 0.4 0.4 40  0 0 0  1  -1 !orange!
#shape_torus 0  0 0 0  0.4 1.2
";

#[test]
fn c_torus_tube_and_ring_radii() {
    // #shape_torus m c iRadius oRadius: tube radius 0.4, ring radius 1.2,
    // axis +y, seen from 37° above: outer radius 1.6 (row 32 is covered from
    // column 19 to 76: ±1.6 at distance 5 is ±28 pixels), a hole of radius
    // 0.8. The centre ray passes through the hole (its closest approach to
    // the ring's centre line is 0.72 > 0.4) and sees the black background
    // at (48, 32). Ks 0.4 mirrors the tube in the hole's inner wall (smooth
    // bands, no speckles).
    golden_text("c_torus", "torus.ray", C_TORUS, &opts(96, 64));
}

#[test]
fn c_course_lens_csg() {
    // The course lens.ray, seen from the side (camera "0,2.2,5 -> 0,1,0,
    // 15°" as --camera gives it: the file's own view from straight above
    // shows a disc): the checkered square and, lifted by 1 under a
    // column-major #static_affine, _lens.ray: the intersection of two r 1.5
    // spheres (centres at y = ±0.95) and an r 1, height 2 cylinder is a
    // biconvex glass lens (Kt 1, Ks 0.5) 1.1 thick at the axis and 0.34 at
    // the rim; around its rim the difference of two cylinders (r 1.1 minus
    // r 1, height 0.3) is a white ring. The lens domes show above and below
    // the ring; the ring's shadow falls to the left on the square. Checked:
    // the ring's front at (64, 56) faces the camera, perpendicular to the
    // light (travelling (-1, -1, 0)), so it has only the ambient term
    // 0.5·0.5 = 0.25 -> 64 (66: the pixel centre is a little right of x = 0).
    let side = Camera {
        position: DVec3::new(0.0, 2.2, 5.0),
        direction: DVec3::new(0.0, -1.2, -5.0),
        up: DVec3::Y,
        half_angle: 15f64.to_radians(),
    };
    let settings = RenderSettings {
        camera: CameraChoice::Given(side),
        ..opts(128, 96)
    };
    golden_file(
        "c_lens",
        "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/lens.ray",
        &settings,
    );
}

const C_CSG_OPS: &str = "
#camera 0 2 8  0 -0.242536 -0.970143  0 0.970143 -0.242536  0.5
#light_dir 0.15 0.15 0.15  0.8 0.8 0.8  0.3 0.3 0.3  -1 -1 -1
#material 0 0 0  0.9 0.5 0.3  0.9 0.5 0.3  0.2 0.2 0.2 20  0 0 0  1  -1 !clay!
#shape_union
  #shape_list_begin
    #shape_sphere 0  -2.6 0 0  0.7
    #shape_box 0  -2.6 -0.5 0  1.6 0.5 1.6
  #shape_list_end
#shape_intersection
  #shape_list_begin
    #shape_box 0  0 0 0  1.4 1.4 1.4
    #shape_sphere 0  0 0 0  0.9
  #shape_list_end
#shape_difference
  #shape_box 0  2.6 0 0  1.4 1.4 1.4
  #shape_sphere 0  2.1 0.6 0.6  0.8
";

#[test]
fn c_csg_union_intersection_difference() {
    // Left: union of a sphere and a flat box around its lower half (a
    // dome on a slab). Centre: intersection of a 1.4 box and an r 0.9 sphere
    // (a cube with rounded edges: each face a flat disc of radius
    // √(0.81 - 0.49) = 0.57). Right: a 1.4 box minus an r 0.8 sphere centred
    // near its upper left front corner (a spherical bite whose inside is lit
    // on the far side). Checked: the centre of the flat front disc (64, 24)
    // is 0.15·Ka + 0.8·Kd·(n·l = 0.577) = (0.551, 0.306, 0.184) ->
    // (140, 78, 47).
    golden_text("c_csg_ops", "csg.ray", C_CSG_OPS, &opts(128, 48));
}

const C_STATIC_AFFINE: &str = "
#camera 0 2 6  0 -0.316228 -0.948683  0 1 0  0.6
#light_dir 0.2 0.2 0.2  0.8 0.8 0.8  0 0 0  -0.3 -0.5 -1
#material 0 0 0  0.3 0.6 0.9  0.3 0.6 0.9  0 0 0 1  0 0 0  1  -1 !sky!
#shape_box 0  -1.2 0 0  1 1 1
#static_affine  1 0 0 0  0.6 1 0 0  0 0 1 0  1.2 0.3 0 1
  #shape_box 0  0 0 0  1 1 1
";

#[test]
fn c_static_affine_is_column_major() {
    // Left, untransformed: a unit cube at x = -1.2. Right, the same cube
    // under the column-major matrix with columns (1 0 0 0) (0.6 1 0 0)
    // (0 0 1 0) (1.2 0.3 0 1): x' = x + 0.6y + 1.2, y' = y + 0.3, a shear
    // leaning right (its top edge 0.6 to the right of the bottom edge)
    // lifted by 0.3; seen from a little above. Both front faces (n = +z,
    // n·l = 0.864) are 0.2·Ka + 0.8·Kd·0.864 -> (68, 136, 205) at (25, 32)
    // and (70, 30); the sheared left face has the normal (inverse
    // transpose) (-1, 0.6, 0), exactly perpendicular to l ∝ (0.3, 0.5, 1),
    // so only the ambient (15, 31, 46) shows at (58, 30).
    golden_text(
        "c_static_affine",
        "affine.ray",
        C_STATIC_AFFINE,
        &opts(96, 64),
    );
}

const C_LIGHT_COLOURS: &str = "
#camera 0 0 5  0 0 -1  0 1 0  0.6
#light_point 0.3 0 0  0 0.6 0  0 0 1  2 2 3  1 0 0
#material 0 0 0  1 1 1  1 1 1  1 1 1 20  0 0 0  1  -1 !white!
#shape_sphere 0  0 0 0  1
";

#[test]
fn c_light_ambient_diffuse_specular_colours() {
    // One white sphere (Ka = Kd = Ks = 1) under a point light at (2, 2, 3)
    // whose ambient colour is red (0.3, 0, 0), diffuse green (0, 0.6, 0),
    // specular blue (0, 0, 1): the side away from the light shows only the
    // ambient red, (77, 0, 0) at (16, 44); the lit side red + green,
    // (77, 88, 0) at the centre (32, 32); the highlight at the upper right
    // adds blue, (77, 137, 242) at (38, 24). Black background at (0, 0).
    golden_text(
        "c_light_colours",
        "colours.ray",
        C_LIGHT_COLOURS,
        &opts(64, 64),
    );
}

const C_LIGHT_SPHERE: &str = "
#camera 0 2.5 3  0 -0.64 -0.768  0 0.768 -0.64  0.8
#light_sphere 0.1 0.1 0.1  0.8 0.8 0.8  0 0 0  1.2 2 0  0.5  1 0 0
#material 0 0 0  0.8 0.8 0.8  0.8 0.8 0.8  0 0 0 1  0 0 0  1  -1 !grey!
#shape_box 0  0 -0.05 0  8 0.1 8
#shape_sphere 0  0 0.4 0  0.4
";

#[test]
fn c_light_sphere_soft_shadow() {
    // #light_sphere at (1.2, 2, 0), radius 0.5, 16 shadow samples: the
    // sphere on the floor (the top of a flat box at y = 0) casts a shadow to
    // the left, centred where the line from the light through the sphere's
    // centre meets the floor, (-0.3, 0, 0) -> pixel (41.5, 36), with a core
    // at the ambient level 0.1·0.8 -> 20 (e.g. (40, 36)) and a grainy soft
    // penumbra. The floor right under the light, (1.2, 0, 0) -> (74, 36),
    // is 0.08 + 0.8·0.8·1 = 0.72 -> 184. The band at the top is the black
    // background.
    let options = RenderSettings {
        light_samples: 16,
        ..opts(96, 72)
    };
    golden_text("c_light_sphere", "soft.ray", C_LIGHT_SPHERE, &options);
}

// ---------------------------------------------------------------- d

const D_SHAPES: &str = "
#version HMCCS155FALL2005
#background 0.1 0.1 0.1
#ambient 0.2 0.2 0.2
#camera 0 -8 5  0 8 -4.2  0 0 1  20
#light_dir -n sun -- 1 1 1  1 1 -1.5
#material -n tan --
  0.8 0.7 0.5  0.8 0.7 0.5  0.3 0.3 0.3  0 0 0  0.2 0 1
#cylinder -n open -m tan -- -3 0 0  0.7 1.6
#cylinder -n closed -m tan -c -- -1 0 0  0.7 1.6
#cone -m tan -- 1 0 0  0.7 1.6
#torus -m tan -- 3 0 0.3  0.7 0.25
#rayfile_end
";

#[test]
fn d_cylinders_cone_torus_along_z() {
    // Dialect d (2005), z up: an open cylinder (we look into it and see its
    // inner wall), a capped one (-c: a flat top cap), a cone (base r 0.7 at
    // z = 0, apex up at z = 1.6) and a torus in the xy plane (major 0.7,
    // minor 0.25) with its hole; camera half angle 20 degrees, from 30°
    // above. Background (0.1, 0.1, 0.1) -> (26, 26, 26) at (0, 0).
    golden_text("d_shapes", "shapes.ray", D_SHAPES, &opts(128, 64));
}

const D_GROUP_2005: &str = "
#version HMCCS155FALL2005
#background 0 0 0
#ambient 0.2 0.2 0.2
#camera 0 0 8  0 0 -1  0 1 0  12
#light_dir -n sun -- 1 1 1  -0.5 -0.5 -1
#material -n red --
  0.9 0.2 0.2  0.9 0.2 0.2  0 0 0  0 0 0  0 0 1
#material -n white --
  0.8 0.8 0.8  0.8 0.8 0.8  0 0 0  0 0 0  0 0 1
#sphere -m white -- 0 0 0  0.2
#group_begin -n bar --
#translate 1 0 0
#rotate 45 0 0 1
#scale 2 0.5 0.5
#box -m red -- 0 0 0  1 1 1
#group_end
#rayfile_end
";

#[test]
fn d_translate_rotate_scale_group() {
    // M = T(1, 0, 0) · R_z(45°) · S(2, 0.5, 0.5) on a unit box: a 2 × 0.5
    // bar tilted 45° (rising to the right), centred at (1, 0) (column 67:
    // 1 unit is 18.6 pixels at half angle 12°); the small white sphere marks
    // the origin. The bar's front (67, 32) is 0.2·Ka + Kd·(n·l = 0.816) =
    // (0.915, 0.203, 0.203) -> (233, 52, 52); the sphere's centre (48, 32)
    // 0.16 + 0.8·0.816 ≈ 0.81 -> 205.
    golden_text("d_group", "group.ray", D_GROUP_2005, &opts(96, 64));
}

// ---------------------------------------------------------------- NFF

const NFF_PRIMITIVES: &str = "
b 0.1 0.1 0.2
v
from 0 3 8
at 0 0 0
up 0 1 0
angle 30
hither 0.01
resolution 128 64
l 4 6 8
f 0.9 0.4 0.2 0.9 0 100000 0 1
c -2.6 -1 0 0.9  -2.6 1 0 0.4
f 0.3 0.8 0.3 0.9 0 100000 0 1
p 10
0 1.3 0
-0.35 0.48 0
-1.24 0.4 0
-0.57 -0.19 0
-0.76 -1.05 0
0 -0.6 0
0.76 -1.05 0
0.57 -0.19 0
1.24 0.4 0
0.35 0.48 0
f 0.3 0.5 0.9 0.9 0 100000 0 1
pp 4
1.8 -1 0  -0.6 -0.6 0.53
3.4 -1 0  0.6 -0.6 0.53
3.4 1 0  0.6 0.6 0.53
1.8 1 0  -0.6 0.6 0.53
";

#[test]
fn nff_open_cone_concave_polygon_smooth_patch() {
    // Left: an open NFF cone `c` (radius 0.9 at y = -1 to 0.4 at y = 1), no
    // caps, so from above we look into its hollow top. Centre: a five-point
    // star `p 10` (concave: the notches between the points stay background).
    // Right: a flat square `pp 4` with normals tilted outward at the
    // corners, shaded like a dome: bright along the top (toward the light at
    // (4, 6, 8)), dark toward the lower left, where the corner normal faces
    // away. One light: intensity and Ia 1/(2√1) = 0.5, Ka = 0.1·colour. The
    // star near its centre (64, 30) is 0.5·0.1·C + 0.5·0.9·C·(n·l ≈ 0.74)
    // with C = (0.3, 0.8, 0.3): ≈ (29, 78, 29); found (30, 79, 30).
    // Background (0.1, 0.1, 0.2) -> (26, 26, 51).
    golden_text(
        "nff_primitives",
        "primitives.nff",
        NFF_PRIMITIVES,
        &opts(128, 64),
    );
}

#[test]
fn nff_spd_jacks() {
    // SPD jacks.nff (open cylinders and spheres, the jacks recursion) at
    // its own view: the same layout as the POV-Ray reference render
    // (reference-renders/jacks_pov37_512.png), darker because NFF lights
    // carry 1/(2√NL). Background (0.2, 0.05, 0.2) -> (51, 13, 51).
    golden_file("nff_jacks", "scenes/spd/nff/jacks.nff", &opts(96, 96));
}

// ---------------------------------------------------------------- meshes

#[test]
fn obj_cornell_box_auto_view() {
    // CornellBox-Original.obj with its MTL: no camera or light in the file,
    // so the automatic camera frames the bounding box from +z (the open
    // side) and the automatic white directional light comes over the
    // camera's left shoulder (l = (-1, 1, 2)/√6). The green wall is on the
    // right, the tall box back left, the short box front right, the
    // emissive ceiling light a white bar. With no ambient light, what the
    // light cannot reach is black: the red left wall faces +x, away from l;
    // the ceiling faces down; most of the back wall is shadowed by the
    // ceiling. The lit floor (n·l = 0.408) is Kd (0.725, 0.71, 0.68)·0.408
    // -> (75, 74, 71) at (48, 78).
    golden_file(
        "obj_cornell",
        "models/cornell/CornellBox-Original.obj",
        &opts(96, 96),
    );
}

#[test]
fn ply_bunny_auto_view() {
    // bun_zipper_res4.ply (the coarsest Stanford bunny, no normals: flat
    // facets) with the automatic camera and light: the bunny faces left
    // (-x), ears up at the back, lit from the upper left; background black.
    golden_file(
        "ply_bunny",
        "models/bunny/bun_zipper_res4.ply",
        &opts(96, 96),
    );
}
