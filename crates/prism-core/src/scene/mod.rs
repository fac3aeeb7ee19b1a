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

pub type MaterialId = u32;
pub type TextureId = u32;
pub type MeshId = u32;
pub type SubsceneId = u32;
pub type AnimationId = u32;

/// What kind of file a scene came from (SPEC section 6, docs/formats.md section 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    RayA1,
    RayA2,
    RayB,
    RayC,
    RayD,
    Nff,
    Obj,
    Ply,
}

impl Format {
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

    pub fn is_mesh(self) -> bool {
        matches!(self, Format::Obj | Format::Ply)
    }
}

/// A file loaded as part of the scene (the top-level file, includes, key
/// files, textures), for `prism info`.
#[derive(Clone, Debug)]
pub struct LoadedFile {
    pub path: PathBuf,
    pub role: FileRole,
    pub bytes: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileRole {
    Scene(Format),
    Include(Format),
    KeyFrames,
    Texture,
    MaterialLibrary,
}

/// A file included with `#ray_file` / `#rayfile_include`, instanced by index.
#[derive(Clone, Debug)]
pub struct Subscene {
    pub path: PathBuf,
    pub root: Node,
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub format: Format,
    pub camera: Option<Camera>,
    /// Colour of every ray that hits nothing (SPEC 4; black when absent).
    pub background: Color,
    /// Global ambient `Ia` (`#ambient`, NFF's suggested value); zero in dialect c.
    pub ambient: Color,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub meshes: Vec<Mesh>,
    pub subscenes: Vec<Subscene>,
    pub animations: Vec<Animation>,
    pub root: Node,
    /// Image size the file asks for (NFF `resolution`), if any.
    pub resolution: Option<(u32, u32)>,
    pub files: Vec<LoadedFile>,
}

impl Scene {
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

    pub fn add_material(&mut self, m: Material) -> MaterialId {
        self.materials.push(m);
        (self.materials.len() - 1) as MaterialId
    }

    pub fn add_texture(&mut self, t: Texture) -> TextureId {
        self.textures.push(t);
        (self.textures.len() - 1) as TextureId
    }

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
