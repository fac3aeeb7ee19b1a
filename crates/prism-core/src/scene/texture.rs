use std::path::PathBuf;
use std::sync::Arc;

/// A decoded texture image in linear RGB, row 0 at the top of the image.
#[derive(Debug)]
pub struct TextureImage {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 3]>,
}

/// A texture as declared by the scene. `image` is `None` when the file could
/// not be read: that is a warning, and the material renders untextured.
#[derive(Clone, Debug)]
pub struct Texture {
    pub path: PathBuf,
    pub image: Option<Arc<TextureImage>>,
}

impl Texture {
    pub fn memory_bytes(&self) -> usize {
        self.image.as_ref().map_or(0, |i| i.texels.capacity() * 12)
    }
}
