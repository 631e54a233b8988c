//! A world written as a scene file: scene entities in id order, defaults left out, model nodes
//! reduced to what differs from their model.

use std::collections::HashSet;

use bevy_ecs::prelude::*;

use super::{
    AttenuationFile, CameraFile, CutoffDeg, EntityFile, FORMAT_VERSION, Finite, FovDeg, LightFile, MaterialFile,
    ModelFile, NodeFile, NonNegative, Positive, SceneFile, SceneSettings, TransformFile, color_file, quat_file,
    vec3_file,
};
use crate::assets::library::MeshKey;
use crate::scene::Scene;
use crate::scene::components::{
    Attenuation, Camera, CastsNoShadows, EntityId, Hidden, Light, LightKind, MeshComponent, Name, PhongMaterial,
    Projection, Transform,
};
use crate::scene::model::{ModelNodeOf, ModelRoot, NodeOverride, node_override};

impl SceneFile {
    /// The file for a scene: entities sorted by id, defaults left out, model nodes reduced to
    /// what differs from the model.
    pub fn from_scene(scene: &mut Scene) -> Self {
        let world = &mut scene.world;
        let listed: Vec<Entity> =
            world.query_filtered::<Entity, (With<EntityId>, Without<ModelNodeOf>)>().iter(world).collect();
        let world: &World = world;
        let mut entities: Vec<EntityFile> = listed.iter().filter_map(|e| entity_file(world, *e)).collect();
        // Sorted through a permutation: entity files are large, and moving each once is cheaper.
        let mut order: Vec<(u64, usize)> = entities.iter().enumerate().map(|(i, e)| (e.id, i)).collect();
        order.sort_unstable();
        let mut slots: Vec<Option<EntityFile>> = entities.drain(..).map(Some).collect();
        let entities = order.iter().filter_map(|&(_, i)| slots[i].take()).collect();
        Self { format_version: FORMAT_VERSION, settings: world.resource::<SceneSettings>().clone(), entities }
    }
}

/// The file form of one entity the scene file lists: any scene entity but a model node, whose
/// changes are written in its model root's entry. `None` for a model node or a non-scene entity.
pub fn entity_file(world: &World, entity: Entity) -> Option<EntityFile> {
    let e = world.get_entity(entity).ok()?;
    if e.contains::<ModelNodeOf>() {
        return None;
    }
    let id = e.get::<EntityId>()?.0;
    let TransformFile { translation, rotation, scale } =
        transform_file(&e.get::<Transform>().copied().unwrap_or_default());
    let model = e.get::<ModelRoot>().map(|root| model_file(world, entity, id, root));
    Some(EntityFile {
        id,
        name: e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default(),
        parent: e.get::<ChildOf>().and_then(|c| world.get::<EntityId>(c.parent())).map(|p| p.0),
        translation,
        rotation,
        scale,
        mesh: e.get::<MeshComponent>().and_then(|m| match &m.0 {
            MeshKey::Ref(r) => Some(r.clone()),
            _ => None,
        }),
        material: e.get::<PhongMaterial>().map(material_file),
        light: e.get::<Light>().map(light_to_file),
        camera: e.get::<Camera>().map(camera_to_file),
        model,
        hidden: e.contains::<Hidden>(),
        casts_shadows: !e.contains::<CastsNoShadows>(),
    })
}

