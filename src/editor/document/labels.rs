//! The labels of undo steps: "Move Cube", "Set Lamp colour", "Delete 3 entities".

use super::super::edit::Property;
use super::super::edit_ops::Op;
use crate::scene::components::{Light, LightKind};
use glam::DVec3;

use super::Document;

impl Document {
    /// "Delete Cube", "Delete 3 entities".
    pub(super) fn label_for_many(&self, verb: &str, ids: &[u64]) -> String {
        match ids {
            [one] => format!("{verb} {}", self.display_name(*one)),
            many => format!("{verb} {} entities", many.len()),
        }
    }

    /// The label of a step of value sets: what changed, and whose; one typed field of one
    /// entity says which and from what to what ("Cutoff of Spot 22° -> 45°").
    pub(super) fn label_for_sets(&self, forward: &[Op], inverse: &[Op]) -> String {
        if let ([Op::Set { id, value: new }], [Op::Set { value: old, .. }]) = (forward, inverse)
            && let Some(change) = one_field_change(new, old)
        {
            let (field, from, to) = change;
            return format!("{field} of {} {from} -> {to}", self.display_name(*id));
        }
        self.label_for_sets_by_verb(forward, inverse)
    }

    pub(super) fn label_for_sets_by_verb(&self, forward: &[Op], inverse: &[Op]) -> String {
        let mut verbs = Vec::new();
        let mut ids = Vec::new();
        for (f, i) in forward.iter().zip(inverse) {
            let (Op::Set { id, value: new }, Op::Set { value: old, .. }) = (f, i) else { continue };
            let verb =
                match (new, old) {
                    (Property::Transform(a), Property::Transform(b)) => {
                        match (a.translation != b.translation, a.rotation != b.rotation, a.scale != b.scale) {
                            (true, false, false) => "Move",
                            (false, true, false) => "Rotate",
                            (false, false, true) => "Scale",
                            _ => "Transform",
                        }
                    }
                    (Property::Material(_), _) => "Edit the material of",
                    (Property::Light(a), Property::Light(b)) if Light { shadows: b.shadows, ..*a } == *b => {
                        if a.shadows { "Turn shadows on for" } else { "Turn shadows off for" }
                    }
                    (Property::Light(a), Property::Light(b)) if Light { muted: b.muted, ..*a } == *b => {
                        if a.muted {
                            "Mute"
                        } else {
                            "Unmute"
                        }
                    }
                    (Property::Light(_), _) => "Edit the light",
                    (Property::CastsShadows(true), _) => "Cast shadows from",
                    (Property::CastsShadows(false), _) => "Cast no shadows from",
                    (Property::Camera(_), _) => "Edit the camera",
                    (Property::Name(n), Property::Name(o)) => {
                        if forward.len() <= 2 {
                            return format!(
                                "Rename {} to {n}",
                                if o.is_empty() { format!("entity {id}") } else { o.clone() }
                            );
                        }
                        "Rename"
                    }
                    (Property::Hidden(true), _) => "Hide",
                    (Property::Hidden(false), _) => "Show",
                    (Property::ModelPath(_), _) => "Move the model file of",
                    _ => "Change",
                };
            if !verbs.contains(&verb) {
                verbs.push(verb);
            }
            if !ids.contains(id) {
                ids.push(*id);
            }
        }
        let verb = if verbs.len() == 1 { verbs[0] } else { "Change" };
        self.label_for_many(verb, &ids)
    }
}

/// The folder a file is in (`.` for a bare name).
/// The one number field a light, material or camera edit changed, with its old and new value
/// as the inspector shows them; `None` when it changed none or more than one.
pub(super) fn one_field_change(new: &Property, old: &Property) -> Option<(&'static str, String, String)> {
    let number = |v: f64| {
        let text = format!("{v:.4}");
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    };
    let colour = |c: DVec3| format!("({}, {}, {})", number(c.x), number(c.y), number(c.z));
    let mut changes: Vec<(&'static str, String, String)> = Vec::new();
    let mut field = |name: &'static str, a: f64, b: f64, unit: &str| {
        if a.to_bits() != b.to_bits() {
            changes.push((name, format!("{}{unit}", number(b)), format!("{}{unit}", number(a))));
        }
    };
    let mut colours: Vec<(&'static str, DVec3, DVec3)> = Vec::new();
    match (new, old) {
        (Property::Light(a), Property::Light(b)) => {
            if a.shadows != b.shadows || a.muted != b.muted {
                return None;
            }
            colours.push(("Colour", a.color, b.color));
            field("Intensity", a.intensity, b.intensity, "");
            field("Constant k_c", a.attenuation.constant, b.attenuation.constant, "");
            field("Linear k_l", a.attenuation.linear, b.attenuation.linear, "");
            field("Quadratic k_q", a.attenuation.quadratic, b.attenuation.quadratic, "");
            match (a.kind, b.kind) {
                (
                    LightKind::Spot { cutoff_deg: c1, exponent: e1 },
                    LightKind::Spot { cutoff_deg: c0, exponent: e0 },
                ) => {
                    field("Cutoff", c1, c0, "°");
                    field("Exponent", e1, e0, "");
                }
                (k1, k0) if k1 != k0 => return None,
                _ => {}
            }
        }
        (Property::Material(a), Property::Material(b)) => {
            if a.diffuse_texture != b.diffuse_texture {
                return None;
            }
            colours.push(("Ambient k_a", a.ambient, b.ambient));
            colours.push(("Diffuse k_d", a.diffuse, b.diffuse));
            colours.push(("Specular k_s", a.specular, b.specular));
            colours.push(("Emissive", a.emissive, b.emissive));
            field("Shininess", a.shininess, b.shininess, "");
        }
        (Property::Camera(a), Property::Camera(b)) => match (a.projection, b.projection) {
            (
                crate::elements::Projection::Perspective { fov_y_deg: f1, near: n1 },
                crate::elements::Projection::Perspective { fov_y_deg: f0, near: n0 },
            ) => {
                field("Field of view", f1, f0, "°");
                field("Near", n1, n0, "");
            }
            (
                crate::elements::Projection::Orthographic { height: h1, near: n1, far: r1 },
                crate::elements::Projection::Orthographic { height: h0, near: n0, far: r0 },
            ) => {
                field("Height", h1, h0, "");
                field("Near", n1, n0, "");
                field("Far", r1, r0, "");
            }
            _ => return None,
        },
        _ => return None,
    }
    for (name, a, b) in colours {
        if a.to_array().map(f64::to_bits) != b.to_array().map(f64::to_bits) {
            changes.push((name, colour(b), colour(a)));
        }
    }
    match <[_; 1]>::try_from(changes) {
        Ok([one]) => Some(one),
        Err(_) => None,
    }
}

/// `text` with its first letter in lower case ("Move Cube" becomes "move Cube").
pub(super) fn lowercase_first(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| c.to_lowercase().chain(chars).collect())
}

/// The undo step's name for choosing `shadows`.
pub(super) fn shadow_settings_label(shadows: &crate::scene::ShadowSettings) -> String {
    match shadows.technique {
        crate::scene::ShadowTechnique::Exact => "Use exact shadows".to_owned(),
        crate::scene::ShadowTechnique::Maps => {
            format!("Use shadow maps of {} texels, PCF {}x{}", shadows.map_size, shadows.pcf, shadows.pcf)
        }
    }
}
