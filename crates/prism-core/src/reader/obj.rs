//! Wavefront OBJ (+MTL), parsed by `tobj` from the bytes already loaded.
//!
//! tobj triangulates polygons as a fan from their first vertex (fine for
//! the convex faces OBJ files hold) and resolves negative indices against
//! the vertices read so far. Its errors carry no position, so when it fails
//! we find the offending line ourselves (`locate`).

mod locate;

use super::builder::mesh_material::default_mesh_material;
use super::toolkit::degenerate::triangle_is_degenerate;
use super::{LoadContext, Part, Role};
use crate::diagnostics::{Diagnostic, FileId, Span};
use crate::scene::{Color, FileRole, LoadedFile, Material, MaterialId, Mesh, Node, Tri};
use glam::{Vec2, Vec3};
use std::cell::RefCell;
use std::collections::HashSet;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A `mtllib` tobj asked for, and what became of it.
struct Library {
    name: String,
    found: Option<(PathBuf, Arc<[u8]>)>,
    /// Materials it contributed (tobj appends libraries in order).
    materials: usize,
    error: Option<String>,
}

/// How tobj reads a file: one index per corner, polygons as triangle
/// fans, points and lines left out.
const TOBJ_OPTIONS: tobj::LoadOptions = tobj::LoadOptions {
    single_index: true,
    triangulate: true,
    ignore_points: true,
    ignore_lines: true,
};

pub fn read(ctx: &mut LoadContext, file: FileId, role: Role) -> Result<Part, Diagnostic> {
    let _ = role; // mesh files carry no camera or lights
    let bytes = ctx.bytes(file);
    let libraries = RefCell::new(Vec::new());
    let scan = locate::scan(&bytes, file);
    if let Some((span, message)) = scan.refused {
        return Err(Diagnostic::error(span, message));
    }
    let loaded = {
        let ctx: &LoadContext = ctx;
        // `scan` keeps the inputs known to panic inside tobj away from it;
        // should another one exist, the file is refused, not the process.
        std::panic::catch_unwind(AssertUnwindSafe(|| {
            tobj::load_obj_buf(&mut &bytes[..], &TOBJ_OPTIONS, |name| {
                load_library(ctx, file, name, &libraries)
            })
        }))
        .unwrap_or(Err(tobj::LoadError::GenericFailure))
    };
    let (models, materials) = loaded.map_err(|e| locate::tobj_error(file, &bytes, e))?;
    let materials = materials.unwrap_or_default();
    let libraries = libraries.into_inner();
    let mut table = MaterialTable::new(ctx, file, &bytes, libraries, &materials);
    let mut builder = MeshBuilder::default();
    for model in &models {
        let material = table.id(ctx, model.mesh.material_id);
        builder.add_model(ctx, file, &bytes, model, material)?;
    }
    warn_unknown_material_names(ctx, file, &bytes, &materials);
    for (span, message) in scan.warnings {
        ctx.warn(span, message);
    }
    Ok(Part {
        shapes: builder.finish(ctx, file, &bytes),
        ..Part::default()
    })
}

fn load_library(
    ctx: &LoadContext,
    file: FileId,
    name: &Path,
    out: &RefCell<Vec<Library>>,
) -> tobj::MTLLoadResult {
    let name = name.to_string_lossy().into_owned();
    let mut library = Library {
        name: name.clone(),
        found: None,
        materials: 0,
        error: None,
    };
    let result = match ctx.resolve(&name, file) {
        None => {
            library.error = Some("not found".into());
            Err(tobj::LoadError::OpenFileFailed)
        }
        Some(path) => match ctx.read_raw(&path) {
            Err(e) => {
                library.error = Some(e);
                Err(tobj::LoadError::ReadError)
            }
            Ok(data) => {
                // Checked first: tobj panics on a colour with too few numbers.
                let result = match locate::mtl_problem(&data) {
                    Some((_, _, problem)) => Err(problem),
                    None => tobj::load_mtl_buf(&mut &data[..]).map_err(|e| e.to_string()),
                };
                let result = match result {
                    Ok(loaded) => {
                        library.materials = loaded.0.len();
                        Ok(loaded)
                    }
                    Err(problem) => {
                        library.error = Some(format!("cannot be parsed: {problem}"));
                        Err(tobj::LoadError::MaterialParseError)
                    }
                };
                library.found = Some((path, data));
                result
            }
        },
    };
    out.borrow_mut().push(library);
    result
}

