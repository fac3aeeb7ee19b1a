//! Counts of what a loaded scene holds, for `prism info` and `prism check`.

use super::{LightKind, Node, Scene};
use std::collections::BTreeMap;

/// What a loaded scene holds, counted (see [`Summary::of`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Light kind name -> count.
    pub lights: BTreeMap<&'static str, usize>,
    /// Materials of every file.
    pub materials: usize,
    /// Textures named (whether or not they could be read).
    pub textures: usize,
    /// Shape kind name -> count, as rendered: instances of included files
    /// are counted once per instance.
    pub shapes: BTreeMap<&'static str, usize>,
    /// Triangles, counted like `shapes`.
    pub triangles: usize,
    /// Vertices of every vertex pool.
    pub vertices: usize,
    /// Group nodes (transforms), counted like `shapes`.
    pub groups: usize,
    /// Instances of included files.
    pub instances: usize,
    /// CSG operations, counted like `shapes`.
    pub csg: usize,
}

/// Instances nested deeper than this are not counted further (the world
/// builder reports such scenes as errors).
const MAX_INSTANCE_DEPTH: usize = 64;

impl Summary {
    /// Counts what `scene` holds.
    pub fn of(scene: &Scene) -> Summary {
        let mut s = Summary {
            materials: scene.materials.len(),
            textures: scene.textures.len(),
            vertices: scene.meshes.iter().map(|m| m.positions.len()).sum(),
            ..Summary::default()
        };
        for l in &scene.lights {
            let kind = match l.kind {
                LightKind::Directional { .. } => "directional",
                LightKind::Point { .. } => "point",
                LightKind::Spot { .. } => "spot",
                LightKind::Sphere { .. } => "sphere",
            };
            *s.lights.entry(kind).or_default() += 1;
        }
        s.count(scene, &scene.root, 0);
        s
    }

    fn count(&mut self, scene: &Scene, root: &Node, depth: usize) {
        let mut stack = vec![root];
        while let Some(node) = stack.pop() {
            match node {
                Node::Shape { shape, .. } => {
                    *self.shapes.entry(shape.kind_name()).or_default() += 1
                }
                Node::Triangles { tris, .. } => {
                    self.triangles += tris.len();
                    if !tris.is_empty() {
                        *self.shapes.entry("triangle").or_default() += tris.len();
                    }
                }
                Node::Group { children, .. } => {
                    self.groups += 1;
                    stack.extend(children.iter());
                }
                Node::Csg { children, .. } => {
                    self.csg += 1;
                    stack.extend(children.iter());
                }
                Node::Instance(id) => {
                    self.instances += 1;
                    if let Some(sub) = scene.subscenes.get(*id as usize) {
                        if depth < MAX_INSTANCE_DEPTH {
                            self.count(scene, &sub.root, depth + 1);
                        }
                    }
                }
            }
        }
    }

    /// Shapes of every kind, triangles included.
    pub fn shape_count(&self) -> usize {
        self.shapes.values().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Format, Mesh, Shape, Subscene, Tri};
    use glam::DVec3;

    #[test]
    fn counts_instances_once_per_use() {
        let mut scene = Scene::new(Format::RayA2);
        let mesh = scene.add_mesh(Mesh::default());
        let tri = Tri {
            v: [0, 1, 2],
            material: 0,
        };
        scene.subscenes.push(Subscene {
            path: "sub.ray".into(),
            root: Node::group(vec![Node::Triangles {
                origins: Vec::new(),
                mesh,
                tris: vec![tri; 2],
            }]),
        });
        let sphere = Node::Shape {
            origin: None,
            shape: Shape::Sphere {
                center: DVec3::ZERO,
                radius: 1.0,
            },
            material: 0,
        };
        scene.root = Node::group(vec![sphere, Node::Instance(0), Node::Instance(0)]);
        let s = Summary::of(&scene);
        assert_eq!(s.triangles, 4);
        assert_eq!(s.shapes["sphere"], 1);
        assert_eq!(s.instances, 2);
        assert_eq!(s.shape_count(), 5);
    }
}
