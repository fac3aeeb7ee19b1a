//! The groups a reader has opened and not closed yet, innermost last, above
//! the file's top level. Each level keeps its children in file order and its
//! triangles as one [`TriangleBatch`], placed among the children when the
//! level closes. An explicit stack rather than recursion: course files nest
//! groups over a thousand deep.
//!
//! What a group *is* (a transform, a joint, a macro body) is the reader's
//! `K`; what a child is before linking is its `C` (a scene [`Node`] by
//! default, or a reader's own unlinked item that can hold one).

use super::triangle_batch::TriangleBatch;
use crate::diagnostics::Span;
use crate::scene::{MeshId, Node, Tri};

/// One level: the top level or an open group.
struct Level<C> {
    children: Vec<C>,
    tris: TriangleBatch,
}

impl<C: From<Node>> Level<C> {
    fn new() -> Level<C> {
        Level {
            children: Vec::new(),
            tris: TriangleBatch::default(),
        }
    }

    fn into_children(self, mesh: Option<MeshId>) -> Vec<C> {
        let mut children = self.children;
        self.tris.place(&mut children, mesh);
        children
    }
}

/// A group closed by [`GroupStack::close`]: what opened it, where, and its
/// children with its triangles in place.
pub(crate) struct ClosedGroup<K, C> {
    pub(crate) kind: K,
    pub(crate) open: Span,
    pub(crate) children: Vec<C>,
}

pub(crate) struct GroupStack<K, C = Node> {
    top: Level<C>,
    open: Vec<(K, Span, Level<C>)>,
}

impl<K, C: From<Node>> Default for GroupStack<K, C> {
    fn default() -> Self {
        GroupStack {
            top: Level::new(),
            open: Vec::new(),
        }
    }
}

impl<K, C: From<Node>> GroupStack<K, C> {
    /// Opens a group at the directive `open`; what follows goes into it.
    pub(crate) fn open(&mut self, kind: K, open: Span) {
        self.open.push((kind, open, Level::new()));
    }

    /// How many groups are open.
    pub(crate) fn depth(&self) -> usize {
        self.open.len()
    }

    /// The innermost open group and where it was opened; `None` at the top
    /// level.
    pub(crate) fn innermost(&self) -> Option<(&K, Span)> {
        self.open.last().map(|(kind, span, _)| (kind, *span))
    }

    fn level(&mut self) -> &mut Level<C> {
        match self.open.last_mut() {
            Some((_, _, level)) => level,
            None => &mut self.top,
        }
    }

    /// Adds a child to the innermost level.
    pub(crate) fn push(&mut self, child: C) {
        self.level().children.push(child);
    }

    /// Adds a triangle read by the directive at `origin` to the innermost
    /// level's batch.
    pub(crate) fn push_triangle(&mut self, tri: Tri, origin: Span) {
        let level = self.level();
        level.tris.push(tri, origin, level.children.len());
    }

    /// Closes the innermost group, its triangles on `mesh`; `None` when no
    /// group is open. The reader decides where the group goes (usually
    /// [`GroupStack::push`] as a child of the level now innermost).
    pub(crate) fn close(&mut self, mesh: Option<MeshId>) -> Option<ClosedGroup<K, C>> {
        let (kind, open, level) = self.open.pop()?;
        Some(ClosedGroup {
            kind,
            open,
            children: level.into_children(mesh),
        })
    }

    /// The top level's children, its triangles on `mesh`. Groups still
    /// open are dropped: the reader closes (or refuses) them first.
    pub(crate) fn finish(self, mesh: Option<MeshId>) -> Vec<C> {
        self.top.into_children(mesh)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_nodes::tri;
    use super::*;
    use crate::scene::Shape;

    fn sphere(radius: f64) -> Node {
        super::super::test_nodes::sphere(radius, 0)
    }

    fn radius(node: &Node) -> f64 {
        match node {
            Node::Shape {
                shape: Shape::Sphere { radius, .. },
                ..
            } => *radius,
            other => panic!("not a sphere: {other:?}"),
        }
    }

    #[test]
    fn children_go_to_the_innermost_group_in_order() {
        let mut stack: GroupStack<&str> = GroupStack::default();
        stack.push(sphere(1.0));
        stack.open("outer", Span::new(0, 10, 11));
        stack.push(sphere(2.0));
        stack.open("inner", Span::new(0, 20, 21));
        assert_eq!(stack.depth(), 2);
        assert_eq!(stack.innermost(), Some((&"inner", Span::new(0, 20, 21))));
        stack.push(sphere(3.0));
        let inner = stack.close(None).unwrap();
        assert_eq!((inner.kind, inner.open), ("inner", Span::new(0, 20, 21)));
        assert_eq!(inner.children.len(), 1);
        assert_eq!(radius(&inner.children[0]), 3.0);
        stack.push(Node::group(inner.children));
        stack.push(sphere(4.0));
        let outer = stack.close(None).unwrap();
        assert_eq!(outer.kind, "outer");
        let radii: Vec<f64> = outer
            .children
            .iter()
            .filter(|n| matches!(n, Node::Shape { .. }))
            .map(radius)
            .collect();
        assert_eq!(radii, [2.0, 4.0]);
        assert!(matches!(outer.children[1], Node::Group { .. }));
        assert!(stack.innermost().is_none());
        assert!(stack.close(None).is_none(), "the top level never closes");
        let top = stack.finish(None);
        assert_eq!(top.len(), 1);
        assert_eq!(radius(&top[0]), 1.0);
    }

    #[test]
    fn each_level_batches_its_own_triangles_where_the_first_was() {
        let mut stack: GroupStack<()> = GroupStack::default();
        stack.push(sphere(1.0));
        stack.push_triangle(tri(0), Span::new(0, 1, 2));
        stack.open((), Span::new(0, 3, 4));
        stack.push(sphere(2.0));
        stack.push_triangle(tri(6), Span::new(0, 5, 6));
        let group = stack.close(Some(9)).unwrap();
        match &group.children[..] {
            [Node::Shape { .. }, Node::Triangles { mesh: 9, tris, .. }] => {
                assert_eq!(tris, &[tri(6)])
            }
            other => panic!("unexpected group children {other:?}"),
        }
        stack.push(Node::group(group.children));
        stack.push_triangle(tri(3), Span::new(0, 7, 8));
        match &stack.finish(Some(9))[..] {
            [Node::Shape { .. }, Node::Triangles { tris, origins, .. }, Node::Group { .. }] => {
                assert_eq!(tris, &[tri(0), tri(3)]);
                assert_eq!(origins, &[Span::new(0, 1, 2), Span::new(0, 7, 8)]);
            }
            other => panic!("unexpected top level {other:?}"),
        }
    }
}
