//! The Viewport panel: shows the renderer's texture, turns mouse and keys into camera moves,
//! picks on click, runs the transform gizmo on the selection (lights included), and builds the
//! overlay (grid, axes, selection boxes, light cones, camera frustums).

use std::collections::HashSet;
use std::time::Instant;

use bevy_ecs::prelude::ChildOf;
use egui::{Color32, PointerButton, Pos2, Rect, Sense};
use glam::{DAffine3, DQuat, DVec2, DVec3, Vec4};
use transform_gizmo_egui::math::Transform as GizmoTransform;
use transform_gizmo_egui::{GizmoConfig, GizmoInteraction, GizmoMode, GizmoOrientation};

use super::document::{Edit, Property};
use super::layout::Keymap;
use super::placement::snap_to;
use super::state::EditorState;
use super::ui_command::UiCommand;
use super::viewport_state::{GizmoKind, SceneExtent, keep_unchanged, select, with_descendants};
use crate::render::PrepareStats;
use crate::render::budget::{FrameBudget, Quality};
use crate::render::overlay::Lines;
use crate::render::viewport::{ViewportFrame, ViewportRenderer};
use crate::scene::components::{Camera, GlobalTransform, Light, LightKind, Transform};
use crate::scene::pick::pick;
use crate::scene::redraw::{Redraw, RedrawRequests};
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::CameraView;

/// The highlight colour of selected entities (the active one is brighter).
const SELECTED: Vec4 = Vec4::new(1.0, 0.15, 0.0, 1.0);
const ACTIVE: Vec4 = Vec4::new(1.0, 0.35, 0.0, 1.0);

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

/// The Viewport panel.
pub fn show(ui: &mut egui::Ui, state: &mut EditorState, gpu: Option<&ViewportGpu>) {
    // The toolbar has its own strip above the picture, so the gizmo is never under it.
    let full = ui.available_rect_before_wrap();
    let bar = Rect::from_min_size(full.min, egui::vec2(full.width(), TOOLBAR_HEIGHT));
    let rect = Rect::from_min_max(egui::pos2(full.min.x, bar.max.y), full.max);
    toolbar(ui, state, bar);
    let ppp = ui.ctx().pixels_per_point();
    state.viewport.rect = rect;
    state.viewport.panel_rect = full;
    state.viewport.size_px = ((rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32);
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    if let Some(id) = gpu.and_then(|g| g.texture_id) {
        painter.image(id, rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
    } else {
        painter.rect_filled(rect, 0.0, Color32::from_gray(20));
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "No GPU adapter: the viewport cannot be drawn (lantern render uses the reference renderer)",
            egui::FontId::proportional(14.0),
            Color32::LIGHT_GRAY,
        );
    }
    super::probe_panel::false_colour_overlay(ui, state, rect, &painter);
    marks(ui, state, gpu, rect, &painter);
    let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };

    if let Some(kind) = state.viewport.modal_pending.take() {
        // The duplicate just made follows the mouse; it and its move are one step.
        let mouse = ui.input(|i| i.pointer.hover_pos()).unwrap_or(rect.center());
        let step = state.doc.history().serial();
        state.viewport.modal = super::viewport_state::ModalTransform::start(state, kind, mouse).map(|mut m| {
            m.duplicate_step = Some(step);
            m
        });
    }
    state.viewport.interacting = state.viewport.modal.is_some()
        || state.viewport.flying
        || state.viewport.gizmo_active
        || state.viewport.handle_drag.is_some()
        || ui.input(|i| {
            (i.pointer.any_down() && i.pointer.hover_pos().is_some_and(|p| rect.contains(p)))
                || i.time_since_last_scroll() < 0.25
        })
        || response.dragged();
    if super::modal::run(ui, state, rect, aspect) {
        // A Blender-style transform has the pointer and the keys.
        return;
    }
    camera_input(ui, state, &response, aspect, to_ndc);
    // The selected light's handles (cutoff, falloff, range) come before the gizmo: a press on
    // one is theirs.
    let handles_took_it = super::light_handles::run(ui, state, &response, rect, aspect);
    let gizmo_took_it = if handles_took_it { true } else { gizmo(ui, state, rect, aspect) };

    let modifiers = ui.input(|i| i.modifiers);
    if response.clicked_by(PointerButton::Primary)
        && (state.viewport.probe_tool || modifiers.alt)
        && let Some(at) = response.interact_pointer_pos()
    {
        let scale = ui.ctx().pixels_per_point();
        let pixel = ((at - rect.min) * scale).max(egui::Vec2::ZERO);
        super::probe_panel::start(state, (pixel.x as u32, pixel.y as u32));
        return;
    }
    // Holding I (without Ctrl) over the viewport probes the pixel under the cursor as it moves.
    // Not while a text field has the keyboard: an "i" typed into the inspector is not a probe.
    held_keys(ui, state, &response, rect, aspect);
    if response.clicked_by(PointerButton::Primary)
        && !gizmo_took_it
        && let Some(at) = response.interact_pointer_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let hit = pick(state.doc.world().resource::<DrawSlots>(), ray).map(|h| h.entity_id);
        let selection = select(state.doc.selection(), hit, modifiers.shift || modifiers.command);
        state.doc.select(selection);
    }
    box_select(ui, state, &response, rect, aspect, gizmo_took_it);
    context_menu(state, &response, aspect, to_ndc);
}

