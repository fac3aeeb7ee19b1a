use glam::DVec3;

/// An analytic shape in its own (object) space. Every dialect's variant is
/// normalised into one of these; the reader that made it records where it
/// came from only through the node's transform.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere (an ellipsoid under a non-uniform scale).
    Sphere {
        /// Its centre.
        center: DVec3,
        /// Its radius.
        radius: f64,
    },
    /// Axis-aligned box, full side lengths `size`.
    Box {
        /// Its centre.
        center: DVec3,
        /// Full side lengths along x, y and z.
        size: DVec3,
    },
    /// A cone frustum between two discs: a cylinder when the radii are equal,
    /// a cone when `apex_radius` is 0. `capped` closes both ends (course
    /// cylinders and cones); NFF `c` and uncapped d shapes are open, thin
    /// surfaces.
    Cone {
        /// Centre of the base disc.
        base: DVec3,
        /// Radius of the base disc.
        base_radius: f64,
        /// Centre of the top disc (the apex of a cone).
        apex: DVec3,
        /// Radius of the top disc; 0 for a pointed cone.
        apex_radius: f64,
        /// Whether both discs close the shape (a closed shape refracts).
        capped: bool,
    },
    /// A torus about `axis` (unit) through `center`: `ring_radius` from the
    /// centre to the tube's centre line, `tube_radius` the tube's radius.
    Torus {
        /// Its centre.
        center: DVec3,
        /// Unit axis of symmetry.
        axis: DVec3,
        /// Distance from the centre to the tube's centre line.
        ring_radius: f64,
        /// Radius of the tube.
        tube_radius: f64,
    },
    /// A planar polygon, possibly concave (NFF `p`/`pp` with more than three
    /// vertices); `normals` for `pp`. Front side: counter-clockwise.
    Polygon {
        /// The corners in order, counter-clockwise seen from the front.
        vertices: Vec<DVec3>,
        /// One shading normal per vertex (`pp`), or `None` for the plane's
        /// normal.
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

    /// The kind of shape as `prism info` counts it: `sphere`, `box`,
    /// `cylinder` (a cone of equal radii), `cone`, `torus` or `polygon`.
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
