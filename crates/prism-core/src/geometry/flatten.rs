//! Flattening the scene's node tree into world-space primitives (SPEC 2):
//! matrices compose outer × inner, key-framed groups take their matrix at
//! the render time, instances expand their subscene under the current
//! matrix. An explicit stack (no recursion) handles any nesting depth;
//! instance cycles and excessive instance depth are errors.

use super::csg::{Csg, CsgNode, Leaf};
use super::origin::Origins;
use super::polygon::Polygon;
use super::solid::{Hull, Solid};
use super::triangle::TriangleSet;
use crate::diagnostics::{Diagnostic, Span};
use crate::kernels::pages::huge_page_vec;
use crate::scene::{CsgOp, Mesh, Node, Scene, Shape, SubsceneId, Transform, Tri};
use glam::{DMat3, DMat4, Vec2, Vec3};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Instances may nest this deep (a chain of includes); beyond it the scene
/// is rejected rather than expanded without bound.
pub const MAX_INSTANCE_DEPTH: usize = 64;

/// CSG operators (and multi-child groups or instances inside them) may nest
/// this deep; CSG is evaluated recursively per ray.
pub const MAX_CSG_DEPTH: usize = 32;

/// A primitive other than a triangle, with its object index.
pub struct Analytic {
    pub body: Body,
    pub object: u32,
}

pub enum Body {
    Solid(Solid),
    Polygon(Polygon),
    Csg(Csg),
}

impl Body {
    pub fn bounds(&self) -> super::Aabb {
        match self {
            Body::Solid(s) => s.bounds(),
            Body::Polygon(p) => p.bounds(),
            Body::Csg(c) => c.bounds(),
        }
    }

    /// Bounds for the BVH: a solid's `tight_bounds`, otherwise `bounds`.
    pub fn tight_bounds(&self) -> super::Aabb {
        match self {
            Body::Solid(s) => s.tight_bounds(),
            _ => self.bounds(),
        }
    }

    /// A hull for cheap rejection (`Hull::may_cross`): a solid's own;
    /// polygons (whose plane crossing is cheap already, and loses accuracy
    /// on grazing lines) and CSG are never rejected by it.
    pub fn hull(&self) -> Hull {
        match self {
            Body::Solid(s) => s.hull(),
            Body::Polygon(_) | Body::Csg(_) => Hull::EVERYWHERE,
        }
    }

    pub fn memory_bytes(&self) -> usize {
        match self {
            Body::Solid(_) => 0,
            Body::Polygon(p) => p.memory_bytes(),
            Body::Csg(c) => c.memory_bytes(),
        }
    }
}

#[derive(Default)]
pub struct Flat {
    pub tris: TriangleSet,
    pub shapes: Vec<Analytic>,
    /// Objects numbered so far (triangles and shapes, in file order,
    /// including the degenerate ones left out).
    pub objects: u32,
    /// Where each object came from.
    pub origins: Origins,
    /// Shapes left out because they have no extent (zero radius or size, a
    /// singular transform), CSG operands included.
    pub degenerate_shapes: usize,
}

/// What a node contributes to a CSG operation.
enum Operand {
    /// A volume: its index in `Csg::nodes`.
    Volume(u32),
    /// No volume (a degenerate shape): empties an intersection.
    Empty,
    /// Thin geometry only: not an operand.
    Thin,
}

/// No instance above this node (index into `Flattener::chain`).
const NO_INSTANCE: u32 = u32::MAX;

struct Task<'a> {
    node: &'a Node,
    matrix: DMat4,
    /// Innermost instance this node was reached through.
    instance: u32,
}

struct Flattener<'a> {
    scene: &'a Scene,
    time: f64,
    out: Flat,
    /// Instances being expanded: (subscene, enclosing instance), a linked
    /// list per stack entry for cycle detection.
    chain: Vec<(SubsceneId, u32)>,
    /// Per mesh vertex: its index in `out.tris.positions` for the current
    /// placement, `u32::MAX` when not yet placed.
    remap: Vec<u32>,
}

pub fn flatten(scene: &Scene, time: f64) -> Result<Flat, Diagnostic> {
    let mut f = Flattener {
        scene,
        time,
        out: Flat::default(),
        chain: Vec::new(),
        remap: Vec::new(),
    };
    let mut stack = vec![Task {
        node: &scene.root,
        matrix: DMat4::IDENTITY,
        instance: NO_INSTANCE,
    }];
    while let Some(task) = stack.pop() {
        f.visit(task, &mut stack)?;
    }
    // Meshes without normals or uvs placed after ones with them: their
    // vertices get zero normals ("use ng") and zero uvs.
    let set = &mut f.out.tris;
    if !set.normals.is_empty() {
        set.normals.resize(set.positions.len(), Vec3::ZERO);
    }
    if !set.uvs.is_empty() {
        set.uvs.resize(set.positions.len(), Vec2::ZERO);
    }
    // The world keeps these two: give back what `reserve_for` asked for
    // vertices no triangle placed.
    set.normals.shrink_to_fit();
    set.uvs.shrink_to_fit();
    Ok(f.out)
}

