//! PLY (ASCII, binary little- and big-endian): the `vertex` element's
//! position, optional normal and texture coordinate, and the `face`
//! element's index list, fanned into triangles. Every other property and
//! element is skipped.
//!
//! A focused reader rather than `ply-rs`, which builds a map of strings per
//! element and is several times too slow for the 100 MB/s target. Counts in
//! the header are checked against the bytes that follow before anything is
//! allocated from them.

mod data;
mod header;

use super::builder::mesh_material::default_mesh_material;
use super::toolkit::degenerate::triangle_is_degenerate;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{Mesh, Node, Tri};
use data::{Ascii, BigEndian, Binary, DataError, LittleEndian, Source};
use glam::{Vec2, Vec3};
use header::{Element, Encoding, Header, PropertyType, Scalar};

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part, Diagnostic> {
    let _ = role; // mesh files carry no camera or lights
    let bytes = ctx.bytes(file);
    let (header, warnings) = header::parse(&bytes, file)?;
    for (span, msg) in warnings {
        ctx.warn(span, msg);
    }
    let data = &bytes[header.data_start.min(bytes.len())..];
    let base = header.data_start;
    let loaded = match header.encoding {
        Encoding::Ascii => read_body(Ascii::new(data), &header, file, base),
        Encoding::BinaryLittleEndian => {
            read_body(Binary::<LittleEndian>::new(data), &header, file, base)
        }
        Encoding::BinaryBigEndian => read_body(Binary::<BigEndian>::new(data), &header, file, base),
    }?;
    for (span, msg) in loaded.warnings {
        ctx.warn(span, msg);
    }
    if loaded.tris.is_empty() {
        return Ok(Part::default());
    }
    let material = ctx.scene.add_material(default_mesh_material());
    let mut tris = loaded.tris;
    for t in &mut tris {
        t.material = material;
    }
    let mesh = ctx.scene.add_mesh(loaded.mesh);
    Ok(Part {
        shapes: vec![Node::Triangles {
            mesh,
            tris,
            origins: Vec::new(),
        }],
        ..Part::default()
    })
}

/// What the body held: the mesh, its triangles (material still unset) and
/// warnings.
struct Body {
    mesh: Mesh,
    tris: Vec<Tri>,
    warnings: Vec<(Span, String)>,
}

/// Where each `vertex` property goes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Slot {
    Position(usize),
    Normal(usize),
    Uv(usize),
    Skip,
}

struct VertexLayout {
    slots: Vec<Slot>,
    normals: bool,
    uvs: bool,
}

fn vertex_layout(element: &Element) -> Result<VertexLayout, Diagnostic> {
    let find = |names: [&str; 3]| names.map(|n| element.property(n));
    let position = find(["x", "y", "z"]);
    if position.iter().any(Option::is_none) {
        return Err(Diagnostic::error(
            element.span,
            "the `vertex` element needs `x`, `y` and `z` properties",
        ));
    }
    let normal = find(["nx", "ny", "nz"]);
    let normals = normal.iter().all(Option::is_some);
    let uv = [
        ["u", "v"],
        ["s", "t"],
        ["texture_u", "texture_v"],
        ["texture_s", "texture_t"],
    ]
    .into_iter()
    .map(|[a, b]| [element.property(a), element.property(b)])
    .find(|p| p.iter().all(Option::is_some));
    let mut slots = vec![Slot::Skip; element.properties.len()];
    for (i, p) in position.iter().enumerate() {
        slots[p.unwrap_or(0)] = Slot::Position(i);
    }
    if normals {
        for (i, p) in normal.iter().enumerate() {
            slots[p.unwrap_or(0)] = Slot::Normal(i);
        }
    }
    if let Some(uv) = uv {
        for (i, p) in uv.iter().enumerate() {
            slots[p.unwrap_or(0)] = Slot::Uv(i);
        }
    }
    for (slot, p) in slots.iter().zip(&element.properties) {
        if *slot != Slot::Skip && !matches!(p.ty, PropertyType::Scalar(_)) {
            return Err(Diagnostic::error(
                p.span,
                format!("vertex property `{}` must be a scalar, not a list", p.name),
            ));
        }
    }
    Ok(VertexLayout {
        slots,
        normals,
        uvs: uv.is_some(),
    })
}

