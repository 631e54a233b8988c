//! What the parser cannot check in a scene file: ids (unique, in range), parents, rotations,
//! segment counts, lights and the active camera; each error names the entity's line.

use std::collections::{HashMap, HashSet};

use bevy_ecs::prelude::*;
use glam::DQuat;

use super::to_world::light_from_file;
use super::{CameraFile, FORMAT_VERSION, LightFile, SceneFile, SceneFileError};
use crate::assets::mesh_ref::{MAX_SEGMENTS, MIN_SEGMENTS, MeshRef};

/// The largest entity id a scene file may hold: exact as a JSON number (`lantern inspect
/// --json`), and so far from `u64::MAX` that the next id after any in the file (and model nodes'
/// ids counted from a first id) cannot overflow.
pub const MAX_ENTITY_ID: u64 = 1 << 53;

/// `(x, y, z, w)` scaled to unit length, left bit-for-bit alone when it already is (to rounding),
/// so that save, load, save writes identical bytes. It is divided by its largest component first,
/// so a squared length past f64 (1e200) or below it (1e-200) still gives the rotation meant;
/// `None` only for a true zero (or a non-finite component).
pub fn unit_quaternion(x: f64, y: f64, z: f64, w: f64) -> Option<DQuat> {
    let q = DQuat::from_xyzw(x, y, z, w);
    let largest = x.abs().max(y.abs()).max(z.abs()).max(w.abs());
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    if (q.length_squared() - 1.0).abs() < 1e-12 {
        return Some(q);
    }
    Some(DQuat::from_xyzw(x / largest, y / largest, z / largest, w / largest).normalize())
}

/// Where entity `id` is written: the 1-based line of its `occurrence`-th (0-based) `id: N`,
/// as ":LINE" for messages, or "" when it cannot be found.
fn line_of_id(text: &str, id: u64, occurrence: usize) -> String {
    let wanted = id.to_string();
    let mut lines = text.lines().enumerate().filter(|(_, line)| {
        let mut rest = line.trim_start();
        while let Some(at) = rest.find("id:") {
            let before = rest[..at].chars().next_back();
            let number: String = rest[at + 3..].trim_start().chars().take_while(char::is_ascii_digit).collect();
            if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_')) && number == wanted {
                return true;
            }
            rest = &rest[at + 3..];
        }
        false
    });
    lines.nth(occurrence).map_or_else(String::new, |(i, _)| format!(":{}", i + 1))
}

/// What is wrong with a light that each of its numbers cannot say alone: its `c_l`, colour times
/// intensity, past [`MAX_MAGNITUDE`] (the GPU's f32 must hold it).
fn light_problem(light: &LightFile) -> Option<String> {
    crate::elements::radiance_problem(light_from_file(light).radiance())
}

impl SceneFile {
    /// The first id past [`MAX_ENTITY_ID`]: the id whose line to name, and the message.
    fn id_past_max(&self) -> Option<(u64, String)> {
        let past = |what: &str, id: u64| {
            format!("{what} {id} is past the largest id, {MAX_ENTITY_ID} (2^53); expected a smaller whole number")
        };
        for entity in &self.entities {
            if entity.id > MAX_ENTITY_ID {
                return Some((entity.id, past("the id", entity.id)));
            }
            if let Some(model) = &entity.model {
                if model.first_id > MAX_ENTITY_ID {
                    return Some((entity.id, past("the model's first id", model.first_id)));
                }
                if let Some(node) = model.nodes.iter().find(|n| n.id > MAX_ENTITY_ID) {
                    return Some((node.id, past("the id", node.id)));
                }
            }
        }
        None
    }

