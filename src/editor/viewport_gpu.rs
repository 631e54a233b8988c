//! The viewport's GPU side: the renderer drawing the scene into a texture egui shows, redrawn
//! only when what it shows changed, at the frame budget's quality while the user interacts
//! and in full once input stops.

use super::state::EditorState;
use super::viewport_overlay::overlay_lines;
use crate::render::PrepareStats;
use crate::render::budget::{FrameBudget, Quality};
use crate::render::overlay::Lines;
use crate::render::viewport::{ViewportFrame, ViewportRenderer};
use crate::scene::redraw::{Redraw, RedrawRequests};
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::CameraView;
use glam::DVec3;
use std::time::Instant;

impl ViewportGpu {
    /// The GPU's first error since this was last asked (the viewport could not draw the scene).
    pub fn take_gpu_error(&self) -> Option<String> {
        self.renderer.take_gpu_error()
    }
}

/// The viewport's GPU side: the renderer and the texture egui shows.
pub struct ViewportGpu {
    renderer: ViewportRenderer,
    pub texture_id: Option<egui::TextureId>,
    redraw: Redraw,
    last_view: Option<CameraView>,
    last_size: (u32, u32),
    last_lines: Lines,
    /// The scene settings the last frame was drawn with: background and shadows.
    last_settings: Option<(DVec3, crate::scene::ShadowSettings)>,
    /// Viewport frames drawn so far (an idle editor draws none).
    pub frames: u64,
    /// Wall time of the last viewport frame, the GPU's work included (the renderer waits for
    /// it), milliseconds.
    pub render_ms: f64,
    /// The GPU's own time for the last viewport frame, from timestamp queries where the
    /// adapter has them.
    pub gpu_ms: Option<f64>,
    pub stats: PrepareStats,
    /// Chooses each frame's quality while the user interacts.
    pub budget: FrameBudget,
    /// The quality of the picture on screen.
    pub shown: Quality,
    /// When the picture on screen, a preview, was drawn: the full one follows once input stops
    /// or nothing has changed for [`SETTLE_AFTER`].
    preview_at: Option<Instant>,
    /// The render scales previews have used, lowest first (for `lantern bench interactive`).
    pub scales_used: Vec<f32>,
    /// Some preview was drawn without shadows.
    pub previews_without_shadows: bool,
    /// Some preview drew the big meshes' coarse versions.
    pub previews_coarse: bool,
    /// Pipelines built as of the last frame (a frame that builds one is not measured).
    pipelines_seen: u32,
}

/// How long a preview stays on screen while nothing changes (the pointer held still in a drag)
/// before the full picture is drawn.
pub const SETTLE_AFTER: std::time::Duration = std::time::Duration::from_millis(150);

