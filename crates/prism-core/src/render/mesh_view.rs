//! The automatic view of a mesh file rendered on its own (SPEC 6), and the
//! `--camera` / `--light` override strings.

use crate::geometry::Aabb;
use crate::scene::{Attenuation, Camera, Color, Light, LightKind, Scene};
use glam::{DVec3, Vec3};

/// Half-height angle of the automatic camera: 30°.
pub const AUTO_HALF_ANGLE_DEG: f64 = 30.0;

/// A camera on the `+z` side of `bounds` looking down `-z`, up `+y`,
/// θ = 30°, at the distance where the bounding sphere of the box (centre
/// the box centre, radius half its diagonal) just fits the narrower of the
/// vertical and horizontal fields (`aspect` = width / height). An empty or
/// degenerate box is treated as the unit sphere about its centre (or the
/// origin).
pub fn auto_camera(bounds: Aabb, aspect: f64) -> Camera {
    let (centre, radius) = if bounds.is_empty() {
        (DVec3::ZERO, 1.0)
    } else {
        let r = 0.5 * bounds.extent().as_dvec3().length();
        let c = bounds.center().as_dvec3();
        (
            if c.is_finite() { c } else { DVec3::ZERO },
            if r > 0.0 && r.is_finite() { r } else { 1.0 },
        )
    };
    let theta = AUTO_HALF_ANGLE_DEG.to_radians();
    let horizontal = (aspect * theta.tan()).atan();
    let dist = radius / theta.min(horizontal).sin();
    Camera {
        position: centre + DVec3::new(0.0, 0.0, dist),
        direction: DVec3::NEG_Z,
        up: DVec3::Y,
        half_angle: theta,
    }
}

/// A white directional light from over the automatic camera's left
/// shoulder: it arrives from up, left and behind the viewer, travelling
/// along `(1, -1, -2)` (so `l = (-1, 1, 2)/√6`).
pub fn auto_light() -> Light {
    Light::single(
        LightKind::Directional {
            direction: DVec3::new(1.0, -1.0, -2.0),
        },
        Color::ONE,
    )
}

/// Gives a scene read from a mesh file (which has neither) the automatic
/// camera and light: the camera only if it has none, the light only if it
/// has no lights. `--camera` / `--light` replace them afterwards.
pub fn frame_mesh(scene: &mut Scene, bounds: Aabb, aspect: f64) {
    if scene.camera.is_none() {
        scene.camera = Some(auto_camera(bounds, aspect));
    }
    if scene.lights.is_empty() {
        scene.lights.push(auto_light());
    }
}

/// `--camera "ex,ey,ez,lx,ly,lz,ux,uy,uz,half_angle_deg"`: eye, look-at
/// point, up vector, half-height angle in degrees.
pub fn parse_camera(text: &str) -> Result<Camera, String> {
    let v = numbers(text, "--camera")?;
    let [ex, ey, ez, lx, ly, lz, ux, uy, uz, ha] = v[..] else {
        return Err(format!(
            "--camera expects 10 numbers `ex,ey,ez,lx,ly,lz,ux,uy,uz,half_angle_deg`, found {}",
            v.len()
        ));
    };
    let eye = DVec3::new(ex, ey, ez);
    let direction = DVec3::new(lx, ly, lz) - eye;
    let up = DVec3::new(ux, uy, uz);
    if direction.length() == 0.0 {
        return Err("--camera: the look-at point is the eye position".into());
    }
    if direction.normalize().cross(up).length() <= 1e-6 * up.length() {
        return Err("--camera: the up vector is zero or parallel to the view direction".into());
    }
    if !(ha > 0.0 && ha < 90.0) {
        return Err(format!(
            "--camera: the half angle {ha}° must be between 0 and 90"
        ));
    }
    Ok(Camera {
        position: eye,
        direction,
        up,
        half_angle: ha.to_radians(),
    })
}

/// `--light "point,x,y,z[,r,g,b]"` (no attenuation) or
/// `--light "dir,dx,dy,dz[,r,g,b]"` (direction of travel); colour white when
/// left out.
pub fn parse_light(text: &str) -> Result<Light, String> {
    const USAGE: &str = "expected `point,x,y,z[,r,g,b]` or `dir,dx,dy,dz[,r,g,b]`";
    let (kind, rest) = text.split_once(',').unwrap_or((text, ""));
    let v = numbers(rest, "--light")?;
    let (xyz, color) = match v[..] {
        [x, y, z] => (DVec3::new(x, y, z), Color::ONE),
        [x, y, z, r, g, b] => (DVec3::new(x, y, z), Vec3::new(r as f32, g as f32, b as f32)),
        _ => {
            return Err(format!(
                "--light `{text}`: {USAGE}, found {} numbers",
                v.len()
            ))
        }
    };
    let kind = match kind.trim() {
        "point" => LightKind::Point {
            position: xyz,
            attenuation: Attenuation::NONE,
        },
        "dir" => {
            if xyz.length() == 0.0 {
                return Err(format!(
                    "--light `{text}`: the direction is the zero vector"
                ));
            }
            LightKind::Directional { direction: xyz }
        }
        other => {
            return Err(format!(
                "--light `{text}`: unknown light kind `{other}`; {USAGE}"
            ))
        }
    };
    Ok(Light::single(kind, color))
}

