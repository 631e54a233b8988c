//! The Inspector's fields, shared by its sections: numbers typed or dragged as live edits,
//! vectors, colours, Euler angles kept near what was shown, and a refused value's message.

use super::document::{Edit, Property};
use super::state::EditorState;
use egui::{Color32, RichText};
use glam::{DQuat, DVec3, EulerRot};

/// Where a refused value's message is kept: the entity and the field's label.
pub(super) fn field_key(id: u64, label: &str) -> String {
    format!("{id}/{label}")
}

/// Applies a value from a field as part of a live edit (a drag, or a typed value on Enter);
/// a refused value changes nothing and its message goes next to the field.
pub(super) fn live(state: &mut EditorState, id: u64, label: &str, value: Property) {
    match state.doc.apply_live(Edit::Set { id, value }) {
        Ok(()) => state.panels.inspector_error = None,
        Err(e) => {
            state.panels.inspector_error =
                Some((field_key(id, label), format!("{label}: {e}; the value was not changed")));
        }
    }
}

/// Shows the message for a refused value beside the field's row, floating, so no field moves.
/// How long a refused value's message floats below its field before it waits for the pointer.
pub(super) const MESSAGE_SECONDS: f64 = 4.0;

pub(super) fn field_message(ui: &egui::Ui, state: &EditorState, id: u64, label: &str, row: egui::Rect) {
    let Some((field, message)) = &state.panels.inspector_error else { return };
    if *field != field_key(id, label) {
        return;
    }
    // Shown for a few seconds, then only while the pointer is on the row (its label stays red):
    // it floats over the field below, which the user may want to use next.
    let now = ui.input(|i| i.time);
    let since_id = egui::Id::new(("lantern_field_message_since", field, message));
    let since = ui.ctx().data_mut(|d| *d.get_temp_mut_or_insert_with(since_id, || now));
    let left = MESSAGE_SECONDS - (now - since);
    if left <= 0.0 && !ui.rect_contains_pointer(row) {
        return;
    }
    if left > 0.0 {
        ui.ctx().request_repaint_after(std::time::Duration::from_secs_f64(left));
    }
    egui::Area::new(egui::Id::new(("lantern_field_message", field)))
        .order(egui::Order::Tooltip)
        .fixed_pos(row.left_bottom() + egui::vec2(0.0, 2.0))
        .interactable(false)
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_max_width(row.width().max(200.0));
                ui.colored_label(Color32::from_rgb(255, 110, 90), message);
            });
        });
}

/// What a field means and its unit, shown when the pointer rests on it.
pub(super) fn hint(label: &str) -> &'static str {
    match label {
        "Position" => "Position relative to the parent, in world units",
        "Rotation" => "Rotation as Euler angles X, Y, Z in degrees (stored as a quaternion)",
        "Scale" => "Scale factors along the entity's own axes",
        "Ambient k_a" => "Ambient reflectance k_a, linear RGB, each >= 0",
        "Diffuse k_d" => "Diffuse reflectance k_d, linear RGB, each >= 0",
        "Specular k_s" => "Specular reflectance k_s, linear RGB, each >= 0",
        "Emissive" => "Emitted colour, linear RGB, added whatever the lights",
        "Shininess" => "Phong exponent p in max(R.e, 0)^p, >= 0",
        "Colour" => "The light's colour, linear RGB, each >= 0; c_l = colour x intensity",
        "Intensity" => {
            "A factor on the colour, >= 0: the light model's c_l is colour x intensity (power apart from hue)"
        }
        "Constant k_c" => "Attenuation 1 / (k_c + k_l d + k_q d^2): constant term, >= 0",
        "Linear k_l" => "Attenuation 1 / (k_c + k_l d + k_q d^2): linear term per world unit, >= 0",
        "Quadratic k_q" => "Attenuation 1 / (k_c + k_l d + k_q d^2): quadratic term per square world unit, >= 0",
        "Cutoff" => "Half-angle of the spot's cone, in degrees, in (0, 180]",
        "Exponent" => "Spot falloff exponent f in (-L.d)^f, >= 0 (0: a hard edge)",
        "Field of view" => "Vertical field of view, in degrees, in (0, 180)",
        "Near" => "Near clipping distance, in world units, > 0",
        "Far" => "Far clipping distance, in world units, beyond Near",
        "Height" => "World units that fit the image vertically, > 0",
        _ => "",
    }
}

