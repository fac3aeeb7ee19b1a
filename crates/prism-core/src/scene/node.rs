use super::{AnimationId, MaterialId, MeshId, Shape, SubsceneId, Tri};
use crate::diagnostics::Span;
use glam::DMat4;

/// The set operation of a [`Node::Csg`] (SPEC 2: intervals along the ray).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOp {
    /// Inside any child.
    Union,
    /// Inside every child.
    Intersection,
    /// First child minus the second.
    Difference,
}

/// The transform of a group: fixed, or taken from a key-frame file at the
/// render time (`--time`).
#[derive(Clone, Debug, PartialEq)]
pub enum Transform {
    /// A fixed object-to-parent matrix (column vectors, `glam`'s
    /// convention).
    Static(DMat4),
    /// a2 `#joint_begin name` / c `#dynamic_affine name`: the matrix of key
    /// file `animation`'s parameter `parameter`.
    KeyFramed {
        /// The key-frame file, an index into [`Scene::animations`](super::Scene::animations).
        animation: AnimationId,
        /// The degree of freedom, an index into its
        /// [`parameters`](super::Animation::parameters).
        parameter: usize,
    },
}

/// The scene graph. Transforms compose outer × inner (SPEC section 2).
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// One analytic shape.
    Shape {
        /// The shape, in the node's object space.
        shape: Shape,
        /// Its material.
        material: MaterialId,
        /// The directive that made it, for the tools that name objects
        /// (`prism explain`, `prism diff --scene`); `None` when it has none.
        origin: Option<Span>,
    },
    /// Triangles of one vertex pool, in file order.
    Triangles {
        /// The vertex pool the triangles index.
        mesh: MeshId,
        /// The triangles, each with its own material.
        tris: Vec<Tri>,
        /// The directive of each triangle (as long as `tris`), or empty
        /// when the triangles are a mesh file's faces, which have none.
        origins: Vec<Span>,
    },
    /// Children placed by one transform.
    Group {
        /// Object-to-parent transform of the children.
        transform: Transform,
        /// The nodes it holds, in file order.
        children: Vec<Node>,
    },
    /// `#ray_file_instance` / `#rayfile_instance`: the root of a subscene.
    Instance(SubsceneId),
    /// Constructive solid geometry over closed operands (dialect c).
    Csg {
        /// How the children combine.
        op: CsgOp,
        /// The operands, in order (the order matters for
        /// [`CsgOp::Difference`]).
        children: Vec<Node>,
    },
}

impl Node {
    /// A group with the identity transform.
    pub fn group(children: Vec<Node>) -> Node {
        Node::Group {
            transform: Transform::Static(DMat4::IDENTITY),
            children,
        }
    }

    /// Bytes held by this node and everything below it (an estimate from
    /// capacities; subscenes are counted where they are stored).
    pub fn memory_bytes(&self) -> usize {
        let own = std::mem::size_of::<Node>();
        match self {
            Node::Shape {
                shape: Shape::Polygon { vertices, normals },
                ..
            } => own + vertices.capacity() * 24 + normals.as_ref().map_or(0, |n| n.capacity() * 24),
            Node::Triangles { tris, origins, .. } => {
                own + tris.capacity() * std::mem::size_of::<Tri>()
                    + origins.capacity() * std::mem::size_of::<Span>()
            }
            Node::Group { children, .. } | Node::Csg { children, .. } => {
                own + children.iter().map(Node::memory_bytes).sum::<usize>()
                    + (children.capacity() - children.len()) * own
            }
            _ => own,
        }
    }

    /// Calls `f` on this node and every node below it (not into instances).
    pub fn visit(&self, f: &mut impl FnMut(&Node)) {
        f(self);
        if let Node::Group { children, .. } | Node::Csg { children, .. } = self {
            for c in children {
                c.visit(f);
            }
        }
    }
}
