//! One editor frame, the same for the window and for `lantern bench interactive`: the UI pass,
//! the viewport if it needs drawing, egui painted into a target, and what the frame cost (fed to
//! the viewport's frame budget). The window supplies its surface's texture; the benchmark its
//! own.

use std::time::{Duration, Instant};

use super::app::EditorApp;

/// What one frame did.
pub struct FrameOutcome {
    /// Wall time of the whole frame: UI, viewport, egui's drawing.
    pub frame_ms: f64,
    /// Whether the viewport was drawn in it.
    pub drew_viewport: bool,
    /// When the frame wants the next one: egui's wish, or sooner to draw the full picture in
    /// place of a preview.
    pub repaint_delay: Duration,
    /// What the platform should do (the cursor, copied text, the window title).
    pub platform_output: egui::PlatformOutput,
}

/// The GPU side of the editor's frames: egui's renderer on a device.
pub struct FramePainter {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub renderer: egui_wgpu::Renderer,
}

impl FramePainter {
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, format: wgpu::TextureFormat) -> Self {
        let renderer = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        Self { device, queue, renderer }
    }

    /// Runs the UI on `input`, draws the viewport if it changed, and paints egui into the
    /// target `target()` hands out (called once the UI has run; `None`: the frame is not shown,
    /// a lost surface), then calls the `present` it handed out with it (the window presents;
    /// the benchmark waits for the GPU, as a software rasteriser's present does).
    pub fn frame(
        &mut self,
        ctx: &egui::Context,
        app: &mut EditorApp,
        input: egui::RawInput,
        size_px: [u32; 2],
        target: impl FnOnce() -> Option<(wgpu::TextureView, Box<dyn FnOnce()>)>,
    ) -> FrameOutcome {
        let started = Instant::now();
        let output = ctx.run_ui(input, |ui| app.ui(ui));
        if tracing::enabled!(target: "lantern::repaint", tracing::Level::DEBUG) {
            // Why this frame was drawn (RUST_LOG=lantern::repaint=debug): idle must be idle.
            tracing::debug!(target: "lantern::repaint", "frame after {:?}", ctx.repaint_causes());
        }
        let drew_viewport = app.render_viewport(&self.device, &self.queue, &mut self.renderer);

        let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
        for (id, delta) in &output.textures_delta.set {
            self.renderer.update_texture(&self.device, &self.queue, *id, delta);
        }
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size_px, pixels_per_point: output.pixels_per_point };
        if let Some((view, present)) = target() {
            let mut encoder =
                self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("editor::egui") });
            let mut commands = self.renderer.update_buffers(&self.device, &self.queue, &mut encoder, &jobs, &screen);
            {
                let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("editor::egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                });
                self.renderer.render(&mut pass.forget_lifetime(), &jobs, &screen);
            }
            commands.push(encoder.finish());
            self.queue.submit(commands);
            present();
        }
        for id in &output.textures_delta.free {
            self.renderer.free_texture(id);
        }
        let frame_ms = started.elapsed().as_secs_f64() * 1e3;
        app.state.viewport.frame_ms = frame_ms;
        app.state.viewport.frame_ended(Instant::now());
        let egui_delay = output.viewport_output.get(&egui::ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        let repaint_delay = match &mut app.gpu {
            Some(gpu) => {
                // What the frame cost outside the viewport: the budget leaves room for it.
                gpu.budget.record_ui(frame_ms - if drew_viewport { gpu.render_ms } else { 0.0 });
                // The corner mark described the picture before this frame's: one more frame says
                // what is on screen now.
                let stale_mark = app.state.viewport.mark_shown.get().is_some_and(|q| q != gpu.shown);
                // A preview on screen: wake to draw the full picture once input stops.
                let delay = gpu.settle_in().map_or(egui_delay, |settle| egui_delay.min(settle));
                if stale_mark { Duration::ZERO } else { delay }
            }
            None => egui_delay,
        };
        FrameOutcome { frame_ms, drew_viewport, repaint_delay, platform_output: output.platform_output }
    }
}