/// The probed pixel's mark, what the picture is (full or a preview) in the corner, and the scene
/// camera's frame while the view looks through it.
fn marks(ui: &egui::Ui, state: &EditorState, gpu: Option<&ViewportGpu>, rect: Rect, painter: &egui::Painter) {
    if state.viewport.through_camera.is_some_and(|v| v == state.camera.view()) {
        // What a render at the Render window's size captures: the camera's vertical field of
        // view, so the frame is the viewport's height at the render's aspect, centred.
        let (w, h) = state.jobs.render.size;
        let aspect = w.max(1) as f32 / h.max(1) as f32;
        let size = if rect.height() * aspect <= rect.width() {
            egui::vec2(rect.height() * aspect, rect.height())
        } else {
            egui::vec2(rect.width(), rect.width() / aspect)
        };
        let frame = Rect::from_center_size(rect.center(), size);
        let dim = Color32::from_black_alpha(110);
        for outside in [
            Rect::from_min_max(rect.min, egui::pos2(frame.left(), rect.bottom())),
            Rect::from_min_max(egui::pos2(frame.right(), rect.top()), rect.max),
            Rect::from_min_max(egui::pos2(frame.left(), rect.top()), egui::pos2(frame.right(), frame.top())),
            Rect::from_min_max(egui::pos2(frame.left(), frame.bottom()), egui::pos2(frame.right(), rect.bottom())),
        ] {
            painter.rect_filled(outside, 0.0, dim);
        }
        painter.rect_stroke(frame, 0.0, egui::Stroke::new(1.5, Color32::from_gray(230)), egui::StrokeKind::Inside);
        let name = state.doc.scene().settings().active_camera.clone().unwrap_or_else(|| "Camera".to_owned());
        painter.text(
            frame.left_top() + egui::vec2(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            format!("{name}: {w} x {h} (Render window size)"),
            egui::FontId::proportional(12.0),
            Color32::from_gray(230),
        );
    }
    if let Some(probe) = &state.viewport.probe {
        // The probed pixel, marked where it is.
        let ppp = ui.ctx().pixels_per_point();
        let at = rect.min + egui::vec2(probe.pixel.0 as f32 + 0.5, probe.pixel.1 as f32 + 0.5) / ppp;
        let mark = [egui::Stroke::new(3.0, Color32::from_black_alpha(180)), egui::Stroke::new(1.0, Color32::WHITE)];
        for stroke in mark {
            painter.circle_stroke(at, 6.0, stroke);
            for d in [egui::vec2(1.0, 0.0), egui::vec2(0.0, 1.0)] {
                painter.line_segment([at + d * 9.0, at + d * 14.0], stroke);
                painter.line_segment([at - d * 9.0, at - d * 14.0], stroke);
            }
        }
    }
    if let Some(gpu) = gpu {
        // What the picture is: the full one with the scene's settings, or a preview while dragging.
        let mark = gpu.mark(state.doc.scene().settings().shadows);
        state.viewport.mark_shown.set(Some(gpu.shown));
        let color =
            if gpu.shown.is_full() { Color32::from_rgb(150, 210, 150) } else { Color32::from_rgb(240, 190, 90) };
        let at = rect.right_bottom() - egui::vec2(8.0, 6.0);
        let galley = painter.layout_no_wrap(mark, egui::FontId::proportional(12.0), color);
        let text_rect = egui::Align2::RIGHT_BOTTOM.anchor_size(at, galley.size());
        painter.rect_filled(text_rect.expand(3.0), 3.0, Color32::from_black_alpha(140));
        painter.galley(text_rect.min, galley, color);
    }
}

/// Keys over the viewport that act where the pointer is: T aims the selected lights at the
/// surface under it; holding I probes the pixel under it.
fn held_keys(ui: &egui::Ui, state: &mut EditorState, response: &egui::Response, rect: Rect, aspect: f64) {
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };
    // T over the viewport: the selected lights and cameras look at the point under the pointer.
    if !ui.ctx().egui_wants_keyboard_input()
        && response.hovered()
        && ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::T))
        && let Some(at) = response.hover_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let slots = state.doc.world().resource::<DrawSlots>();
        match crate::scene::pick::pick_where(slots, ray, |item| !item.mesh.is_light_mesh()) {
            Some(hit) => state.aim_selection_at(hit.point, None),
            None => state.info("nothing under the pointer to aim at"),
        }
    }
    // A hold begins with a press of I alone; Ctrl+I (import) is a chord, never the hold, even
    // when Ctrl is let go before the I.
    let (pressed_alone, chord, down) = ui.input(|i| {
        let mut alone = false;
        let mut chord = false;
        for event in &i.events {
            if let egui::Event::Key { key: egui::Key::I, pressed: true, repeat: false, modifiers, .. } = event {
                if modifiers.is_none() {
                    alone = true;
                } else {
                    chord = true;
                }
            }
        }
        (alone, chord, i.key_down(egui::Key::I))
    });
    if chord || !down {
        state.viewport.holding_i = false;
    } else if pressed_alone {
        state.viewport.holding_i = true;
    }
    let holding_i = state.viewport.holding_i && !ui.ctx().egui_wants_keyboard_input();
    if holding_i && let Some(at) = response.hover_pos() {
        let scale = ui.ctx().pixels_per_point();
        let pixel = ((at - rect.min) * scale).max(egui::Vec2::ZERO);
        let pixel = (pixel.x as u32, pixel.y as u32);
        if state.viewport.probe.as_ref().is_none_or(|p| p.pixel != pixel) {
            super::probe_panel::start(state, pixel);
        }
    }
}

