//! What a renderer needs from a scene, extracted once per frame as plain f64 data: the camera,
//! every draw with its world transform and shading, every light in world space, and the meshes.
//!
//! The GPU renderer and the reference renderer both draw a [`SceneView`], so they cannot disagree
//! about what is in the picture.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DAffine3, DVec3};

use super::components::{Camera, GlobalTransform, Name};
pub use super::draw::*;
use super::render_sync::DrawSlots;
use super::{EntityId, Scene, SceneSettings, ShadowSettings};
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::assets::texture::TextureData;

/// Everything a renderer draws for one frame.
#[derive(Clone, Debug)]
pub struct SceneView {
    pub camera: CameraView,
    pub draws: Vec<DrawItem>,
    pub lights: Vec<LightView>,
    /// The entity id of each of `lights`.
    pub light_ids: Vec<u64>,
    pub background: DVec3,
    pub meshes: HashMap<MeshKey, Arc<MeshData>>,
    /// Every texture a draw samples, each once.
    pub textures: Vec<Arc<TextureData>>,
    /// How the GPU draws shadows (the reference traces them exactly).
    pub shadows: ShadowSettings,
}

impl SceneView {
    /// Whether any light has shadows on and anything casts them: otherwise no renderer spends
    /// anything on shadows.
    pub fn has_shadows(&self) -> bool {
        self.lights.iter().any(|l| l.shadows) && self.draws.iter().any(|d| d.casts_shadows)
    }
}

/// Choices made when extracting a view.
#[derive(Clone, Debug, Default)]
pub struct ViewOptions {
    /// Camera entity name; the scene's active camera, else the first camera by id, when `None`.
    pub camera: Option<String>,
    /// Leave out light meshes even if the scene shows them.
    pub hide_light_meshes: bool,
    /// Light entity names: only these give light (solo); every light when empty. Their meshes,
    /// and the other lights' meshes, still show.
    pub only_lights: Vec<String>,
}

/// Why no view could be extracted.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("the scene has no camera named {0:?}")]
    NoSuchCamera(String),
    #[error("the scene has no camera; add an entity with a camera component")]
    NoCamera,
    #[error("the scene has no light named {0:?}")]
    NoSuchLight(String),
    #[error("{count} lights are named {name:?} (ids {ids}); rename them so each name picks one light")]
    SharedLightName { name: String, count: usize, ids: String },
}

impl SceneView {
    /// Extracts the view of `scene`, building the meshes it uses in its [`MeshLibrary`](crate::assets::library::MeshLibrary).
    pub fn extract(scene: &mut Scene, options: &ViewOptions) -> Result<Self, ViewError> {
        scene.update();
        let settings = scene.world.resource::<SceneSettings>().clone();
        let camera = find_camera(scene, options.camera.as_deref().or(settings.active_camera.as_deref()))?;
        Self::extract_updated(scene, options, camera)
    }

    /// [`SceneView::extract`] seen through `camera` instead of one of the scene's (the editor's
    /// viewport camera).
    pub fn extract_through(scene: &mut Scene, options: &ViewOptions, camera: CameraView) -> Result<Self, ViewError> {
        scene.update();
        Self::extract_updated(scene, options, camera)
    }

    /// The view of a scene already updated this frame.
    fn extract_updated(scene: &mut Scene, options: &ViewOptions, camera: CameraView) -> Result<Self, ViewError> {
        let settings = scene.world.resource::<SceneSettings>().clone();
        let world = &mut scene.world;

        let slots = world.resource::<DrawSlots>();
        let show_light_meshes = settings.show_light_meshes && !options.hide_light_meshes;
        let mut draws: Vec<DrawItem> =
            slots.items.iter().flatten().filter(|d| show_light_meshes || !d.mesh.is_light_mesh()).cloned().collect();
        // Slot order is an ECS detail; renderers see draws in a stable order (objects before
        // the light mesh of the same entity).
        draws.sort_by_key(|d| (d.entity_id, d.mesh.is_light_mesh()));
        let meshes = draws.iter().map(|d| (d.mesh.clone(), slots.meshes[&d.mesh].clone())).collect();
        let lights = slots.lights.clone();
        let light_ids = slots.light_ids.clone();
        let textures = slots.textures.clone();
        let mut view = Self {
            camera,
            draws,
            lights,
            light_ids,
            background: settings.background_rgb(),
            meshes,
            textures,
            shadows: settings.shadows,
        };
        if !options.only_lights.is_empty() {
            let named: Vec<(u64, String)> = world
                .query::<(&EntityId, &Name, &crate::scene::components::Light)>()
                .iter(world)
                .map(|(id, name, _)| (id.0, name.0.clone()))
                .collect();
            for wanted in &options.only_lights {
                let mut ids: Vec<u64> = named.iter().filter(|(_, name)| name == wanted).map(|(id, _)| *id).collect();
                ids.sort_unstable();
                match ids.len() {
                    0 => return Err(ViewError::NoSuchLight(wanted.clone())),
                    1 => {}
                    count => {
                        let ids = ids.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
                        return Err(ViewError::SharedLightName { name: wanted.clone(), count, ids });
                    }
                }
            }
            let kept: Vec<u64> =
                named.into_iter().filter(|(_, name)| options.only_lights.contains(name)).map(|(id, _)| id).collect();
            view.retain_lights(|id| kept.contains(&id));
        }
        Ok(view)
    }

    /// Keeps only the lights whose entity id `keep` accepts (solo, `render --only-light`): the
    /// others give no light, and their meshes still show.
    pub fn retain_lights(&mut self, keep: impl Fn(u64) -> bool) {
        let (lights, ids) =
            self.lights.iter().zip(&self.light_ids).filter(|(_, id)| keep(**id)).map(|(l, id)| (*l, *id)).unzip();
        self.lights = lights;
        self.light_ids = ids;
    }

    /// Total triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.draws.iter().map(|d| self.meshes[&d.mesh].triangle_count()).sum()
    }
}

/// The camera named `name`, or the first camera by id, placed in the world.
pub fn find_camera(scene: &mut Scene, name: Option<&str>) -> Result<CameraView, ViewError> {
    let world = &mut scene.world;
    let mut cameras: Vec<(u64, Option<String>, DAffine3, Camera)> = world
        .query::<(&EntityId, Option<&Name>, &GlobalTransform, &Camera)>()
        .iter(world)
        .map(|(id, name, global, camera)| (id.0, name.map(|n| n.0.clone()), global.0, *camera))
        .collect();
    cameras.sort_by_key(|c| c.0);
    let chosen = match name {
        Some(name) => cameras
            .into_iter()
            .find(|c| c.1.as_deref() == Some(name))
            .ok_or_else(|| ViewError::NoSuchCamera(name.into()))?,
        None => cameras.into_iter().next().ok_or(ViewError::NoCamera)?,
    };
    let (_, rotation, translation) = chosen.2.to_scale_rotation_translation();
    Ok(CameraView {
        world_from_view: DAffine3::from_rotation_translation(rotation, translation),
        projection: chosen.3.projection,
    })
}
