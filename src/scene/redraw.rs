//! When a frame is needed: only when something a frame shows changed. The editor's event loop
//! asks [`Redraw::needed`] before rendering, so an idle editor renders no frames.

use super::Scene;
use super::render_sync::DrawSlots;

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
    frames: u64,
}

impl Redraw {
    /// Brings the scene up to date and says whether a frame is needed: on any request, or when
    /// a draw or light changed since the last frame. Does not consume the scene's changes; the
    /// renderer does that when it prepares the frame.
    pub fn needed(&mut self, scene: &mut Scene, requests: RedrawRequests) -> bool {
        scene.update();
        let slots = scene.world.resource::<DrawSlots>();
        let scene_changed = slots.has_dirty() || self.lights_generation != Some(slots.lights_generation);
        let needed = scene_changed
            || requests.input
            || requests.resized
            || requests.camera_moved
            || requests.ui
            || self.frames == 0;
        if needed {
            self.lights_generation = Some(slots.lights_generation);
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
        assert!(redraw.needed(&mut scene, idle), "the first frame");
        // The renderer takes the changes when it prepares the frame.
        scene.world.resource_mut::<DrawSlots>().take_dirty();
        for _ in 0..100 {
            assert!(!redraw.needed(&mut scene, idle), "idle: no frame");
        }
        assert_eq!(redraw.frames(), 1);

        let world = &mut scene.world;
        let mut transforms = world.query_filtered::<&mut Transform, bevy_ecs::query::With<MeshComponent>>();
        transforms.iter_mut(world).next().unwrap().translation += DVec3::X;
        assert!(redraw.needed(&mut scene, idle), "a moved entity needs a frame");
        scene.world.resource_mut::<DrawSlots>().take_dirty();
        assert!(!redraw.needed(&mut scene, idle));
        assert!(redraw.needed(&mut scene, RedrawRequests { input: true, ..idle }));
        assert!(redraw.needed(&mut scene, RedrawRequests { resized: true, ..idle }));
        assert_eq!(redraw.frames(), 4);
    }
}