/// The toolbar strip's height in points.
const TOOLBAR_HEIGHT: f32 = 30.0;

/// A drag on empty space draws a box; on release everything drawn wholly inside it is selected
/// (Shift adds, Ctrl removes).
fn box_select(ui: &egui::Ui, state: &mut EditorState, response: &egui::Response, rect: Rect, aspect: f64, gizmo: bool) {
    let modifiers = ui.input(|i| i.modifiers);
    if response.drag_started_by(PointerButton::Primary) && !gizmo && !modifiers.alt {
        // Where the button went down: a drag is noticed only once the pointer has moved a few
        // pixels, and the box must not lose them.
        state.viewport.box_start = ui.input(|i| i.pointer.press_origin()).or_else(|| response.interact_pointer_pos());
    }
    let Some(start) = state.viewport.box_start else { return };
    if gizmo || state.viewport.gizmo_active {
        state.viewport.box_start = None;
        return;
    }
    let now = ui.input(|i| i.pointer.hover_pos()).unwrap_or(start);
    let area = Rect::from_two_pos(start, now);
    let stroke = egui::Stroke::new(1.0, Color32::from_rgb(255, 160, 0));
    ui.painter_at(rect).rect_stroke(area, 0.0, stroke, egui::StrokeKind::Inside);
    ui.painter_at(rect).rect_filled(area, 0.0, Color32::from_rgba_unmultiplied(255, 160, 0, 24));
    if !response.drag_stopped() {
        return;
    }
    state.viewport.box_start = None;
    let inside = in_box(state, rect, area, aspect);
    let mut selection = if modifiers.shift || modifiers.command { state.doc.selection().to_vec() } else { Vec::new() };
    for id in inside {
        if modifiers.command {
            selection.retain(|s| *s != id);
        } else if !selection.contains(&id) {
            selection.push(id);
        }
    }
    state.doc.select(selection);
}

/// Entities whose drawing lies wholly inside `area` of the viewport `rect` on screen (each
/// corner of its box projected inside), by id: as in Godot, a box drawn around two objects on
/// the ground takes the objects and not the ground it merely overlaps.
pub fn in_box(state: &EditorState, rect: Rect, area: Rect, aspect: f64) -> Vec<u64> {
    let slots = state.doc.world().resource::<DrawSlots>();
    let mut ids = Vec::new();
    for item in slots.items.iter().flatten() {
        let (lo, hi) = slots.local_bounds(&item.mesh).unwrap_or((DVec3::ZERO, DVec3::ZERO));
        let inside = (0..8).all(|i| {
            let corner = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            // A corner behind the eye is off the screen: not inside.
            state.camera.project(item.world_from_local.transform_point3(corner), aspect).is_some_and(|at| {
                area.contains(egui::pos2(
                    rect.left() + at.x as f32 * rect.width(),
                    rect.top() + at.y as f32 * rect.height(),
                ))
            })
        });
        if inside && !ids.contains(&item.entity_id) {
            ids.push(item.entity_id);
        }
    }
    ids.sort_unstable();
    ids
}

