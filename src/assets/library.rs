//! The meshes a scene draws, each built once on first use (primitives, light meshes, imported
//! meshes) and shared by every instance, keyed by what it is.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::mesh::MeshData;
use super::mesh_ref::{MeshRef, Shading};

/// Identifies a mesh in the [`MeshLibrary`]: what the renderers share and upload once.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum MeshKey {
    /// A mesh an entity refers to.
    Ref(MeshRef),
    /// The small sphere drawn at a point light.
    LightPoint,
    /// The cone drawn at a spot light, apex at the light, opening along local -Z.
    LightSpot,
    /// The arrow drawn at a directional light, pointing along local -Z.
    LightDirectional,
    /// Mesh `index` of an imported model file (canonical path), inserted by the loader.
    Model { model: Arc<Path>, index: u32 },
    /// Stands in for a model mesh whose file is missing or no longer has that mesh.
    Placeholder,
}

impl MeshKey {
    /// Whether this is one of the meshes drawn at lights.
    pub fn is_light_mesh(&self) -> bool {
        matches!(self, Self::LightPoint | Self::LightSpot | Self::LightDirectional)
    }
}

/// Every mesh the scene draws, built on first use and shared by all instances.
#[derive(Default, bevy_ecs::prelude::Resource)]
pub struct MeshLibrary {
    meshes: HashMap<MeshKey, Arc<MeshData>>,
}

impl MeshLibrary {
    /// The mesh for `key`, generating built-in shapes the first time they are asked for.
    /// A model mesh that was never inserted gets the placeholder.
    pub fn get_or_build(&mut self, key: &MeshKey) -> Arc<MeshData> {
        self.meshes.entry(key.clone()).or_insert_with(|| Arc::new(build_mesh(key))).clone()
    }

    /// The mesh for `key` without storing anything: the stored one, or a built-in shape made
    /// afresh (readers such as the export, which must not change the scene).
    pub fn get_or_make(&self, key: &MeshKey) -> Arc<MeshData> {
        self.meshes.get(key).cloned().unwrap_or_else(|| Arc::new(build_mesh(key)))
    }

    /// Adds (or replaces) a mesh, as the model importer does.
    pub fn insert(&mut self, key: MeshKey, mesh: Arc<MeshData>) {
        self.meshes.insert(key, mesh);
    }

    /// Takes the model meshes of `other` (a scene built beside this one), keeping its own.
    pub fn merge_models(&mut self, other: MeshLibrary) {
        for (key, mesh) in other.meshes {
            if matches!(key, MeshKey::Model { .. }) {
                self.meshes.entry(key).or_insert(mesh);
            }
        }
    }

    /// Forgets every mesh of `model`, so a reload inserts fresh ones.
    pub fn remove_model(&mut self, model: &Path) {
        self.meshes.retain(|key, _| !matches!(key, MeshKey::Model { model: m, .. } if &**m == model));
    }
}

fn build_mesh(key: &MeshKey) -> MeshData {
    use super::primitives;
    match key {
        MeshKey::Ref(MeshRef::Primitive { shape, shading }) => {
            let smooth = primitives::build(*shape);
            match shading {
                Shading::Smooth => smooth,
                Shading::Flat => smooth.to_flat(),
            }
        }
        MeshKey::LightPoint => primitives::light_point(),
        MeshKey::LightSpot => primitives::light_spot(),
        MeshKey::LightDirectional => primitives::light_directional(),
        MeshKey::Model { .. } | MeshKey::Placeholder => primitives::placeholder(),
    }
}
