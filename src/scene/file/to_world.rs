//! A scene file made into a world: entities spawned in id order, models loaded and their
//! nodes' changes applied, and what cannot be loaded kept as placeholders and warnings.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use bevy_ecs::prelude::*;
use glam::DQuat;

use super::{
    AttenuationFile, CameraFile, LightFile, MAX_ENTITY_ID, MaterialFile, ModelFile, SceneFile, SceneSettings,
    TransformFile, color_from, unit_quaternion, vec3_from,
};
use crate::assets::library::MeshKey;
use crate::assets::texture::{Sampler, UvTransform};
use crate::scene::Scene;
use crate::scene::components::{
    Attenuation, Camera, CastsNoShadows, EntityId, GlobalTransform, Hidden, Light, LightKind, MeshComponent, Name,
    PhongMaterial, Projection, SceneWarnings, TextureBinding, Transform,
};
use crate::scene::model::{LoadContext, ModelRoot, NodeOverride, instantiate, spawn_missing_node};

impl SceneFile {
    /// Builds the scene's entities in a fresh [`Scene`], with paths relative to the current
    /// folder, and brings world transforms up to date.
    pub fn to_scene(&self) -> Scene {
        self.to_scene_with(&mut LoadContext::new("."))
    }

    /// Builds the scene with model and texture paths resolved against `base_dir` (the scene
    /// file's folder).
    pub fn to_scene_at(&self, base_dir: &Path) -> Scene {
        self.to_scene_with(&mut LoadContext::new(base_dir))
    }

    /// Builds the scene, loading models and textures through `context`. What cannot be loaded
    /// becomes a placeholder and a warning in [`SceneWarnings`]; the rest of the scene is intact.
    pub fn to_scene_with(&self, context: &mut LoadContext) -> Scene {
        let mut scene = Scene::new();
        scene.world.insert_resource(self.settings.clone());
        let mut entity_of = HashMap::new();
        let used: HashSet<u64> = self
            .entities
            .iter()
            .flat_map(|e| std::iter::once(e.id).chain(e.model.iter().flat_map(|m| m.nodes.iter().map(|n| n.id))))
            .collect();
        let mut ids = IdAllocator { used, next: 0 };
        ids.next = ids.used.iter().max().map_or(1, |m| m + 1);
        for file in &self.entities {
            let transform = transform_from(&TransformFile {
                translation: file.translation,
                rotation: file.rotation,
                scale: file.scale,
            });
            let material = file.material.as_ref().map(|m| material_from(m, context));
            let mut entity = scene.world.spawn((EntityId(file.id), transform, GlobalTransform::default()));
            if !file.name.is_empty() {
                entity.insert(Name(file.name.clone()));
            }
            if let Some(mesh) = &file.mesh {
                entity.insert(MeshComponent(MeshKey::Ref(mesh.clone())));
            }
            if let Some(m) = material {
                entity.insert(m);
            }
            if let Some(light) = &file.light {
                entity.insert(light_from_file(light));
            }
            if let Some(camera) = &file.camera {
                entity.insert(camera_from_file(camera));
            }
            if file.hidden {
                entity.insert(Hidden);
            }
            if !file.casts_shadows {
                entity.insert(CastsNoShadows);
            }
            entity_of.insert(file.id, entity.id());
        }
        for file in &self.entities {
            if let Some(model) = &file.model {
                let nodes =
                    Self::load_model_entities(&mut scene, file.id, entity_of[&file.id], model, context, &mut ids);
                entity_of.extend(nodes);
            }
        }
        for file in &self.entities {
            if let Some(parent) = file.parent {
                scene.world.entity_mut(entity_of[&file.id]).insert(ChildOf(entity_of[&parent]));
            }
        }
        if let Some(name) = &self.settings.active_camera {
            let world = &mut scene.world;
            let named = world.query::<(&Name, &Camera)>().iter(world).any(|(n, _)| n.0 == *name);
            if !named {
                context.warnings.push(format!(
                    "settings: active_camera {name:?} is not the name of a camera in this file or its models; \
                     the first camera is used"
                ));
                let settings = SceneSettings { active_camera: None, ..scene.world.resource::<SceneSettings>().clone() };
                scene.world.insert_resource(settings);
            }
        }
        scene.world.resource_mut::<SceneWarnings>().0.append(&mut context.warnings);
        scene.update();
        scene
    }

