//! The scene model: everything a scene file can say, normalised so the
//! renderer never needs to know which dialect it came from (SPEC sections 1-3).
//!
//! Per-dialect conventions (angle units, half vs full angles, shininess
//! scale, matrix order, cylinder axes) are resolved by the readers; what is
//! stored here is always the SPEC's meaning.

mod animation;
mod camera;
mod light;
mod material;
mod mesh;
mod node;
mod shape;
mod summary;
mod texture;

pub use animation::Animation;
pub use camera::Camera;
pub use light::{Attenuation, Light, LightKind};
pub use material::Material;
pub use mesh::{Mesh, Tri};
pub use node::{CsgOp, Node, Transform};
pub use shape::Shape;
pub use summary::Summary;
pub use texture::{Texture, TextureImage};

use std::path::PathBuf;

/// Linear RGB, multiplied channel by channel.
pub type Color = glam::Vec3;

/// Index of a material in [`Scene::materials`].
pub type MaterialId = u32;
/// Index of a texture in [`Scene::textures`].
pub type TextureId = u32;
/// Index of a vertex pool in [`Scene::meshes`].
pub type MeshId = u32;
/// Index of an included file's scene in [`Scene::subscenes`].
pub type SubsceneId = u32;
/// Index of a key-frame file in [`Scene::animations`].
pub type AnimationId = u32;

/// What kind of file a scene came from (SPEC section 6, docs/formats.md section 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// `.ray` dialect a1 (Princeton COS426): `*_num` counts, 15-number
    /// materials, shininess in \[0,1\] (scaled by 128).
    RayA1,
    /// `.ray` dialect a2 (Kazhdan, JHU/UVA): `*_num` counts, 17-number
    /// materials, key-frame files.
    RayA2,
    /// `.ray` dialect b (Princeton COS426 "R3" parser): no counts,
    /// cylinders and cones on any axis.
    RayB,
    /// `.ray` dialect c (Kazhdan's modern format): three-colour lights,
    /// CSG, tori, sphere lights.
    RayC,
    /// `.ray` dialect d (Harvey Mudd CS155, `#version HMCCS155…`): named
    /// materials, angles in degrees.
    RayD,
    /// NFF, Eric Haines' Neutral File Format (the SPD scenes).
    Nff,
    /// Wavefront OBJ, with its MTL material libraries.
    Obj,
    /// PLY meshes, ASCII or binary.
    Ply,
}

impl Format {
    /// A human-readable name of the format and, for `.ray` dialects, the
    /// course it comes from (what `prism info` prints).
    pub fn name(self) -> &'static str {
        match self {
            Format::RayA1 => ".ray dialect a1 (Princeton COS426)",
            Format::RayA2 => ".ray dialect a2 (Kazhdan JHU/UVA)",
            Format::RayB => ".ray dialect b (Princeton R3)",
            Format::RayC => ".ray dialect c (Kazhdan modern)",
            Format::RayD => ".ray dialect d (Harvey Mudd CS155)",
            Format::Nff => "NFF (Neutral File Format)",
            Format::Obj => "Wavefront OBJ",
            Format::Ply => "PLY",
        }
    }

    /// Whether this is a bare mesh format (OBJ, PLY), which gets the
    /// automatic camera and light of SPEC 6 when rendered on its own.
    pub fn is_mesh(self) -> bool {
        matches!(self, Format::Obj | Format::Ply)
    }
}

/// A file loaded as part of the scene (the top-level file, includes, key
/// files, textures), for `prism info`.
#[derive(Clone, Debug)]
pub struct LoadedFile {
    /// The path it was read from, as resolved (relative names joined to the
    /// folder they were found in).
    pub path: PathBuf,
    /// What the file was loaded as.
    pub role: FileRole,
    /// Its size in bytes.
    pub bytes: u64,
}

/// Why a file was read while loading a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileRole {
    /// The top-level scene file, in the format it was detected as.
    Scene(Format),
    /// A scene file included by another (`#ray_file`, `#rayfile_include`),
    /// in its own detected format.
    Include(Format),
    /// A key-frame file (`.key`, `#key_file`).
    KeyFrames,
    /// A texture image that was decoded.
    Texture,
    /// An OBJ material library (`mtllib`).
    MaterialLibrary,
}

