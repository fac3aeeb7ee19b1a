//! Materials named by shapes before or after their definition. A shape's
//! material field holds a *reference* index until the whole file is read;
//! [`MaterialRefs::link`] then puts the material id in its place, so the
//! last definition of a name serves every shape that names it. A shape that
//! does not ask for texture mapping gets an untextured copy of a textured
//! material (made once per material).

use super::names::Names;
use crate::diagnostics::{Diagnostic, Span};
use crate::scene::{Material, MaterialId, Node, Scene};
use std::collections::HashMap;

/// Names shown in the note of an unknown-material error.
const LISTED_NAMES: usize = 12;

struct Ref<'t> {
    name: &'t str,
    textured: bool,
    /// Where the name was first used, for the unknown-material error.
    span: Span,
    resolved: Option<MaterialId>,
}

pub(crate) struct MaterialRefs<'t> {
    /// The directive that defines a material, for the error's note.
    definer: &'static str,
    defined: Names<'t, MaterialId>,
    refs: Vec<Ref<'t>>,
    index: HashMap<(&'t str, bool), u32>,
    untextured: HashMap<MaterialId, MaterialId>,
}

impl<'t> MaterialRefs<'t> {
    /// A table for a file whose materials are defined by `definer`
    /// (`#material`).
    pub(crate) fn new(definer: &'static str) -> MaterialRefs<'t> {
        MaterialRefs {
            definer,
            defined: Names::default(),
            refs: Vec::new(),
            index: HashMap::new(),
            untextured: HashMap::new(),
        }
    }

    /// Defines `name` as the scene material `id`; the span of the
    /// definition it replaces, if any.
    pub(crate) fn define(&mut self, name: &'t str, id: MaterialId, span: Span) -> Option<Span> {
        self.defined.define(name, id, span)
    }

    /// The reference index standing for `name` (first used at `span`) in a
    /// shape's material field, with or without texture mapping.
    pub(crate) fn reference(&mut self, name: &'t str, span: Span, textured: bool) -> u32 {
        let next = self.refs.len() as u32;
        *self.index.entry((name, textured)).or_insert_with(|| {
            self.refs.push(Ref {
                name,
                textured,
                span,
                resolved: None,
            });
            next
        })
    }

    /// Replaces the reference indices in a shape's or a triangle batch's
    /// material fields by material ids.
    pub(crate) fn link(&mut self, scene: &mut Scene, node: &mut Node) -> Result<(), Diagnostic> {
        match node {
            Node::Shape { material, .. } => *material = self.resolve(scene, *material)?,
            Node::Triangles { tris, .. } => {
                for t in tris {
                    t.material = self.resolve(scene, t.material)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn resolve(&mut self, scene: &mut Scene, index: u32) -> Result<MaterialId, Diagnostic> {
        let Some(r) = self.refs.get(index as usize) else {
            return Ok(index);
        };
        if let Some(id) = r.resolved {
            return Ok(id);
        }
        let (name, textured, span) = (r.name, r.textured, r.span);
        let Some(&id) = self.defined.get(name) else {
            return Err(self.unknown(name, span));
        };
        let id = if textured {
            id
        } else {
            self.untextured_version(scene, id)
        };
        if let Some(r) = self.refs.get_mut(index as usize) {
            r.resolved = Some(id);
        }
        Ok(id)
    }

    /// The material itself, or a copy without its texture.
    fn untextured_version(&mut self, scene: &mut Scene, id: MaterialId) -> MaterialId {
        if let Some(&copy) = self.untextured.get(&id) {
            return copy;
        }
        let copy = match scene.materials.get(id as usize) {
            Some(m) if m.texture.is_some() => Material {
                texture: None,
                ..m.clone()
            },
            _ => return id,
        };
        let copy_id = scene.add_material(copy);
        self.untextured.insert(id, copy_id);
        copy_id
    }

    fn unknown(&self, name: &str, span: Span) -> Diagnostic {
        let e = Diagnostic::error(span, format!("unknown material `{name}`"));
        let (names, more) = self.defined.listed(LISTED_NAMES);
        if names.is_empty() {
            e.with_note(format!("this file defines no `{}`", self.definer))
        } else {
            e.with_note(format!(
                "materials defined in this file: {}{}",
                names.join(", "),
                if more { ", ..." } else { "" }
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Format, Tri};

    fn sphere(material: u32) -> Node {
        super::super::test_nodes::sphere(1.0, material)
    }

    fn material_of(node: &Node) -> MaterialId {
        match node {
            Node::Shape { material, .. } => *material,
            other => panic!("not a shape: {other:?}"),
        }
    }

    fn scene_with(materials: &[(&str, Option<u32>)]) -> Scene {
        let mut scene = Scene::new(Format::RayD);
        for &(name, texture) in materials {
            scene.add_material(Material {
                name: name.to_string(),
                texture,
                ..Material::default_material()
            });
        }
        scene
    }

    #[test]
    fn a_name_used_before_its_definition_links_to_the_last_definition() {
        let mut scene = scene_with(&[("red", None), ("red again", None)]);
        let mut refs = MaterialRefs::new("#material");
        let mut first = sphere(refs.reference("red", Span::new(0, 0, 3), true));
        assert_eq!(refs.define("red", 0, Span::new(0, 10, 13)), None);
        assert_eq!(
            refs.define("red", 1, Span::new(0, 20, 23)),
            Some(Span::new(0, 10, 13))
        );
        let mut second = sphere(refs.reference("red", Span::new(0, 30, 33), true));
        assert_eq!(
            material_of(&first),
            material_of(&second),
            "one reference per name"
        );
        refs.link(&mut scene, &mut first).unwrap();
        refs.link(&mut scene, &mut second).unwrap();
        assert_eq!((material_of(&first), material_of(&second)), (1, 1));
    }

    #[test]
    fn untextured_uses_of_a_textured_material_share_one_copy() {
        let mut scene = scene_with(&[("wood", Some(0)), ("plain", None)]);
        let mut refs = MaterialRefs::new("#material");
        refs.define("wood", 0, Span::new(0, 0, 4));
        refs.define("plain", 1, Span::new(0, 5, 9));
        let mut mapped = sphere(refs.reference("wood", Span::new(0, 10, 14), true));
        let mut tris = Node::Triangles {
            mesh: 0,
            tris: vec![
                Tri {
                    v: [0, 1, 2],
                    material: refs.reference("wood", Span::new(0, 20, 24), false),
                },
                Tri {
                    v: [0, 2, 3],
                    material: refs.reference("plain", Span::new(0, 30, 35), false),
                },
            ],
            origins: vec![Span::new(0, 20, 24), Span::new(0, 30, 35)],
        };
        let mut bare = sphere(refs.reference("wood", Span::new(0, 40, 44), false));
        for node in [&mut mapped, &mut tris, &mut bare] {
            refs.link(&mut scene, node).unwrap();
        }
        assert_eq!(material_of(&mapped), 0);
        let Node::Triangles { tris, .. } = &tris else {
            unreachable!()
        };
        assert_eq!(tris[0].material, 2, "the untextured copy is a new material");
        assert_eq!(tris[1].material, 1, "an untextured material is itself");
        assert_eq!(material_of(&bare), 2, "made once");
        assert_eq!(scene.materials.len(), 3);
        assert_eq!(scene.materials[2].name, "wood");
        assert_eq!(scene.materials[2].texture, None);
    }

    #[test]
    fn an_unknown_name_is_an_error_at_its_first_use_listing_the_names() {
        let mut scene = scene_with(&[("b", None), ("a", None)]);
        let mut refs = MaterialRefs::new("#material");
        let mut node = sphere(refs.reference("c", Span::new(0, 7, 8), true));
        let e = refs.link(&mut scene, &mut node).unwrap_err();
        assert_eq!(e.message, "unknown material `c`");
        assert_eq!(e.span, Some(Span::new(0, 7, 8)));
        assert_eq!(e.notes, ["this file defines no `#material`"]);
        refs.define("b", 0, Span::new(0, 0, 1));
        refs.define("a", 1, Span::new(0, 2, 3));
        let e = refs.link(&mut scene, &mut node).unwrap_err();
        assert_eq!(e.notes, ["materials defined in this file: a, b"]);
    }
}