impl ViewportGpu {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        Self {
            renderer: ViewportRenderer::new(device, queue),
            texture_id: None,
            redraw: Redraw::default(),
            last_view: None,
            last_size: (0, 0),
            last_lines: Lines::default(),
            last_settings: None,
            frames: 0,
            render_ms: 0.0,
            gpu_ms: None,
            stats: PrepareStats::default(),
            budget: FrameBudget::default(),
            shown: Quality::FULL,
            preview_at: None,
            scales_used: Vec::new(),
            previews_without_shadows: false,
            previews_coarse: false,
            pipelines_seen: 0,
        }
    }

    /// Hands over a mesh's upload prepared ahead (an import's worker made it).
    pub fn add_prepared(&mut self, prepared: crate::render::mesh_prep::PreparedMesh) {
        self.renderer.add_prepared(prepared);
    }

    /// When the window should wake to draw the full picture in place of a preview, if one is
    /// on screen.
    pub fn settle_in(&self) -> Option<std::time::Duration> {
        self.preview_at.map(|at| SETTLE_AFTER.saturating_sub(at.elapsed()))
    }

    /// Draws a frame when the scene, its settings, the camera, the size or the overlay
    /// changed, or when a preview is on screen and input has stopped. While `interacting` (a
    /// drag, an orbit, a Blender-style transform) the frame keeps to the budget.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        egui_renderer: &mut egui_wgpu::Renderer,
        state: &EditorState,
    ) -> bool {
        let size = state.viewport.size_px;
        if size.0 == 0 || size.1 == 0 {
            return false;
        }
        let view = state.camera.view();
        let lines = overlay_lines(state);
        let background = state.doc.scene().settings().background_rgb();
        let shadows = state.doc.scene().settings().shadows;
        let requests = RedrawRequests {
            camera_moved: self.last_view != Some(view),
            resized: self.last_size != size,
            ui: self.last_lines != lines,
            input: self.last_settings != Some((background, shadows)),
        };
        let interacting = state.viewport.interacting;
        self.budget.budget_ms = state.viewport.frame_budget_ms;
        self.budget.enabled = state.viewport.frame_budget_ms > 0.0;
        let changed = self.redraw.needed(state.doc.scene(), requests);
        let settle = !changed
            && !self.shown.is_full()
            && (!interacting || self.preview_at.is_some_and(|at| at.elapsed() >= SETTLE_AFTER));
        if !changed && !settle {
            return false;
        }
        let pixels = u64::from(size.0) * u64::from(size.1);
        self.budget.coarse_available = self.renderer.coarse_in_view();
        let quality = if settle { Quality::FULL } else { self.budget.choose(interacting, pixels) };
        let drawn = (
            ((size.0 as f32 * quality.scale).round() as u32).max(1),
            ((size.1 as f32 * quality.scale).round() as u32).max(1),
        );
        let slots = state.doc.world().resource::<DrawSlots>();
        let frame = ViewportFrame {
            camera: &view,
            size: drawn,
            background,
            lines: &lines,
            show_light_meshes: true,
            shadows,
            frame_shadows: quality.shadows,
            frame_coarse: quality.coarse,
        };
        let switched = self.renderer.render(device, queue, slots, &frame);
        if switched {
            let texture_view = self.renderer.texture_view().expect("just rendered");
            // A preview is magnified smoothly; the full picture maps pixel to pixel.
            let filter = if quality.scale < 1.0 { wgpu::FilterMode::Linear } else { wgpu::FilterMode::Nearest };
            match self.texture_id {
                None => {
                    self.texture_id = Some(egui_renderer.register_native_texture(device, texture_view, filter));
                }
                Some(id) => {
                    egui_renderer.update_egui_texture_from_wgpu_texture(device, texture_view, filter, id);
                }
            }
        }
        self.last_view = Some(view);
        self.last_size = size;
        self.last_lines = lines;
        self.last_settings = Some((background, shadows));
        self.frames += 1;
        self.stats = self.renderer.stats;
        self.render_ms = self.renderer.last_frame_ms;
        self.gpu_ms = self.renderer.last_gpu_ms;
        // A frame that built pipelines (the first, a new kind of light or material) or drew
        // into a new target says nothing about what the next ones cost.
        let one_off = self.stats.pipelines != self.pipelines_seen || (switched && self.frames == 1);
        self.pipelines_seen = self.stats.pipelines;
        if !one_off {
            self.budget.record(quality, pixels, self.render_ms, None);
        }
        self.shown = quality;
        self.preview_at = (!quality.is_full()).then(Instant::now);
        if !quality.is_full() {
            if !self.scales_used.contains(&quality.scale) {
                self.scales_used.push(quality.scale);
                self.scales_used.sort_by(f32::total_cmp);
            }
            self.previews_without_shadows |= !quality.shadows;
            self.previews_coarse |= quality.coarse;
        }
        true
    }

    /// What the picture on screen is, for the viewport's mark: "full, exact shadows", "preview
    /// 1/2, no shadows".
    pub fn mark(&self, shadows: crate::scene::ShadowSettings) -> String {
        let technique = match shadows.technique {
            crate::scene::ShadowTechnique::Exact => "exact".to_owned(),
            crate::scene::ShadowTechnique::Maps => format!("maps {}, PCF {}", shadows.map_size, shadows.pcf),
        };
        if self.shown.is_full() {
            format!("full: {technique}")
        } else if self.shown.shadows {
            format!("preview {}: {technique}", self.shown.scale_text())
        } else if self.shown.coarse {
            format!("preview {}: no shadows, coarse meshes", self.shown.scale_text())
        } else {
            format!("preview {}: no shadows", self.shown.scale_text())
        }
    }

    /// The texture of the last frame (for tests that read the viewport back).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.renderer.texture()
    }
}
