//! The Viewport panel: shows the renderer's texture, turns mouse and keys into camera moves,
//! picks on click, runs the transform gizmo on the selection (lights included), and builds the
//! overlay (grid, axes, selection boxes, light cones, camera frustums).

use std::collections::HashSet;
use std::time::Instant;

use bevy_ecs::prelude::{ChildOf, Children, Entity};
use egui::{Color32, PointerButton, Pos2, Rect, Sense};
use glam::{DAffine3, DQuat, DVec2, DVec3, Vec4};
use transform_gizmo_egui::math::Transform as GizmoTransform;
use transform_gizmo_egui::{Gizmo, GizmoConfig, GizmoInteraction, GizmoMode, GizmoOrientation};

use super::app::EditorState;
use super::document::{Document, Edit, Property};
use crate::render::overlay::Lines;
use crate::render::phong::PrepareStats;
use crate::render::viewport::{ViewportFrame, ViewportRenderer};
use crate::scene::components::{Camera, GlobalTransform, Light, LightKind, Transform};
use crate::scene::pick::pick;
use crate::scene::redraw::{Redraw, RedrawRequests};
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::CameraView;

/// Which transform the gizmo edits (W, E, R).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GizmoKind {
    #[default]
    Translate,
    Rotate,
    Scale,
}

/// The highlight colour of selected entities (the active one is brighter).
const SELECTED: Vec4 = Vec4::new(1.0, 0.15, 0.0, 1.0);
const ACTIVE: Vec4 = Vec4::new(1.0, 0.35, 0.0, 1.0);

/// The viewport's interaction state.
#[expect(clippy::struct_excessive_bools, reason = "independent toggles of the toolbar and the pointer")]
pub struct ViewportUi {
    /// The panel's size in physical pixels, as last laid out.
    pub size_px: (u32, u32),
    pub gizmo: Gizmo,
    pub gizmo_kind: GizmoKind,
    pub gizmo_local: bool,
    pub snapping: bool,
    /// A gizmo drag is in progress.
    pub gizmo_active: bool,
    /// Right mouse held: fly mode (mouse look, WASD).
    pub flying: bool,
    /// Wall time of the last whole frame (UI and viewport), for the Stats panel.
    pub frame_ms: f64,
}

impl Default for ViewportUi {
    fn default() -> Self {
        Self {
            size_px: (0, 0),
            gizmo: Gizmo::default(),
            gizmo_kind: GizmoKind::Translate,
            gizmo_local: false,
            snapping: false,
            gizmo_active: false,
            flying: false,
            frame_ms: 0.0,
        }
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
    /// Viewport frames drawn so far (an idle editor draws none).
    pub frames: u64,
    /// CPU time of the last viewport frame (prepare and submit), milliseconds.
    pub render_ms: f64,
    pub stats: PrepareStats,
}

impl ViewportGpu {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            renderer: ViewportRenderer::new(device),
            texture_id: None,
            redraw: Redraw::default(),
            last_view: None,
            last_size: (0, 0),
            last_lines: Lines::default(),
            frames: 0,
            render_ms: 0.0,
            stats: PrepareStats::default(),
        }
    }

    /// Draws a frame when the scene, the camera, the size or the overlay changed.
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
        let started = Instant::now();
        let view = state.camera.view();
        let lines = overlay_lines(state);
        let requests = RedrawRequests {
            camera_moved: self.last_view != Some(view),
            resized: self.last_size != size,
            ui: self.last_lines != lines,
            input: false,
        };
        if !self.redraw.needed(&state.doc.scene, requests) {
            return false;
        }
        let background = state.doc.scene.settings().background_rgb();
        let slots = state.doc.scene.world.resource::<DrawSlots>();
        let recreated = self.renderer.render(
            device,
            queue,
            slots,
            &ViewportFrame { camera: &view, size, background, lines: &lines, show_light_meshes: true },
        );
        if recreated {
            let texture_view = self.renderer.texture_view().expect("just rendered");
            match self.texture_id {
                None => {
                    self.texture_id =
                        Some(egui_renderer.register_native_texture(device, texture_view, wgpu::FilterMode::Nearest));
                }
                Some(id) => {
                    egui_renderer.update_egui_texture_from_wgpu_texture(
                        device,
                        texture_view,
                        wgpu::FilterMode::Nearest,
                        id,
                    );
                }
            }
        }
        self.last_view = Some(view);
        self.last_size = size;
        self.last_lines = lines;
        self.frames += 1;
        self.stats = self.renderer.stats;
        self.render_ms = started.elapsed().as_secs_f64() * 1e3;
        true
    }

    /// The texture of the last frame (for tests that read the viewport back).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.renderer.texture()
    }
}

