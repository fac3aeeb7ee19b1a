//! The triangles of one group (or of a file without groups), kept as one
//! `Node::Triangles` placed where the first of them appeared among the
//! group's children: one node for a whole triangle list instead of one per
//! triangle, with the file's order of shapes otherwise kept.

use crate::diagnostics::Span;
use crate::scene::{MeshId, Node, Tri};

#[derive(Debug, Default)]
pub(crate) struct TriangleBatch {
    tris: Vec<Tri>,
    /// The directive of each of `tris`.
    origins: Vec<Span>,
    /// How many children the group had at the first triangle.
    at: usize,
}

impl TriangleBatch {
    /// Adds a triangle read by the directive at `origin`, when the group
    /// has `siblings` children.
    pub(crate) fn push(&mut self, tri: Tri, origin: Span, siblings: usize) {
        if self.tris.is_empty() {
            self.at = siblings;
        }
        self.tris.push(tri);
        self.origins.push(origin);
    }

    /// Puts the batch among `children` (scene nodes, or a reader's unlinked
    /// items that can hold one), on `mesh`; nothing without a mesh or a
    /// triangle.
    pub(crate) fn place<C: From<Node>>(self, children: &mut Vec<C>, mesh: Option<MeshId>) {
        if let (Some(mesh), false) = (mesh, self.tris.is_empty()) {
            let at = self.at.min(children.len());
            children.insert(
                at,
                Node::Triangles {
                    mesh,
                    tris: self.tris,
                    origins: self.origins,
                }
                .into(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_nodes::tri;
    use super::*;

    fn sphere() -> Node {
        super::super::test_nodes::sphere(1.0, 0)
    }

    #[test]
    fn the_batch_goes_where_its_first_triangle_was() {
        // sphere, tri, sphere, tri: the batch is the second child.
        let mut children = vec![sphere()];
        let mut batch = TriangleBatch::default();
        batch.push(tri(0), Span::new(0, 1, 2), children.len());
        children.push(sphere());
        batch.push(tri(3), Span::new(0, 3, 4), children.len());
        batch.place(&mut children, Some(7));
        match &children[..] {
            [Node::Shape { .. }, Node::Triangles {
                mesh: 7,
                tris,
                origins,
            }, Node::Shape { .. }] => {
                assert_eq!(tris, &[tri(0), tri(3)]);
                assert_eq!(origins, &[Span::new(0, 1, 2), Span::new(0, 3, 4)]);
            }
            other => panic!("unexpected children {other:?}"),
        }
    }

    #[test]
    fn nothing_is_placed_without_triangles_or_a_mesh() {
        let mut children = vec![sphere()];
        TriangleBatch::default().place(&mut children, Some(0));
        let mut batch = TriangleBatch::default();
        batch.push(tri(0), Span::new(0, 0, 1), 0);
        batch.place(&mut children, None);
        assert_eq!(children.len(), 1);
    }
}