/// A labelled number field; returns the new value when the user changed it: while dragging,
/// or once when a typed value is confirmed (Enter or leaving the field), never per keystroke.
/// The label is the field's accessible name, so UI tests find it by label.
pub(super) fn number(
    ui: &mut egui::Ui,
    state: &EditorState,
    id: u64,
    label: &str,
    value: f64,
    speed: f64,
) -> Option<f64> {
    let mut v = value;
    let response = ui.horizontal(|ui| {
        let refused = state.panels.inspector_error.as_ref().is_some_and(|(f, _)| *f == field_key(id, label));
        let text =
            if refused { RichText::new(label).color(Color32::from_rgb(255, 110, 90)) } else { RichText::new(label) };
        let l = ui.label(text).on_hover_text(hint(label));
        ui.add(egui::DragValue::new(&mut v).speed(speed).max_decimals(6).update_while_editing(false))
            .labelled_by(l.id)
            .on_hover_text(hint(label))
    });
    field_message(ui, state, id, label, response.response.rect);
    // The scene's rule for small numbers: below 1e-15 is 0 (`elements::MIN_MAGNITUDE`).
    let v = crate::elements::flush_tiny(v);
    (response.inner.changed() && v != value).then_some(v)
}

pub(super) fn vec3_row(
    ui: &mut egui::Ui,
    state: &EditorState,
    id: u64,
    label: &str,
    value: DVec3,
    speed: f64,
) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    let row = ui.horizontal(|ui| {
        ui.label(label).on_hover_text(hint(label));
        for (axis, c) in ["X", "Y", "Z"].iter().zip([&mut v.x, &mut v.y, &mut v.z]) {
            let l = ui.label(*axis);
            let unit = match label {
                "Position" => "in world units, relative to the parent",
                "Rotation" => "in degrees (Euler XYZ)",
                _ => "a factor along the entity's own axis",
            };
            changed |= ui
                .add(egui::DragValue::new(c).speed(speed).max_decimals(5).update_while_editing(false))
                .labelled_by(l.id)
                .on_hover_text(format!("{label} {axis}: {unit}; drag, or type and press Enter"))
                .changed();
        }
    });
    field_message(ui, state, id, label, row.response.rect);
    let v = crate::elements::flush_tiny_vec(v);
    (changed && v != value).then_some(v)
}

/// Euler XYZ degrees of `q`: of the two triples that give it, (x, y, z) and (x + 180, 180 - y,
/// z + 180), the one nearest `previous` (each angle within 180 of it), else the one with Y in
/// [-90, 90]; rounding noise (-0.0, 1e-14) shown as 0.
pub fn euler_near(q: DQuat, previous: Option<DVec3>) -> DVec3 {
    let (x, y, z) = q.to_euler(EulerRot::XYZ);
    let a = DVec3::new(x, y, z) * (180.0 / std::f64::consts::PI);
    let b = DVec3::new(a.x + 180.0, 180.0 - a.y, a.z + 180.0);
    let wrap = |v: f64, near: f64| v - ((v - near) / 360.0).round() * 360.0;
    let clean = |v: DVec3| {
        v.to_array()
            .map(|c| {
                let r = (c * 1e9).round() / 1e9;
                if r == 0.0 { 0.0 } else { r }
            })
            .into()
    };
    let Some(p) = previous else {
        return clean(DVec3::new(wrap(a.x, 0.0), a.y, wrap(a.z, 0.0)));
    };
    let near = |v: DVec3| DVec3::new(wrap(v.x, p.x), wrap(v.y, p.y), wrap(v.z, p.z));
    let (a, b) = (near(a), near(b));
    let best = if (b - p).length_squared() < (a - p).length_squared() - 1e-9 { b } else { a };
    clean(best)
}

