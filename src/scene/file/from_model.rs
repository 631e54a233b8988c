//! The scene of one model: its root at the origin and, when framed, a camera and two lights
//! placed from its bounds (`lantern import`, the editor's open of a model).

use std::path::Path;

use crate::import::Model;

/// A scene holding one model: its root entity at the origin, and when `frame` is set a camera
/// and two lights placed from the model's bounds so the whole model is in view.
///
/// The model path is written relative to `scene_dir`, where the scene file will live.
pub fn scene_for_model(model_path: &Path, model: &Model, scene_dir: &Path, frame: bool) -> super::SceneFile {
    use super::{
        CameraFile, EntityFile, FovDeg, LightFile, ModelFile, Positive, SceneFile, SceneSettings, color_file,
        quat_file, vec3_file,
    };
    use glam::{DQuat, DVec3};

    let absolute = std::fs::canonicalize(model_path).unwrap_or_else(|_| model_path.to_path_buf());
    let base = std::fs::canonicalize(scene_dir).unwrap_or_else(|_| scene_dir.to_path_buf());
    let relative = pathdiff::diff_paths(&absolute, &base).unwrap_or(absolute);
    let path = relative.to_string_lossy().replace('\\', "/");
    let name = model_path.file_stem().map_or_else(|| "Model".to_owned(), |s| s.to_string_lossy().into_owned());
    let entity = EntityFile::new;
    // The root is 1, its nodes 2, 3, ...; the camera and lights follow.
    let first_id = 2;
    let after_nodes = first_id + model.nodes.len() as u64;
    let mut entities = vec![EntityFile {
        model: Some(ModelFile { path, first_id, deleted: Vec::new(), nodes: Vec::new() }),
        ..entity(1, &name)
    }];
    let mut settings = SceneSettings::default();
    if let Some(lantern) = &model.lantern {
        // A scene Lantern exported: its own camera and lights, at its own place in the world.
        entities[0].translation = vec3_file(DVec3::from_array(lantern.origin));
        if let Some(saved) = lantern.settings.clone().and_then(|v| serde_json::from_value::<SceneSettings>(v).ok()) {
            settings = saved;
        }
        settings.active_camera.clone_from(&lantern.active_camera);
    } else if frame {
        let (lo, hi) = model.bounds().unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
        let center = (lo + hi) / 2.0;
        let radius = ((hi - lo).length() / 2.0).max(1e-6);
        let fov_y_deg: f64 = 40.0;
        let distance = radius / (fov_y_deg.to_radians() / 2.0).sin() * 1.15;
        let looking = |from: DVec3| {
            // Rotation taking -Z onto the direction from `from` towards the centre, +Y kept up.
            let forward = (center - from).normalize();
            let right = forward.cross(DVec3::Y).try_normalize().unwrap_or(DVec3::X);
            let up = right.cross(forward);
            DQuat::from_mat3(&glam::DMat3::from_cols(right, up, -forward))
        };
        let eye = center + DVec3::new(0.55, 0.45, 1.0).normalize() * distance;
        entities.push(EntityFile {
            translation: vec3_file(eye),
            rotation: quat_file(looking(eye)),
            camera: Some(CameraFile::Perspective {
                fov_y_deg: FovDeg(fov_y_deg),
                near: Positive((distance - radius * 1.5).max(distance * 1e-3)),
            }),
            ..entity(after_nodes, "Camera")
        });
        for (id, name, from, color) in [
            (after_nodes + 1, "Key light", DVec3::new(0.6, 1.0, 0.8), DVec3::new(0.95, 0.92, 0.85)),
            (after_nodes + 2, "Fill light", DVec3::new(-0.9, 0.3, -0.4), DVec3::new(0.25, 0.28, 0.35)),
        ] {
            let at = center + from.normalize() * radius * 1.3;
            entities.push(EntityFile {
                translation: vec3_file(at),
                rotation: quat_file(looking(at)),
                scale: vec3_file(DVec3::splat(radius * 0.4)),
                light: Some(LightFile::Directional {
                    color: color_file(color),
                    intensity: super::NonNegative(1.0),
                    shadows: false,
                    muted: false,
                }),
                ..entity(id, name)
            });
        }
        settings.active_camera = Some("Camera".into());
    }
    SceneFile { format_version: super::FORMAT_VERSION, settings, entities }
}