    /// Imports `model` under entity `root` and applies the file's changes; returns the entity
    /// of every node id the file names.
    fn load_model_entities(
        scene: &mut Scene,
        root_id: u64,
        root: Entity,
        model: &ModelFile,
        context: &mut LoadContext,
        ids: &mut IdAllocator,
    ) -> HashMap<u64, Entity> {
        let resolved: std::sync::Arc<Path> = context.resolve(&model.path).into();
        let overrides: HashMap<String, (u64, NodeOverride)> = model
            .nodes
            .iter()
            .map(|n| {
                let change = NodeOverride {
                    name: n.name.clone(),
                    transform: n.transform.as_ref().map(transform_from),
                    material: n.material.as_ref().map(|m| material_from(m, context)),
                };
                (n.node.clone(), (n.id, change))
            })
            .collect();
        let world = &mut scene.world;
        // Its nodes take the ids from `first_id` on: all must stay within what a file holds.
        let loaded = context.model_at(&model.path, &resolved).and_then(|imported| {
            let last = model.first_id.checked_add(imported.nodes.len().saturating_sub(1) as u64);
            if last.is_some_and(|last| last <= MAX_ENTITY_ID) {
                Ok(imported)
            } else {
                Err(format!(
                    "its {} nodes would take ids from first_id {} past the largest id, {MAX_ENTITY_ID} (2^53); \
                     expected a first_id of at most {}",
                    imported.nodes.len(),
                    model.first_id,
                    MAX_ENTITY_ID.saturating_sub(imported.nodes.len().saturating_sub(1) as u64)
                ))
            }
        });
        let (by_key, keys, missing) = match loaded {
            Ok(imported) => {
                let mut id_of = |index: usize| ids.take(model.first_id.saturating_add(index as u64));
                let by_key =
                    instantiate(world, root, root_id, &resolved, &imported, &model.deleted, &overrides, &mut id_of);
                let keys = imported.nodes.iter().map(|n| (n.key.clone(), n.parent)).collect();
                (by_key, keys, None)
            }
            Err(message) => {
                world.entity_mut(root).insert(MeshComponent(MeshKey::Placeholder));
                context.warnings.push(format!(
                    "entity {root_id}: model {:?} could not be loaded, so a placeholder stands in for it and the \
                     scene keeps its changes to the model: {message}",
                    model.path
                ));
                (HashMap::new(), Vec::new(), Some(message))
            }
        };
        let mut entity_of_id = HashMap::new();
        for node in &model.nodes {
            let entity = if let Some(&e) = by_key.get(&node.node) {
                e
            } else {
                if missing.is_none() {
                    context.warnings.push(format!(
                        "{}: node {:?} (entity {}) is no longer in the model; kept as an empty entity",
                        resolved.display(),
                        node.node,
                        node.id
                    ));
                }
                spawn_missing_node(world, root, root_id, &node.node, node.id, overrides[&node.node].1.clone())
            };
            if node.hidden {
                world.entity_mut(entity).insert(Hidden);
            }
            if !node.casts_shadows {
                world.entity_mut(entity).insert(CastsNoShadows);
            }
            entity_of_id.insert(node.id, entity);
        }
        world.entity_mut(root).insert(ModelRoot {
            path: model.path.clone(),
            resolved,
            keys,
            deleted: model.deleted.clone(),
            first_id: model.first_id,
            missing,
        });
        entity_of_id
    }
}

/// Entity ids for model nodes: the one asked for when it is free, else a fresh one.
struct IdAllocator {
    used: HashSet<u64>,
    next: u64,
}

impl IdAllocator {
    fn take(&mut self, wanted: u64) -> u64 {
        let id = if self.used.contains(&wanted) || wanted == 0 {
            while self.used.contains(&self.next) {
                self.next += 1;
            }
            self.next
        } else {
            wanted
        };
        self.used.insert(id);
        id
    }
}

fn transform_from(t: &TransformFile) -> Transform {
    let (x, y, z, w) = t.rotation;
    Transform {
        translation: vec3_from(t.translation),
        rotation: unit_quaternion(x.0, y.0, z.0, w.0).unwrap_or(DQuat::IDENTITY),
        scale: vec3_from(t.scale),
    }
}

fn material_from(m: &MaterialFile, context: &mut LoadContext) -> PhongMaterial {
    PhongMaterial {
        ambient: color_from(m.ambient),
        diffuse: color_from(m.diffuse),
        specular: color_from(m.specular),
        shininess: m.shininess.0,
        emissive: color_from(m.emissive),
        diffuse_texture: m.diffuse_texture.as_ref().and_then(|path| {
            Some(TextureBinding {
                texture: context.texture(path)?,
                path: Some(path.clone()),
                sampler: Sampler::default(),
                uv_transform: UvTransform::default(),
            })
        }),
    }
}

fn attenuation_from(a: AttenuationFile) -> Attenuation {
    Attenuation { constant: a.constant.0, linear: a.linear.0, quadratic: a.quadratic.0 }
}

pub(super) fn light_from_file(light: &LightFile) -> Light {
    match *light {
        LightFile::Directional { color, intensity, shadows, muted } => Light {
            kind: LightKind::Directional,
            color: color_from(color),
            intensity: intensity.0,
            attenuation: Attenuation::NONE,
            shadows,
            muted,
        },
        LightFile::Point { color, intensity, attenuation, shadows, muted } => Light {
            kind: LightKind::Point,
            color: color_from(color),
            intensity: intensity.0,
            attenuation: attenuation_from(attenuation),
            shadows,
            muted,
        },
        LightFile::Spot { color, intensity, attenuation, cutoff_deg, exponent, shadows, muted } => Light {
            kind: LightKind::Spot { cutoff_deg: cutoff_deg.0, exponent: exponent.0 },
            color: color_from(color),
            intensity: intensity.0,
            attenuation: attenuation_from(attenuation),
            shadows,
            muted,
        },
    }
}

fn camera_from_file(camera: &CameraFile) -> Camera {
    let projection = match *camera {
        CameraFile::Perspective { fov_y_deg, near } => Projection::Perspective { fov_y_deg: fov_y_deg.0, near: near.0 },
        CameraFile::Orthographic { height, near, far } => {
            Projection::Orthographic { height: height.0, near: near.0, far: far.0 }
        }
    };
    Camera { projection }
}
