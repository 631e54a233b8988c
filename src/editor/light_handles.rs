//! Handles in the viewport on the selected light: a spot's cutoff cone (a dot on its rim), its
//! falloff cone (where `(-L.d)^f = 1/2`) and the range of a point or spot light (where it adds
//! under half an 8-bit step, `render::culling::light_range`). Dragging one changes that value
//! live, as one undo step when the button is let go ("Cutoff of Spot 30° -> 45°"); the inspector
//! takes typed values for the same fields.

use egui::{Color32, PointerButton, Pos2, Rect};
use glam::{DVec2, DVec3};

use super::document::{Edit, Property};
use super::state::EditorState;
use super::viewport_state::{HandleDrag, HandleKind};
use crate::scene::components::{GlobalTransform, Light, LightKind};

/// Pixels from a handle's centre that still grab it.
const GRAB_RADIUS: f32 = 9.0;

/// The active light's handles: kind, world point, and the unit vectors of the plane it moves in
/// (the light's forward and the handle's side); `None` for what has none.
struct Handles {
    id: u64,
    light: Light,
    position: DVec3,
    forward: DVec3,
    range: Option<f64>,
    points: Vec<(HandleKind, DVec3, DVec3)>,
}

fn handles(state: &EditorState) -> Option<Handles> {
    let &id = state.doc.selection().last()?;
    if state.doc.selection().len() != 1 {
        return None;
    }
    let entity = state.doc.entity(id)?;
    let world = state.doc.world();
    let light = *world.get::<Light>(entity)?;
    let global = world.get::<GlobalTransform>(entity)?;
    let view = crate::scene::render_sync::light_view(global, &light);
    let brightest = super::viewport_state::brightest_material(&state.doc);
    let reach = crate::render::culling::light_reaches(std::slice::from_ref(&view))[0];
    let range = crate::render::culling::light_range(&reach, brightest).filter(|r| r.is_finite() && *r > 0.0);
    let forward = view.direction;
    let (right, up) = forward.any_orthonormal_pair();
    let mut points = Vec::new();
    match light.kind {
        LightKind::Spot { cutoff_deg, exponent } => {
            // On the cone the overlay draws (to the range, else 5 units), but no farther out than
            // a few tenths of the view's distance, so the handles are on screen: the angle is
            // what they set, not the length.
            let length = range.unwrap_or(5.0).min(state.camera.trackball.distance * 0.3);
            let at = |angle: f64, side: DVec3| view.position + (forward * angle.cos() + side * angle.sin()) * length;
            points.push((HandleKind::Cutoff, at(cutoff_deg.to_radians(), right), right));
            if exponent > 0.0 {
                let half = 0.5f64.powf(1.0 / exponent).acos();
                if half < cutoff_deg.to_radians() {
                    points.push((HandleKind::Falloff, at(half, up), up));
                }
            }
            if let Some(r) = range {
                points.push((HandleKind::Range, view.position + forward * r, right));
            }
        }
        LightKind::Point => {
            if let Some(r) = range {
                points.push((HandleKind::Range, view.position + right * r, up));
            }
        }
        LightKind::Directional => {}
    }
    Some(Handles { id, light, position: view.position, forward, range, points })
}

/// Where the selected light's handles are on screen, in the viewport `rect` (for tests and the
/// walkthrough).
pub fn screen_points(state: &EditorState, rect: Rect, aspect: f64) -> Vec<(HandleKind, Pos2)> {
    let Some(found) = handles(state) else { return Vec::new() };
    found
        .points
        .iter()
        .filter_map(|&(kind, point, _)| {
            let f = state.camera.project(point, aspect)?;
            Some((kind, egui::pos2(rect.left() + f.x as f32 * rect.width(), rect.top() + f.y as f32 * rect.height())))
        })
        .collect()
}

