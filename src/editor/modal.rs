//! Blender-style transforms (the Blender keymap): G, R or S starts moving, rotating or scaling
//! the selection with the mouse; X, Y or Z constrains it to that world axis (again: free);
//! typed digits set the amount (units, degrees or a factor); Enter or a left click makes it one
//! step, Escape or a right click puts everything back. Values go through the document's gate
//! as a live edit, so undo sees one step.

use egui::{Color32, Key, PointerButton, Pos2, Rect};
use glam::{DAffine3, DQuat, DVec2, DVec3};

use super::document::{Edit, Property};
use super::state::EditorState;
use super::viewport_state::{GizmoKind, ModalTransform, keep_unchanged};
use crate::scene::components::Transform;

impl ModalTransform {
    /// Starts a transform of the selection with the pointer at `mouse`; `None` when nothing is selected.
    pub fn start(state: &EditorState, kind: GizmoKind, mouse: Pos2) -> Option<Self> {
        let mut starts = Vec::new();
        for &id in state.doc.selection() {
            let Some(entity) = state.doc.entity(id) else { continue };
            let world = state.doc.world();
            let local = world.get::<Transform>(entity).copied().unwrap_or_default();
            let parent = world.get::<bevy_ecs::prelude::ChildOf>(entity).map(bevy_ecs::prelude::ChildOf::parent);
            let world_from_parent = parent.map_or(DAffine3::IDENTITY, |p| super::edit_ops::world_from_local(world, p));
            starts.push((id, world_from_parent * local.to_affine(), world_from_parent, local));
        }
        if starts.is_empty() {
            return None;
        }
        let pivot = starts.iter().map(|s| s.1.translation).sum::<DVec3>() / starts.len() as f64;
        Some(Self {
            kind,
            axis: None,
            typed: String::new(),
            start_mouse: mouse,
            pivot,
            starts,
            last_sets: None,
            duplicate_step: None,
        })
    }

    /// The typed amount, when it is a number.
    fn typed_value(&self) -> Option<f64> {
        self.typed.parse::<f64>().ok().filter(|v| v.is_finite())
    }

    /// What the status text says.
    pub fn describe(&self, amount: f64) -> String {
        let verb = match self.kind {
            GizmoKind::Translate => "Move",
            GizmoKind::Rotate => "Rotate",
            GizmoKind::Scale => "Scale",
        };
        let along = self.axis.map_or_else(String::new, |a| format!(" along {}", ["X", "Y", "Z"][a]));
        let unit = match self.kind {
            GizmoKind::Translate => " units",
            GizmoKind::Rotate => "°",
            GizmoKind::Scale => "x",
        };
        let typed = if self.typed.is_empty() { String::new() } else { format!(" [{}]", self.typed) };
        format!(
            "{verb}{along}: {amount:.4}{unit}{typed}   X/Y/Z axis, type a number, Enter or click confirms, Esc cancels"
        )
    }

    /// A typed amount as it applies to the local transform of an entity without rotation
    /// between its axes and the world's: a move by a vector, a scale by factors.
    fn exact_amount(&self) -> Option<Exact> {
        let v = self.typed_value()?;
        let axis = self.axis.map(|a| DVec3::AXES[a]);
        match self.kind {
            GizmoKind::Translate => Some(Exact::Move(axis.unwrap_or(DVec3::X) * v)),
            GizmoKind::Scale => Some(Exact::Scale(axis.map_or(DVec3::splat(v), |a| DVec3::ONE + a * (v - 1.0)))),
            GizmoKind::Rotate => None,
        }
    }

    /// What the history step says after the entities' names: the amount and the axis ("by 2
    /// along X", "by 90° about Z", "by 1.5x").
    pub fn detail(&self, amount: f64) -> String {
        let axis = self.axis.map(|a| ["X", "Y", "Z"][a]);
        let amount = short_number(amount);
        match (self.kind, axis) {
            (GizmoKind::Translate, Some(a)) => format!("by {amount} along {a}"),
            (GizmoKind::Translate, None) => format!("by {amount}"),
            (GizmoKind::Rotate, Some(a)) => format!("by {amount}° about {a}"),
            (GizmoKind::Rotate, None) => format!("by {amount}° about the view"),
            (GizmoKind::Scale, Some(a)) => format!("by {amount}x along {a}"),
            (GizmoKind::Scale, None) => format!("by {amount}x"),
        }
    }

