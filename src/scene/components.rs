//! ECS components of a Lantern scene: plain data, no GPU types.
//!
//! Transforms are f64 so that a scene far from the origin keeps its precision until the renderer
//! subtracts the camera position.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::lifecycle::HookContext;
use bevy_ecs::prelude::*;
use bevy_ecs::world::DeferredWorld;
use glam::{DAffine3, DQuat, DVec3};

use crate::assets::mesh::MeshKey;
use crate::assets::texture::{Sampler, TextureData, UvTransform};

/// Stable identity of an entity in the scene file. Never reused within a file.
///
/// Immutable (replace it to change it), so its hooks keep [`EntityIndex`] exact.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[component(immutable, on_insert = index_entity_id, on_discard = unindex_entity_id)]
pub struct EntityId(pub u64);

/// Every entity by its [`EntityId`], kept up to date by that component's hooks, so finding an
/// entity by id (the editor does, every frame) costs a hash lookup, not a scan of the world.
#[derive(Resource, Default, Debug)]
pub struct EntityIndex(HashMap<u64, Entity>);

impl EntityIndex {
    /// The entity carrying `EntityId(id)`.
    pub fn get(&self, id: u64) -> Option<Entity> {
        self.0.get(&id).copied()
    }

    /// Whether no entity carries an id.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// The entity carrying `EntityId(id)` in `world`.
pub fn entity_by_id(world: &World, id: u64) -> Option<Entity> {
    world.get_resource::<EntityIndex>()?.get(id)
}

fn index_entity_id(mut world: DeferredWorld<'_>, context: HookContext) {
    let Some(&EntityId(id)) = world.get::<EntityId>(context.entity) else { return };
    if let Some(mut index) = world.get_resource_mut::<EntityIndex>() {
        index.0.insert(id, context.entity);
    }
}

fn unindex_entity_id(mut world: DeferredWorld<'_>, context: HookContext) {
    let Some(&EntityId(id)) = world.get::<EntityId>(context.entity) else { return };
    if let Some(mut index) = world.get_resource_mut::<EntityIndex>()
        && index.0.get(&id) == Some(&context.entity)
    {
        index.0.remove(&id);
    }
}

/// Human-readable name shown in the outliner and used by `--camera NAME`.
#[derive(Component, Clone, Debug, PartialEq, Eq)]
pub struct Name(pub String);

/// Transform relative to the parent (or the world for roots): scale, then rotate, then translate.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self { translation: DVec3::ZERO, rotation: DQuat::IDENTITY, scale: DVec3::ONE };

    pub fn from_translation(translation: DVec3) -> Self {
        Self { translation, ..Self::IDENTITY }
    }

    /// `parent_from_local` as an affine matrix.
    pub fn to_affine(&self) -> DAffine3 {
        DAffine3::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// `world_from_local`, written by [`super::propagate::propagate_transforms`] only when it changes.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub DAffine3);

impl Default for GlobalTransform {
    fn default() -> Self {
        Self(DAffine3::IDENTITY)
    }
}

/// RGB colour or reflectance, linear, each channel >= 0.
pub type Rgb = DVec3;

/// Classic Phong material: `k_a`, `k_d`, `k_s` and shininess `p`, plus an emitted colour
/// (see `docs/lighting.md`).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct PhongMaterial {
    pub ambient: Rgb,
    pub diffuse: Rgb,
    pub specular: Rgb,
    pub shininess: f64,
    /// Added to the lit colour, independent of lights (glTF and MTL emission).
    pub emissive: Rgb,
    /// Texture whose colour multiplies `k_a` and `k_d`.
    pub diffuse_texture: Option<TextureBinding>,
}

impl Default for PhongMaterial {
    fn default() -> Self {
        Self {
            ambient: DVec3::splat(0.1),
            diffuse: DVec3::splat(0.8),
            specular: DVec3::splat(0.2),
            shininess: 32.0,
            emissive: DVec3::ZERO,
            diffuse_texture: None,
        }
    }
}

/// A texture as a material uses it.
#[derive(Clone, Debug)]
pub struct TextureBinding {
    pub texture: Arc<TextureData>,
    /// The path as the scene file writes it (relative to the scene); `None` for a texture that
    /// belongs to an imported model and is found again through the model.
    pub path: Option<String>,
    pub sampler: Sampler,
    pub uv_transform: UvTransform,
}

impl PartialEq for TextureBinding {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.texture, &other.texture)
            && self.path == other.path
            && self.sampler == other.sampler
            && self.uv_transform == other.uv_transform
    }
}

