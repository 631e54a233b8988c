//! The view and placement commands: looking through a camera or light, aligning one to the
//! view, framing the selection, dropping it to the floor and aiming lights.

use super::camera::ViewportCamera;
use super::document::Edit;
use super::document::Property;
use super::state::EditorState;
use crate::scene::components::Transform;
use glam::DVec3;

impl EditorState {
    /// Numpad 0: the viewport looks from the scene's active camera (the first when none is named).
    pub fn look_through_scene_camera(&mut self) {
        if let Ok(view) = crate::scene::view::find_camera(self.doc.scene_for_queries(), None) {
            let distance = self.camera.trackball.distance;
            self.camera = ViewportCamera {
                rotate_mode: self.camera.rotate_mode,
                axis_views_orthographic: self.camera.axis_views_orthographic,
                ..ViewportCamera::from_view(&view, distance)
            };
            // Its frame is drawn while the view stays where the camera is.
            self.viewport.through_camera = Some(self.camera.view());
        } else {
            self.error("the scene has no camera to look through");
        }
    }

    /// View > Look through the selected light (or camera): the viewport looks from its place
    /// along its direction.
    pub fn look_through_selected(&mut self) {
        let Some(&id) = self.doc.selection().last() else {
            self.info("select a light or camera to look through");
            return;
        };
        let Some(world_from_local) = self.doc.world_from_local(id) else { return };
        let distance = self.camera.trackball.distance;
        self.camera.look_from(world_from_local, distance);
    }

    /// View > Align the selected to the view: the active entity (a light, say) moves and turns
    /// to where the viewport looks from, keeping its scale, as one step.
    pub fn align_selected_to_view(&mut self) {
        let Some(&id) = self.doc.selection().last() else {
            self.info("select a light or camera to align to the view");
            return;
        };
        self.align_to_view(id);
    }

    /// `id` moves and turns to the viewport's eye, as one step.
    fn align_to_view(&mut self, id: u64) {
        let Some(entity) = self.doc.entity(id) else { return };
        let world = self.doc.world();
        let old = world.get::<Transform>(entity).copied().unwrap_or_default();
        let parent = world.get::<bevy_ecs::prelude::ChildOf>(entity).map(bevy_ecs::prelude::ChildOf::parent);
        let world_from_parent =
            parent.map_or(glam::DAffine3::IDENTITY, |p| super::edit_ops::world_from_local(world, p));
        let (_, rotation, translation) =
            (world_from_parent.inverse() * self.camera.world_from_view()).to_scale_rotation_translation();
        let new = Transform { translation, rotation: rotation.normalize(), scale: old.scale };
        self.apply(Edit::Set { id, value: Property::Transform(new) });
    }

    /// View > Align the scene camera to the view: the active camera moves to where the
    /// viewport looks from, as one step.
    pub fn align_scene_camera_to_view(&mut self) {
        let name = self.doc.scene().settings().active_camera.clone();
        let world = &mut self.doc.scene_for_queries().world;
        let camera = world
            .query_filtered::<(&crate::scene::components::EntityId, Option<&crate::scene::components::Name>), bevy_ecs::query::With<crate::scene::components::Camera>>()
            .iter(world)
            .filter(|(_, n)| name.is_none() || n.map(|n| &n.0) == name.as_ref())
            .map(|(id, _)| id.0)
            .min();
        let Some(id) = camera else {
            self.error("the scene has no camera to align");
            return;
        };
        self.align_to_view(id);
    }

