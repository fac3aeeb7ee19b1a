//! Where each object of the world came from: the directive that made it,
//! or its face number in a mesh file. The tools that name objects
//! (`prism explain`, `prism diff --scene`) read it; rendering never does.

use crate::diagnostics::Span;

/// The source of one object (see [`World::object_origin`](super::World::object_origin)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectOrigin {
    /// The scene-file directive that made it.
    Directive(Span),
    /// Face `n` (from 0) of a mesh file (OBJ, PLY), whose faces have no
    /// directive to point at.
    MeshFace(u32),
    /// Built by the program (the built-in scene) or a CSG combination.
    Unknown,
}

/// One run of consecutive object numbers sharing how their origin is found.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Run {
    Directive(Span),
    /// Faces of one mesh file; the run's first object is face 0.
    Faces,
    Unknown,
}

/// Object origins stored as runs, so a million-face mesh costs one entry.
#[derive(Clone, Debug, Default)]
pub(crate) struct Origins {
    /// `(first object of the run, run)`, in increasing object order.
    runs: Vec<(u32, Run)>,
}

impl Origins {
    /// Records that object `object` (numbered in increasing order) came
    /// from `directive`.
    pub fn directive(&mut self, object: u32, directive: Span) {
        self.runs.push((object, Run::Directive(directive)));
    }

    /// Records that objects from `object` on are the faces of one mesh file.
    pub fn faces_from(&mut self, object: u32) {
        self.runs.push((object, Run::Faces));
    }

    /// Records that objects from `object` on have no known origin.
    pub fn unknown_from(&mut self, object: u32) {
        if !matches!(self.runs.last(), Some((_, Run::Unknown)) | None) {
            self.runs.push((object, Run::Unknown));
        }
    }

    pub fn get(&self, object: u32) -> ObjectOrigin {
        let i = self.runs.partition_point(|&(first, _)| first <= object);
        match i.checked_sub(1).map(|i| self.runs[i]) {
            Some((_, Run::Directive(span))) => ObjectOrigin::Directive(span),
            Some((first, Run::Faces)) => ObjectOrigin::MeshFace(object - first),
            Some((_, Run::Unknown)) | None => ObjectOrigin::Unknown,
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<(u32, Run)>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span(start: u32) -> Span {
        Span {
            file: 0,
            start,
            end: start + 1,
        }
    }

    #[test]
    fn runs_answer_every_object() {
        let mut o = Origins::default();
        o.unknown_from(0); // nothing before: no run needed
        o.directive(0, span(10));
        o.directive(1, span(20));
        o.faces_from(2); // objects 2.. are faces 0..
        o.unknown_from(7);
        o.directive(9, span(30));
        assert_eq!(o.get(0), ObjectOrigin::Directive(span(10)));
        assert_eq!(o.get(1), ObjectOrigin::Directive(span(20)));
        assert_eq!(o.get(2), ObjectOrigin::MeshFace(0));
        assert_eq!(o.get(6), ObjectOrigin::MeshFace(4));
        assert_eq!(o.get(8), ObjectOrigin::Unknown);
        assert_eq!(o.get(9), ObjectOrigin::Directive(span(30)));
        assert_eq!(o.get(1000), ObjectOrigin::Directive(span(30)));
        assert_eq!(Origins::default().get(3), ObjectOrigin::Unknown);
    }
}