    /// Checks what the parser cannot: ids, parents, rotations, segment counts, the active camera.
    pub(super) fn check(&self, text: &str, origin: &str) -> Result<(), SceneFileError> {
        if self.format_version != FORMAT_VERSION {
            return Err(SceneFileError::Version { origin: origin.into(), found: self.format_version });
        }
        let fail_at = |id: u64, occurrence: usize, message: String| SceneFileError::Entity {
            origin: origin.into(),
            line: line_of_id(text, id, occurrence),
            id,
            message,
        };
        let fail = |id: u64, message: String| fail_at(id, 0, message);
        if let Some((id, message)) = self.id_past_max() {
            return Err(fail(id, message));
        }
        let mut parent_of = HashMap::new();
        for entity in &self.entities {
            if parent_of.insert(entity.id, entity.parent).is_some() {
                return Err(fail_at(entity.id, 1, "the id is used by an earlier entity; ids must be unique".into()));
            }
            for node in entity.model.iter().flat_map(|m| &m.nodes) {
                if parent_of.insert(node.id, Some(entity.id)).is_some() {
                    return Err(fail_at(node.id, 1, "the id is used by an earlier entity; ids must be unique".into()));
                }
            }
        }
        // Entities whose parent chain is known to end at a root: each chain is walked only up to
        // the first of them, so the check is linear in the entities however deep the tree.
        let mut reaches_root: HashSet<u64> = HashSet::new();
        for entity in &self.entities {
            if let Some(parent) = entity.parent {
                if !parent_of.contains_key(&parent) {
                    return Err(fail(entity.id, format!("parent {parent} is not an entity in this file")));
                }
                let mut walked = vec![entity.id];
                let mut on_walk = HashSet::from([entity.id]);
                let mut at = Some(parent);
                while let Some(p) = at.filter(|p| !reaches_root.contains(p)) {
                    if !on_walk.insert(p) {
                        return Err(fail(entity.id, "the parent chain loops back on itself".into()));
                    }
                    walked.push(p);
                    // An unknown parent further up is reported at its own entity.
                    at = parent_of.get(&p).copied().flatten();
                }
                reaches_root.extend(walked);
            }
            if let Some(message) = entity.light.as_ref().and_then(light_problem) {
                return Err(fail(entity.id, message));
            }
            let (x, y, z, w) = entity.rotation;
            if unit_quaternion(x.0, y.0, z.0, w.0).is_none() {
                return Err(fail(entity.id, "rotation is a zero quaternion; expected (x, y, z, w) of length 1".into()));
            }
            if let Some(MeshRef::Primitive { shape, .. }) = &entity.mesh
                && let Some(segments) = shape.segments().filter(|s| !(MIN_SEGMENTS..=MAX_SEGMENTS).contains(s))
            {
                return Err(fail(
                    entity.id,
                    format!("mesh has {segments} segments; expected {MIN_SEGMENTS} to {MAX_SEGMENTS}"),
                ));
            }
            if let Some(model) = &entity.model {
                if model.path.trim().is_empty() {
                    return Err(fail(entity.id, "model path is empty; expected a .obj, .gltf or .glb file".into()));
                }
                let mut keys = HashSet::new();
                for node in &model.nodes {
                    if !keys.insert(node.node.as_str()) {
                        return Err(fail_at(node.id, 0, format!("node {:?} is listed twice", node.node)));
                    }
                    let rotation = node.transform.map(|t| t.rotation);
                    if let Some((x, y, z, w)) = rotation
                        && unit_quaternion(x.0, y.0, z.0, w.0).is_none()
                    {
                        return Err(fail_at(
                            node.id,
                            0,
                            "rotation is a zero quaternion; expected (x, y, z, w) of length 1".into(),
                        ));
                    }
                }
            }
            if let Some(CameraFile::Orthographic { near, far, .. }) = &entity.camera
                && far.0 <= near.0
            {
                return Err(fail(entity.id, format!("orthographic far {} must be beyond near {}", far.0, near.0)));
            }
        }
        if let Some(message) = self.settings.shadows.problem() {
            return Err(SceneFileError::Settings { origin: origin.into(), message });
        }
        // A camera of a model (a glTF file's own) is named by the model: it is looked for
        // once the models are loaded (a warning there where none has the name).
        let has_models = self.entities.iter().any(|e| e.model.is_some());
        if let Some(name) = &self.settings.active_camera
            && !has_models
            && !self.entities.iter().any(|e| e.camera.is_some() && e.name == *name)
        {
            return Err(SceneFileError::Settings {
                origin: origin.into(),
                message: format!("active_camera {name:?} is not the name of a camera in this file"),
            });
        }
        Ok(())
    }
}
