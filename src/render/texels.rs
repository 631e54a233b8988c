//! The texel buffer: every texture's mip chain packed RGBA8 in one storage buffer, as the Phong
//! shader samples it, fitted to what one binding holds on the device.

use std::sync::Arc;

use wgpu::util::DeviceExt as _;

use crate::assets::texture::TextureData;

/// The texels of the scene's textures on the GPU, and which textures they are.
pub(crate) struct TexelBuffer {
    buffer: wgpu::Buffer,
    /// The scene's textures the buffer was made from.
    sources: Vec<Arc<TextureData>>,
    /// Those it holds: the same, or with their largest levels left out where the device's
    /// buffers are too small for them.
    textures: Vec<Arc<TextureData>>,
    /// Where each texture's level 0 starts, in texels.
    offsets: Vec<u32>,
}

impl TexelBuffer {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        Self { buffer: Self::buffer_of(device, &[0]), sources: Vec::new(), textures: Vec::new(), offsets: Vec::new() }
    }

    /// The storage buffer (made again when the textures change: bind groups on it must be made again).
    pub(crate) fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// The textures it holds (the scene's, or with their largest levels left out).
    pub(crate) fn textures(&self) -> &[Arc<TextureData>] {
        &self.textures
    }

    /// Where each texture's level 0 starts, in texels.
    pub(crate) fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    fn buffer_of(device: &wgpu::Device, texels: &[u32]) -> wgpu::Buffer {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phong::texels"),
            contents: bytemuck::cast_slice(texels),
            usage: wgpu::BufferUsages::STORAGE,
        })
    }

    /// Uploads the texels of every texture when the list changed. Returns the bytes written and
    /// whether a texture the objects already use moved in the buffer (then every object's
    /// texture offset is written again; textures only added at the end move nothing). Textures
    /// that together exceed what one storage buffer may hold on this device lose their largest
    /// mip levels until they fit (see [`fit_textures`]).
    pub(crate) fn update(&mut self, device: &wgpu::Device, textures: &[Arc<TextureData>]) -> (u64, bool, bool) {
        let kept =
            self.sources.len() <= textures.len() && textures.iter().zip(&self.sources).all(|(a, b)| Arc::ptr_eq(a, b));
        if kept && textures.len() == self.sources.len() {
            return (0, false, false);
        }
        let limits = device.limits();
        let budget_bytes = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let (fitted, warnings) = fit_textures(textures, (budget_bytes / 4) as usize);
        for warning in warnings {
            tracing::warn!("{warning}");
        }
        let moved = !kept || fitted.iter().zip(&self.textures).any(|(a, b)| !Arc::ptr_eq(a, b));
        let mut texels: Vec<u32> = Vec::with_capacity(fitted.iter().map(|t| t.texel_count()).sum::<usize>().max(1));
        self.offsets.clear();
        for texture in &fitted {
            self.offsets.push(texels.len() as u32);
            for level in &texture.levels {
                texels.extend(level.texels.iter().map(|t| u32::from_le_bytes(*t)));
            }
        }
        if texels.is_empty() {
            texels.push(0);
        }
        self.buffer = Self::buffer_of(device, &texels);
        self.sources = textures.to_vec();
        self.textures = fitted;
        ((texels.len() * 4) as u64, true, moved)
    }
}

/// `textures` within `budget` texels in all (see [`crate::assets::texture::fit_to_texels`]),
/// with a warning per texture made smaller: it does not fit this GPU's buffers.
pub fn fit_textures(textures: &[Arc<TextureData>], budget: usize) -> (Vec<Arc<TextureData>>, Vec<String>) {
    crate::assets::texture::fit_to_texels(
        textures,
        budget,
        &format!("does not fit this GPU's buffers ({budget} texels for all textures)"),
    )
}
