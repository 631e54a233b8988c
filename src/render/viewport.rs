//! The editor viewport's renderer: the Phong pass and the overlay into an sRGB colour texture
//! that a UI shows (the editor hands it to egui), redrawn from the scene's [`DrawSlots`] so only
//! what changed is uploaded.

use super::DEPTH_FORMAT;
use super::PrepareStats;
use super::overlay::{Lines, OverlayPass};
use super::phong::{PhongPass, SlotsSeen};
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::CameraView;

/// The viewport texture's format: the GPU encodes the shader's linear colour to sRGB.
pub const VIEWPORT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The same bytes read without decoding: sRGB-encoded values, as UIs (egui) expect textures.
pub const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The colour and depth targets of one size.
struct Targets {
    size: (u32, u32),
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    display_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
}

/// Renders a scene's draw slots and overlay lines into a texture.
pub struct ViewportRenderer {
    pass: PhongPass,
    overlay: OverlayPass,
    /// Targets of the sizes drawn lately (the full size and a preview's), the last drawn first.
    targets: Vec<Targets>,
    seen: SlotsSeen,
    /// What the last frame did, overlay uploads included.
    pub stats: PrepareStats,
    /// Timestamps around each frame's passes, where the device has them.
    timer: Option<super::gpu_timer::GpuTimer>,
    /// How long the last frame took: recording and submitting, then the GPU until it finished.
    pub last_frame_ms: f64,
    /// The GPU's own time for the last frame's passes, from timestamps (`None`: not available).
    pub last_gpu_ms: Option<f64>,
    /// The first error the GPU reported outside a scope since it was last taken (a scene past
    /// its buffers, say).
    gpu_error: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// Sizes of targets kept: the full size and one preview size.
const TARGETS_KEPT: usize = 2;

/// What to draw in one frame.
pub struct ViewportFrame<'a> {
    pub camera: &'a CameraView,
    pub size: (u32, u32),
    pub background: glam::DVec3,
    pub lines: &'a Lines,
    pub show_light_meshes: bool,
    /// The scene's shadow technique and quality.
    pub shadows: crate::scene::ShadowSettings,
    /// Draw the shadows (`false`: this frame without them, a preview).
    pub frame_shadows: bool,
    /// Draw the big meshes' coarse versions (a preview whose geometry does not fit).
    pub frame_coarse: bool,
}

