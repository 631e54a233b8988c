//! The editor viewport's renderer: the Phong pass and the overlay into an sRGB colour texture
//! that a UI shows (the editor hands it to egui), redrawn from the scene's [`DrawSlots`] so only
//! what changed is uploaded.

use super::overlay::{Lines, OverlayPass};
use super::phong::{DEPTH_FORMAT, PhongPass, PrepareStats, SlotsSeen};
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
    targets: Option<Targets>,
    seen: SlotsSeen,
    /// What the last frame did, overlay uploads included.
    pub stats: PrepareStats,
}

/// What to draw in one frame.
pub struct ViewportFrame<'a> {
    pub camera: &'a CameraView,
    pub size: (u32, u32),
    pub background: glam::DVec3,
    pub lines: &'a Lines,
    pub show_light_meshes: bool,
    /// The scene's shadow technique and quality.
    pub shadows: crate::scene::ShadowSettings,
}

impl ViewportRenderer {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            pass: PhongPass::new(device, VIEWPORT_FORMAT),
            overlay: OverlayPass::new(device, VIEWPORT_FORMAT, 1),
            targets: None,
            seen: SlotsSeen::default(),
            stats: PrepareStats::default(),
        }
    }

    /// Forgets what was uploaded for a scene whose slots are gone (another file was opened):
    /// called by [`ViewportRenderer::render`] when the slots are not the ones it drew.
    fn scene_replaced(&mut self, device: &wgpu::Device) {
        self.pass = PhongPass::new(device, VIEWPORT_FORMAT);
        self.seen = SlotsSeen::default();
    }

    /// The colour texture of the last frame, if one was drawn.
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|t| &t.color)
    }

    /// The colour texture as a UI samples it ([`DISPLAY_FORMAT`]: encoded values, no
    /// decoding); it changes only when the size does.
    pub fn texture_view(&self) -> Option<&wgpu::TextureView> {
        self.targets.as_ref().map(|t| &t.display_view)
    }

    /// Uploads what changed and draws a frame. Returns whether the target was (re)created, so
    /// the caller can register the new view with its UI.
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
        let (width, height) = (frame.size.0.max(1), frame.size.1.max(1));
        let recreated = self.targets.as_ref().is_none_or(|t| t.size != (width, height));
        if recreated {
            self.targets = Some(create_targets(device, (width, height)));
        }
        let aspect = f64::from(width) / f64::from(height);
        self.pass.set_scene_shadows(frame.shadows);
        self.pass.prepare_slots(device, queue, slots, &mut self.seen, frame.camera, aspect, frame.show_light_meshes);
        let overlay_bytes = self.overlay.prepare(device, queue, frame.camera, aspect, frame.lines);
        self.stats = self.pass.stats;
        self.stats.bytes_uploaded += overlay_bytes;

        let targets = self.targets.as_ref().expect("created above");
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewport::encoder") });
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
        queue.submit([encoder.finish()]);
        recreated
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
