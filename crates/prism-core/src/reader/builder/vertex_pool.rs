//! One file's vertex pool, built beside the scene and stored into the mesh
//! slot it reserved at its first vertex. Reserving the slot early keeps the
//! mesh ids in file order (an include read later gets the next id); keeping
//! the vertices apart lets the reader grow them without indexing the scene.

use crate::reader::LoadContext;
use crate::scene::{Mesh, MeshId};
use glam::{Vec2, Vec3};

/// Whether [`VertexPool::store`] gives back the spare capacity of the
/// vertex arrays (which the scene's memory estimate counts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Capacity {
    Shrink,
    Keep,
}

#[derive(Default)]
pub(crate) struct VertexPool {
    id: Option<MeshId>,
    mesh: Mesh,
}

impl VertexPool {
    /// Vertices so far.
    pub(crate) fn len(&self) -> usize {
        self.mesh.positions.len()
    }

    /// The reserved mesh slot, if any vertex or triangle asked for one.
    pub(crate) fn id(&self) -> Option<MeshId> {
        self.id
    }

    pub(crate) fn positions(&self) -> &[Vec3] {
        &self.mesh.positions
    }

    /// Room for `n` more vertices with normals and texture coordinates.
    pub(crate) fn reserve(&mut self, n: usize) {
        self.mesh.positions.reserve(n);
        self.mesh.normals.reserve(n);
        self.mesh.uvs.reserve(n);
    }

    /// The mesh slot, reserved in the scene on first use.
    pub(crate) fn id_or_reserve(&mut self, ctx: &mut LoadContext) -> MeshId {
        *self
            .id
            .get_or_insert_with(|| ctx.scene.add_mesh(Mesh::default()))
    }

    /// The arrays themselves, for a reader that fills them its own way; the
    /// slot is reserved first.
    pub(crate) fn mesh_mut(&mut self, ctx: &mut LoadContext) -> (MeshId, &mut Mesh) {
        let id = self.id_or_reserve(ctx);
        (id, &mut self.mesh)
    }

    /// Adds a vertex with its normal and texture coordinates.
    pub(crate) fn push(&mut self, ctx: &mut LoadContext, position: Vec3, normal: Vec3, uv: Vec2) {
        self.id_or_reserve(ctx);
        self.mesh.positions.push(position);
        self.mesh.normals.push(normal);
        self.mesh.uvs.push(uv);
    }

    /// Stores the pool in its slot. Normals that are all zero are dropped:
    /// the renderer then uses face normals throughout.
    pub(crate) fn store(self, ctx: &mut LoadContext, capacity: Capacity) {
        let Some(id) = self.id else { return };
        let mut mesh = self.mesh;
        if mesh.normals.iter().all(|n| *n == Vec3::ZERO) {
            mesh.normals = Vec::new();
        }
        if capacity == Capacity::Shrink {
            mesh.positions.shrink_to_fit();
            mesh.normals.shrink_to_fit();
            mesh.uvs.shrink_to_fit();
        }
        if let Some(slot) = ctx.scene.meshes.get_mut(id as usize) {
            *slot = mesh;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::{MemoryFiles, MAX_FILE_BYTES};
    use std::path::Path;
    use std::sync::Arc;

    fn ctx() -> LoadContext {
        LoadContext::new(
            Path::new("t.ray"),
            Arc::new(MemoryFiles::default()),
            MAX_FILE_BYTES,
        )
    }

    #[test]
    fn the_slot_is_reserved_at_the_first_vertex_and_filled_at_store() {
        let mut ctx = ctx();
        let mut pool = VertexPool::default();
        assert_eq!(pool.id(), None);
        pool.push(&mut ctx, Vec3::X, Vec3::Z, Vec2::new(0.5, 1.0));
        let id = pool.id().unwrap();
        assert!(ctx.scene.meshes[id as usize].positions.is_empty());
        pool.store(&mut ctx, Capacity::Keep);
        let mesh = &ctx.scene.meshes[id as usize];
        assert_eq!(mesh.positions, [Vec3::X]);
        assert_eq!(mesh.normals, [Vec3::Z]);
        assert_eq!(mesh.uvs, [Vec2::new(0.5, 1.0)]);
    }

    #[test]
    fn all_zero_normals_are_dropped_and_shrink_frees_capacity() {
        let mut ctx = ctx();
        let mut pool = VertexPool::default();
        pool.reserve(100);
        pool.push(&mut ctx, Vec3::X, Vec3::ZERO, Vec2::ZERO);
        pool.push(&mut ctx, Vec3::Y, Vec3::ZERO, Vec2::ZERO);
        let id = pool.id().unwrap();
        pool.store(&mut ctx, Capacity::Shrink);
        let mesh = &ctx.scene.meshes[id as usize];
        assert!(mesh.normals.is_empty());
        assert_eq!(mesh.positions.capacity(), 2);
    }

    #[test]
    fn keep_leaves_the_capacity_as_it_grew() {
        let mut ctx = ctx();
        let mut pool = VertexPool::default();
        pool.reserve(100);
        pool.push(&mut ctx, Vec3::X, Vec3::Z, Vec2::ZERO);
        let id = pool.id().unwrap();
        pool.store(&mut ctx, Capacity::Keep);
        assert!(ctx.scene.meshes[id as usize].positions.capacity() >= 100);
    }

    #[test]
    fn a_pool_without_vertices_stores_nothing() {
        let mut ctx = ctx();
        VertexPool::default().store(&mut ctx, Capacity::Shrink);
        assert!(ctx.scene.meshes.is_empty());
    }
}