/// The face element's index list: `vertex_indices` or `vertex_index`.
fn face_list(element: &Element) -> Result<(usize, Scalar, Scalar), Diagnostic> {
    let i = element
        .property("vertex_indices")
        .or_else(|| element.property("vertex_index"))
        .ok_or_else(|| {
            Diagnostic::error(
                element.span,
                "the `face` element has no `vertex_indices` (or `vertex_index`) list",
            )
        })?;
    let p = &element.properties[i];
    match p.ty {
        PropertyType::List { count, item } if item.is_integer() => Ok((i, count, item)),
        _ => Err(Diagnostic::error(
            p.span,
            format!("`{}` must be a list of integers", p.name),
        )),
    }
}

struct BodyReader<'h, S> {
    src: S,
    header: &'h Header,
    file: FileId,
    /// Offset of the data in the file (spans are file offsets).
    base: usize,
    vertex_count: usize,
    body: Body,
    vertices_read: bool,
    /// Dropped zero-area triangles: count and where the first one's face ends.
    degenerate: Option<(usize, Span)>,
    /// Faces with fewer than three corners: count and the first one.
    short_faces: Option<(usize, Span)>,
    /// Vertices with a coordinate that is not a finite 32-bit number:
    /// count, the first one's index and span.
    nonfinite: Option<(usize, u64, Span)>,
}

fn read_body<S: Source>(
    src: S,
    header: &Header,
    file: FileId,
    base: usize,
) -> Result<Body, Diagnostic> {
    let vertex = header.elements.iter().find(|e| e.name == "vertex");
    let vertex_count = vertex.map_or(0, |e| e.count);
    let mut r = BodyReader {
        src,
        header,
        file,
        base,
        vertex_count: usize::try_from(vertex_count).unwrap_or(usize::MAX),
        body: Body {
            mesh: Mesh::default(),
            tris: Vec::new(),
            warnings: Vec::new(),
        },
        vertices_read: false,
        degenerate: None,
        short_faces: None,
        nonfinite: None,
    };
    let mut seen_vertex = false;
    let mut seen_face = false;
    for element in &header.elements {
        r.check_room(element)?;
        match element.name.as_str() {
            "vertex" if !seen_vertex => {
                seen_vertex = true;
                r.vertices(element)?;
            }
            "face" if !seen_face => {
                seen_face = true;
                r.faces(element)?;
            }
            _ => r.skip_element(element)?,
        }
    }
    r.finish()
}

