//! Scene data: ECS components, the hierarchy, the scene file format and what renderers read.
//!
//! Nothing here knows about wgpu or egui.

pub mod components;
pub mod file;
pub mod mesh_ref;
pub mod propagate;
pub mod view;

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

pub use components::*;
pub use file::{SceneFile, SceneFileError, SceneSettings};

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
        let mut schedule = Schedule::new(SceneUpdate);
        schedule.configure_sets(
            (SceneSystems::Input, SceneSystems::Edit, SceneSystems::Propagate, SceneSystems::PrepareRender).chain(),
        );
        schedule.add_systems(propagate::propagate_transforms.in_set(SceneSystems::Propagate));
        Self { world, schedule }
    }

    /// Runs the systems once, so derived data (world transforms) is up to date.
    pub fn update(&mut self) {
        self.schedule.run(&mut self.world);
    }

    /// The scene's settings.
    pub fn settings(&self) -> &SceneSettings {
        self.world.resource::<SceneSettings>()
    }
}