/// The Viewport panel.
pub fn show(ui: &mut egui::Ui, state: &mut EditorState, gpu: Option<&ViewportGpu>) {
    let rect = ui.available_rect_before_wrap();
    let ppp = ui.ctx().pixels_per_point();
    state.viewport.size_px = ((rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32);
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    if let Some(id) = gpu.and_then(|g| g.texture_id) {
        painter.image(id, rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
    } else {
        {
            painter.rect_filled(rect, 0.0, Color32::from_gray(20));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No GPU adapter: the viewport cannot be drawn (lantern render uses the reference renderer)",
                egui::FontId::proportional(14.0),
                Color32::LIGHT_GRAY,
            );
        }
    }
    let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };

    camera_input(ui, state, &response, aspect, to_ndc);
    let gizmo_took_it = gizmo(ui, state, rect, aspect);

    if response.clicked_by(PointerButton::Primary)
        && !gizmo_took_it
        && let Some(at) = response.interact_pointer_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let hit = pick(state.doc.scene.world.resource::<DrawSlots>(), ray).map(|h| h.entity_id);
        let modifiers = ui.input(|i| i.modifiers);
        let selection = select(&state.doc.selection, hit, modifiers.shift || modifiers.command);
        state.doc.select(selection);
    }
    toolbar(ui, state, rect);
}

/// Click selection: replace, or with Shift/Ctrl add and toggle; empty space clears.
pub fn select(selection: &[u64], hit: Option<u64>, toggle: bool) -> Vec<u64> {
    let mut selection = selection.to_vec();
    match (hit, toggle) {
        (Some(id), true) => {
            if let Some(at) = selection.iter().position(|s| *s == id) {
                selection.remove(at);
            } else {
                selection.push(id);
            }
        }
        (Some(id), false) => selection = vec![id],
        (None, true) => {}
        (None, false) => selection.clear(),
    }
    selection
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
    let ids = state.doc.selection.clone();
    let mut targets = Vec::new();
    for &id in &ids {
        if let Some(world) = state.doc.world_from_local(id) {
            let (scale, rotation, translation) = world.to_scale_rotation_translation();
            targets.push((id, GizmoTransform::from_scale_rotation_translation(scale, rotation, translation)));
        }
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
    let gizmo = &mut state.viewport.gizmo;
    gizmo.update_config(GizmoConfig {
        view_matrix: view_from_world.into(),
        projection_matrix: projection.into(),
        viewport: rect,
        modes,
        orientation: if state.viewport.gizmo_local { GizmoOrientation::Local } else { GizmoOrientation::Global },
        snapping: state.viewport.snapping || modifiers.command,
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
    let draw = gizmo.draw();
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

    if let Some((_, new)) = result {
        let mut sets = Vec::with_capacity(targets.len());
        for ((id, _), new) in targets.iter().zip(new) {
            let world_from_local = DAffine3::from_scale_rotation_translation(
                DVec3::from(new.scale),
                DQuat::from(new.rotation).normalize(),
                DVec3::from(new.translation),
            );
            let Some(entity) = state.doc.entity(*id) else { continue };
            let world = &state.doc.scene.world;
            let old = world.get::<Transform>(entity).copied().unwrap_or_default();
            let parent = world.get::<ChildOf>(entity).map(ChildOf::parent);
            let world_from_parent = parent.map_or(DAffine3::IDENTITY, |p| super::edit::world_from_local(world, p));
            let (scale, rotation, translation) =
                (world_from_parent.inverse() * world_from_local).to_scale_rotation_translation();
            let new = Transform { translation, rotation: rotation.normalize(), scale };
            sets.push((*id, Property::Transform(keep_unchanged(old, new))));
        }
        if let Err(e) = state.doc.apply_live(Edit::SetMany(sets)) {
            state.error(e.to_string());
        }
        state.viewport.gizmo_active = true;
    } else if !down {
        state.viewport.gizmo_active = false;
    }
    focused || state.viewport.gizmo_active
}

fn toolbar(ui: &mut egui::Ui, state: &mut EditorState, rect: Rect) {
    let bar = Rect::from_min_size(rect.min + egui::vec2(6.0, 6.0), egui::vec2(rect.width() - 12.0, 24.0));
    let mut child =
        ui.new_child(egui::UiBuilder::new().max_rect(bar).layout(egui::Layout::left_to_right(egui::Align::Center)));
    let ui = &mut child;
    egui::Frame::popup(ui.style()).inner_margin(2.0).show(ui, |ui| {
        ui.horizontal(|ui| {
            let v = &mut state.viewport;
            ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Translate, "Move (W)");
            ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Rotate, "Rotate (E)");
            ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Scale, "Scale (R)");
            ui.separator();
            ui.selectable_value(&mut v.gizmo_local, false, "World");
            ui.selectable_value(&mut v.gizmo_local, true, "Local");
            ui.checkbox(&mut v.snapping, "Snap");
            ui.separator();
            let label = if state.camera.orthographic { "Orthographic" } else { "Perspective" };
            if ui.button(label).on_hover_text("Toggle the projection (5)").clicked() {
                state.camera.orthographic = !state.camera.orthographic;
            }
        });
    });
}