impl<'a> Flattener<'a> {
    fn scene_path(&self) -> PathBuf {
        self.scene
            .files
            .first()
            .map_or_else(|| PathBuf::from("<scene>"), |f| f.path.clone())
    }

    fn visit(&mut self, task: Task<'a>, stack: &mut Vec<Task<'a>>) -> Result<(), Diagnostic> {
        let Task {
            node,
            matrix,
            instance,
        } = task;
        match node {
            Node::Shape {
                shape,
                material,
                origin,
            } => self.add_shape(shape, matrix, *material, *origin),
            Node::Triangles {
                mesh,
                tris,
                origins,
            } => self.add_triangles(*mesh, tris, origins, matrix)?,
            Node::Group {
                transform,
                children,
            } => {
                let m = matrix * self.group_matrix(transform)?;
                push_children(stack, children, m, instance);
            }
            Node::Csg { .. } => {
                let object = self.next_object();
                self.out.origins.unknown_from(object);
                let mut csg = Csg::default();
                let mut plain = Vec::new();
                let operand = self.csg_operand(&mut csg, node, matrix, false, 0, &mut plain)?;
                if let Operand::Volume(root) = operand {
                    csg.root = root;
                    self.out.shapes.push(Analytic {
                        body: Body::Csg(csg),
                        object,
                    });
                }
                for (child, m) in plain.into_iter().rev() {
                    stack.push(Task {
                        node: child,
                        matrix: m,
                        instance,
                    });
                }
            }
            Node::Instance(id) => {
                let link = self.enter_instance(*id, instance)?;
                let sub = &self.scene.subscenes[*id as usize];
                stack.push(Task {
                    node: &sub.root,
                    matrix,
                    instance: link,
                });
            }
        }
        Ok(())
    }

    fn group_matrix(&self, transform: &Transform) -> Result<DMat4, Diagnostic> {
        match transform {
            Transform::Static(m) => Ok(*m),
            Transform::KeyFramed {
                animation,
                parameter,
            } => match self.scene.animations.get(*animation as usize) {
                Some(a) => Ok(a.matrix(*parameter, self.time)),
                None => Err(Diagnostic::file_error(
                    &self.scene_path(),
                    format!(
                        "key-framed group refers to key file #{animation}, which was not loaded"
                    ),
                )),
            },
        }
    }

    /// Checks the instance against the chain of instances it sits in and
    /// returns its own chain link.
    fn enter_instance(&mut self, id: SubsceneId, parent: u32) -> Result<u32, Diagnostic> {
        let Some(sub) = self.scene.subscenes.get(id as usize) else {
            return Err(Diagnostic::file_error(
                &self.scene_path(),
                format!("instance of subscene #{id}, which was not loaded"),
            ));
        };
        let mut depth = 1;
        let mut link = parent;
        while link != NO_INSTANCE {
            let (outer, up) = self.chain[link as usize];
            if outer == id {
                return Err(cycle_error(&sub.path));
            }
            depth += 1;
            link = up;
        }
        if depth > MAX_INSTANCE_DEPTH {
            return Err(Diagnostic::file_error(
                &sub.path,
                format!("ray-file instances nest deeper than {MAX_INSTANCE_DEPTH} levels"),
            ));
        }
        self.chain.push((id, parent));
        Ok((self.chain.len() - 1) as u32)
    }

    fn next_object(&mut self) -> u32 {
        let id = self.out.objects;
        self.out.objects = self.out.objects.saturating_add(1);
        id
    }

    fn add_shape(&mut self, shape: &Shape, matrix: DMat4, material: u32, origin: Option<Span>) {
        let object = self.next_object();
        match origin {
            Some(span) => self.out.origins.directive(object, span),
            None => self.out.origins.unknown_from(object),
        }
        let body = match shape {
            Shape::Polygon { vertices, normals } => {
                place_polygon(vertices, normals.as_deref(), matrix, material).map(Body::Polygon)
            }
            _ => Solid::from_shape(shape, matrix, material).map(Body::Solid),
        };
        match body {
            Some(body) => self.out.shapes.push(Analytic { body, object }),
            None => self.out.degenerate_shapes += 1,
        }
    }