impl<S: Source> BodyReader<'_, S> {
    fn span(&self, start: usize, end: usize) -> Span {
        Span::new(self.file, self.base + start, self.base + end)
    }

    /// Refuses a count the remaining bytes cannot hold, before allocating.
    fn check_room(&self, element: &Element) -> Result<(), Diagnostic> {
        let remaining = self.src.remaining() as u128;
        let count = element.count as u128;
        let needed = if S::BINARY {
            count * element.min_binary_bytes() as u128
        } else {
            // Each value is at least one character and one separator.
            (count * element.properties.len() as u128 * 2).saturating_sub(1)
        };
        if needed > remaining {
            let at = self.src.offset();
            return Err(Diagnostic::error(
                self.span(at, at),
                format!(
                    "the header declares {} `{}` elements, which need at least {needed} bytes, but only {remaining} bytes of data are left",
                    element.count, element.name
                ),
            )
            .with_note("the file is truncated or its header is wrong"));
        }
        Ok(())
    }

    fn data_error(
        &self,
        e: DataError,
        element: &Element,
        index: u64,
        property: usize,
    ) -> Diagnostic {
        let name = &element.properties[property.min(element.properties.len() - 1)].name;
        let what = format!("property `{name}` of `{}` {index}", element.name);
        match e {
            DataError::End(at) => Diagnostic::error(
                self.span(at, at),
                format!(
                    "the data ends inside {what} (the header declares {} `{}` elements)",
                    element.count, element.name
                ),
            ),
            DataError::Bad { start, end } => Diagnostic::error(
                self.span(start, end),
                format!("expected a number for {what}"),
            ),
            DataError::NotCount { start, end } => Diagnostic::error(
                self.span(start, end),
                format!("bad list length for {what}: expected a count ≥ 0"),
            ),
        }
    }

    fn vertices(&mut self, element: &Element) -> Result<(), Diagnostic> {
        let layout = vertex_layout(element)?;
        let n = self.vertex_count;
        let mesh = &mut self.body.mesh;
        mesh.positions.reserve_exact(n);
        if layout.normals {
            mesh.normals.reserve_exact(n);
        }
        if layout.uvs {
            mesh.uvs.reserve_exact(n);
        }
        let mut values = [0f32; 8];
        for index in 0..element.count {
            self.src.skip_blanks();
            let start = self.src.offset();
            for (k, (slot, p)) in layout.slots.iter().zip(&element.properties).enumerate() {
                let value = match p.ty {
                    PropertyType::Scalar(s) => self.src.value(s),
                    PropertyType::List { count, item } => {
                        self.src.skip_list(count, item).map(|_| 0.0)
                    }
                };
                let value = value.map_err(|e| self.data_error(e, element, index, k))? as f32;
                match *slot {
                    Slot::Position(i) => values[i] = value,
                    Slot::Normal(i) => values[3 + i] = value,
                    Slot::Uv(i) => values[6 + i] = value,
                    Slot::Skip => {}
                }
            }
            let position = Vec3::new(values[0], values[1], values[2]);
            if !position.is_finite() {
                let span = self.span(start, self.src.offset());
                self.nonfinite.get_or_insert((0, index, span)).0 += 1;
            }
            let mesh = &mut self.body.mesh;
            mesh.positions.push(position);
            if layout.normals {
                mesh.normals
                    .push(Vec3::new(values[3], values[4], values[5]));
            }
            if layout.uvs {
                mesh.uvs.push(Vec2::new(values[6], values[7]));
            }
        }
        self.vertices_read = true;
        Ok(())
    }

    fn faces(&mut self, element: &Element) -> Result<(), Diagnostic> {
        let (list, count_ty, item_ty) = face_list(element)?;
        // A face that makes a triangle takes its count and three indices.
        let per_triangle = if S::BINARY {
            count_ty.size() + 3 * item_ty.size()
        } else {
            8
        };
        let bound = self.src.remaining() / per_triangle + 1;
        self.body.tris.reserve_exact(
            usize::try_from(element.count)
                .unwrap_or(usize::MAX)
                .min(bound),
        );
        let mut corners: Vec<u32> = Vec::new();
        for index in 0..element.count {
            for (k, p) in element.properties.iter().enumerate() {
                let read = if k == list {
                    self.face_indices(count_ty, item_ty, &mut corners)
                } else {
                    match p.ty {
                        PropertyType::Scalar(s) => self.src.value(s).map(|_| ()),
                        PropertyType::List { count, item } => self.src.skip_list(count, item),
                    }
                    .map_err(FaceError::Data)
                };
                read.map_err(|e| match e {
                    FaceError::Data(e) => self.data_error(e, element, index, k),
                    FaceError::Range { start, end, value } => Diagnostic::error(
                        self.span(start, end),
                        format!(
                            "face {index}: vertex index {value} is out of range (the file has {} vertices)",
                            self.vertex_count
                        ),
                    ),
                })?;
            }
            self.fan(&corners);
        }
        Ok(())
    }

    /// Reads one index list into `corners`, checking every index.
    fn face_indices(
        &mut self,
        count_ty: Scalar,
        item_ty: Scalar,
        corners: &mut Vec<u32>,
    ) -> Result<(), FaceError> {
        let n = self.src.count(count_ty)?;
        corners.clear();
        for _ in 0..n {
            let start = self.src.offset();
            let value = self.src.value(item_ty)?;
            // A whole number: the header admits only integer index lists.
            // (A test of that with `fract`, a library call on x86-64's
            // baseline, took a million triangles' 3.9 million indices about
            // 12 ms.)
            if !(value >= 0.0 && value < self.vertex_count as f64) {
                let end = self.src.offset();
                return Err(FaceError::Range { start, end, value });
            }
            corners.push(value as u32);
        }
        Ok(())
    }

    /// Fans a polygon from its first corner; drops zero-area triangles.
    fn fan(&mut self, corners: &[u32]) {
        let at = self.src.offset();
        if corners.len() < 3 {
            let span = self.span(at, at);
            self.short_faces.get_or_insert((0, span)).0 += 1;
            return;
        }
        for i in 1..corners.len() - 1 {
            let v = [corners[0], corners[i], corners[i + 1]];
            if self.vertices_read {
                let p = &self.body.mesh.positions;
                let [a, b, c] = v.map(|k| p[k as usize]);
                if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                    // Reported with the vertex.
                    continue;
                }
                if triangle_is_degenerate(a, b, c) {
                    let span = self.span(at, at);
                    self.degenerate.get_or_insert((0, span)).0 += 1;
                    continue;
                }
            }
            self.body.tris.push(Tri { v, material: 0 });
        }
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), Diagnostic> {
        if let Some(size) = element.fixed_binary_bytes() {
            if let Some(skipped) = self.src.skip_fixed_records(element.count, size) {
                return skipped.map_err(|e| self.data_error(e, element, 0, 0));
            }
        }
        for index in 0..element.count {
            for (k, p) in element.properties.iter().enumerate() {
                let read = match p.ty {
                    PropertyType::Scalar(s) => self.src.value(s).map(|_| ()),
                    PropertyType::List { count, item } => self.src.skip_list(count, item),
                };
                read.map_err(|e| self.data_error(e, element, index, k))?;
            }
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Body, Diagnostic> {
        if !self.vertices_read {
            // Faces came first: check their areas now that positions exist.
            self.drop_degenerate_late();
        }
        if let Some((count, span)) = self.degenerate {
            self.body.warnings.push((
                span,
                format!("dropped {count} degenerate (zero-area) triangle(s); the first ends here"),
            ));
        }
        if let Some((count, index, span)) = self.nonfinite {
            self.body.warnings.push((
                span,
                format!(
                    "vertex {index} has a coordinate that is not a finite number (NaN, infinite, or beyond 3.4e38); {count} such vertex(es), the triangles that use them are dropped"
                ),
            ));
        }
        if let Some((count, span)) = self.short_faces {
            self.body.warnings.push((
                span,
                format!("skipped {count} face(s) with fewer than 3 vertices; the first ends here"),
            ));
        }
        let trailing = self.src.trailing();
        if trailing > 0 {
            let at = self.src.offset();
            self.body.warnings.push((
                self.span(at, at + 1),
                format!("{trailing} bytes after the last element are ignored"),
            ));
        }
        let tris = &mut self.body.tris;
        if tris.capacity() > tris.len() + tris.len() / 4 {
            tris.shrink_to_fit();
        }
        Ok(self.body)
    }

    fn drop_degenerate_late(&mut self) {
        let p = &self.body.mesh.positions;
        let corners = |t: &Tri| {
            t.v.map(|k| p.get(k as usize).copied().unwrap_or(Vec3::ZERO))
        };
        // Those with a non-finite corner are reported with the vertex.
        self.body
            .tris
            .retain(|t| corners(t).iter().all(|c| c.is_finite()));
        let before = self.body.tris.len();
        self.body.tris.retain(|t| {
            let [a, b, c] = corners(t);
            !triangle_is_degenerate(a, b, c)
        });
        let dropped = before - self.body.tris.len();
        if dropped > 0 {
            let face = self.header.elements.iter().find(|e| e.name == "face");
            let span = face.map_or(self.span(0, 0), |e| e.span);
            self.degenerate = Some((dropped, span));
        }
    }
}

enum FaceError {
    Data(DataError),
    Range {
        start: usize,
        end: usize,
        value: f64,
    },
}

impl From<DataError> for FaceError {
    fn from(e: DataError) -> FaceError {
        FaceError::Data(e)
    }
}

#[cfg(test)]
mod tests {
    use crate::reader::{load_source, Loaded};
    use crate::scene::{Node, Scene, Tri};
    use glam::{Vec2, Vec3};
    use std::path::Path;

    fn load(bytes: Vec<u8>) -> Loaded {
        load_source(
            Path::new("/tmp/prism-test/t.ply"),
            bytes,
            &Default::default(),
        )
    }

    fn scene(bytes: Vec<u8>) -> Scene {
        let l = load(bytes);
        match l.result {
            Ok(s) => s,
            Err(e) => panic!("{}", l.sources.render(&e)),
        }
    }

    fn tris(s: &Scene) -> Vec<Tri> {
        match &s.root {
            Node::Group { children, .. } => match &children[..] {
                [Node::Triangles { tris, .. }] => tris.clone(),
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        }
    }

    const VERTICES: [[f32; 7]; 5] = [
        // x y z confidence nx ny nz
        [0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.8, 0.0, 0.6, 0.8],
        [1.0, 1.0, 0.0, 0.7, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 0.6, 0.0, 0.0, 1.0],
        [0.5, 0.5, -1.5, 0.5, 1.0, 0.0, 0.0],
    ];
    const FACES: [&[i32]; 2] = [&[0, 1, 2, 3], &[0, 4, 1]];

    const HEADER: &str = "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
        property float confidence\nproperty float nx\nproperty float ny\nproperty float nz\n\
        property uchar intensity\nelement edge 2\nproperty int vertex1\nproperty int vertex2\n\
        element face 2\nproperty uchar flags\nproperty list uchar int vertex_indices\nend_header\n";

    /// The same mesh in each encoding, with properties and an element to skip.
    fn test_file(format: &str) -> Vec<u8> {
        let mut out = format!("ply\nformat {format} 1.0\ncomment test\n{HEADER}").into_bytes();
        let big = format == "binary_big_endian";
        let f32b = |v: f32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let i32b = |v: i32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        if format == "ascii" {
            for v in VERTICES {
                let nums: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                out.extend(format!("{} 7\n", nums.join(" ")).bytes());
            }
            out.extend(b"0 1\n1 2\n");
            for f in FACES {
                let idx: Vec<String> = f.iter().map(|i| i.to_string()).collect();
                out.extend(format!("9 {} {}\n", f.len(), idx.join(" ")).bytes());
            }
        } else {
            for v in VERTICES {
                v.iter().for_each(|&x| out.extend(f32b(x)));
                out.push(7);
            }
            [0, 1, 1, 2].iter().for_each(|&i| out.extend(i32b(i)));
            for f in FACES {
                out.extend([9, f.len() as u8]);
                f.iter().for_each(|&i| out.extend(i32b(i)));
            }
        }
        out
    }

    #[test]
    fn ascii_and_both_binary_orders_give_the_same_mesh() {
        let scenes =
            ["ascii", "binary_little_endian", "binary_big_endian"].map(|f| scene(test_file(f)));
        for s in &scenes {
            let m = &s.meshes[0];
            let positions: Vec<Vec3> = VERTICES
                .iter()
                .map(|v| Vec3::new(v[0], v[1], v[2]))
                .collect();
            let normals: Vec<Vec3> = VERTICES
                .iter()
                .map(|v| Vec3::new(v[4], v[5], v[6]))
                .collect();
            assert_eq!(m.positions, positions);
            assert_eq!(m.normals, normals);
            assert!(m.uvs.is_empty());
            let v: Vec<[u32; 3]> = tris(s).iter().map(|t| t.v).collect();
            assert_eq!(v, [[0, 1, 2], [0, 2, 3], [0, 4, 1]]);
            let material = &s.materials[tris(s)[0].material as usize];
            assert_eq!(material.diffuse, Vec3::splat(0.8));
        }
    }

    #[test]
    fn texture_coordinates_and_other_types() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
            property double z\nproperty float s\nproperty float t\nelement face 1\n\
            property list int uint vertex_index\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 2 1 0\n";
        let s = scene(text.into());
        assert_eq!(s.meshes[0].uvs, [Vec2::ZERO, Vec2::X, Vec2::Y]);
        assert_eq!(tris(&s)[0].v, [2, 1, 0]);
    }

    fn error(bytes: Vec<u8>) -> (String, usize) {
        let l = load(bytes);
        let e = l.result.expect_err("an error");
        (e.message, e.span.map_or(0, |s| s.start as usize))
    }

    #[test]
    fn bad_headers_are_errors() {
        let cases = [
            (
                "ply\nformat binary 1.0\nend_header\n",
                "unknown PLY format `binary`",
            ),
            (
                "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                "`property` before any `element` line",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex many\nend_header\n",
                "element `vertex`: expected a count, found `many`",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n",
                "unknown PLY property type `real`",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n",
                "PLY header has no `end_header` line",
            ),
            (
                "ply\nelement vertex 0\nend_header\n",
                "PLY header has no `format` line",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
                "the `vertex` element needs `x`, `y` and `z` properties",
            ),
            (
                "ply\nformat ascii 1.0\nelement face 1\nproperty int x\nend_header\n1\n",
                "the `face` element has no `vertex_indices`",
            ),
            (
                "ply\nformat ascii 1.0\nbogus line\nend_header\n",
                "unknown PLY header line `bogus`",
            ),
        ];
        for (text, message) in cases {
            let (m, _) = error(text.into());
            assert!(m.starts_with(message), "{text:?}: {m}");
        }
    }

    #[test]
    fn huge_counts_fail_before_allocating() {
        let mut f =
            b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n\
            property float y\nproperty float z\nend_header\n"
                .to_vec();
        f.resize(1024, 0);
        let start = std::time::Instant::now();
        let (m, _) = error(f);
        assert!(
            m.starts_with("the header declares 4000000000 `vertex` elements"),
            "{m}"
        );
        assert!(start.elapsed().as_millis() < 100);
        let ascii = "ply\nformat ascii 1.0\nelement vertex 3000000000\nproperty float x\nproperty float y\n\
            property float z\nend_header\n0 0 0\n";
        assert!(error(ascii.into())
            .0
            .starts_with("the header declares 3000000000"));
    }

    #[test]
    fn truncated_data_and_bad_indices_have_offsets() {
        let full = test_file("binary_little_endian");
        let (m, at) = error(full[..full.len() - 3].to_vec());
        assert!(
            m.starts_with("the data ends inside property `vertex_indices` of `face` 1"),
            "{m}"
        );
        assert_eq!(at, full.len() - 3);
        // Face 1's second index (4) becomes 5: out of range.
        let mut bad = full.clone();
        let at5 = bad.len() - 8;
        bad[at5] = 5;
        let (m, at) = error(bad);
        assert_eq!(
            m,
            "face 1: vertex index 5 is out of range (the file has 5 vertices)"
        );
        assert_eq!(at, at5);
        let ascii = test_file("ascii");
        let text = String::from_utf8(ascii)
            .unwrap()
            .replace("9 3 0 4 1", "9 3 0 x 1");
        let (m, at) = error(text.clone().into());
        assert!(
            m.starts_with("expected a number for property `vertex_indices` of `face` 1"),
            "{m}"
        );
        assert_eq!(at, text.find("x 1").unwrap());
    }

    /// Index lists are integers (a float list is refused by the header);
    /// negative indices and those past the vertices are out of range.
    #[test]
    fn indices_must_be_integers_in_range() {
        let with = |ty: &str, face: &str| {
            format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nelement face 1\nproperty list uchar {ty} vertex_indices\n\
                 end_header\n0 0 0\n1 0 0\n0 1 0\n{face}\n"
            )
        };
        assert_eq!(
            load(with("int", "3 0 1 2").into())
                .result
                .unwrap()
                .meshes
                .len(),
            1
        );
        let (m, _) = error(with("float", "3 0 1 2").into());
        assert_eq!(m, "`vertex_indices` must be a list of integers");
        for (face, value) in [("3 0 -1 2", "-1"), ("3 0 3 2", "3")] {
            let (m, _) = error(with("int", face).into());
            let expected =
                format!("face 0: vertex index {value} is out of range (the file has 3 vertices)");
            assert_eq!(m, expected, "{face}");
        }
    }

    #[test]
    fn degenerate_and_short_faces_warn() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nelement face 3\nproperty list uchar int vertex_indices\nend_header\n\
            0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n2 0 1\n3 2 1 0\n";
        let l = load(text.into());
        let w: Vec<&str> = l.diagnostics.iter().map(|d| d.message.as_str()).collect();
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].starts_with("dropped 2 degenerate"), "{w:?}");
        assert!(
            w[1].starts_with("skipped 1 face(s) with fewer than 3 vertices"),
            "{w:?}"
        );
        assert!(l.result.unwrap().meshes.is_empty());
    }

    #[test]
    fn every_truncation_and_byte_flip_is_handled_without_panic() {
        for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let full = test_file(format);
            for len in 0..full.len() {
                let _ = load(full[..len].to_vec());
            }
            for at in 0..full.len() {
                let mut bad = full.clone();
                bad[at] ^= 0xa5;
                let _ = load(bad);
            }
        }
    }
}