impl ViewportRenderer {
    /// The GPU's first error since this was last asked, if any.
    pub fn take_gpu_error(&self) -> Option<String> {
        self.gpu_error.lock().ok().and_then(|mut e| e.take())
    }

    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        // A scene the GPU cannot draw is reported, never a panic of the editor.
        let gpu_error = std::sync::Arc::default();
        super::keep_uncaptured_errors(device, std::sync::Arc::clone(&gpu_error));
        Self {
            gpu_error,
            pass: PhongPass::new(device, VIEWPORT_FORMAT).with_coarse_meshes(),
            overlay: OverlayPass::new(device, VIEWPORT_FORMAT, 1),
            targets: Vec::new(),
            seen: SlotsSeen::default(),
            stats: PrepareStats::default(),
            timer: super::gpu_timer::GpuTimer::new(device, queue),
            last_frame_ms: 0.0,
            last_gpu_ms: None,
        }
    }

    /// Forgets what was uploaded for a scene whose slots are gone (another file was opened):
    /// called by [`ViewportRenderer::render`] when the slots are not the ones it drew.
    fn scene_replaced(&mut self, device: &wgpu::Device) {
        self.pass = PhongPass::new(device, VIEWPORT_FORMAT).with_coarse_meshes();
        self.seen = SlotsSeen::default();
    }

    /// Whether some mesh of the last frame has a coarse version a preview could draw.
    pub fn coarse_in_view(&self) -> bool {
        self.pass.coarse_in_view()
    }

    /// Hands over a mesh's upload prepared ahead (`render::mesh_prep`).
    pub fn add_prepared(&mut self, prepared: crate::render::mesh_prep::PreparedMesh) {
        self.pass.prepared_meshes().add(prepared);
    }

    /// The colour texture of the last frame, if one was drawn.
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.targets.first().map(|t| &t.color)
    }

    /// The colour texture as a UI samples it ([`DISPLAY_FORMAT`]: encoded values, no
    /// decoding); it changes only when the size drawn does.
    pub fn texture_view(&self) -> Option<&wgpu::TextureView> {
        self.targets.first().map(|t| &t.display_view)
    }

    /// Uploads what changed, draws a frame and waits for the GPU to finish it (its time is
    /// [`ViewportRenderer::last_frame_ms`]). Returns whether it went into another texture than
    /// the last frame (a new size, or a preview's), so the caller can show the new view.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        slots: &DrawSlots,
        frame: &ViewportFrame<'_>,
    ) -> bool {
        if self.seen.slots.is_some_and(|cursor| !slots.is_same_instance(cursor)) {
            self.scene_replaced(device);
        }
        let started = std::time::Instant::now();
        let (width, height) = (frame.size.0.max(1), frame.size.1.max(1));
        let switched = self.targets.first().is_none_or(|t| t.size != (width, height));
        if switched {
            let targets = match self.targets.iter().position(|t| t.size == (width, height)) {
                Some(at) => self.targets.remove(at),
                None => create_targets(device, (width, height)),
            };
            self.targets.insert(0, targets);
            self.targets.truncate(TARGETS_KEPT);
        }
        let aspect = f64::from(width) / f64::from(height);
        self.pass.set_scene_shadows(frame.shadows);
        self.pass.set_frame_shadows(frame.frame_shadows);
        self.pass.set_frame_coarse(frame.frame_coarse && !frame.frame_shadows);
        self.pass.prepare_slots(device, queue, slots, &mut self.seen, frame.camera, aspect, frame.show_light_meshes);
        let overlay_bytes = self.overlay.prepare(device, queue, frame.camera, aspect, frame.lines);
        self.stats = self.pass.stats;
        self.stats.bytes_uploaded += overlay_bytes;

        let targets = self.targets.first().expect("inserted above");
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewport::encoder") });
        if let Some(timer) = &self.timer {
            timer.begin(&mut encoder);
        }
        self.pass.encode_shadow_maps(device, &mut encoder);
        {
            let bg = frame.background;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewport::pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &targets.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: bg.x, g: bg.y, b: bg.z, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            self.pass.draw(&mut pass);
            self.overlay.draw(&mut pass);
        }
        if let Some(timer) = &self.timer {
            timer.end(&mut encoder);
        }
        let submission = queue.submit([encoder.finish()]);
        // The frame's cost, GPU included: the frame budget needs it, and on a software
        // rasteriser the window's present would wait for this work anyway.
        if let Err(e) = device.poll(wgpu::PollType::Wait { submission_index: Some(submission), timeout: None }) {
            tracing::warn!("waiting for the viewport frame: {e}");
        }
        self.last_frame_ms = started.elapsed().as_secs_f64() * 1e3;
        self.last_gpu_ms = self.timer.as_ref().and_then(|t| t.read(device).ok()).map(|d| d.as_secs_f64() * 1e3);
        switched
    }
}

fn create_targets(device: &wgpu::Device, size: (u32, u32)) -> Targets {
    let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
    let texture = |label, format, usage, view_formats: &[wgpu::TextureFormat]| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats,
        })
    };
    let color = texture(
        "viewport::color",
        VIEWPORT_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        &[DISPLAY_FORMAT],
    );
    let depth = texture("viewport::depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, &[]);
    Targets {
        size,
        color_view: color.create_view(&wgpu::TextureViewDescriptor::default()),
        display_view: color
            .create_view(&wgpu::TextureViewDescriptor { format: Some(DISPLAY_FORMAT), ..Default::default() }),
        color,
        depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
    }
}

/// Reads an RGBA8 texture (the viewport's, [`VIEWPORT_FORMAT`]) back as its stored bytes:
/// sRGB-encoded values, as a screenshot shows them. Waits for the GPU.
pub fn read_back_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<image::RgbaImage, String> {
    let (width, height) = (texture.width(), texture.height());
    let row_bytes = width * 4;
    let padded = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("viewport::readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder =
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewport::readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        sender.send(result).ok();
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| e.to_string())?;
    receiver.recv().map_err(|e| e.to_string())?.map_err(|e| e.to_string())?;
    let mut bytes = Vec::with_capacity((row_bytes * height) as usize);
    {
        let data = slice.get_mapped_range();
        for row in data.chunks_exact(padded as usize) {
            bytes.extend_from_slice(&row[..row_bytes as usize]);
        }
    }
    buffer.unmap();
    image::RgbaImage::from_raw(width, height, bytes).ok_or_else(|| "the read-back has the wrong size".to_owned())
}
