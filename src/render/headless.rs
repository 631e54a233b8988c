//! Offscreen rendering: draw a [`SceneView`] into a linear float target and read it back.

use super::phong::{DEPTH_FORMAT, PhongPass, PrepareStats};
use super::{GpuContext, RenderError};
use crate::image_io::LinearImage;
use crate::scene::view::SceneView;

/// Linear float colour, so read-back values are the shader's own (no 8-bit rounding on the GPU);
/// sRGB encoding happens once, on the CPU, with the same function the reference renderer uses.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const BYTES_PER_PIXEL: u32 = 16;

struct Target {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row_bytes: u32,
}

/// A GPU renderer that draws into an image instead of a window.
pub struct HeadlessRenderer {
    pub context: GpuContext,
    pass: PhongPass,
    target: Option<Target>,
}

impl HeadlessRenderer {
    pub fn new() -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let pass = PhongPass::new(&context.device, COLOR_FORMAT);
        Ok(Self { context, pass, target: None })
    }

    /// What the last render uploaded and drew.
    pub fn stats(&self) -> PrepareStats {
        self.pass.stats
    }

    /// A renderer whose pass has these quality settings.
    pub fn with_settings(settings: super::phong::RenderSettings) -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let pass = PhongPass::with_settings(&context.device, COLOR_FORMAT, 1, settings);
        Ok(Self { context, pass, target: None })
    }

    /// The pass, to prepare frames in other ways (the benchmarks).
    pub fn pass_mut(&mut self) -> &mut PhongPass {
        &mut self.pass
    }

    /// Renders `view` at `width` x `height` and returns the linear image.
    pub fn render(&mut self, view: &SceneView, width: u32, height: u32) -> Result<LinearImage, RenderError> {
        self.check_size(width, height)?;
        let GpuContext { device, queue, .. } = &self.context;
        self.pass.prepare(device, queue, view, f64::from(width) / f64::from(height));
        self.draw_prepared(width, height, view.background, true).map(|image| image.expect("read back"))
    }

    fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        let max = self.context.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        Ok(())
    }

    /// Draws what the pass last prepared, waits for the GPU to finish, and reads the image
    /// back when `read_back` is set.
    pub fn draw_prepared(
        &mut self,
        width: u32,
        height: u32,
        background: glam::DVec3,
        read_back: bool,
    ) -> Result<Option<LinearImage>, RenderError> {
        self.check_size(width, height)?;
        if self.target.as_ref().is_none_or(|t| t.width != width || t.height != height) {
            self.target = Some(create_target(&self.context.device, width, height));
        }
        let target = self.target.as_ref().expect("created above");
        let GpuContext { device, queue, .. } = &self.context;

        let color_view = target.color.create_view(&wgpu::TextureViewDescriptor::default());
        let depth_view = target.depth.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("headless::encoder") });
        {
            let bg = background;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("headless::pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: bg.x, g: bg.y, b: bg.z, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            self.pass.draw(&mut pass);
        }
        if !read_back {
            queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
            return Ok(None);
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row_bytes),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        queue.submit([encoder.finish()]);

        let slice = target.readback.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            sender.send(result).ok();
        });
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
        receiver
            .recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut pixels = Vec::with_capacity((width * height) as usize);
        {
            let data = slice.get_mapped_range();
            for row in data.chunks_exact(target.padded_row_bytes as usize) {
                let row: &[[f32; 4]] = bytemuck::cast_slice(&row[..(width * BYTES_PER_PIXEL) as usize]);
                pixels.extend_from_slice(row);
            }
        }
        target.readback.unmap();
        Ok(Some(LinearImage { width, height, pixels }))
    }
}

fn create_target(device: &wgpu::Device, width: u32, height: u32) -> Target {
    let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
    let texture = |label, format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = texture(
        "headless::color",
        COLOR_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth = texture("headless::depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let padded_row_bytes = (width * BYTES_PER_PIXEL).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("headless::readback"),
        size: u64::from(padded_row_bytes) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    Target { width, height, color, depth, readback, padded_row_bytes }
}