/// `new`, with each part that only rounding changed put back to `old` exactly: a rotate drag
/// changes only the rotation, a move only the translation, so files stay diff-friendly.
fn keep_unchanged(old: Transform, new: Transform) -> Transform {
    let near = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-9 * a.abs().max_element().max(1.0);
    let same_rotation = old.rotation.dot(new.rotation).abs() >= 1.0 - 1e-15;
    Transform {
        translation: if near(old.translation, new.translation) { old.translation } else { new.translation },
        rotation: if same_rotation { old.rotation } else { new.rotation },
        scale: if near(old.scale, new.scale) { old.scale } else { new.scale },
    }
}

/// The entities of `ids` and everything below them.
fn with_descendants(doc: &mut Document, ids: &[u64]) -> HashSet<u64> {
    let mut out = HashSet::new();
    let mut stack: Vec<Entity> = ids.iter().filter_map(|id| doc.entity(*id)).collect();
    while let Some(e) = stack.pop() {
        if let Some(id) = doc.id_of(e)
            && out.insert(id)
            && let Some(children) = doc.scene.world.get::<Children>(e)
        {
            stack.extend(children.iter());
        }
    }
    out
}

/// The world box around what `ids` (and their descendants) draw; everything when `ids` is
/// empty; the entities' positions when they draw nothing.
pub fn bounds_of(doc: &mut Document, ids: &[u64]) -> Option<(DVec3, DVec3)> {
    let wanted = with_descendants(doc, ids);
    let mut bounds: Option<(DVec3, DVec3)> = None;
    let add = |bounds: &mut Option<(DVec3, DVec3)>, p: DVec3| {
        *bounds = Some(bounds.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))));
    };
    let slots = doc.scene.world.resource::<DrawSlots>();
    for item in slots.items.iter().flatten() {
        if !ids.is_empty() && !wanted.contains(&item.entity_id) {
            continue;
        }
        if let Some((lo, hi)) = slots.local_bounds(&item.mesh) {
            for i in 0..8 {
                let corner = DVec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                add(&mut bounds, item.world_from_local.transform_point3(corner));
            }
        }
    }
    if bounds.is_none() {
        for id in wanted {
            if let Some(e) = doc.entity(id)
                && let Some(g) = doc.scene.world.get::<GlobalTransform>(e)
            {
                let p = g.0.translation;
                add(&mut bounds, p - DVec3::ONE);
                add(&mut bounds, p + DVec3::ONE);
            }
        }
    }
    bounds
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
    grid_lines(&mut lines, &state.camera);
    let eye = state.camera.world_from_view().translation;
    let doc = &state.doc;
    let selection: Vec<u64> = doc.selection.clone();
    let active = selection.last().copied();
    let color_of = |id: u64| if Some(id) == active { ACTIVE } else { SELECTED };
    let selected: HashSet<u64> = selection.iter().copied().collect();
    {
        let slots = doc.scene.world.resource::<DrawSlots>();
        for item in slots.items.iter().flatten() {
            if !selected.contains(&item.entity_id) {
                continue;
            }
            if let Some((lo, hi)) = slots.local_bounds(&item.mesh) {
                lines.oriented_box(item.world_from_local, lo, hi, color_of(item.entity_id), true);
            }
        }
    }
    // Cameras show their frustum; selected lights show their beam.
    let world = &doc.scene.world;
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
            && is_selected
        {
            let color = color_of(id.0);
            let forward = (rotation * Light::FORWARD_LOCAL).normalize();
            match light.kind {
                LightKind::Directional => {
                    for offset in [DVec3::ZERO, DVec3::X * 0.3, DVec3::NEG_X * 0.3, DVec3::Y * 0.3, DVec3::NEG_Y * 0.3]
                    {
                        let start = position + rotation * offset;
                        lines.line(start, start + forward * 2.0, color, true);
                    }
                }
                LightKind::Spot { cutoff_deg, .. } => {
                    let length = 2.0;
                    let angle = cutoff_deg.min(89.0).to_radians();
                    let radius = length * angle.tan();
                    let ring: Vec<DVec3> = (0..24)
                        .map(|i| {
                            let a = f64::from(i) / 24.0 * std::f64::consts::TAU;
                            position + rotation * DVec3::new(a.cos() * radius, a.sin() * radius, -length)
                        })
                        .collect();
                    for i in 0..ring.len() {
                        lines.line(ring[i], ring[(i + 1) % ring.len()], color, true);
                        if i % 6 == 0 {
                            lines.line(position, ring[i], color, true);
                        }
                    }
                }
                LightKind::Point => {}
            }
        }
    }
    lines
}