/// tobj's material indices -> scene material ids, added on first use.
struct MaterialTable<'m> {
    materials: &'m [tobj::Material],
    ids: Vec<Option<MaterialId>>,
    /// The library file each material comes from (for `map_Kd` paths and spans).
    origin: Vec<Option<FileId>>,
    default: Option<MaterialId>,
}

impl<'m> MaterialTable<'m> {
    /// Registers the libraries tobj read as loaded files and warns about
    /// those that were missing or broken.
    fn new(
        ctx: &mut LoadContext,
        file: FileId,
        obj: &[u8],
        libraries: Vec<Library>,
        materials: &'m [tobj::Material],
    ) -> MaterialTable<'m> {
        let mut origin = Vec::with_capacity(materials.len());
        for lib in libraries {
            let lib_file = lib.found.map(|(path, data)| {
                ctx.scene.files.push(LoadedFile {
                    path: path.clone(),
                    role: FileRole::MaterialLibrary,
                    bytes: data.len() as u64,
                });
                ctx.sources.add(path, data)
            });
            if let Some(why) = &lib.error {
                let span = match lib_file {
                    Some(f) => locate::mtl_error(&ctx.bytes(f), f),
                    None => locate::keyword_line(obj, file, "mtllib", Some(&lib.name)),
                };
                ctx.warn(
                    span,
                    format!(
                        "material library `{}` {why}; its faces use the default material",
                        lib.name
                    ),
                );
            }
            origin.extend(std::iter::repeat_n(lib_file, lib.materials));
        }
        origin.resize(materials.len(), None);
        MaterialTable {
            materials,
            ids: vec![None; materials.len()],
            origin,
            default: None,
        }
    }

    fn id(&mut self, ctx: &mut LoadContext, index: Option<usize>) -> MaterialId {
        let Some(i) = index.filter(|&i| i < self.materials.len()) else {
            return *self
                .default
                .get_or_insert_with(|| ctx.scene.add_material(default_mesh_material()));
        };
        if let Some(id) = self.ids[i] {
            return id;
        }
        let m = convert_material(ctx, &self.materials[i], self.origin[i]);
        let id = ctx.scene.add_material(m);
        self.ids[i] = Some(id);
        id
    }
}

/// MTL -> SPEC material: `Ka Kd Ks Ke` as written, `Ns` used raw,
/// transmission `Tr` or else `1 - d`, `Ni` the index, `map_Kd` the texture.
/// Fields the MTL leaves out take the default mesh material's values.
fn convert_material(ctx: &mut LoadContext, m: &tobj::Material, lib: Option<FileId>) -> Material {
    let rgb = |c: Option<[f32; 3]>| c.map(Color::from_array);
    let base = default_mesh_material();
    let diffuse = rgb(m.diffuse).unwrap_or(base.diffuse);
    let transmission = m
        .unknown_param
        .get("Tr")
        .and_then(|t| t.split_whitespace().next()?.parse::<f32>().ok())
        .or(m.dissolve.map(|d| 1.0 - d))
        .unwrap_or(0.0)
        .clamp(0.0, 1.0);
    let texture = match (&m.diffuse_texture, lib) {
        (Some(name), Some(lib)) => {
            let name = texture_file_name(name);
            let span = locate::material_line(&ctx.bytes(lib), lib, &m.name, "map_Kd");
            Some(ctx.texture(name, span, lib))
        }
        _ => None,
    };
    Material {
        name: m.name.clone(),
        emissive: rgb(m.emissive).unwrap_or(Color::ZERO),
        ambient: rgb(m.ambient).unwrap_or(diffuse * 0.2),
        diffuse,
        specular: rgb(m.specular).unwrap_or(base.specular),
        shininess: m.shininess.unwrap_or(base.shininess),
        transmission: Color::splat(transmission),
        ior: m.optical_density.unwrap_or(1.0),
        texture,
    }
}

