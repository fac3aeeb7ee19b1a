//! Scene-building pieces the readers share once a directive's arguments
//! are read: where vertices and triangles accumulate before they become
//! scene meshes and nodes. Grammar and messages stay in the readers.

pub(crate) mod forward_textures;
pub(crate) mod group_stack;
pub(crate) mod material_refs;
pub(crate) mod mesh_material;
pub(crate) mod names;
#[cfg(test)]
mod test_nodes;
pub(crate) mod triangle_batch;
pub(crate) mod vertex_pool;