/// Runs the handles of the selected light: draws them, starts and runs a drag. Returns whether
/// they have the pointer (so neither the gizmo nor a pick takes the click).
pub fn run(ui: &egui::Ui, state: &mut EditorState, response: &egui::Response, rect: Rect, aspect: f64) -> bool {
    let Some(found) = handles(state) else {
        state.viewport.handle_drag = None;
        return false;
    };
    let to_screen = |p: DVec3| {
        state
            .camera
            .project(p, aspect)
            .map(|f| egui::pos2(rect.left() + f.x as f32 * rect.width(), rect.top() + f.y as f32 * rect.height()))
    };
    let (pointer, pressed, down) = ui
        .input(|i| (i.pointer.hover_pos(), i.pointer.button_pressed(PointerButton::Primary), i.pointer.primary_down()));
    let painter = ui.painter_at(rect);
    let mut hovered = None;
    for &(kind, point, _) in &found.points {
        let Some(at) = to_screen(point) else { continue };
        let near = pointer.is_some_and(|p| p.distance(at) <= GRAB_RADIUS) && response.hovered();
        if near {
            hovered = Some(kind);
        }
        let active = state.viewport.handle_drag.is_some_and(|d| d.kind == kind);
        let radius = if near || active { 6.0 } else { 4.5 };
        painter.circle_filled(at, radius + 1.5, Color32::from_black_alpha(200));
        let fill = match kind {
            HandleKind::Cutoff => Color32::from_rgb(255, 200, 80),
            HandleKind::Falloff => Color32::from_rgb(255, 235, 170),
            HandleKind::Range => Color32::from_rgb(140, 200, 255),
        };
        painter.circle_filled(at, radius, fill);
    }
    if pressed && let Some(kind) = hovered {
        state.viewport.handle_drag =
            Some(HandleDrag { id: found.id, kind, start: found.light, start_range: found.range.unwrap_or(0.0) });
    }
    let Some(drag) = state.viewport.handle_drag.filter(|d| d.id == found.id) else {
        state.viewport.handle_drag = None;
        return hovered.is_some();
    };
    if !down {
        // Let go: the live edit becomes one step (`finish_live_edit`).
        state.viewport.handle_drag = None;
        return true;
    }
    let Some(pointer) = pointer else { return true };
    let side = found.points.iter().find(|(k, _, _)| *k == drag.kind).map_or(DVec3::X, |p| p.2);
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };
    let ray = state.camera.ray(to_ndc(pointer), aspect);
    if let Some(new) = dragged_light(&drag, &found, side, ray) {
        let text = match (drag.kind, new.kind) {
            (HandleKind::Cutoff, LightKind::Spot { cutoff_deg, .. }) => format!("Cutoff {cutoff_deg:.1}°"),
            (HandleKind::Falloff, LightKind::Spot { exponent, .. }) => format!("Exponent {exponent:.3}"),
            _ => "Range".to_owned(),
        };
        painter.text(
            pointer + egui::vec2(14.0, -14.0),
            egui::Align2::LEFT_BOTTOM,
            text,
            egui::FontId::proportional(13.0),
            Color32::WHITE,
        );
        if let Err(e) = state.doc.apply_live(Edit::Set { id: drag.id, value: Property::Light(new) }) {
            state.error(e.to_string());
        }
    }
    true
}

/// The light as the drag has it with the pointer's ray at `ray`: the handle stays in the plane
/// through the light spanned by its forward and the handle's `side`.
fn dragged_light(drag: &HandleDrag, found: &Handles, side: DVec3, ray: crate::scene::pick::Ray) -> Option<Light> {
    let normal = match (drag.kind, found.light.kind) {
        // A point light's range moves in the plane facing the viewer.
        (HandleKind::Range, LightKind::Point) => ray.direction.normalize(),
        _ => found.forward.cross(side).try_normalize()?,
    };
    let denom = ray.direction.dot(normal);
    if denom.abs() < 1e-9 {
        return None;
    }
    let t = (found.position - ray.origin).dot(normal) / denom;
    let q = ray.origin + ray.direction * t - found.position;
    let angle = q.dot(side).abs().atan2(q.dot(found.forward));
    let light = drag.start;
    match (drag.kind, light.kind) {
        (HandleKind::Cutoff, LightKind::Spot { exponent, .. }) => {
            let cutoff_deg = angle.to_degrees().clamp(0.5, 180.0);
            Some(Light { kind: LightKind::Spot { cutoff_deg: (cutoff_deg * 10.0).round() / 10.0, exponent }, ..light })
        }
        (HandleKind::Falloff, LightKind::Spot { cutoff_deg, .. }) => {
            // (-L.d)^f = 1/2 at the handle's angle.
            let max = cutoff_deg.min(89.5).to_radians();
            let a = angle.clamp(0.5f64.to_radians(), max);
            let exponent = 0.5f64.ln() / a.cos().ln();
            Some(Light {
                kind: LightKind::Spot { cutoff_deg, exponent: (exponent * 1000.0).round() / 1000.0 },
                ..light
            })
        }
        (HandleKind::Range, _) if drag.start_range > 0.0 => {
            // Distance scaled by s: k_l / s and k_q / s^2 give the same falloff s times as far.
            let r = q.length().max(1e-3);
            let s = r / drag.start_range;
            let a = light.attenuation;
            let attenuation = crate::scene::components::Attenuation {
                constant: a.constant,
                linear: a.linear / s,
                quadratic: a.quadratic / (s * s),
            };
            Some(Light { attenuation, ..light })
        }
        _ => None,
    }
}