/// A file included with `#ray_file` / `#rayfile_include`, instanced by index.
#[derive(Clone, Debug)]
pub struct Subscene {
    /// The included file, as resolved.
    pub path: PathBuf,
    /// Its shapes, in file order, under an identity group.
    pub root: Node,
}

/// A loaded scene: what every reader produces, in the SPEC's terms. Shapes
/// refer to materials, meshes, subscenes and animations by their index in
/// the arenas below ([`MaterialId`], [`MeshId`], ...).
#[derive(Clone, Debug)]
pub struct Scene {
    /// The format of the top-level file.
    pub format: Format,
    /// The file's camera; `None` for files without one (meshes), which then
    /// render through the automatic camera of SPEC 6.
    pub camera: Option<Camera>,
    /// Colour of every ray that hits nothing (SPEC 4; black when absent).
    pub background: Color,
    /// Global ambient `Ia` (`#ambient`, NFF's suggested value); zero in dialect c.
    pub ambient: Color,
    /// The lights of the top-level file (included files' lights are
    /// ignored, SPEC 6).
    pub lights: Vec<Light>,
    /// Every material of every file, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Every texture named, indexed by [`TextureId`]; a file named twice is
    /// loaded once.
    pub textures: Vec<Texture>,
    /// The vertex pools, indexed by [`MeshId`].
    pub meshes: Vec<Mesh>,
    /// Included files, indexed by [`SubsceneId`] and placed by
    /// [`Node::Instance`].
    pub subscenes: Vec<Subscene>,
    /// Key-frame files, indexed by [`AnimationId`].
    pub animations: Vec<Animation>,
    /// The top-level file's shapes, in file order.
    pub root: Node,
    /// Image size the file asks for (NFF `resolution`), if any.
    pub resolution: Option<(u32, u32)>,
    /// Every file read for the scene, in the order read.
    pub files: Vec<LoadedFile>,
}

impl Scene {
    /// An empty scene of `format`: no camera, lights or shapes, black
    /// background and ambient.
    pub fn new(format: Format) -> Scene {
        Scene {
            format,
            camera: None,
            background: Color::ZERO,
            ambient: Color::ZERO,
            lights: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            meshes: Vec::new(),
            subscenes: Vec::new(),
            animations: Vec::new(),
            root: Node::group(Vec::new()),
            resolution: None,
            files: Vec::new(),
        }
    }

    /// Appends a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> MaterialId {
        self.materials.push(m);
        (self.materials.len() - 1) as MaterialId
    }

    /// Appends a texture and returns its index.
    pub fn add_texture(&mut self, t: Texture) -> TextureId {
        self.textures.push(t);
        (self.textures.len() - 1) as TextureId
    }

    /// Appends a vertex pool and returns its index.
    pub fn add_mesh(&mut self, m: Mesh) -> MeshId {
        self.meshes.push(m);
        (self.meshes.len() - 1) as MeshId
    }

    /// Frees the geometry (meshes, the node tree, subscenes and key
    /// frames) once a `World` holds its own copy of it: what rendering
    /// still reads (camera, lights, materials, textures, background) stays.
    /// Rendering a 1M-triangle mesh then holds the world's ~54 bytes per
    /// triangle instead of the world and the loaded mesh side by side.
    pub fn release_geometry(&mut self) {
        self.meshes = Vec::new();
        self.subscenes = Vec::new();
        self.animations = Vec::new();
        self.root = Node::group(Vec::new());
    }

    /// Bytes held by the loaded scene (meshes, nodes, materials, textures),
    /// an estimate from capacities, for `prism info` and the load benchmark.
    pub fn memory_bytes(&self) -> usize {
        let textures: usize = self.textures.iter().map(Texture::memory_bytes).sum();
        std::mem::size_of::<Scene>()
            + self.geometry_bytes()
            + textures
            + self.materials.capacity() * std::mem::size_of::<Material>()
            + self.lights.capacity() * std::mem::size_of::<Light>()
    }

    /// The part of `memory_bytes` that `release_geometry` frees.
    pub fn geometry_bytes(&self) -> usize {
        let meshes: usize = self.meshes.iter().map(Mesh::memory_bytes).sum();
        let subscenes: usize = self.subscenes.iter().map(|s| s.root.memory_bytes()).sum();
        meshes
            + subscenes
            + self.root.memory_bytes()
            + self
                .animations
                .iter()
                .map(Animation::memory_bytes)
                .sum::<usize>()
    }
}
