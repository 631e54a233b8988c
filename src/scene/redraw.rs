//! When a frame is needed: only when something a frame shows changed. The editor's event loop
//! asks [`Redraw::needed`] before rendering, so an idle editor renders no frames.

use super::Scene;
use super::render_sync::{DrawSlots, SlotCursor};

/// Why a frame may be needed, beyond the scene's own changes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[expect(clippy::struct_excessive_bools, reason = "independent reasons, set by different events")]
pub struct RedrawRequests {
    /// Input that may change what is shown (a key, a click, a drag in progress).
    pub input: bool,
    /// The window or viewport changed size.
    pub resized: bool,
    /// The viewport camera moved.
    pub camera_moved: bool,
    /// The user interface asked for another frame (an animation, a tooltip).
    pub ui: bool,
}

/// Tracks what the last rendered frame showed.
#[derive(Debug, Default)]
pub struct Redraw {
    lights_generation: Option<u64>,
    /// The slot writes the last granted frame showed.
    slots_seen: Option<SlotCursor>,
    frames: u64,
}

impl Redraw {
    /// Says whether a frame is needed: on any request, or when a draw or light changed since
    /// the last frame granted. The scene's schedule must have run since its last edit (the
    /// editor runs it once per frame); this reads the draw slots and changes nothing.
    pub fn needed(&mut self, scene: &Scene, requests: RedrawRequests) -> bool {
        let slots = scene.world.resource::<DrawSlots>();
        let scene_changed =
            slots.changed_since(self.slots_seen) || self.lights_generation != Some(slots.lights_generation);
        let needed = scene_changed
            || requests.input
            || requests.resized
            || requests.camera_moved
            || requests.ui
            || self.frames == 0;
        if needed {
            self.lights_generation = Some(slots.lights_generation);
            self.slots_seen = Some(slots.cursor());
            self.frames += 1;
        }
        needed
    }

    /// Frames granted so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::scene::SceneFile;
    use crate::scene::components::{MeshComponent, Transform};

    #[test]
    fn an_idle_scene_needs_no_frames_and_a_change_needs_one() {
        let mut scene = SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "default").unwrap().to_scene();
        let mut redraw = Redraw::default();
        let idle = RedrawRequests::default();
        assert!(redraw.needed(&scene, idle), "the first frame");
        for _ in 0..100 {
            scene.update();
            assert!(!redraw.needed(&scene, idle), "idle: no frame");
        }
        assert_eq!(redraw.frames(), 1);

        let world = &mut scene.world;
        let mut transforms = world.query_filtered::<&mut Transform, bevy_ecs::query::With<MeshComponent>>();
        transforms.iter_mut(world).next().unwrap().translation += DVec3::X;
        scene.update();
        assert!(redraw.needed(&scene, idle), "a moved entity needs a frame");
        assert!(!redraw.needed(&scene, idle), "the change was shown");
        assert!(redraw.needed(&scene, RedrawRequests { input: true, ..idle }));
        assert!(redraw.needed(&scene, RedrawRequests { resized: true, ..idle }));
        assert_eq!(redraw.frames(), 4);
    }
}