/// `map_Kd -s 1 1 1 wood.png` names the file last, after its options.
fn texture_file_name(spec: &str) -> &str {
    if spec.starts_with('-') {
        spec.split_whitespace().last().unwrap_or(spec)
    } else {
        spec
    }
}

/// `usemtl` names no library defines: tobj gives those faces no material
/// (they get the default); say so once per name.
fn warn_unknown_material_names(
    ctx: &mut LoadContext,
    file: FileId,
    obj: &[u8],
    materials: &[tobj::Material],
) {
    let known: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let mut reported = HashSet::new();
    for (span, name) in locate::usemtl_lines(obj, file) {
        if !known.contains(name.as_str()) && reported.insert(name.clone()) {
            ctx.warn(
                span,
                format!("material `{name}` is not defined in any loaded library; its faces use the default material"),
            );
        }
    }
}

/// Collects tobj's models into one vertex pool and one triangle node per
/// group (consecutive models of one name).
#[derive(Default)]
struct MeshBuilder {
    mesh: Mesh,
    nodes: Vec<(String, Vec<Tri>)>,
    degenerate: usize,
}

impl MeshBuilder {
    fn add_model(
        &mut self,
        ctx: &mut LoadContext,
        file: FileId,
        obj: &[u8],
        model: &tobj::Model,
        material: MaterialId,
    ) -> Result<(), Diagnostic> {
        let m = &model.mesh;
        let base = self.mesh.positions.len();
        let count = m.positions.len() / 3;
        if base + count > u32::MAX as usize {
            return Err(Diagnostic::error(
                Span::new(file, 0, 0),
                "more than 4294967295 vertices: too many for one mesh",
            ));
        }
        self.mesh
            .positions
            .extend(m.positions.chunks_exact(3).map(Vec3::from_slice));
        let normals = m.normals.len() == count * 3;
        let uvs = m.texcoords.len() == count * 2;
        if (!normals && !m.normals.is_empty()) || (!uvs && !m.texcoords.is_empty()) {
            let span = locate::group_line(obj, file, &model.name);
            ctx.warn(
                span,
                format!(
                    "group `{}`: only some face vertices give a normal or texture coordinate; those are ignored for this group",
                    model.name
                ),
            );
        }
        extend_attribute(
            &mut self.mesh.normals,
            base,
            count,
            normals.then(|| m.normals.chunks_exact(3).map(Vec3::from_slice)),
        );
        extend_attribute(
            &mut self.mesh.uvs,
            base,
            count,
            uvs.then(|| m.texcoords.chunks_exact(2).map(Vec2::from_slice)),
        );
        let p = &self.mesh.positions;
        let mut tris = Vec::with_capacity(m.indices.len() / 3);
        for t in m.indices.chunks_exact(3) {
            let v = [t[0], t[1], t[2]].map(|k| (base + k as usize) as u32);
            let corners = v.map(|k| p[k as usize]);
            if !corners.iter().all(|c| c.is_finite()) {
                // Reported at the vertex (`locate::scan`).
                continue;
            }
            if triangle_is_degenerate(corners[0], corners[1], corners[2]) {
                self.degenerate += 1;
            } else {
                tris.push(Tri { v, material });
            }
        }
        match self.nodes.last_mut() {
            Some((name, group)) if *name == model.name => group.append(&mut tris),
            _ => self.nodes.push((model.name.clone(), tris)),
        }
        Ok(())
    }

