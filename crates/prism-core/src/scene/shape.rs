use glam::DVec3;

/// An analytic shape in its own (object) space. Every dialect's variant is
/// normalised into one of these; the reader that made it records where it
/// came from only through the node's transform.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Sphere {
        center: DVec3,
        radius: f64,
    },
    /// Axis-aligned box, full side lengths `size`.
    Box {
        center: DVec3,
        size: DVec3,
    },
    /// A cone frustum between two discs: a cylinder when the radii are equal,
    /// a cone when `apex_radius` is 0. `capped` closes both ends (course
    /// cylinders and cones); NFF `c` and uncapped d shapes are open, thin
    /// surfaces.
    Cone {
        base: DVec3,
        base_radius: f64,
        apex: DVec3,
        apex_radius: f64,
        capped: bool,
    },
    /// A torus about `axis` (unit) through `center`: `ring_radius` from the
    /// centre to the tube's centre line, `tube_radius` the tube's radius.
    Torus {
        center: DVec3,
        axis: DVec3,
        ring_radius: f64,
        tube_radius: f64,
    },
    /// A planar polygon, possibly concave (NFF `p`/`pp` with more than three
    /// vertices); `normals` for `pp`. Front side: counter-clockwise.
    Polygon {
        vertices: Vec<DVec3>,
        normals: Option<Vec<DVec3>>,
    },
}

impl Shape {
    /// A course cylinder (`cone == false`) or cone with both ends capped,
    /// its base disc of `radius` at `base` and its top (or apex) at `apex`.
    pub fn capped_cylinder_or_cone(base: DVec3, apex: DVec3, radius: f64, cone: bool) -> Shape {
        Shape::Cone {
            base,
            base_radius: radius,
            apex,
            apex_radius: if cone { 0.0 } else { radius },
            capped: true,
        }
    }

    /// Closed shapes refract with Snell's law; open ones are thin sheets
    /// (SPEC section 4).
    pub fn is_closed(&self) -> bool {
        match self {
            Shape::Sphere { .. } | Shape::Box { .. } | Shape::Torus { .. } => true,
            Shape::Cone { capped, .. } => *capped,
            Shape::Polygon { .. } => false,
        }
    }

    pub fn kind_name(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Box { .. } => "box",
            Shape::Cone {
                base_radius,
                apex_radius,
                ..
            } if base_radius == apex_radius => "cylinder",
            Shape::Cone { .. } => "cone",
            Shape::Torus { .. } => "torus",
            Shape::Polygon { .. } => "polygon",
        }
    }
}
