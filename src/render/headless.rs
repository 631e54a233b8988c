//! Offscreen rendering: draw a [`SceneView`] into a linear float target and read it back.

use std::time::Duration;

use super::DEPTH_FORMAT;
use super::PrepareStats;
use super::gpu_timer::GpuTimer;
use super::phong::PhongPass;
use super::{GpuContext, RenderError};
use crate::image_io::LinearImage;
use crate::scene::view::SceneView;

/// Linear float colour, so read-back values are the shader's own (no 8-bit rounding on the GPU);
/// sRGB encoding happens once, on the CPU, with the same function the reference renderer uses.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const BYTES_PER_PIXEL: u32 = 16;

/// The colour format of MSAA renders: WebGPU multisamples and resolves it everywhere (not
/// `Rgba32Float`), and its 11-bit mantissa is far finer than an 8-bit sRGB step. Read back as
/// f32.
pub const MSAA_COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

struct Target {
    width: u32,
    height: u32,
    /// The multisampled attachment, resolved into `color`, when the pass uses MSAA.
    multisampled: Option<wgpu::Texture>,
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
    samples: u32,
    /// Times each frame on the GPU once [`HeadlessRenderer::time_gpu`] turned it on.
    timer: Option<GpuTimer>,
    /// The GPU time of the last frame drawn with the timer on.
    pub last_gpu_time: Option<Duration>,
}