    /// `world_from_local` of each entity for the pointer at `mouse`, and the amount shown.
    fn transforms(&self, state: &EditorState, mouse: Pos2, rect: Rect, aspect: f64) -> (Vec<DAffine3>, f64) {
        let to_ndc = |p: Pos2| {
            DVec2::new(
                f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
                1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
            )
        };
        let axis_dir = self.axis.map(|a| DVec3::AXES[a]);
        let camera = &state.camera;
        let view_dir = camera.world_from_view().matrix3 * DVec3::NEG_Z;
        let pivot_screen = camera.project(self.pivot, aspect).map_or(rect.center(), |f| {
            egui::pos2(rect.left() + f.x as f32 * rect.width(), rect.top() + f.y as f32 * rect.height())
        });
        let (about_pivot, amount): (DAffine3, f64) = match self.kind {
            GizmoKind::Translate => {
                let on_plane = |p: Pos2| {
                    let ray = camera.ray(to_ndc(p), aspect);
                    let denom = ray.direction.dot(view_dir);
                    let t = if denom.abs() < 1e-12 { 0.0 } else { (self.pivot - ray.origin).dot(view_dir) / denom };
                    ray.origin + ray.direction * t
                };
                let mut delta = on_plane(mouse) - on_plane(self.start_mouse);
                if let Some(a) = axis_dir {
                    delta = a * delta.dot(a);
                }
                if let Some(v) = self.typed_value() {
                    delta = axis_dir.unwrap_or(DVec3::X) * v;
                }
                let amount = axis_dir.map_or(delta.length(), |a| delta.dot(a));
                (DAffine3::from_translation(delta), amount)
            }
            GizmoKind::Rotate => {
                let angle_of = |p: Pos2| f64::from((p.y - pivot_screen.y).atan2(p.x - pivot_screen.x));
                // Screen y grows downwards: a counter-clockwise turn on screen is a negative angle.
                let mut angle = -(angle_of(mouse) - angle_of(self.start_mouse));
                if let Some(v) = self.typed_value() {
                    angle = v.to_radians();
                }
                // About the view axis (towards the viewer), or the constrained world axis.
                let axis = axis_dir.unwrap_or(-view_dir);
                let turn = DAffine3::from_translation(self.pivot)
                    * DAffine3::from_quat(DQuat::from_axis_angle(axis, angle))
                    * DAffine3::from_translation(-self.pivot);
                (turn, angle.to_degrees())
            }
            GizmoKind::Scale => {
                let start = (self.start_mouse - pivot_screen).length().max(1.0);
                let mut factor = f64::from((mouse - pivot_screen).length() / start);
                if let Some(v) = self.typed_value() {
                    factor = v;
                }
                let scale = axis_dir.map_or(DVec3::splat(factor), |a| DVec3::ONE + a * (factor - 1.0));
                let stretch = DAffine3::from_translation(self.pivot)
                    * DAffine3::from_scale(scale)
                    * DAffine3::from_translation(-self.pivot);
                (stretch, factor)
            }
        };
        let worlds = self
            .starts
            .iter()
            .map(|(_, world, _, _)| match self.kind {
                // Scaling keeps each entity's rotation: its own axes scale, its place moves.
                GizmoKind::Scale => {
                    let (s, r, t) = world.to_scale_rotation_translation();
                    let factor = about_pivot
                        .matrix3
                        .col(0)
                        .x
                        .max(about_pivot.matrix3.col(1).y)
                        .max(about_pivot.matrix3.col(2).z);
                    let scale = match self.axis {
                        Some(a) => {
                            let mut s = s;
                            s[a] *= about_pivot.matrix3.col(a)[a];
                            s
                        }
                        None => s * factor,
                    };
                    DAffine3::from_scale_rotation_translation(scale, r, about_pivot.transform_point3(t))
                }
                _ => about_pivot * *world,
            })
            .collect();
        (worlds, amount)
    }
}

/// A typed amount, exactly.
#[derive(Clone, Copy, Debug)]
enum Exact {
    Move(DVec3),
    Scale(DVec3),
}

/// `new`, with a part that a typed amount gives exactly put exactly: the matrices it went
/// through (about the pivot, into the parent's frame) leave rounding noise (a scale of 2 read
/// 2.0000000000000004). Only where the exact value is within that noise of `new`.
fn exactly(start: Transform, new: Transform, exact: Option<Exact>) -> Transform {
    let near = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-12 * a.abs().max_element().max(1.0);
    match exact {
        Some(Exact::Move(delta)) if near(start.translation + delta, new.translation) => {
            Transform { translation: start.translation + delta, ..new }
        }
        Some(Exact::Scale(factors)) if near(start.scale * factors, new.scale) => {
            Transform { scale: start.scale * factors, ..new }
        }
        _ => new,
    }
}