    /// Edit > Drop to floor: each selected entity moves straight down (or up) until its bounds
    /// rest on the first surface below it (else the ground at y = 0), as one step.
    pub fn drop_to_floor(&mut self) {
        let ids = self.doc.selection().to_vec();
        let mut sets = Vec::new();
        for &id in &ids {
            let Some((lo, hi)) = super::viewport_state::bounds_of(&mut self.doc, &[id]) else { continue };
            let own = super::viewport_state::with_descendants(&self.doc, &[id]);
            let slots = self.doc.world().resource::<crate::scene::render_sync::DrawSlots>();
            let centre = (lo + hi) / 2.0;
            let lift = 1e-9 * (hi - lo).abs().max_element().max(1.0);
            let floor =
                super::placement::floor_below(slots, DVec3::new(centre.x, lo.y + lift, centre.z), |e| own.contains(&e))
                    .unwrap_or(0.0);
            let Some(entity) = self.doc.entity(id) else { continue };
            let world = self.doc.world();
            let old = world.get::<Transform>(entity).copied().unwrap_or_default();
            let parent = world.get::<bevy_ecs::prelude::ChildOf>(entity).map(bevy_ecs::prelude::ChildOf::parent);
            let world_from_parent =
                parent.map_or(glam::DAffine3::IDENTITY, |p| super::edit_ops::world_from_local(world, p));
            let world_from_local = world_from_parent * old.to_affine();
            let moved = glam::DAffine3::from_translation(DVec3::Y * (floor - lo.y)) * world_from_local;
            let (_, _, translation) = (world_from_parent.inverse() * moved).to_scale_rotation_translation();
            let new = super::viewport_state::keep_unchanged(old, Transform { translation, ..old });
            sets.push((id, Property::Transform(new)));
        }
        if sets.is_empty() {
            self.info("nothing selected to drop to the floor");
            return;
        }
        if let Some(summary) = self.apply(Edit::SetMany(sets))
            && summary.step.is_none()
        {
            self.info("already on the floor");
        }
    }

    /// Turns the selected lights and cameras (not `exclude`) to look at `target` (their -Z
    /// towards it), keeping their place and scale, as one step: Blender's Track To, once.
    pub fn aim_selection_at(&mut self, target: DVec3, exclude: Option<u64>) {
        let mut sets = Vec::new();
        for &id in self.doc.selection() {
            if Some(id) == exclude {
                continue;
            }
            let Some(entity) = self.doc.entity(id) else { continue };
            let world = self.doc.world();
            let aims = world.get::<crate::scene::components::Light>(entity).is_some()
                || world.get::<crate::scene::components::Camera>(entity).is_some();
            if !aims {
                continue;
            }
            let old = world.get::<Transform>(entity).copied().unwrap_or_default();
            let parent = world.get::<bevy_ecs::prelude::ChildOf>(entity).map(bevy_ecs::prelude::ChildOf::parent);
            let world_from_parent =
                parent.map_or(glam::DAffine3::IDENTITY, |p| super::edit_ops::world_from_local(world, p));
            let position = (world_from_parent * old.to_affine()).translation;
            let world_rotation = super::placement::look_at(position, target);
            let (_, parent_rotation, _) = world_from_parent.to_scale_rotation_translation();
            let rotation = (parent_rotation.inverse() * world_rotation).normalize();
            sets.push((id, Property::Transform(Transform { rotation, ..old })));
        }
        if sets.is_empty() {
            self.info("select a light or camera to aim (and, for Aim at active, the target last)");
            return;
        }
        self.apply(Edit::SetMany(sets));
    }

    /// Ctrl+T: the selected lights and cameras aim at the active entity's centre.
    pub fn aim_at_active(&mut self) {
        let Some(&active) = self.doc.selection().last() else { return };
        let Some((lo, hi)) = super::viewport_state::bounds_of(&mut self.doc, &[active]) else { return };
        self.aim_selection_at((lo + hi) / 2.0, Some(active));
    }

    /// F: frames the selection (or everything when nothing is selected).
    pub fn focus_selection(&mut self) {
        let ids = self.doc.selection().to_vec();
        if let Some((lo, hi)) = super::viewport_state::bounds_of(&mut self.doc, &ids) {
            self.camera.focus(lo, hi);
        }
    }
}