/// Distance attenuation `1 / (constant + linear d + quadratic d^2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f64,
    pub linear: f64,
    pub quadratic: f64,
}

impl Default for Attenuation {
    fn default() -> Self {
        Self::NONE
    }
}

impl Attenuation {
    /// No falloff with distance.
    pub const NONE: Self = Self { constant: 1.0, linear: 0.0, quadratic: 0.0 };
}

/// The three light types of the course notes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Light from infinitely far along the entity's forward axis.
    Directional,
    /// Light from the entity's position in all directions.
    Point,
    /// Light from the entity's position in a cone around its forward axis.
    Spot {
        /// Half-angle of the cone in degrees, in (0, 180].
        cutoff_deg: f64,
        /// Falloff exponent `f` in `(-L.d)^f`, >= 0.
        exponent: f64,
    },
}

/// A light source. Its position and direction come from the entity's [`GlobalTransform`]:
/// direction is the rotation applied to [`Light::FORWARD_LOCAL`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub color: Rgb,
    /// Ignored for directional lights.
    pub attenuation: Attenuation,
    /// Surfaces that cast shadows block this light's diffuse and specular terms
    /// (see `docs/lighting.md`); off by default, as in the course notes' model.
    pub shadows: bool,
}

impl Light {
    /// The axis a light shines along in its own frame (as in Godot and three.js: -Z).
    pub const FORWARD_LOCAL: DVec3 = DVec3::NEG_Z;
}

/// How a camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with an infinite far plane. The field of view is kept in degrees, as the
    /// user typed it, so saving never changes it by a rounding step.
    Perspective { fov_y_deg: f64, near: f64 },
    /// Orthographic: `height` world units fit the image vertically.
    Orthographic { height: f64, near: f64, far: f64 },
}

impl Projection {
    /// Every number it holds.
    pub fn numbers(&self) -> Vec<f64> {
        match *self {
            Self::Perspective { fov_y_deg, near } => vec![fov_y_deg, near],
            Self::Orthographic { height, near, far } => vec![height, near, far],
        }
    }
}

/// A camera looks along its entity's local -Z with +Y up.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub projection: Projection,
}

impl Default for Camera {
    fn default() -> Self {
        Self { projection: Projection::Perspective { fov_y_deg: 50.0, near: 0.05 } }
    }
}

/// The mesh an entity draws: a built-in primitive (`MeshKey::Ref`) or an imported model's mesh.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct MeshComponent(pub MeshKey);

/// Hidden by the user (the outliner's eye): neither the entity nor anything below it is drawn,
/// and a hidden light gives no light, as in Blender, Godot and three.js.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hidden;

/// The mesh casts no shadow: shadow rays and shadow maps pass through it (Blender's and Godot's
/// "cast shadows" unticked). Without it, a lit mesh casts shadows.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CastsNoShadows;

/// Warnings from loading a scene and its models, for the log and `lantern inspect`.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct SceneWarnings(pub Vec<String>);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn the_entity_index_follows_spawns_replacements_and_despawns() {
        let mut scene = Scene::new();
        let a = scene.world.spawn(EntityId(7)).id();
        let b = scene.world.spawn(EntityId(9)).id();
        assert_eq!((scene.entity(7), scene.entity(9), scene.entity(8)), (Some(a), Some(b), None));
        // A new id replaces the old one.
        scene.world.entity_mut(a).insert(EntityId(8));
        assert_eq!((scene.entity(7), scene.entity(8)), (None, Some(a)));
        // Removing the component, then despawning, forget the entity.
        scene.world.entity_mut(a).remove::<EntityId>();
        assert_eq!(scene.entity(8), None);
        scene.world.despawn(b);
        assert_eq!(scene.entity(9), None);
        assert!(scene.world.resource::<EntityIndex>().is_empty());
        // Despawning an entity that once had a (since reused) id leaves the new holder indexed.
        let c = scene.world.spawn(EntityId(3)).id();
        let d = scene.world.spawn(EntityId(3)).id();
        scene.world.despawn(c);
        assert_eq!(scene.entity(3), Some(d));
    }
}