/// The viewport's right-click menu: on what is under the cursor (selecting it first) or the
/// selection.
fn context_menu(state: &mut EditorState, response: &egui::Response, aspect: f64, to_ndc: impl Fn(Pos2) -> DVec2) {
    if response.secondary_clicked()
        && let Some(at) = response.interact_pointer_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let hit = pick(state.doc.world().resource::<DrawSlots>(), ray).map(|h| h.entity_id);
        if let Some(id) = hit
            && !state.doc.selection().contains(&id)
        {
            state.doc.select(vec![id]);
        }
    }
    response.context_menu(|ui| super::menus::entity_menu(ui, state));
}

fn camera_input(
    ui: &egui::Ui,
    state: &mut EditorState,
    response: &egui::Response,
    aspect: f64,
    to_ndc: impl Fn(Pos2) -> DVec2,
) {
    let (modifiers, delta, scroll, hover) =
        ui.input(|i| (i.modifiers, i.pointer.delta(), i.smooth_scroll_delta.y, i.pointer.hover_pos()));
    let camera = &mut state.camera;
    if response.hovered()
        && scroll != 0.0
        && let Some(at) = hover
    {
        camera.zoom_at(to_ndc(at), (-f64::from(scroll) * 0.0025).exp(), aspect);
    }
    let middle = response.dragged_by(PointerButton::Middle);
    let alt_primary = response.dragged_by(PointerButton::Primary) && modifiers.alt;
    if (middle || alt_primary)
        && let Some(now) = hover
    {
        let before = now - delta;
        if modifiers.shift {
            camera.pan(to_ndc(before), to_ndc(now), aspect);
        } else if modifiers.command {
            camera.zoom_at(DVec2::ZERO, (f64::from(delta.y) * 0.01).exp(), aspect);
        } else {
            camera.rotate(to_ndc(before), to_ndc(now), aspect);
        }
    }
    state.viewport.flying = response.dragged_by(PointerButton::Secondary);
    if state.viewport.flying {
        camera.look(-f64::from(delta.x) * 0.004, -f64::from(delta.y) * 0.004);
        let step = camera.trackball.distance * 0.02 * if modifiers.shift { 4.0 } else { 1.0 };
        let mut local = DVec3::ZERO;
        ui.input(|i| {
            for (key, dir) in [
                (egui::Key::W, DVec3::NEG_Z),
                (egui::Key::S, DVec3::Z),
                (egui::Key::A, DVec3::NEG_X),
                (egui::Key::D, DVec3::X),
                (egui::Key::E, DVec3::Y),
                (egui::Key::Q, DVec3::NEG_Y),
            ] {
                if i.key_down(key) {
                    local += dir;
                }
            }
        });
        if local != DVec3::ZERO {
            camera.fly(local * step);
        }
        ui.ctx().request_repaint();
    }
}

