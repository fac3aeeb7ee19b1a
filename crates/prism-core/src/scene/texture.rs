use std::path::PathBuf;
use std::sync::Arc;

/// A decoded texture image in linear RGB, row 0 at the top of the image.
#[derive(Debug)]
pub struct TextureImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width × height` RGB texels in \[0,1\], row by row from the top.
    pub texels: Vec<[f32; 3]>,
}

/// A texture as declared by the scene. `image` is `None` when the file could
/// not be read: that is a warning, and the material renders untextured.
#[derive(Clone, Debug)]
pub struct Texture {
    /// The file, as resolved (or as named when it was not found).
    pub path: PathBuf,
    /// The decoded image, shared by clones.
    pub image: Option<Arc<TextureImage>>,
}

impl Texture {
    /// Bytes held by the decoded texels (from their capacity).
    pub fn memory_bytes(&self) -> usize {
        self.image.as_ref().map_or(0, |i| i.texels.capacity() * 12)
    }
}
