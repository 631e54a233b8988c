//! The viewport's UI state: the gizmo, snapping, the tools, the probe, a Blender-style
//! transform or a light handle drag in progress, and the frame budget. Plain data that the
//! editor's state holds; the viewport's panels drive it.

use std::collections::HashSet;
use std::time::Instant;

use bevy_ecs::prelude::{Children, Entity};
use egui::{Pos2, Rect};
use glam::{DAffine3, DVec3};
use transform_gizmo_egui::Gizmo;
use transform_gizmo_egui::math::Transform as GizmoTransform;

use super::document::Document;
use super::layout::Keymap;
use crate::probe::Report;
use crate::render::budget::Quality;
use crate::scene::components::{GlobalTransform, Light, Transform};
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

/// The viewport's interaction state.
#[expect(clippy::struct_excessive_bools, reason = "independent toggles of the toolbar and the pointer")]
pub struct ViewportUi {
    /// The panel's size in physical pixels, as last laid out.
    pub size_px: (u32, u32),
    /// Where the picture is, in points, as last laid out.
    pub rect: Rect,
    /// The whole panel, the toolbar's strip included.
    pub panel_rect: Rect,
    pub gizmo: Gizmo,
    pub gizmo_kind: GizmoKind,
    pub gizmo_local: bool,
    pub snapping: bool,
    /// A gizmo drag is in progress.
    pub gizmo_active: bool,
    /// During a gizmo drag: each entity's world transform as the pointer has it, before snapping.
    pub gizmo_unsnapped: Option<Vec<(u64, GizmoTransform)>>,
    /// Where each entity of a gizmo drag began (world translation).
    pub gizmo_drag_start: Vec<(u64, DVec3)>,
    /// Right mouse held: fly mode (mouse look, WASD).
    pub flying: bool,
    /// Wall time of the last whole frame (UI and viewport), for the Stats panel.
    pub frame_ms: f64,
    /// When the last window frames ended (the last second's), for the frame rate.
    pub frame_ends: std::collections::VecDeque<Instant>,
    /// The user is dragging, orbiting, flying, scrolling or in a Blender-style transform: the
    /// viewport keeps to its frame budget.
    pub interacting: bool,
    /// The viewport's frame budget while interacting, milliseconds (0: always the full picture).
    pub frame_budget_ms: f64,
    /// The picture the corner mark described in the last UI pass: the viewport is drawn after
    /// the UI, so when the picture then changes, the window draws one more frame to say so.
    pub mark_shown: std::cell::Cell<Option<Quality>>,
    /// Snapping steps: world units for moves (to the grid, absolute), degrees for rotations,
    /// and a factor step for scaling.
    pub snap_distance: f64,
    pub snap_angle_deg: f64,
    pub snap_scale: f64,
    /// Where a box selection began (a drag on empty space).
    pub box_start: Option<Pos2>,
    /// The view when the viewport last looked through the scene camera (numpad 0): while the
    /// view is still that, the camera's frame (what a render captures) is drawn.
    pub through_camera: Option<CameraView>,
    /// A drag of one of the selected light's handles (cutoff, falloff, range).
    pub handle_drag: Option<HandleDrag>,
    /// I was pressed alone and is still held: the pixel under the cursor is probed as it moves.
    pub holding_i: bool,
    /// Clicks probe the pixel (why it has its colour) instead of selecting; Alt+click always does.
    pub probe_tool: bool,
    /// A false-colour view over the picture (View > Light view), traced by the reference.
    pub false_colour: Option<crate::probe::FalseColour>,
    pub false_colour_image: Option<FalseColourView>,
    /// The pixel probed last, shown in the Probe window and kept up to date.
    pub probe: Option<ProbeView>,
    /// A Blender-style move, rotate or scale in progress (G, R, S).
    pub modal: Option<ModalTransform>,
    /// One to start at the next frame (a duplicate in the Blender keymap follows the mouse).
    pub modal_pending: Option<GizmoKind>,
    /// Which keys transform: the gizmo's W, E, R, or Blender's G, R, S.
    pub keymap: Keymap,
    /// Show every light's range and cones, not only the selected ones' (View menu).
    pub show_all_light_ranges: bool,
    /// Draw the overlay (grid, axes, selection boxes, light gizmos, camera frames) over the
    /// picture (View > Overlays); off, the viewport shows what `lantern render` draws.
    pub show_overlay: bool,
}

impl ViewportUi {
    /// Records that a window frame ended at `at`.
    pub fn frame_ended(&mut self, at: Instant) {
        self.frame_ends.push_back(at);
        while self.frame_ends.front().is_some_and(|t| at.duration_since(*t).as_secs_f64() > 1.0) {
            self.frame_ends.pop_front();
        }
    }

    /// Window frames drawn in the second before `now`.
    pub fn frames_in_last_second(&self, now: Instant) -> usize {
        self.frame_ends.iter().filter(|t| now.saturating_duration_since(**t).as_secs_f64() <= 1.0).count()
    }
}

impl Default for ViewportUi {
    fn default() -> Self {
        Self {
            size_px: (0, 0),
            rect: Rect::NOTHING,
            panel_rect: Rect::NOTHING,
            gizmo: Gizmo::default(),
            gizmo_kind: GizmoKind::Translate,
            gizmo_local: false,
            snapping: false,
            gizmo_active: false,
            gizmo_unsnapped: None,
            gizmo_drag_start: Vec::new(),
            flying: false,
            frame_ms: 0.0,
            frame_ends: std::collections::VecDeque::new(),
            interacting: false,
            frame_budget_ms: 50.0,
            mark_shown: std::cell::Cell::new(None),
            snap_distance: 0.25,
            snap_angle_deg: 15.0,
            snap_scale: 0.1,
            box_start: None,
            probe_tool: false,
            holding_i: false,
            handle_drag: None,
            through_camera: None,
            false_colour: None,
            false_colour_image: None,
            probe: None,
            modal: None,
            modal_pending: None,
            keymap: Keymap::Gizmo,
            show_all_light_ranges: false,
            show_overlay: true,
        }
    }
}