/// Comma-separated finite numbers.
fn numbers(text: &str, option: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("{option}: `{s}` is not a finite number")),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_camera_frames_the_bounding_sphere() {
        // Box [-1,1]×[-2,2]×[-2,2]: centre 0, half diagonal √(1+4+4) = 3.
        // θ = 30°, aspect 4/3 (horizontal wider): distance 3 / sin 30° = 6.
        let b = Aabb {
            min: Vec3::new(-1.0, -2.0, -2.0),
            max: Vec3::new(1.0, 2.0, 2.0),
        };
        let c = auto_camera(b, 4.0 / 3.0);
        assert!((c.position - DVec3::new(0.0, 0.0, 6.0)).length() < 1e-9);
        assert_eq!(c.direction, DVec3::NEG_Z);
        assert_eq!(c.up, DVec3::Y);
        assert!((c.half_angle - std::f64::consts::PI / 6.0).abs() < 1e-12);
        // Portrait 1:2: horizontal half angle atan(0.5·tan 30°) = 16.102°,
        // distance 3 / sin(16.102°) = 10.817.
        let c = auto_camera(b, 0.5);
        assert!((c.position.z - 10.8167).abs() < 1e-3, "{}", c.position.z);
        // Empty box: the unit sphere at the origin, distance 2.
        let c = auto_camera(Aabb::EMPTY, 1.0);
        assert!((c.position - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-9);
    }

    #[test]
    fn auto_light_is_white_and_from_behind_the_viewer() {
        let l = auto_light();
        assert_eq!(l.diffuse, Color::ONE);
        let LightKind::Directional { direction } = l.kind else {
            panic!("directional");
        };
        // Travels away from the viewer (-z), downward and rightward.
        assert!(direction.z < 0.0 && direction.y < 0.0 && direction.x > 0.0);
    }

    #[test]
    fn meshes_get_a_camera_and_a_light_only_when_missing() {
        let mut s = Scene::new(crate::scene::Format::Obj);
        frame_mesh(&mut s, Aabb::EMPTY, 1.0);
        assert_eq!(s.camera, Some(auto_camera(Aabb::EMPTY, 1.0)));
        assert_eq!(s.lights, vec![auto_light()]);
        let own = parse_light("point,0,5,0").unwrap();
        s.lights = vec![own.clone()];
        s.camera = None;
        frame_mesh(&mut s, Aabb::EMPTY, 2.0);
        assert_eq!(s.lights, vec![own]);
        assert_eq!(s.camera, Some(auto_camera(Aabb::EMPTY, 2.0)));
    }

    #[test]
    fn camera_strings() {
        let c = parse_camera("0,0,5, 0,0,0, 0,1,0, 45").unwrap();
        assert_eq!(c.position, DVec3::new(0.0, 0.0, 5.0));
        assert_eq!(c.direction, DVec3::new(0.0, 0.0, -5.0));
        assert!((c.half_angle - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(parse_camera("0,0,5,0,0,0,0,1,0")
            .unwrap_err()
            .contains("found 9"));
        assert!(parse_camera("0,0,5,0,0,0,0,0,1,45")
            .unwrap_err()
            .contains("parallel"));
        assert!(parse_camera("0,0,0,0,0,0,0,1,0,45")
            .unwrap_err()
            .contains("eye"));
        assert!(parse_camera("0,0,5,0,0,0,0,1,0,90")
            .unwrap_err()
            .contains("between"));
        assert!(parse_camera("0,0,x,0,0,0,0,1,0,45")
            .unwrap_err()
            .contains("`x`"));
    }

    #[test]
    fn light_strings() {
        let l = parse_light("point,1,2,3").unwrap();
        assert_eq!(
            l.kind,
            LightKind::Point {
                position: DVec3::new(1.0, 2.0, 3.0),
                attenuation: Attenuation::NONE
            }
        );
        assert_eq!(l.specular, Color::ONE);
        let l = parse_light("dir,0,-1,0,0.5,0.25,1").unwrap();
        assert_eq!(
            l.kind,
            LightKind::Directional {
                direction: DVec3::NEG_Y
            }
        );
        assert_eq!(l.diffuse, Color::new(0.5, 0.25, 1.0));
        assert_eq!(l.ambient, Color::ZERO);
        assert!(parse_light("spot,0,0,0")
            .unwrap_err()
            .contains("unknown light kind `spot`"));
        assert!(parse_light("point,1,2")
            .unwrap_err()
            .contains("found 2 numbers"));
        assert!(parse_light("dir,0,0,0")
            .unwrap_err()
            .contains("zero vector"));
        assert!(parse_light("point")
            .unwrap_err()
            .contains("not a finite number"));
    }
}