/// A model root's entry: the nodes below it that differ from the model (or that the file must
/// name as a parent), and the nodes deleted.
fn model_file(world: &World, root_entity: Entity, root_id: u64, root: &ModelRoot) -> ModelFile {
    let mut present = HashSet::new();
    let mut nodes = Vec::new();
    let mut stack: Vec<Entity> = world.get::<Children>(root_entity).map(|c| c.to_vec()).unwrap_or_default();
    while let Some(entity) = stack.pop() {
        let Some(node) = world.get::<ModelNodeOf>(entity).filter(|n| n.root == root_id) else { continue };
        present.insert(node.key.clone());
        let children = world.get::<Children>(entity);
        // A node with a child the user added is written, so the child can name it as its parent.
        let pinned = children.is_some_and(|c| c.iter().any(|k| world.get::<ModelNodeOf>(k).is_none()));
        if let Some(children) = children {
            stack.extend(children.iter());
        }
        let name = world.get::<Name>(entity).map(|n| n.0.clone()).unwrap_or_default();
        let transform = world.get::<Transform>(entity).copied().unwrap_or_default();
        let material = world.get::<PhongMaterial>(entity);
        let hidden = world.get::<Hidden>(entity).is_some();
        let casts_shadows = world.get::<CastsNoShadows>(entity).is_none();
        let change = node_override(node, &name, &transform, material);
        if change != NodeOverride::default() || pinned || node.base.is_none() || hidden || !casts_shadows {
            let id = world.get::<EntityId>(entity).map_or(0, |id| id.0);
            nodes.push(NodeFile {
                node: node.key.clone(),
                id,
                name: change.name,
                transform: change.transform.as_ref().map(transform_file),
                material: change.material.as_ref().map(material_file),
                hidden,
                casts_shadows,
            });
        }
    }
    let mut deleted = root.deleted.clone();
    // A node is deleted when its entity is gone; only the top of a deleted subtree is written.
    let mut gone = vec![false; root.keys.len()];
    for (i, (key, parent)) in root.keys.iter().enumerate() {
        gone[i] = !present.contains(key);
        let parent_gone = parent.is_some_and(|p| gone[p]);
        if gone[i] && !parent_gone && !deleted.contains(key) {
            deleted.push(key.clone());
        }
    }
    nodes.sort_by_key(|n| n.id);
    ModelFile { path: root.path.clone(), first_id: root.first_id, deleted, nodes }
}

fn transform_file(t: &Transform) -> TransformFile {
    TransformFile { translation: vec3_file(t.translation), rotation: quat_file(t.rotation), scale: vec3_file(t.scale) }
}

fn material_file(m: &PhongMaterial) -> MaterialFile {
    MaterialFile {
        ambient: color_file(m.ambient),
        diffuse: color_file(m.diffuse),
        specular: color_file(m.specular),
        shininess: NonNegative(m.shininess),
        emissive: color_file(m.emissive),
        diffuse_texture: m.diffuse_texture.as_ref().and_then(|t| t.path.clone()),
    }
}

fn attenuation_to(a: Attenuation) -> AttenuationFile {
    AttenuationFile {
        constant: NonNegative(a.constant),
        linear: NonNegative(a.linear),
        quadratic: NonNegative(a.quadratic),
    }
}

fn light_to_file(light: &Light) -> LightFile {
    let color = color_file(light.color);
    let attenuation = attenuation_to(light.attenuation);
    let (shadows, muted) = (light.shadows, light.muted);
    let intensity = NonNegative(light.intensity);
    match light.kind {
        LightKind::Directional => LightFile::Directional { color, intensity, shadows, muted },
        LightKind::Point => LightFile::Point { color, intensity, attenuation, shadows, muted },
        LightKind::Spot { cutoff_deg, exponent } => LightFile::Spot {
            color,
            intensity,
            attenuation,
            cutoff_deg: CutoffDeg(cutoff_deg),
            exponent: NonNegative(exponent),
            shadows,
            muted,
        },
    }
}

fn camera_to_file(camera: &Camera) -> CameraFile {
    match camera.projection {
        Projection::Perspective { fov_y_deg, near } => {
            CameraFile::Perspective { fov_y_deg: FovDeg(fov_y_deg), near: Positive(near) }
        }
        Projection::Orthographic { height, near, far } => {
            CameraFile::Orthographic { height: Positive(height), near: Finite(near), far: Finite(far) }
        }
    }
}