/// A colour with a picker and three number fields. Only channels the user changed take a new
/// value: the picker works in f32, and a channel it merely round-tripped keeps its f64 value.
pub(super) fn color_row(ui: &mut egui::Ui, state: &EditorState, id: u64, label: &str, value: DVec3) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    let row = ui.horizontal(|ui| {
        let l = ui.label(label).on_hover_text(hint(label));
        if v.max_element() <= 1.0 {
            let shown = v.as_vec3().to_array();
            let mut rgb = shown;
            let picker = ui.color_edit_button_rgb(&mut rgb).labelled_by(l.id).on_hover_text(
                "Pick a colour: the picker shows it as display sRGB (0-255, hex); the R G B fields beside it are the \
                 linear values the light model uses (0.5 linear is 188 in sRGB)",
            );
            if picker.changed() {
                v = picked_colour(v, shown, rgb);
                changed = v != value;
            }
        }
        // Narrow enough that B fits beside the picker in the inspector's default width.
        let width = ((ui.available_width() - 3.0 * 14.0) / 3.0).clamp(36.0, 60.0);
        for (c, name) in [&mut v.x, &mut v.y, &mut v.z].into_iter().zip(["R", "G", "B"]) {
            ui.label(name).on_hover_text("Linear, as the light model uses it");
            let field = egui::DragValue::new(c).speed(0.005).max_decimals(4).update_while_editing(false);
            changed |= ui
                .add_sized([width, ui.spacing().interact_size.y], field)
                .on_hover_text(format!("{label} {name}, linear (the picker shows display sRGB)"))
                .changed();
        }
    });
    field_message(ui, state, id, label, row.response.rect);
    let v = crate::elements::flush_tiny_vec(v);
    (changed && v != value).then_some(v)
}

/// The colour after the picker reported `picked` for a colour it was shown as `shown` (the
/// f32 form of `value`): channels the picker left alone keep their f64 value exactly.
pub fn picked_colour(value: DVec3, shown: [f32; 3], picked: [f32; 3]) -> DVec3 {
    let mut v = value;
    for (channel, (new, old)) in picked.iter().zip(shown).enumerate() {
        if *new != old {
            // The shortest decimal of the picker's f32 (0.21404114, not 0.21404114365577698):
            // what was picked, not its binary noise.
            v[channel] = new.to_string().parse::<f64>().unwrap_or(f64::from(*new));
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_colour_the_picker_did_not_change_keeps_its_f64_value() {
        let value = DVec3::new(0.9, 0.15, 0.12);
        let shown = value.as_vec3().to_array();
        assert_eq!(picked_colour(value, shown, shown), value, "opened and closed: not rewritten through f32");
        let picked = [shown[0], 0.5, shown[2]];
        assert_eq!(picked_colour(value, shown, picked), DVec3::new(0.9, 0.5, 0.12), "only the changed channel");
    }
}

#[cfg(test)]
mod euler_tests {
    use glam::{DQuat, DVec3, EulerRot};

    use super::euler_near;

    #[test]
    fn euler_angles_stay_near_what_was_shown() {
        // A 120-degree turn about Y from no rotation reads (0, 120, 0), not (-180, 60, -180).
        let q = DQuat::from_rotation_y(120f64.to_radians());
        let e = euler_near(q, Some(DVec3::ZERO));
        assert!((e - DVec3::new(0.0, 120.0, 0.0)).length() < 1e-6, "{e}");
        // No -0.0 or rounding noise.
        let e = euler_near(DQuat::IDENTITY, None);
        assert_eq!(e.to_array().map(f64::to_bits), [0.0f64; 3].map(f64::to_bits));
        // Whatever is shown gives the same rotation back.
        for previous in [None, Some(DVec3::new(170.0, 10.0, -170.0)), Some(DVec3::new(0.0, 200.0, 0.0))] {
            let q = DQuat::from_euler(EulerRot::XYZ, 0.3, 2.0, -1.1);
            let r = euler_near(q, previous) * (std::f64::consts::PI / 180.0);
            let back = DQuat::from_euler(EulerRot::XYZ, r.x, r.y, r.z);
            assert!(back.dot(q).abs() > 1.0 - 1e-12, "{previous:?}");
        }
    }
}
