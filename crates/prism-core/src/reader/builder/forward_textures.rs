//! Texture indices of materials, resolved once the whole file is read: the
//! `.ray` dialects with numbered textures let a material name a texture
//! declared after it. What an index out of range means (an error, and its
//! wording) is the reader's; this keeps the list and applies it.

use crate::diagnostics::Span;
use crate::reader::LoadContext;
use crate::scene::{MaterialId, TextureId};

/// A material's texture index as written, where it was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TextureRef {
    pub material: MaterialId,
    pub index: i64,
    pub span: Span,
}

#[derive(Debug, Default)]
pub(crate) struct ForwardTextures {
    refs: Vec<TextureRef>,
}

impl ForwardTextures {
    pub(crate) fn add(&mut self, material: MaterialId, index: i64, span: Span) {
        self.refs.push(TextureRef {
            material,
            index,
            span,
        });
    }

    /// Gives each material the texture its index names in `textures` (the
    /// file's textures in order), in the order the materials were read;
    /// stops at the first index that names none and returns it.
    pub(crate) fn resolve(
        self,
        ctx: &mut LoadContext,
        textures: &[TextureId],
    ) -> Result<(), TextureRef> {
        for r in self.refs {
            let texture = usize::try_from(r.index)
                .ok()
                .and_then(|i| textures.get(i))
                .ok_or(r)?;
            if let Some(m) = ctx.scene.materials.get_mut(r.material as usize) {
                m.texture = Some(*texture);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::{MemoryFiles, MAX_FILE_BYTES};
    use crate::scene::Material;
    use std::path::Path;
    use std::sync::Arc;

    fn ctx_with_materials(n: usize) -> LoadContext {
        let mut ctx = LoadContext::new(
            Path::new("t.ray"),
            Arc::new(MemoryFiles::default()),
            MAX_FILE_BYTES,
        );
        for _ in 0..n {
            ctx.scene.add_material(Material::default_material());
        }
        ctx
    }

    #[test]
    fn each_material_gets_the_texture_its_index_names() {
        let mut ctx = ctx_with_materials(2);
        let mut refs = ForwardTextures::default();
        refs.add(1, 0, Span::new(0, 0, 1));
        refs.add(0, 1, Span::new(0, 2, 3));
        assert_eq!(refs.resolve(&mut ctx, &[10, 20]), Ok(()));
        assert_eq!(ctx.scene.materials[0].texture, Some(20));
        assert_eq!(ctx.scene.materials[1].texture, Some(10));
    }

    #[test]
    fn the_first_index_without_a_texture_is_returned() {
        let mut ctx = ctx_with_materials(3);
        let mut refs = ForwardTextures::default();
        refs.add(0, 0, Span::new(0, 0, 1));
        refs.add(1, 5, Span::new(0, 4, 5));
        refs.add(2, -2, Span::new(0, 6, 8));
        let missing = refs.resolve(&mut ctx, &[10]).unwrap_err();
        assert_eq!((missing.material, missing.index), (1, 5));
        assert_eq!(missing.span, Span::new(0, 4, 5));
        // Those before it are applied, those after it are not.
        assert_eq!(ctx.scene.materials[0].texture, Some(10));
        assert_eq!(ctx.scene.materials[2].texture, None);
    }
}
