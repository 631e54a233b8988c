//! A headless editor driven frame by frame with synthetic pointer and key events, rendered on
//! whatever GPU adapter wgpu finds: what `lantern bench interactive` measures.

use super::app::EditorApp;
use super::document::Document;
use super::frame::FramePainter;
use egui::{Event, Modifiers, PointerButton, Pos2};
use glam::DVec3;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// A headless editor window: the app, its egui context and the painter into an offscreen target.
pub(super) struct Bench {
    pub(super) app: EditorApp,
    pub(super) ctx: egui::Context,
    pub(super) painter: FramePainter,
    pub(super) target: wgpu::Texture,
    pub(super) size: [u32; 2],
    pub(super) started: Instant,
    /// When the last frame asked for the next one (within [`IDLE_AFTER`]).
    pub(super) next_at: Option<Instant>,
    /// When it asked for the next one, however far ahead.
    pub(super) wants_at: Option<Instant>,
}

impl Bench {
    pub(super) fn new(doc: Document, config_dir: PathBuf, size: [u32; 2], budget_on: bool) -> anyhow::Result<Self> {
        let gpu = crate::render::GpuContext::new_headless()?;
        // What the window's surface has (`window`): a plain 8-bit format.
        let format = wgpu::TextureFormat::Rgba8Unorm;
        let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("bench::window"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let mut app = EditorApp::new(doc, config_dir);
        app.state.session.autosave.idle = Duration::from_hours(1);
        if !budget_on {
            app.state.viewport.frame_budget_ms = 0.0;
        }
        let painter = FramePainter::new(gpu.device, gpu.queue, format);
        Ok(Self {
            app,
            ctx: egui::Context::default(),
            painter,
            target,
            size,
            started: Instant::now(),
            next_at: None,
            wants_at: None,
        })
    }

    /// One frame with `events`; returns its wall time in milliseconds.
    pub(super) fn frame(&mut self, events: Vec<Event>, modifiers: Modifiers) -> f64 {
        let mut input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                Pos2::ZERO,
                egui::vec2(self.size[0] as f32, self.size[1] as f32),
            )),
            time: Some(self.started.elapsed().as_secs_f64()),
            focused: true,
            modifiers,
            events,
            ..Default::default()
        };
        input.viewports.entry(egui::ViewportId::ROOT).or_default().native_pixels_per_point = Some(1.0);
        let view = self.target.create_view(&wgpu::TextureViewDescriptor::default());
        let device = self.painter.device.clone();
        let target = move || {
            let present: Box<dyn FnOnce()> = Box::new(move || {
                // A software rasteriser's present waits for the frame: so does this.
                device.poll(wgpu::PollType::wait_indefinitely()).ok();
            });
            Some((view, present))
        };
        let outcome = self.painter.frame(&self.ctx, &mut self.app, input, self.size, target);
        // A wish for a frame more than a few seconds away (a tooltip's, autosave's idle timer)
        // is idle here: the gestures and the settling it waits for take less.
        self.next_at = (outcome.repaint_delay < IDLE_AFTER).then(|| Instant::now() + outcome.repaint_delay);
        self.wants_at = Instant::now().checked_add(outcome.repaint_delay);
        outcome.frame_ms
    }

    /// Frames until nothing asks for one (at most `limit`), each when it was asked for.
    pub(super) fn run_until_idle(&mut self, limit: usize) -> usize {
        let mut frames = 0;
        while let Some(at) = self.next_at {
            if frames >= limit {
                break;
            }
            std::thread::sleep(at.saturating_duration_since(Instant::now()));
            self.frame(Vec::new(), Modifiers::NONE);
            frames += 1;
        }
        frames
    }

    pub(super) fn gpu(&self) -> &super::viewport_gpu::ViewportGpu {
        self.app.gpu.as_ref().expect("a frame was drawn")
    }

    /// Where the world point `p` is in the window.
    pub(super) fn on_screen(&self, p: DVec3) -> Option<Pos2> {
        let rect = self.app.state.viewport.rect;
        let aspect = f64::from(rect.width()) / f64::from(rect.height().max(1.0));
        let at = self.app.state.camera.project(p, aspect)?;
        Some(egui::pos2(rect.left() + at.x as f32 * rect.width(), rect.top() + at.y as f32 * rect.height()))
    }

    pub(super) fn select(&mut self, name: &str) -> Option<u64> {
        let world = &mut self.app.state.doc.scene_for_queries().world;
        let id = world
            .query::<(&crate::scene::components::EntityId, &crate::scene::components::Name)>()
            .iter(world)
            .find(|(_, n)| n.0 == name)
            .map(|(id, _)| id.0)?;
        self.app.state.doc.select(vec![id]);
        Some(id)
    }
}

pub(super) fn button(pos: Pos2, which: PointerButton, pressed: bool) -> Event {
    Event::PointerButton { pos, button: which, pressed, modifiers: Modifiers::NONE }
}

pub(super) fn key(key: egui::Key, pressed: bool) -> Event {
    Event::Key { key, pressed, repeat: false, modifiers: Modifiers::NONE, physical_key: None }
}

/// A frame asked for further ahead than this counts as none (see [`Bench::frame`]).
pub(super) const IDLE_AFTER: Duration = Duration::from_secs(5);