    /// Adds `node` as a CSG operand. Thin parts (triangles, polygons, open
    /// cones) have no inside to classify: they are no operand at all, and
    /// are handed back in `plain` to be rendered as ordinary primitives.
    fn csg_operand(
        &mut self,
        csg: &mut Csg,
        node: &'a Node,
        matrix: DMat4,
        flip: bool,
        depth: usize,
        plain: &mut Vec<(&'a Node, DMat4)>,
    ) -> Result<Operand, Diagnostic> {
        if depth > MAX_CSG_DEPTH {
            return Err(Diagnostic::file_error(
                &self.scene_path(),
                format!("CSG operations nest deeper than {MAX_CSG_DEPTH} levels"),
            ));
        }
        // Chains of one-child groups only compose matrices.
        let (mut node, mut matrix) = (node, matrix);
        while let Node::Group {
            transform,
            children,
        } = node
        {
            if children.len() != 1 {
                break;
            }
            matrix *= self.group_matrix(transform)?;
            node = &children[0];
        }
        let (op, children): (CsgOp, Vec<(&'a Node, DMat4)>) = match node {
            Node::Shape {
                shape, material, ..
            } => {
                if !shape.is_closed() {
                    plain.push((node, matrix));
                    return Ok(Operand::Thin);
                }
                let Some(solid) = Solid::from_shape(shape, matrix, *material) else {
                    self.out.degenerate_shapes += 1;
                    return Ok(Operand::Empty);
                };
                csg.leaves.push(Leaf { solid, flip });
                csg.nodes.push(CsgNode::Leaf((csg.leaves.len() - 1) as u32));
                return Ok(Operand::Volume((csg.nodes.len() - 1) as u32));
            }
            Node::Triangles { .. } => {
                plain.push((node, matrix));
                return Ok(Operand::Thin);
            }
            Node::Group {
                transform,
                children,
            } => {
                let m = matrix * self.group_matrix(transform)?;
                (CsgOp::Union, children.iter().map(|c| (c, m)).collect())
            }
            Node::Instance(id) => match self.scene.subscenes.get(*id as usize) {
                Some(sub) => (CsgOp::Union, vec![(&sub.root, matrix)]),
                None => return Ok(Operand::Empty),
            },
            Node::Csg { op, children } => (*op, children.iter().map(|c| (c, matrix)).collect()),
        };
        let mut operands = Vec::with_capacity(children.len());
        let mut seen = 0;
        let mut empty = false;
        for (child, m) in children {
            let subtracted = op == CsgOp::Difference && seen > 0;
            match self.csg_operand(csg, child, m, flip ^ subtracted, depth + 1, plain)? {
                Operand::Thin => continue,
                Operand::Volume(i) => operands.push(i),
                // An empty operand empties an intersection, or a difference
                // when it is the first one; elsewhere it changes nothing.
                Operand::Empty
                    if op == CsgOp::Intersection || op == CsgOp::Difference && seen == 0 =>
                {
                    return Ok(Operand::Empty)
                }
                Operand::Empty => empty = true,
            }
            seen += 1;
        }
        match operands.len() {
            0 if empty => Ok(Operand::Empty),
            0 => Ok(Operand::Thin),
            1 => Ok(Operand::Volume(operands[0])),
            n => {
                let first = csg.operands.len() as u32;
                csg.operands.extend_from_slice(&operands);
                csg.nodes.push(CsgNode::Op {
                    op,
                    first,
                    count: n as u32,
                });
                Ok(Operand::Volume((csg.nodes.len() - 1) as u32))
            }
        }
    }

    /// Places the triangles' vertices in world space (each used vertex once
    /// per placement) and appends the index triples. A placement that
    /// could use every vertex of its mesh (a mesh file, a `.ray` vertex
    /// pool of its own) takes the mesh's numbering whole, in parallel.
    /// Otherwise the vertices are numbered in the order the triangles first
    /// use them, by one serial pass over the indices, and transformed in
    /// parallel afterwards. Either way a placement adds at most three
    /// vertices per triangle.
    fn add_triangles(
        &mut self,
        mesh_id: u32,
        tris: &[Tri],
        origins: &[Span],
        matrix: DMat4,
    ) -> Result<(), Diagnostic> {
        let Some(mesh) = self.scene.meshes.get(mesh_id as usize) else {
            return Err(Diagnostic::file_error(
                &self.scene_path(),
                format!("triangles refer to vertex pool #{mesh_id}, which does not exist"),
            ));
        };
        let normal_matrix = NormalMatrix::new(matrix);
        self.reserve_for(mesh, tris.len());
        // Readers give every triangle its directive, or none (mesh files).
        let directives = origins.len() == tris.len();
        if !directives && !tris.is_empty() {
            self.out.origins.faces_from(self.out.objects);
        }
        // Triangle `k` is object `objects + k`, whether placed or left out.
        let objects = self.out.objects;
        let object = |k: usize| objects.saturating_add(u32::try_from(k).unwrap_or(u32::MAX));
        if directives {
            for (k, &origin) in origins.iter().enumerate() {
                self.out.origins.directive(object(k), origin);
            }
        }
        self.out.objects = object(tris.len());
        let Some(nm) = normal_matrix else {
            return Ok(());
        };
        let first = self.out.tris.positions.len();
        let vertices = mesh.positions.len();
        let whole = vertices <= tris.len().saturating_mul(3)
            && (tris.par_iter()).all(|t| t.v.iter().all(|&v| (v as usize) < vertices));
        if whole {
            let at = first as u32;
            self.out.tris.extend(
                tris.par_iter().map(|t| t.v.map(|v| at + v)),
                tris.iter()
                    .enumerate()
                    .map(|(k, t)| (t.material, object(k))),
            );
            place_vertices(&mut self.out.tris, mesh, vertices, |i| i, matrix, &nm);
            return Ok(());
        }
        self.remap.clear();
        self.remap.resize(vertices, u32::MAX);
        // The mesh vertex of each world vertex this placement adds.
        let mut placed: Vec<u32> = Vec::new();
        for (k, tri) in tris.iter().enumerate() {
            if !tri.v.iter().all(|&v| (v as usize) < vertices) {
                continue;
            }
            let idx = tri.v.map(|v| {
                let index = &mut self.remap[v as usize];
                if *index == u32::MAX {
                    *index = (first + placed.len()) as u32;
                    placed.push(v);
                }
                *index
            });
            self.out.tris.push(idx, tri.material, object(k));
        }
        let count = placed.len();
        place_vertices(
            &mut self.out.tris,
            mesh,
            count,
            |i| placed[i] as usize,
            matrix,
            &nm,
        );
        Ok(())
    }

    /// Room for `tris` more triangles of `mesh` and the vertices they can
    /// place, so the arrays are not copied again and again as they grow.
    fn reserve_for(&mut self, mesh: &Mesh, tris: usize) {
        let set = &mut self.out.tris;
        reserve(&mut set.indices, tris);
        let vertices = mesh.positions.len().min(tris.saturating_mul(3));
        reserve(&mut set.positions, vertices);
        if !mesh.normals.is_empty() {
            reserve(&mut set.normals, vertices);
        }
        if !mesh.uvs.is_empty() {
            reserve(&mut set.uvs, vertices);
        }
    }
}

/// Room for `extra` more items; the first room of a vector on huge pages
/// (see `huge_page_vec`): a million-triangle mesh's corner indices and
/// positions are 24 MB of fresh memory, whose 4 KiB page faults took most
/// of their writing time.
fn reserve<T>(v: &mut Vec<T>, extra: usize) {
    if v.capacity() == 0 {
        *v = huge_page_vec(extra);
    } else {
        v.reserve(extra);
    }
}

/// Appends the world-space positions of `count` vertices of `mesh`,
/// `vertex(0)`, `vertex(1)`, … (and their normals and uvs when the mesh has
/// them; a mesh placed after ones without gives the earlier vertices zero
/// normals and uvs first).
fn place_vertices(
    set: &mut TriangleSet,
    mesh: &Mesh,
    count: usize,
    vertex: impl Fn(usize) -> usize + Sync,
    matrix: DMat4,
    nm: &NormalMatrix,
) {
    if count == 0 {
        return;
    }
    let first = set.positions.len();
    let vertex = &vertex;
    let vertices = (0..count)
        .into_par_iter()
        .with_min_len(PARALLEL_VERTICES)
        .map(vertex);
    set.positions.par_extend(vertices.clone().map(|v| {
        matrix
            .transform_point3(mesh.positions[v].as_dvec3())
            .as_vec3()
    }));
    if !mesh.normals.is_empty() {
        set.normals.resize(first, Vec3::ZERO);
        set.normals.par_extend(
            (vertices.clone())
                .map(|v| nm.apply(mesh.normals.get(v).copied().unwrap_or(Vec3::ZERO))),
        );
    }
    if !mesh.uvs.is_empty() {
        set.uvs.resize(first, Vec2::ZERO);
        set.uvs
            .par_extend(vertices.map(|v| mesh.uvs.get(v).copied().unwrap_or(Vec2::ZERO)));
    }
}

/// Vertices per parallel task when placing a mesh: small meshes stay on
/// the calling thread.
const PARALLEL_VERTICES: usize = 1 << 14;

/// Takes vertex normals to world space: the inverse transpose divided by
/// the (signed) cube root of its determinant. Without that factor the
/// interpolated normals would point the same way (SPEC 2 normalises after
/// interpolating), but a zero vertex normal is replaced at hit time by the
/// unit world `ng`; with the factor, that stand-in is exactly the
/// object-space unit `ng` transformed, for any similarity transform
/// (including mirrors), so the interpolation weights match the SPEC.
struct NormalMatrix {
    m: DMat3,
}

impl NormalMatrix {
    fn new(matrix: DMat4) -> Option<NormalMatrix> {
        let linear = DMat3::from_mat4(matrix);
        let det = linear.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let it = linear.inverse().transpose();
        let scale = it.determinant().cbrt();
        Some(NormalMatrix {
            m: it * (1.0 / scale),
        })
    }

    fn apply(&self, n: Vec3) -> Vec3 {
        self.apply64(n.as_dvec3()).as_vec3()
    }

    fn apply64(&self, n: glam::DVec3) -> glam::DVec3 {
        self.m * n
    }
}

/// A polygon's vertices in world space, its `pp` normals through the
/// normal matrix.
fn place_polygon(
    vertices: &[glam::DVec3],
    normals: Option<&[glam::DVec3]>,
    matrix: DMat4,
    material: u32,
) -> Option<Polygon> {
    let world: Vec<glam::DVec3> = vertices
        .iter()
        .map(|v| matrix.transform_point3(*v))
        .collect();
    let nm = NormalMatrix::new(matrix)?;
    let normals = normals.map(|ns| ns.iter().map(|n| nm.apply64(*n)).collect());
    Polygon::new(&world, normals, material)
}

fn push_children<'a>(
    stack: &mut Vec<Task<'a>>,
    children: &'a [Node],
    matrix: DMat4,
    instance: u32,
) {
    for child in children.iter().rev() {
        stack.push(Task {
            node: child,
            matrix,
            instance,
        });
    }
}

fn cycle_error(path: &Path) -> Diagnostic {
    Diagnostic::file_error(
        path,
        "ray-file instance includes itself (directly or through other instances)",
    )
    .with_note("an instance cycle would expand forever; remove the instance that closes the loop")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Format;

    fn tri(v: [u32; 3], material: u32) -> Tri {
        Tri { v, material }
    }

    /// A pool of six vertices (the third with a normal) placed twice:
    /// whole by two triangles, moved up by 10 in x, then by one triangle
    /// and one whose vertex 9 is out of range, which numbers the vertices
    /// it uses in the order it uses them.
    #[test]
    fn placements_take_the_mesh_whole_or_number_vertices_by_first_use() {
        let mut scene = Scene::new(Format::RayC);
        let positions: Vec<Vec3> = (0..6).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        let mut normals = vec![Vec3::ZERO; 6];
        normals[2] = Vec3::Z;
        let mesh = scene.add_mesh(Mesh {
            positions,
            normals,
            ..Mesh::default()
        });
        let whole = Node::Group {
            transform: Transform::Static(DMat4::from_translation(glam::DVec3::X * 10.0)),
            children: vec![Node::Triangles {
                origins: Vec::new(),
                mesh,
                tris: vec![tri([0, 1, 2], 1), tri([5, 4, 3], 2)],
            }],
        };
        let used = Node::Triangles {
            origins: Vec::new(),
            mesh,
            tris: vec![tri([4, 2, 5], 1), tri([3, 4, 9], 2)],
        };
        scene.root = Node::group(vec![whole, used]);
        let flat = flatten(&scene, 0.0).expect("flattens");
        let set = &flat.tris;
        let x: Vec<f32> = set.positions.iter().map(|p| p.x).collect();
        assert_eq!(x, [10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 4.0, 2.0, 5.0]);
        // The triangle with vertex 9 is left out but keeps its object number.
        assert_eq!(set.indices, [[0, 1, 2], [5, 4, 3], [6, 7, 8]]);
        assert_eq!(set.normals.len(), 9);
        assert_eq!((set.normals[2], set.normals[7]), (Vec3::Z, Vec3::Z));
        let ids: Vec<(u32, u32)> = (0..3).map(|t| (set.material(t), set.object(t))).collect();
        assert_eq!(ids, [(1, 0), (2, 1), (1, 2)]);
        assert_eq!(flat.objects, 4);
    }
}