/// Runs the gizmo on the selection; returns whether it has the pointer (so a click is not a pick).
fn gizmo(ui: &egui::Ui, state: &mut EditorState, rect: Rect, aspect: f64) -> bool {
    let ids = state.doc.selection().to_vec();
    let mut targets = Vec::new();
    for &id in &ids {
        if let Some(world) = state.doc.world_from_local(id) {
            let (scale, rotation, translation) = world.to_scale_rotation_translation();
            targets.push((id, GizmoTransform::from_scale_rotation_translation(scale, rotation, translation)));
        }
    }
    // The gizmo adds each frame's pointer motion to the transforms it is given. During a drag it
    // is given the unsnapped ones it made last frame, so a snapped move follows the pointer: the
    // scene gets the grid point nearest the unsnapped position, all along the drag.
    if state.viewport.gizmo_active
        && let Some(unsnapped) = &state.viewport.gizmo_unsnapped
        && unsnapped.iter().map(|(id, _)| *id).eq(targets.iter().map(|(id, _)| *id))
    {
        targets.clone_from(unsnapped);
    }
    if targets.is_empty() || state.viewport.flying {
        state.viewport.gizmo_active = false;
        return false;
    }
    let (view_from_world, projection) = state.camera.gizmo_matrices(aspect);
    let modes = match state.viewport.gizmo_kind {
        GizmoKind::Translate => GizmoMode::all_translate(),
        GizmoKind::Rotate => GizmoMode::all_rotate(),
        GizmoKind::Scale => GizmoMode::all_scale(),
    };
    let (modifiers, cursor, pressed, down) = ui.input(|i| {
        (i.modifiers, i.pointer.hover_pos(), i.pointer.button_pressed(PointerButton::Primary), i.pointer.primary_down())
    });
    let snapping = state.viewport.snapping || modifiers.command;
    let grid = (snapping && state.viewport.gizmo_kind == GizmoKind::Translate).then_some(state.viewport.snap_distance);
    let gizmo = &mut state.viewport.gizmo;
    gizmo.update_config(GizmoConfig {
        view_matrix: view_from_world.into(),
        projection_matrix: projection.into(),
        viewport: rect,
        modes,
        orientation: if state.viewport.gizmo_local { GizmoOrientation::Local } else { GizmoOrientation::Global },
        // Moves snap to the grid below (absolute); rotations and scales by the gizmo's steps.
        snapping: snapping && state.viewport.gizmo_kind != GizmoKind::Translate,
        snap_angle: state.viewport.snap_angle_deg.to_radians() as f32,
        snap_distance: state.viewport.snap_distance as f32,
        snap_scale: state.viewport.snap_scale as f32,
        pixels_per_point: ui.ctx().pixels_per_point(),
        ..GizmoConfig::default()
    });
    let cursor = cursor.unwrap_or_default();
    let hovered = rect.contains(cursor) && !modifiers.alt;
    let gizmo_targets: Vec<GizmoTransform> = targets.iter().map(|(_, t)| *t).collect();
    let result = gizmo.update(
        GizmoInteraction {
            cursor_pos: (cursor.x, cursor.y),
            hovered,
            drag_started: pressed && hovered,
            dragging: down,
        },
        &gizmo_targets,
    );
    let focused = gizmo.is_focused();
    // Clipped to the whole panel, the toolbar's strip included: a gizmo near the picture's top
    // edge is drawn whole (over the toolbar) rather than cut.
    draw_gizmo(ui, state.viewport.panel_rect.union(rect), gizmo.draw());

    if let Some((_, new)) = result {
        if !state.viewport.gizmo_active {
            state.viewport.gizmo_drag_start = targets.iter().map(|(id, t)| (*id, DVec3::from(t.translation))).collect();
        }
        let new_targets = new.clone();
        let sets = gizmo_sets(state, &targets, new, grid);
        if let Err(e) = state.doc.apply_live(Edit::SetMany(sets)) {
            state.error(e.to_string());
        }
        state.viewport.gizmo_unsnapped = Some(targets.iter().map(|(id, _)| *id).zip(new_targets).collect());
        state.viewport.gizmo_active = true;
    } else if !down {
        state.viewport.gizmo_active = false;
        state.viewport.gizmo_unsnapped = None;
    }
    focused || state.viewport.gizmo_active
}

/// The local transforms the gizmo's `new` world transforms of `targets` give, moves snapped to
/// the `grid` step: each coordinate the drag moved from where it began lands on a multiple of
/// the step, exactly; the others keep their values bit for bit.
fn gizmo_sets(
    state: &EditorState,
    targets: &[(u64, GizmoTransform)],
    new: Vec<GizmoTransform>,
    grid: Option<f64>,
) -> Vec<(u64, Property)> {
    let mut sets = Vec::with_capacity(targets.len());
    for ((id, before), new) in targets.iter().zip(new) {
        let mut translation = DVec3::from(new.translation);
        if let Some(step) = grid {
            let start = state
                .viewport
                .gizmo_drag_start
                .iter()
                .find(|(i, _)| i == id)
                .map_or(DVec3::from(before.translation), |(_, t)| *t);
            for axis in 0..3 {
                if (translation[axis] - start[axis]).abs() > 1e-9 * start[axis].abs().max(1.0) {
                    translation[axis] = snap_to(translation[axis], step);
                }
            }
        }
        let world_from_local = DAffine3::from_scale_rotation_translation(
            DVec3::from(new.scale),
            DQuat::from(new.rotation).normalize(),
            translation,
        );
        let Some(entity) = state.doc.entity(*id) else { continue };
        let world = state.doc.world();
        let old = world.get::<Transform>(entity).copied().unwrap_or_default();
        let parent = world.get::<ChildOf>(entity).map(ChildOf::parent);
        let world_from_parent = parent.map_or(DAffine3::IDENTITY, |p| super::edit::world_from_local(world, p));
        let (scale, rotation, translation) =
            (world_from_parent.inverse() * world_from_local).to_scale_rotation_translation();
        let new = Transform { translation, rotation: rotation.normalize(), scale };
        sets.push((*id, Property::Transform(keep_unchanged(old, new))));
    }
    sets
}

