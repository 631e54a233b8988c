//! The editor's window: winit events into egui (egui-winit), the UI and the viewport drawn with
//! wgpu (egui-wgpu). Frames are drawn only when egui or the viewport asks for one: an idle
//! editor draws nothing.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::app::EditorApp;
use super::document::Document;
use super::frame::FramePainter;

/// Opens the editor on `path` (a scene or a model) or the built-in default scene.
pub fn run(path: Option<&Path>, import: crate::import::ImportOptions) -> anyhow::Result<()> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        anyhow::bail!(
            "no display: the editor needs a window, and neither DISPLAY nor WAYLAND_DISPLAY is set. \
             Without a display, render images with `lantern render [SCENE] -o out.png`"
        );
    }
    let config_dir = super::layout::config_dir();
    // Read with the folders this user trusts, so their own scene opens once, without a question.
    let trusted = super::layout::EditorSettings::load(&config_dir).trusted_dirs;
    let doc = match path {
        Some(p) => Document::open_trusting(p, import, &trusted)?,
        None => Document::default_scene(),
    };
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow::anyhow!("could not connect to the display ({e}); without one, use `lantern render [SCENE] -o out.png`")
    })?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut handler = Handler { app: EditorApp::new(doc, config_dir), window: None, error: None, next_repaint: None };
    event_loop.run_app(&mut handler)?;
    match handler.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct Handler {
    app: EditorApp,
    window: Option<WindowState>,
    error: Option<anyhow::Error>,
    /// When egui asked to be repainted after a delay (a tooltip, a blinking cursor).
    next_repaint: Option<Instant>,
}

struct WindowState {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    egui: egui_winit::State,
    painter: FramePainter,
    title: String,
}

impl WindowState {
    fn new(event_loop: &ActiveEventLoop, title: &str) -> anyhow::Result<Self> {
        let attributes =
            Window::default_attributes().with_title(title).with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, Some(&surface)))
            .map_err(|e| anyhow::anyhow!("no GPU adapter can draw to the window: {e}"))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lantern::editor"),
            required_limits: crate::render::required_limits(&adapter),
            // Timestamps, where the adapter has them, for the viewport's GPU time (Stats).
            required_features: adapter.features() & crate::render::gpu_timer::TIMER_FEATURES,
            ..Default::default()
        }))?;
        let caps = surface.get_capabilities(&adapter);
        // A plain 8-bit format, as egui prefers: egui's colours are sRGB-encoded already and
        // blended as such, and the viewport's encoded values pass through unchanged. An sRGB
        // target would have every pixel decoded in the shader and encoded again on store
        // (slower on a software rasteriser, and a rounding step away from the viewport's bytes).
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| anyhow::anyhow!("the window's surface offers no format: {e}"))?;
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let ctx = egui::Context::default();
        let max_texture_side = device.limits().max_texture_dimension_2d as usize;
        let egui = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_texture_side),
        );
        tracing::info!("editor on {} ({:?})", adapter.get_info().name, adapter.get_info().backend);
        let painter = FramePainter::new(device, queue, format);
        Ok(Self { window, surface, config, egui, painter, title: title.to_owned() })
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width > 0 && height > 0 {
            self.config.width = width;
            self.config.height = height;
            self.surface.configure(&self.painter.device, &self.config);
        }
    }

    /// One frame: the UI, the viewport if it changed, then egui on top. Returns when the next
    /// frame is wanted.
    fn frame(&mut self, app: &mut EditorApp) -> Duration {
        let input = self.egui.take_egui_input(&self.window);
        let ctx = self.egui.egui_ctx().clone();
        let device = self.painter.device.clone();
        let (surface, config, window) = (&self.surface, &self.config, &self.window);
        let target = || {
            let frame = match surface.get_current_texture() {
                wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
                wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                    surface.configure(&device, config);
                    return None;
                }
                _ => return None,
            };
            let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
            let window = window.clone();
            let present: Box<dyn FnOnce()> = Box::new(move || {
                window.pre_present_notify();
                frame.present();
            });
            Some((view, present))
        };
        let outcome = self.painter.frame(&ctx, app, input, [self.config.width, self.config.height], target);
        self.egui.handle_platform_output(&self.window, outcome.platform_output);
        let title = app.title();
        if title != self.title {
            self.window.set_title(&title);
            self.title = title;
        }
        outcome.repaint_delay
    }
}

/// Whether a window event needs a frame, given egui-winit's answer. egui-winit says yes to
/// `RedrawRequested` itself: obeyed, every frame asked for the next one, and an idle editor drew
/// about 26 frames a second (1.4 of two cores, measured under Xvfb). A frame asks for the next
/// only through its own repaint delay.
fn event_wants_frame(event: &WindowEvent, egui_repaint: bool) -> bool {
    egui_repaint && !matches!(event, WindowEvent::RedrawRequested)
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        match WindowState::new(event_loop, &self.app.title()) {
            Ok(state) => {
                state.window.request_redraw();
                self.window = Some(state);
            }
            Err(e) => {
                self.error = Some(e.context("could not open the editor window; without one, use `lantern render`"));
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(state) = &mut self.window else { return };
        let response = state.egui.on_window_event(&state.window, &event);
        let repaint = event_wants_frame(&event, response.repaint);
        if repaint && tracing::enabled!(target: "lantern::repaint", tracing::Level::DEBUG) {
            tracing::debug!(target: "lantern::repaint", "window event asks for a frame: {event:?}");
        }
        match event {
            WindowEvent::CloseRequested => {
                self.app.request_quit();
                state.window.request_redraw();
            }
            WindowEvent::Resized(size) => {
                state.resize(size.width, size.height);
                state.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                let delay = state.frame(&mut self.app);
                tracing::debug!(target: "lantern::repaint", "the next frame wanted in {delay:?}");
                self.next_repaint = None;
                if delay.is_zero() {
                    state.window.request_redraw();
                } else if delay < Duration::from_hours(1) {
                    self.next_repaint = Some(Instant::now() + delay);
                }
            }
            _ => {}
        }
        if repaint {
            state.window.request_redraw();
        }
        if self.app.state.quit {
            self.app.state.before_exit();
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        match self.next_repaint {
            Some(at) if at <= Instant::now() => {
                self.next_repaint = None;
                if let Some(state) = &self.window {
                    state.window.request_redraw();
                }
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Some(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}

#[cfg(test)]
mod tests {
    use winit::event::WindowEvent;

    use super::event_wants_frame;

    #[test]
    fn a_frame_does_not_ask_for_the_next_by_being_drawn() {
        assert!(!event_wants_frame(&WindowEvent::RedrawRequested, true));
        assert!(event_wants_frame(&WindowEvent::Focused(true), true));
        assert!(!event_wants_frame(&WindowEvent::Focused(true), false));
    }
}