impl HeadlessRenderer {
    pub fn new() -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let pass = PhongPass::new(&context.device, COLOR_FORMAT);
        Ok(Self { context, pass, target: None, samples: 1, timer: None, last_gpu_time: None })
    }

    /// What the last render uploaded and drew.
    pub fn stats(&self) -> PrepareStats {
        self.pass.stats
    }

    /// A renderer whose pass has these quality settings.
    pub fn with_settings(settings: super::settings::RenderSettings) -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let samples = settings.samples.max(1);
        let format = if samples > 1 { MSAA_COLOR_FORMAT } else { COLOR_FORMAT };
        for format in [format, DEPTH_FORMAT] {
            if !context.adapter.get_texture_format_features(format).flags.sample_count_supported(samples) {
                return Err(RenderError::Unsupported {
                    adapter: context.describe(),
                    what: format!("draw {format:?} with {samples} samples per pixel"),
                });
            }
        }
        let pass = PhongPass::with_settings(&context.device, format, samples, settings);
        Ok(Self { context, pass, target: None, samples, timer: None, last_gpu_time: None })
    }

    /// Times every later frame with timestamp queries, from the first shadow map pass to the end
    /// of the main pass (in [`HeadlessRenderer::last_gpu_time`]); false where the adapter has no
    /// timestamps.
    pub fn time_gpu(&mut self) -> bool {
        self.timer = GpuTimer::new(&self.context.device, &self.context.queue);
        self.timer.is_some()
    }

    /// The pass, to prepare frames in other ways (the benchmarks).
    pub fn pass_mut(&mut self) -> &mut PhongPass {
        &mut self.pass
    }

    /// Renders `view` at `width` x `height` and returns the linear image.
    pub fn render(&mut self, view: &SceneView, width: u32, height: u32) -> Result<LinearImage, RenderError> {
        self.check_size(width, height)?;
        let device = self.context.device.clone();
        super::scoped(&device, || {
            let GpuContext { device, queue, .. } = &self.context;
            self.pass.prepare(device, queue, view, f64::from(width) / f64::from(height));
            self.draw_prepared(width, height, view.background, true)
                .and_then(|image| image.ok_or_else(|| RenderError::Readback("no image came back".into())))
        })
    }

    /// Refuses sizes the adapter cannot draw or read back: a side past its largest texture,
    /// or an image whose read-back buffer exceeds its largest buffer.
    fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        let limits = self.context.device.limits();
        let max = limits.max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        let bytes_per_pixel = if self.samples > 1 { 8 } else { BYTES_PER_PIXEL };
        let row = u64::from(width * bytes_per_pixel).next_multiple_of(u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT));
        let bytes = row * u64::from(height);
        if bytes > limits.max_buffer_size {
            return Err(RenderError::TooManyPixels { width, height, bytes, max_bytes: limits.max_buffer_size });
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
        self.draw_frame(width, height, background, read_back, None)
    }

    /// Draws with `draw` instead of the pass (another renderer sharing the targets: the
    /// benchmarks' naive baseline), and waits for the GPU to finish.
    pub fn draw_other(
        &mut self,
        width: u32,
        height: u32,
        background: glam::DVec3,
        draw: &dyn Fn(&mut wgpu::RenderPass<'_>),
    ) -> Result<(), RenderError> {
        self.draw_frame(width, height, background, false, Some(draw)).map(|_| ())
    }

    fn draw_frame(
        &mut self,
        width: u32,
        height: u32,
        background: glam::DVec3,
        read_back: bool,
        other: Option<&dyn Fn(&mut wgpu::RenderPass<'_>)>,
    ) -> Result<Option<LinearImage>, RenderError> {
        self.check_size(width, height)?;
        if self.target.as_ref().is_none_or(|t| t.width != width || t.height != height) {
            self.target = Some(create_target(&self.context.device, width, height, self.samples));
        }
        let target = self.target.as_ref().expect("created above");
        let GpuContext { device, queue, .. } = &self.context;

        let color_view = target.color.create_view(&wgpu::TextureViewDescriptor::default());
        let multisampled_view =
            target.multisampled.as_ref().map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
        let depth_view = target.depth.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("headless::encoder") });
        if let Some(timer) = &self.timer {
            timer.begin(&mut encoder);
        }
        if other.is_none() {
            self.pass.encode_shadow_maps(device, &mut encoder);
        }
        {
            let bg = background;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("headless::pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: multisampled_view.as_ref().unwrap_or(&color_view),
                    depth_slice: None,
                    resolve_target: multisampled_view.as_ref().map(|_| &color_view),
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
            match other {
                Some(draw) => draw(&mut pass),
                None => self.pass.draw(&mut pass),
            }
        }
        if let Some(timer) = &self.timer {
            timer.end(&mut encoder);
        }
        if !read_back {
            queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
            self.last_gpu_time =
                self.timer.as_ref().map(|t| t.read(device)).transpose().map_err(RenderError::Readback)?;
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
                if target.multisampled.is_some() {
                    let row: &[[u16; 4]] = bytemuck::cast_slice(&row[..(width * 8) as usize]);
                    pixels.extend(row.iter().map(|p| p.map(half_to_f32)));
                } else {
                    let row: &[[f32; 4]] = bytemuck::cast_slice(&row[..(width * BYTES_PER_PIXEL) as usize]);
                    pixels.extend_from_slice(row);
                }
            }
        }
        target.readback.unmap();
        self.last_gpu_time = self.timer.as_ref().map(|t| t.read(device)).transpose().map_err(RenderError::Readback)?;
        Ok(Some(LinearImage { width, height, pixels }))
    }
}

/// IEEE half to f32 (the MSAA read-back; finite values only come out of the shader's clamp-free
/// sum, and infinities and NaN map to their f32 counterparts).
fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = i32::from((h >> 10) & 0x1f);
    let mantissa = f32::from(h & 0x3ff);
    match exponent {
        0 => sign * mantissa * 2f32.powi(-24),
        31 => {
            if mantissa == 0.0 {
                sign * f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => sign * (1.0 + mantissa / 1024.0) * 2f32.powi(e - 15),
    }
}

fn create_target(device: &wgpu::Device, width: u32, height: u32, samples: u32) -> Target {
    let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
    let format = if samples > 1 { MSAA_COLOR_FORMAT } else { COLOR_FORMAT };
    let texture = |label, format, usage, sample_count| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color =
        texture("headless::color", format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC, 1);
    let multisampled =
        (samples > 1).then(|| texture("headless::color_msaa", format, wgpu::TextureUsages::RENDER_ATTACHMENT, samples));
    let depth = texture("headless::depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, samples);
    let bytes_per_pixel = if samples > 1 { 8 } else { BYTES_PER_PIXEL };
    let padded_row_bytes = (width * bytes_per_pixel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("headless::readback"),
        size: u64::from(padded_row_bytes) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    Target { width, height, multisampled, color, depth, readback, padded_row_bytes }
}