fn toolbar(ui: &mut egui::Ui, state: &mut EditorState, bar: Rect) {
    let mut child = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(bar.shrink2(egui::vec2(4.0, 2.0)))
            .layout(egui::Layout::left_to_right(egui::Align::Center)),
    );
    let ui = &mut child;
    let blender = state.viewport.keymap == Keymap::Blender;
    let v = &mut state.viewport;
    let key = |kind| {
        let command = if blender { UiCommand::MouseTransform(kind) } else { UiCommand::GizmoMode(kind) };
        command.shortcut_text(ui.ctx(), v.keymap).unwrap_or_default()
    };
    let (m, r, s) = (key(GizmoKind::Translate), key(GizmoKind::Rotate), key(GizmoKind::Scale));
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Translate, format!("Move ({m})"))
        .on_hover_text("The gizmo moves the selection");
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Rotate, format!("Rotate ({r})"))
        .on_hover_text("The gizmo rotates the selection; a light's direction turns with it");
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Scale, format!("Scale ({s})"))
        .on_hover_text("The gizmo scales the selection");
    ui.separator();
    ui.selectable_value(&mut v.gizmo_local, false, "World").on_hover_text("Gizmo axes along the world's");
    ui.selectable_value(&mut v.gizmo_local, true, "Local").on_hover_text("Gizmo axes along the entity's own");
    ui.separator();
    let snap_before = (v.snapping, v.snap_distance, v.snap_angle_deg);
    ui.checkbox(&mut v.snapping, "Snap").on_hover_text("Snap moves to the grid and rotations to steps (or hold Ctrl)");
    ui.add(egui::DragValue::new(&mut v.snap_distance).range(0.001..=1000.0).speed(0.01).suffix(" u").max_decimals(3))
        .on_hover_text("Grid step for moves, in world units: positions snap to multiples of it");
    ui.add(egui::DragValue::new(&mut v.snap_angle_deg).range(0.1..=180.0).speed(0.5).suffix("°").max_decimals(2))
        .on_hover_text("Rotation step, in degrees");
    let snap = (v.snapping, v.snap_distance, v.snap_angle_deg);
    if snap != snap_before {
        // Remembered for the next start, as the keymap and the layout are.
        state.session.settings.snap = Some(snap);
        state.save_settings();
    }
    ui.separator();
    ui.toggle_value(&mut state.viewport.probe_tool, "Probe")
        .on_hover_text("Click a pixel to see why it has its colour: each light's terms (or Alt+click, or hold I)");
    ui.separator();
    let label = if state.camera.orthographic { "Orthographic" } else { "Perspective" };
    let key = UiCommand::ToggleOrthographic.shortcut_text(ui.ctx(), state.viewport.keymap).unwrap_or_default();
    if ui.button(label).on_hover_text(format!("{} ({key})", UiCommand::ToggleOrthographic.tooltip())).clicked() {
        let ctx = ui.ctx().clone();
        state.run_command(&ctx, UiCommand::ToggleOrthographic);
    }
}

/// The gizmo's triangles, painted over the viewport.
fn draw_gizmo(ui: &egui::Ui, rect: Rect, draw: transform_gizmo_egui::GizmoDrawData) {
    let mesh = egui::Mesh {
        indices: draw.indices,
        vertices: draw
            .vertices
            .into_iter()
            .zip(draw.colors)
            .map(|(pos, [r, g, b, a])| egui::epaint::Vertex {
                pos: pos.into(),
                uv: Pos2::ZERO,
                color: egui::Rgba::from_rgba_premultiplied(r, g, b, a).into(),
            })
            .collect(),
        ..Default::default()
    };
    ui.painter_at(rect).add(mesh);
}

