use glam::{Vec2, Vec3};

/// A pool of vertices: one per `.ray` file (its `#vertex` list), one per OBJ
/// or PLY file. Normals and texture coordinates are either absent (empty) or
/// one per position. At most 32 bytes per vertex.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions, in the object space of the nodes that use them.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals; a zero normal means "use the face normal".
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates; `(0, 0)` is the bottom-left corner
    /// of the image.
    pub uvs: Vec<Vec2>,
}

impl Mesh {
    /// Bytes held by the vertex arrays (from their capacity).
    pub fn memory_bytes(&self) -> usize {
        self.positions.capacity() * 12 + self.normals.capacity() * 12 + self.uvs.capacity() * 8
    }
}

/// A triangle by vertex indices into a [`Mesh`], with its material.
/// 16 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tri {
    /// The corners `v1, v2, v3`, indices into the mesh's vertices; the
    /// geometric normal is `(v2-v1)×(v3-v1)`.
    pub v: [u32; 3],
    /// Its material, a [`MaterialId`](super::MaterialId).
    pub material: u32,
}
