//! Scene data: ECS components, the hierarchy, the scene file format and what renderers read.
//!
//! Nothing here knows about wgpu or egui.

pub mod components;
pub mod draw;
pub mod file;
pub mod file_cache;
pub mod model;
pub mod pick;
pub mod propagate;
pub mod redraw;
pub mod render_sync;
pub mod settings;
pub mod trackball;
pub mod values;
pub mod view;

use bevy_ecs::prelude::{IntoScheduleConfigs, Schedule, SystemSet, World};
use bevy_ecs::schedule::ScheduleLabel;

pub use crate::assets::mesh_ref;
pub use components::*;
pub use file::{SceneFile, SceneFileError};
pub use settings::{SceneSettings, ShadowSettings, ShadowTechnique};

/// The order systems run in each update, set once in [`Scene::new`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneSystems {
    /// Input from the user or a script.
    Input,
    /// Edits applied to components.
    Edit,
    /// `world_from_local` recomputed from local transforms.
    Propagate,
    /// Renderers read what changed.
    PrepareRender,
}

/// The schedule that updates a scene.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SceneUpdate;

/// An ECS world holding one scene, with the schedule that keeps it consistent.
pub struct Scene {
    pub world: World,
    pub schedule: Schedule,
}

impl Default for Scene {
    fn default() -> Self {
        Self::new()
    }
}

impl Scene {
    /// An empty scene with default settings.
    pub fn new() -> Self {
        let mut world = World::new();
        world.insert_resource(SceneSettings::default());
        world.insert_resource(crate::assets::library::MeshLibrary::default());
        world.insert_resource(SceneWarnings::default());
        world.insert_resource(components::SoloLight::default());
        world.insert_resource(render_sync::DrawSlots::default());
        world.insert_resource(components::EntityIndex::default());
        let mut schedule = Schedule::new(SceneUpdate);
        schedule.configure_sets(
            (SceneSystems::Input, SceneSystems::Edit, SceneSystems::Propagate, SceneSystems::PrepareRender).chain(),
        );
        schedule.add_systems(propagate::propagate_transforms.in_set(SceneSystems::Propagate));
        schedule.add_systems(render_sync::sync_draws.in_set(SceneSystems::PrepareRender));
        Self { world, schedule }
    }

    /// Runs the systems once, so derived data (world transforms) is up to date.
    pub fn update(&mut self) {
        self.schedule.run(&mut self.world);
    }

    /// The entity with scene id `id`.
    pub fn entity(&self, id: u64) -> Option<bevy_ecs::entity::Entity> {
        self.world.resource::<components::EntityIndex>().get(id)
    }

    /// The scene's settings.
    pub fn settings(&self) -> &SceneSettings {
        self.world.resource::<SceneSettings>()
    }

    /// Warnings from loading the scene and its models.
    pub fn warnings(&self) -> &[String] {
        &self.world.resource::<SceneWarnings>().0
    }

    /// Triangles drawn by meshes (not light meshes), every instance counted, and the world-space
    /// box over their vertices (`None` when nothing is drawn).
    pub fn mesh_stats(&mut self) -> (usize, Option<(glam::DVec3, glam::DVec3)>) {
        self.update();
        let world = &mut self.world;
        let draws: Vec<(glam::DAffine3, crate::assets::library::MeshKey)> =
            world.query::<(&GlobalTransform, &MeshComponent)>().iter(world).map(|(g, m)| (g.0, m.0.clone())).collect();
        let mut library = world.resource_mut::<crate::assets::library::MeshLibrary>();
        let mut triangles = 0;
        // The vertices each mesh's triangles use (instances share the mask), each taken once:
        // a mask, not a list of indices, and no `Option` per vertex (a million triangles' list
        // was 2 MB of fresh pages).
        let mut used: std::collections::HashMap<crate::assets::library::MeshKey, Vec<bool>> =
            std::collections::HashMap::new();
        let (mut lo, mut hi) = (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY);
        let mut any = false;
        for (world_from_local, key) in draws {
            let mesh = library.get_or_build(&key);
            triangles += mesh.triangle_count();
            let used = used.entry(key).or_insert_with(|| mesh.used_vertices());
            for (position, _) in mesh.positions.iter().zip(used.iter()).filter(|(_, used)| **used) {
                let p = world_from_local.transform_point3(glam::Vec3::from(*position).as_dvec3());
                (lo, hi) = (lo.min(p), hi.max(p));
                any = true;
            }
        }
        (triangles, any.then_some((lo, hi)))
    }
}