/// A grid on the ground whose spacing follows the zoom, and the world axes.
fn grid_lines(lines: &mut Lines, camera: &super::camera::ViewportCamera) {
    // A grid on the ground whose spacing follows the zoom, in powers of ten.
    let distance = camera.trackball.distance;
    let step = 10f64.powf((distance / 2.0).log10().floor()).max(1e-6);
    let count = 20;
    let centre = (camera.trackball.pivot / step).round() * step;
    let half = step * f64::from(count);
    let grid = Vec4::new(0.5, 0.5, 0.5, 0.35);
    for i in -count..=count {
        let o = f64::from(i) * step;
        lines.line(
            DVec3::new(centre.x + o, 0.0, centre.z - half),
            DVec3::new(centre.x + o, 0.0, centre.z + half),
            grid,
            false,
        );
        lines.line(
            DVec3::new(centre.x - half, 0.0, centre.z + o),
            DVec3::new(centre.x + half, 0.0, centre.z + o),
            grid,
            false,
        );
    }
    let far = half * 4.0;
    lines.line(DVec3::new(-far, 0.0, 0.0), DVec3::new(far, 0.0, 0.0), Vec4::new(0.9, 0.2, 0.2, 0.9), false);
    lines.line(DVec3::new(0.0, 0.0, -far), DVec3::new(0.0, 0.0, far), Vec4::new(0.2, 0.4, 0.95, 0.9), false);
    lines.line(DVec3::ZERO, DVec3::new(0.0, step, 0.0), Vec4::new(0.3, 0.85, 0.3, 0.9), false);
}

/// The overlay for this frame: grid and axes, selection boxes, light cones, camera frustums.
/// Reads the draw slots and world transforms as the frame's schedule run left them.
pub fn overlay_lines(state: &EditorState) -> Lines {
    let mut lines = Lines::default();
    if !state.viewport.show_overlay {
        return lines;
    }
    grid_lines(&mut lines, &state.camera);
    let eye = state.camera.world_from_view().translation;
    let doc = &state.doc;
    // Found over every slot only in frames that draw a light gizmo.
    let mut scene: Option<SceneExtent> = None;
    let selection: Vec<u64> = doc.selection().to_vec();
    let active = selection.last().copied();
    let color_of = |id: u64| if Some(id) == active { ACTIVE } else { SELECTED };
    let selected: HashSet<u64> = selection.iter().copied().collect();
    // A selected model root or group shows the boxes of what it draws below it.
    let boxed = with_descendants(doc, &selection);
    {
        let slots = doc.world().resource::<DrawSlots>();
        for item in slots.items.iter().flatten() {
            if !boxed.contains(&item.entity_id) {
                continue;
            }
            if let Some((lo, hi)) = slots.local_bounds(&item.mesh) {
                lines.oriented_box(item.world_from_local, lo, hi, color_of(item.entity_id), true);
            }
        }
    }
    // Cameras show their frustum; selected lights show their beam.
    let world = doc.world();
    // Only cameras and lights: the filter matches their archetypes, so meshes cost nothing here.
    let Some(mut query) = world.try_query_filtered::<
        (&crate::scene::components::EntityId, &GlobalTransform, Option<&Camera>, Option<&Light>),
        bevy_ecs::query::Or<(bevy_ecs::query::With<Camera>, bevy_ecs::query::With<Light>)>,
    >() else {
        return lines;
    };
    for (id, global, camera, light) in query.iter(world) {
        let is_selected = selected.contains(&id.0);
        let m = global.0;
        let (_, rotation, position) = m.to_scale_rotation_translation();
        // A camera's frustum, unless the viewport looks from where it is (it would fill the view).
        if camera.is_some() && (position - eye).length() > 1.0 {
            let color = if is_selected { color_of(id.0) } else { Vec4::new(0.7, 0.7, 0.7, 0.8) };
            let (w, h, d) = (0.4, 0.3, 0.6);
            let corners = [(-w, -h), (w, -h), (w, h), (-w, h)].map(|(x, y)| position + rotation * DVec3::new(x, y, -d));
            for i in 0..4 {
                lines.line(position, corners[i], color, false);
                lines.line(corners[i], corners[(i + 1) % 4], color, false);
            }
            lines.line(
                corners[3] + rotation * DVec3::new(0.1, 0.05, 0.0),
                corners[2] + rotation * DVec3::new(-0.1, 0.05, 0.0),
                color,
                false,
            );
        }
        if let Some(light) = light
            && (is_selected || state.viewport.show_all_light_ranges)
        {
            let color = if is_selected { color_of(id.0) } else { Vec4::new(0.95, 0.85, 0.35, 0.6) };
            let view = crate::scene::render_sync::light_view(global, light);
            let scene = scene.get_or_insert_with(|| SceneExtent::of(doc.world().resource::<DrawSlots>()));
            light_gizmo(&mut lines, &view, scene, color);
        }
    }
    lines
}