/// Runs the transform in progress, if any: returns whether it has the pointer and the keys.
pub fn run(ui: &egui::Ui, state: &mut EditorState, rect: Rect, aspect: f64) -> bool {
    let Some(mut modal) = state.viewport.modal.take() else { return false };
    let (mouse, confirm, cancel) = ui.input_mut(|i| {
        for (key, axis) in [(Key::X, 0), (Key::Y, 1), (Key::Z, 2)] {
            if i.consume_key(egui::Modifiers::NONE, key) {
                modal.axis = if modal.axis == Some(axis) { None } else { Some(axis) };
            }
        }
        for event in &i.events {
            if let egui::Event::Text(text) = event {
                for c in text.chars().filter(|c| c.is_ascii_digit() || *c == '.' || *c == '-') {
                    modal.typed.push(c);
                }
            }
        }
        if i.consume_key(egui::Modifiers::NONE, Key::Backspace) {
            modal.typed.pop();
        }
        let confirm =
            i.consume_key(egui::Modifiers::NONE, Key::Enter) || i.pointer.button_clicked(PointerButton::Primary);
        let cancel =
            i.consume_key(egui::Modifiers::NONE, Key::Escape) || i.pointer.button_clicked(PointerButton::Secondary);
        (i.pointer.hover_pos().unwrap_or(modal.start_mouse), confirm, cancel)
    });
    if cancel {
        // Everything back as it was, bit for bit: the values the live edit began from, and no
        // duplicate.
        match modal.duplicate_step {
            Some(step) => {
                if !state.doc.discard_step(step) {
                    state.doc.cancel_live();
                }
            }
            None => state.doc.cancel_live(),
        }
        return true;
    }
    let (worlds, amount) = modal.transforms(state, mouse, rect, aspect);
    let exact = modal.exact_amount();
    let sets: Vec<(u64, Property)> = modal
        .starts
        .iter()
        .zip(worlds)
        .map(|((id, _, world_from_parent, local), world)| {
            let (scale, rotation, translation) = (world_from_parent.inverse() * world).to_scale_rotation_translation();
            let new = exactly(*local, Transform { translation, rotation: rotation.normalize(), scale }, exact);
            (*id, Property::Transform(keep_unchanged(*local, new)))
        })
        .collect();
    let values: Vec<(u64, Transform)> =
        sets.iter().filter_map(|(id, p)| if let Property::Transform(t) = p { Some((*id, *t)) } else { None }).collect();
    if modal.last_sets.as_ref() != Some(&values) {
        if let Err(e) = state.doc.apply_live(Edit::SetMany(sets)) {
            state.error(e.to_string());
        }
        modal.last_sets = Some(values);
    }
    if confirm {
        state.doc.commit_live_as(Some(&modal.detail(amount)), modal.duplicate_step);
        return true;
    }
    let painter = ui.painter_at(rect);
    if let Some(a) = modal.axis {
        let color =
            [Color32::from_rgb(230, 60, 60), Color32::from_rgb(60, 200, 90), Color32::from_rgb(70, 110, 240)][a];
        let far = DVec3::AXES[a] * state.camera.trackball.distance * 10.0;
        let ends = [modal.pivot - far, modal.pivot + far].map(|p| state.camera.project(p, aspect));
        if let [Some(a0), Some(a1)] = ends {
            let at =
                |f: DVec2| egui::pos2(rect.left() + f.x as f32 * rect.width(), rect.top() + f.y as f32 * rect.height());
            painter.line_segment([at(a0), at(a1)], egui::Stroke::new(1.5, color));
        }
    }
    painter.text(
        rect.left_top() + egui::vec2(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        modal.describe(amount),
        egui::FontId::proportional(14.0),
        Color32::WHITE,
    );
    // Pointer moves and keys bring the next frame; nothing else needs one.
    state.viewport.modal = Some(modal);
    true
}

/// `value` with at most four decimals and no trailing zeros ("2", "0.5", "-90", "1.2346").
fn short_number(value: f64) -> String {
    let text = format!("{value:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0".to_owned() } else { text.to_owned() }
}

#[cfg(test)]
mod tests {
    use super::short_number;

    #[test]
    fn amounts_in_step_names_are_short() {
        assert_eq!(short_number(2.0), "2");
        assert_eq!(short_number(-90.0), "-90");
        assert_eq!(short_number(0.5), "0.5");
        assert_eq!(short_number(1.234_56), "1.2346");
        assert_eq!(short_number(-0.000_01), "0");
    }
}