    fn finish(mut self, ctx: &mut LoadContext, file: FileId, obj: &[u8]) -> Vec<Node> {
        if self.degenerate > 0 {
            ctx.warn(
                locate::degenerate_face(obj, file),
                format!(
                    "dropped {} degenerate (zero-area) triangle(s); this is the first",
                    self.degenerate
                ),
            );
        }
        if self.nodes.iter().all(|(_, tris)| tris.is_empty()) {
            return Vec::new();
        }
        let n = self.mesh.positions.len();
        if !self.mesh.normals.is_empty() {
            self.mesh.normals.resize(n, Vec3::ZERO);
        }
        if !self.mesh.uvs.is_empty() {
            self.mesh.uvs.resize(n, Vec2::ZERO);
        }
        let mesh = ctx.scene.add_mesh(self.mesh);
        self.nodes
            .into_iter()
            .filter(|(_, tris)| !tris.is_empty())
            .map(|(_, tris)| Node::Triangles {
                mesh,
                tris,
                origins: Vec::new(),
            })
            .collect()
    }
}

/// Appends one group's per-vertex attribute to the pool, which holds either
/// nothing or one value per vertex (zero where a group had none).
fn extend_attribute<T: Copy + Default>(
    pool: &mut Vec<T>,
    base: usize,
    count: usize,
    values: Option<impl Iterator<Item = T>>,
) {
    match values {
        Some(values) => {
            pool.resize(base, T::default());
            pool.extend(values);
        }
        None if !pool.is_empty() => pool.resize(base + count, T::default()),
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use crate::reader::{load, Loaded};
    use crate::scene::{Node, Scene, Tri};
    use crate::test_util::{temp_dir, TempDir};
    use glam::Vec3;
    use std::path::Path;

    /// Writes `files` (relative path, contents) into a fresh folder and
    /// returns that folder.
    fn folder(name: &str, files: &[(&str, &str)]) -> TempDir {
        let dir = temp_dir(&format!("obj-{name}"));
        for (path, text) in files {
            let p = dir.join(path);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        dir
    }

    fn load_ok(path: &Path) -> (Scene, Vec<String>) {
        let l: Loaded = load(path, &Default::default());
        let warnings = l.diagnostics.iter().map(|d| d.message.clone()).collect();
        match l.result {
            Ok(s) => (s, warnings),
            Err(e) => panic!("{}", l.sources.render(&e)),
        }
    }

    fn triangles(s: &Scene) -> Vec<Tri> {
        let mut out = Vec::new();
        s.root.visit(&mut |n| {
            if let Node::Triangles { tris, .. } = n {
                out.extend_from_slice(tris)
            }
        });
        out
    }

    fn corners(s: &Scene, t: &Tri) -> [Vec3; 3] {
        t.v.map(|i| s.meshes[0].positions[i as usize])
    }

    #[test]
    fn negative_indices_count_back_from_the_vertices_so_far() {
        let dir = folder(
            "neg",
            &[(
                "m.obj",
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf -4 -3 -2 -1\nf 1 -3 -1\n",
            )],
        );
        let (s, warnings) = load_ok(&dir.join("m.obj"));
        assert!(warnings.is_empty(), "{warnings:?}");
        let t = triangles(&s);
        assert_eq!(t.len(), 4);
        let z = |z: f32, x: f32, y: f32| Vec3::new(x, y, z);
        assert_eq!(
            corners(&s, &t[0]),
            [z(0., 0., 0.), z(0., 1., 0.), z(0., 0., 1.)]
        );
        // The quad is fanned from its first corner.
        assert_eq!(
            corners(&s, &t[1]),
            [z(1., 0., 0.), z(1., 1., 0.), z(1., 1., 1.)]
        );
        assert_eq!(
            corners(&s, &t[2]),
            [z(1., 0., 0.), z(1., 1., 1.), z(1., 0., 1.)]
        );
        assert_eq!(
            corners(&s, &t[3]),
            [z(0., 0., 0.), z(1., 1., 0.), z(1., 0., 1.)]
        );
        assert!(s.meshes[0].normals.is_empty());
    }

    #[test]
    fn mtl_fields_map_to_the_material() {
        let dir = folder(
            "mtl",
            &[
                (
                    "m.obj",
                    "mtllib mat/lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n\
                     usemtl glass\nf 1/1/1 2/2/1 3/3/1\nusemtl tr\nf 1 2 3\n",
                ),
                (
                    "mat/lib.mtl",
                    "newmtl glass\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 96\nKe 1 2 3\n\
                     d 0.25\nNi 1.5\nmap_Kd wood.ppm\n\nnewmtl tr\nKd 0.5 0.5 0.5\nTr 0.4\nd 1\n",
                ),
                ("mat/wood.ppm", "P3\n1 1\n255\n255 0 0\n"),
            ],
        );
        let (s, warnings) = load_ok(&dir.join("m.obj"));
        assert!(warnings.is_empty(), "{warnings:?}");
        let t = triangles(&s);
        let glass = &s.materials[t[0].material as usize];
        assert_eq!(glass.name, "glass");
        assert_eq!(glass.ambient, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(glass.diffuse, Vec3::new(0.4, 0.5, 0.6));
        assert_eq!(glass.specular, Vec3::new(0.7, 0.8, 0.9));
        assert_eq!(glass.shininess, 96.0);
        assert_eq!(glass.emissive, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(glass.transmission, Vec3::splat(0.75));
        assert_eq!(glass.ior, 1.5);
        let tex = &s.textures[glass.texture.unwrap() as usize];
        assert!(tex.path.ends_with("mat/wood.ppm"), "{:?}", tex.path);
        assert_eq!(tex.image.as_ref().unwrap().texels[0], [1.0, 0.0, 0.0]);
        let tr = &s.materials[t[1].material as usize];
        assert_eq!(tr.transmission, Vec3::splat(0.4));
        assert_eq!(tr.ambient, Vec3::splat(0.1), "missing Ka is 0.2·Kd");
        assert_eq!(tr.specular, Vec3::ZERO);
        let mesh = &s.meshes[0];
        // tobj gives each (v, vt, vn) combination its own vertex.
        assert_eq!(mesh.positions.len(), 6);
        assert_eq!(mesh.normals[0], Vec3::Z);
        assert_eq!(mesh.normals[3], Vec3::ZERO);
        assert_eq!(mesh.uvs[1], glam::Vec2::new(1.0, 0.0));
    }

    #[test]
    fn missing_library_and_unknown_names_warn_and_use_the_default() {
        let dir = folder(
            "nomtl",
            &[(
                "m.obj",
                "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
            )],
        );
        let (s, warnings) = load_ok(&dir.join("m.obj"));
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].starts_with("material library `none.mtl` not found"));
        assert!(warnings[1].starts_with("material `red` is not defined"));
        let m = &s.materials[triangles(&s)[0].material as usize];
        assert_eq!(m.diffuse, Vec3::splat(0.8));
        assert_eq!(m.ambient, Vec3::splat(0.16));
        assert_eq!(m.specular, Vec3::ZERO);
        assert_eq!(m.shininess, 1.0);
    }

    #[test]
    fn malformed_mtl_is_a_warning_at_its_line() {
        let dir = folder(
            "badmtl",
            &[
                (
                    "m.obj",
                    "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
                ),
                ("b.mtl", "newmtl a\nKd 1 1\n"),
            ],
        );
        let l = load(&dir.join("m.obj"), &Default::default());
        assert!(l.result.is_ok());
        let d = &l.diagnostics[0];
        assert!(
            d.message.contains("`Kd`: expected three numbers"),
            "{}",
            d.message
        );
        assert_eq!(l.sources.line_col(d.span.unwrap()), (2, 1));
    }

    #[test]
    fn errors_point_at_the_bad_line() {
        let cases = [
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n",
                5,
                "face index out of range",
            ),
            ("v 0 0 0\nv 1 x 0\n", 2, "bad `v` line"),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n",
                4,
                "bad face vertex `a`",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/-5 3/1\n",
                5,
                "face index out of range",
            ),
        ];
        for (i, (text, line, message)) in cases.iter().enumerate() {
            let dir = folder(&format!("err{i}"), &[("m.obj", text)]);
            let l = load(&dir.join("m.obj"), &Default::default());
            let e = l.result.as_ref().expect_err(text);
            assert!(e.message.starts_with(message), "{}", e.message);
            assert_eq!(l.sources.line_col(e.span.unwrap()).0, *line, "{text}");
        }
    }

    /// tobj turns an attribute index before the first entry or near 2^64
    /// into an offset whose arithmetic overflows (`470/-470` with one `vt`
    /// came from the `obj` fuzz target). Such a file must be refused before
    /// tobj reads it, and whatever is passed on must not panic there: the
    /// fuzzer's panic hook, unlike the reader, does not wait for a catch.
    #[test]
    fn indices_tobj_cannot_take_are_refused_before_it_reads_them() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let refused = [
            (
                format!("{tri}vt 0 0\nf 1/1 2/-470 3/1\n"),
                5,
                "`2/-470`: the file defines 1 texture coordinate(s)",
            ),
            (
                format!("{tri}vt 0 0\nf 1/1 2/-5 3/1\n"),
                5,
                "`2/-5`: the file defines 1 texture coordinate(s)",
            ),
            (
                format!("{tri}f 1/-3 2/1 3/1\nvt 0 0\n"),
                4,
                "`1/-3`: the file defines 0 texture coordinate(s)",
            ),
            (
                format!("{tri}vn 0 0 1\nf 1//1 2//1 3//-9\n"),
                5,
                "`3//-9`: the file defines 1 normal(s)",
            ),
            (
                format!("{tri}vn 0 0 1\nf 1//1 2//9223372036854775807 3//1\n"),
                5,
                "`2//9223372036854775807`",
            ),
        ];
        for (text, line, message) in &refused {
            let scan = super::locate::scan(text.as_bytes(), 0);
            assert!(scan.refused.is_some(), "{text}");
            let dir = folder("huge-index", &[("m.obj", text)]);
            let l = load(&dir.join("m.obj"), &Default::default());
            let e = l.result.as_ref().expect_err(text);
            assert!(
                e.message.starts_with("face index out of range in "),
                "{}",
                e.message
            );
            assert!(e.message.contains(message), "{}", e.message);
            assert_eq!(l.sources.line_col(e.span.unwrap()).0, *line, "{text}");
        }
        // Out of range but harmless to tobj: no `vt` at all (the index is
        // ignored with a warning), and a forward reference (tobj resolves
        // positive indices against the whole file).
        let passed = [
            format!("{tri}f 1/-470 2/1 3/1\n"),
            format!("{tri}f 1/2 2/1 3/1\nvt 0 0\nvt 1 0\n"),
        ];
        for text in &passed {
            assert!(
                super::locate::scan(text.as_bytes(), 0).refused.is_none(),
                "{text}"
            );
        }
        for text in refused.iter().map(|(t, ..)| t).chain(&passed) {
            if super::locate::scan(text.as_bytes(), 0).refused.is_none() {
                let read = std::panic::catch_unwind(|| {
                    tobj::load_obj_buf(&mut text.as_bytes(), &super::TOBJ_OPTIONS, |_| {
                        Err(tobj::LoadError::OpenFileFailed)
                    })
                });
                assert!(read.is_ok(), "tobj panicked on {text}");
            }
        }
    }

    #[test]
    fn degenerate_faces_are_dropped_with_one_warning() {
        let dir = folder(
            "degen",
            &[(
                "m.obj",
                "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\nf 3 2 1\n",
            )],
        );
        let l = load(&dir.join("m.obj"), &Default::default());
        assert_eq!(l.diagnostics.len(), 1);
        assert!(l.diagnostics[0].message.starts_with("dropped 2 degenerate"));
        assert_eq!(l.sources.line_col(l.diagnostics[0].span.unwrap()).0, 6);
        assert_eq!(triangles(l.result.as_ref().unwrap()).len(), 1);
    }

    #[test]
    fn every_truncation_is_handled_without_panic() {
        let text = "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ng a\nusemtl x\nf 1/1/1 2/1/1 3/1/1\nf -3 -2 -1\n";
        let dir = folder("trunc", &[]);
        for len in 0..text.len() {
            let path = dir.join("t.obj");
            let _ = crate::reader::load_source(&path, text[..len].into(), &Default::default());
        }
    }
}
