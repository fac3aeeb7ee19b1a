use super::{AnimationId, MaterialId, MeshId, Shape, SubsceneId, Tri};
use glam::DMat4;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOp {
    Union,
    Intersection,
    /// First child minus the second.
    Difference,
}

/// The transform of a group: fixed, or taken from a key-frame file at the
/// render time (`--time`).
#[derive(Clone, Debug, PartialEq)]
pub enum Transform {
    Static(DMat4),
    /// a2 `#joint_begin name` / c `#dynamic_affine name`: the matrix of key
    /// file `animation`'s parameter `parameter`.
    KeyFramed {
        animation: AnimationId,
        parameter: usize,
    },
}

/// The scene graph. Transforms compose outer × inner (SPEC section 2).
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    Shape {
        shape: Shape,
        material: MaterialId,
    },
    /// Triangles of one vertex pool, in file order.
    Triangles {
        mesh: MeshId,
        tris: Vec<Tri>,
    },
    Group {
        transform: Transform,
        children: Vec<Node>,
    },
    /// `#ray_file_instance` / `#rayfile_instance`: the root of a subscene.
    Instance(SubsceneId),
    Csg {
        op: CsgOp,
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

    pub fn memory_bytes(&self) -> usize {
        let own = std::mem::size_of::<Node>();
        match self {
            Node::Shape {
                shape: Shape::Polygon { vertices, normals },
                ..
            } => own + vertices.capacity() * 24 + normals.as_ref().map_or(0, |n| n.capacity() * 24),
            Node::Triangles { tris, .. } => own + tris.capacity() * std::mem::size_of::<Tri>(),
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
