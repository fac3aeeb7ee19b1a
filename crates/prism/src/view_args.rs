//! The `--camera` and `--light` strings of `prism render`.

use glam::{DVec3, Vec3};
use prism_core::scene::{Attenuation, Camera, Color, Light, LightKind};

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