/// What a handle changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandleKind {
    Cutoff,
    Falloff,
    Range,
}

/// A handle drag in progress: the light, what it changes, the light and range it began with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandleDrag {
    pub id: u64,
    pub kind: HandleKind,
    pub(super) start: Light,
    pub(super) start_range: f64,
}

/// A probed pixel and what was found there.
pub struct ProbeView {
    /// Physical pixels from the viewport's top-left.
    pub pixel: (u32, u32),
    pub report: Option<Report>,
    /// The scene and camera the report was made for: history serial, draw slots written,
    /// lights generation, camera.
    pub(super) made_for: ProbeKey,
}

/// What a report depends on: history serial, the draw slots' writes (a drag's live moves),
/// lights generation (mute, solo), the camera and the viewport's size.
pub(super) type ProbeKey = (u64, crate::scene::render_sync::SlotCursor, u64, [u64; 16], (u32, u32));

/// A false-colour view traced for one state of the scene and camera.
pub struct FalseColourView {
    pub(super) kind: crate::probe::FalseColour,
    pub(super) made_for: ProbeKey,
    pub(super) size: (u32, u32),
    pub(super) texture: egui::TextureHandle,
    pub(super) legend: Vec<([u8; 3], String)>,
}

/// A transform in progress.
#[derive(Clone, Debug)]
pub struct ModalTransform {
    pub kind: GizmoKind,
    /// The world axis it is constrained to (0 = X, 1 = Y, 2 = Z).
    pub axis: Option<usize>,
    /// The amount typed so far ("", "1.5", "-90").
    pub typed: String,
    pub(super) start_mouse: Pos2,
    /// The selection's centre, the point rotations and scales turn about.
    pub(super) pivot: DVec3,
    /// Each entity: id, `world_from_local`, `world_from_parent` and the local transform at the start.
    pub(super) starts: Vec<(u64, DAffine3, DAffine3, Transform)>,
    /// The values it set last frame: a frame that would set the same sets nothing (the scene
    /// stays unchanged, so the viewport can settle while the mouse rests).
    pub(super) last_sets: Option<Vec<(u64, Transform)>>,
    /// The history serial of the duplicate this transform places (Ctrl+D in the Blender keys):
    /// confirming makes the duplicate and the move one step, cancelling removes the duplicate.
    pub duplicate_step: Option<u64>,
}

/// `new`, with each part that only rounding changed put back to `old` exactly: a rotate drag
/// changes only the rotation, a move only the translation, so files stay diff-friendly.
pub fn keep_unchanged(old: Transform, new: Transform) -> Transform {
    let near = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-9 * a.abs().max_element().max(1.0);
    let same_rotation = old.rotation.dot(new.rotation).abs() >= 1.0 - 1e-15;
    Transform {
        translation: if near(old.translation, new.translation) { old.translation } else { new.translation },
        rotation: if same_rotation { old.rotation } else { new.rotation },
        scale: if near(old.scale, new.scale) { old.scale } else { new.scale },
    }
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

/// The entities of `ids` and everything below them.
pub fn with_descendants(doc: &Document, ids: &[u64]) -> HashSet<u64> {
    let mut out = HashSet::new();
    let mut stack: Vec<Entity> = ids.iter().filter_map(|id| doc.entity(*id)).collect();
    while let Some(e) = stack.pop() {
        if let Some(id) = doc.id_of(e)
            && out.insert(id)
            && let Some(children) = doc.world().get::<Children>(e)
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
    let slots = doc.world().resource::<DrawSlots>();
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
                && let Some(g) = doc.world().get::<GlobalTransform>(e)
            {
                let p = g.0.translation;
                add(&mut bounds, p - DVec3::ONE);
                add(&mut bounds, p + DVec3::ONE);
            }
        }
    }
    bounds
}

/// The brightest channel of `k_a + k_d + k_s` over the drawn materials: what a light's range is
/// measured against.
pub fn brightest_material(doc: &Document) -> f64 {
    SceneExtent::of(doc.world().resource::<DrawSlots>()).brightest
}

/// What the light gizmos need of the scene: its box and its brightest material.
pub struct SceneExtent {
    pub bounds: Option<(DVec3, DVec3)>,
    /// The brightest channel of `k_a + k_d + k_s` over the drawn materials.
    pub brightest: f64,
}

impl SceneExtent {
    pub fn of(slots: &DrawSlots) -> Self {
        let mut bounds: Option<(DVec3, DVec3)> = None;
        let mut brightest: f64 = 0.0;
        for item in slots.items.iter().flatten() {
            if let crate::scene::view::DrawShading::Phong { ambient, diffuse, specular, .. } = item.shading {
                brightest = brightest.max((ambient + diffuse + specular).max_element());
            }
            if item.mesh.is_light_mesh() {
                continue;
            }
            if let Some((lo, hi)) = slots.local_bounds(&item.mesh) {
                let (lo, hi) = crate::render::culling::world_bounds(&item.world_from_local, lo, hi);
                bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
            }
        }
        Self { bounds, brightest }
    }
}

#[cfg(test)]
mod tests {
    use glam::DQuat;

    use super::super::placement::snap_to;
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