/// The truth about a light, drawn: for point and spot lights the sphere beyond which it adds
/// under half an 8-bit step to the brightest material (the range light culling uses); for a
/// spot its true cutoff cone and the cone where its falloff halves the intensity; for a
/// directional light its direction through the scene's box.
fn light_gizmo(lines: &mut Lines, light: &crate::scene::view::LightView, scene: &SceneExtent, color: Vec4) {
    let reach = crate::render::culling::light_reaches(std::slice::from_ref(light))[0];
    let range = crate::render::culling::light_range(&reach, scene.brightest);
    let forward = light.direction;
    let (right, up) = forward.any_orthonormal_pair();
    let circle = |lines: &mut Lines, centre: DVec3, a: DVec3, b: DVec3, radius: f64, color: Vec4| {
        let n = 48;
        let at = |i: i32| {
            let t = f64::from(i) / f64::from(n) * std::f64::consts::TAU;
            centre + (a * t.cos() + b * t.sin()) * radius
        };
        for i in 0..n {
            lines.line(at(i), at(i + 1), color, true);
        }
    };
    let faint = Vec4::new(color.x, color.y, color.z, color.w * 0.5);
    if let Some(r) = range.filter(|r| *r > 0.0 && r.is_finite()) {
        for (a, b) in [(DVec3::X, DVec3::Y), (DVec3::Y, DVec3::Z), (DVec3::Z, DVec3::X)] {
            circle(lines, light.position, a, b, r, faint);
        }
    }
    match light.kind {
        LightKind::Directional => {
            // Rays across the scene's box, along the light's direction.
            let (lo, hi) = scene.bounds.unwrap_or((light.position - DVec3::ONE, light.position + DVec3::ONE));
            let centre = (lo + hi) / 2.0;
            let radius = ((hi - lo).length() / 2.0).max(0.5);
            for offset in [DVec3::ZERO, right, -right, up, -up] {
                let through = centre + offset * radius * 0.5;
                lines.line(through - forward * radius, through + forward * radius, faint, true);
            }
            lines.line(light.position, light.position + forward * radius * 0.5, color, true);
        }
        LightKind::Spot { cutoff_deg, exponent } => {
            let length = range.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(5.0);
            let cone = |lines: &mut Lines, angle: f64, color: Vec4, spokes: bool| {
                let (s, c) = angle.sin_cos();
                let ring_centre = light.position + forward * length * c;
                circle(lines, ring_centre, right, up, length * s, color);
                if spokes {
                    for k in 0..4 {
                        let t = f64::from(k) * std::f64::consts::FRAC_PI_2;
                        let edge = forward * c + (right * t.cos() + up * t.sin()) * s;
                        lines.line(light.position, light.position + edge * length, color, true);
                    }
                }
            };
            // The cone as the light model has it, at any cutoff up to 180 degrees.
            cone(lines, cutoff_deg.to_radians(), color, true);
            if exponent > 0.0 {
                // (-L.d)^f = 1/2: the half-intensity cone.
                let half = 0.5f64.powf(1.0 / exponent).acos();
                if half < cutoff_deg.to_radians() {
                    cone(lines, half, faint, false);
                }
            }
        }
        LightKind::Point => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapped_values_are_the_multiples_as_typed() {
        assert_eq!(snap_to(6.400_000_067_055_226, 0.1), 6.4);
        assert_eq!(format!("{}", snap_to(6.38, 0.1)), "6.4");
        assert_eq!(snap_to(0.37, 0.25), 0.25);
        assert_eq!(snap_to(-1.13, 0.5), -1.0);
        assert_eq!(snap_to(7.0, 3.0), 6.0);
        assert_eq!(snap_to(1.0, 0.0), 1.0, "no step: unchanged");
    }

    #[test]
    fn a_rotation_keeps_scale_and_translation_exactly() {
        let old = Transform { translation: DVec3::new(1.0, 0.5, -2.0), rotation: DQuat::IDENTITY, scale: DVec3::ONE };
        // What a rotate drag gives back through f32 and a matrix decomposition.
        let new = Transform {
            translation: DVec3::new(1.000_000_000_000_2, 0.5, -2.0),
            rotation: DQuat::from_rotation_y(0.3),
            scale: DVec3::splat(0.999_999_999_999_999_6),
        };
        let kept = keep_unchanged(old, new);
        assert_eq!((kept.translation, kept.scale), (old.translation, old.scale));
        assert_eq!(kept.rotation, new.rotation);
        let moved = Transform { translation: DVec3::new(2.0, 0.5, -2.0), ..old };
        assert_eq!(keep_unchanged(old, moved), moved);
    }
}
