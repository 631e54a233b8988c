//! The viewport camera: the course notes' virtual trackball and a turntable orbit about a
//! pivot, pan, zoom to the cursor, fly, focus, axis views and a perspective/orthographic
//! toggle. Pure math on f64; the viewport panel feeds it input.

use glam::{DAffine3, DMat4, DQuat, DVec2, DVec3};

use crate::scene::components::Projection;
use crate::scene::pick::Ray;
use crate::scene::trackball::Trackball;
use crate::scene::view::CameraView;

/// How a rotate drag turns the view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RotateMode {
    /// Yaw about the world's up axis and pitch about the view's right axis (Blender's turntable).
    #[default]
    Orbit,
    /// The virtual sphere: rotate about the axis perpendicular to the drag.
    Trackball,
}

/// The fixed views of the View menu (Blender's numpad 1, 3, 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisView {
    Front,
    Right,
    Top,
    /// Ctrl+1, Ctrl+3, Ctrl+7: the opposite sides, as in Blender.
    Back,
    Left,
    Bottom,
}

/// The editor's own camera (not a scene camera).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewportCamera {
    pub trackball: Trackball,
    pub fov_y_deg: f64,
    pub orthographic: bool,
    pub rotate_mode: RotateMode,
    /// Axis views (1, 3, 7) switch to orthographic, and rotating away switches back, as in
    /// Blender (View > Axis views are orthographic).
    pub axis_views_orthographic: bool,
    /// The view is orthographic because an axis view made it so.
    pub(super) ortho_from_axis_view: bool,
}

impl Default for ViewportCamera {
    fn default() -> Self {
        let mut camera = Self {
            trackball: Trackball { pivot: DVec3::ZERO, rotation: DQuat::IDENTITY, distance: 10.0 },
            fov_y_deg: 45.0,
            orthographic: false,
            rotate_mode: RotateMode::Orbit,
            axis_views_orthographic: false,
            ortho_from_axis_view: false,
        };
        camera.trackball.orbit(0.6, -0.45);
        camera
    }
}

impl ViewportCamera {
    /// A viewport camera at a scene camera's place, orbiting a point `distance` ahead of it.
    pub fn from_view(view: &CameraView, distance: f64) -> Self {
        let rotation = DQuat::from_mat3(&view.world_from_view.matrix3).normalize();
        let (fov_y_deg, orthographic) = match view.projection {
            Projection::Perspective { fov_y_deg, .. } => (fov_y_deg, false),
            Projection::Orthographic { .. } => (45.0, true),
        };
        let pivot = view.position() + rotation * DVec3::new(0.0, 0.0, -distance);
        Self {
            trackball: Trackball { pivot, rotation, distance },
            fov_y_deg,
            orthographic,
            rotate_mode: RotateMode::Orbit,
            axis_views_orthographic: false,
            ortho_from_axis_view: false,
        }
    }

    /// Looks from `world_from_local`'s place along its -Z (a light's direction), orbiting a
    /// point `distance` ahead; keeps this camera's settings.
    pub fn look_from(&mut self, world_from_local: glam::DAffine3, distance: f64) {
        let (_, rotation, position) = world_from_local.to_scale_rotation_translation();
        let rotation = rotation.normalize();
        self.trackball.rotation = rotation;
        self.trackball.distance = distance.max(1e-3);
        self.trackball.pivot = position + rotation * DVec3::new(0.0, 0.0, -self.trackball.distance);
        self.ortho_from_axis_view = false;
    }

    fn half_height_at_pivot(&self) -> f64 {
        self.trackball.distance * (self.fov_y_deg.to_radians() / 2.0).tan()
    }

    /// What the renderer draws from.
    pub fn view(&self) -> CameraView {
        let d = self.trackball.distance;
        let projection = if self.orthographic {
            // Sized so the pivot's plane looks the same as in perspective.
            Projection::Orthographic { height: 2.0 * self.half_height_at_pivot(), near: -100.0 * d, far: 100.0 * d }
        } else {
            Projection::Perspective { fov_y_deg: self.fov_y_deg, near: (d * 1e-3).max(1e-9) }
        };
        CameraView { world_from_view: self.trackball.world_from_view(), projection }
    }

    /// The ray through a viewport point in normalised coordinates (-1..1, y up).
    pub fn ray(&self, ndc: DVec2, aspect: f64) -> Ray {
        let world_from_view = self.trackball.world_from_view();
        let half_h = (self.fov_y_deg.to_radians() / 2.0).tan();
        if self.orthographic {
            let h = self.half_height_at_pivot();
            let offset = DVec3::new(ndc.x * h * aspect, ndc.y * h, 0.0);
            Ray {
                origin: world_from_view.transform_point3(offset)
                    + world_from_view.matrix3 * DVec3::Z * 100.0 * self.trackball.distance,
                direction: world_from_view.matrix3 * DVec3::NEG_Z,
            }
        } else {
            let local = DVec3::new(ndc.x * half_h * aspect, ndc.y * half_h, -1.0);
            Ray { origin: world_from_view.translation, direction: world_from_view.matrix3 * local }
        }
    }

    /// A rotate drag from `from` to `to` (normalised viewport coordinates).
    pub fn rotate(&mut self, from: DVec2, to: DVec2, aspect: f64) {
        if std::mem::take(&mut self.ortho_from_axis_view) {
            // Rotated away from an axis view: perspective again, as in Blender.
            self.orthographic = false;
        }
        match self.rotate_mode {
            RotateMode::Trackball => {
                // The sphere is round on screen: scale x by the aspect ratio.
                let fix = |p: DVec2| DVec2::new(p.x * aspect, p.y);
                self.trackball.drag(fix(from), fix(to));
            }
            RotateMode::Orbit => {
                let delta = to - from;
                self.trackball.orbit(-delta.x * aspect * 1.6, delta.y * 1.6);
            }
        }
    }

    /// Moves the pivot with the cursor: the point under it stays under it.
    pub fn pan(&mut self, from: DVec2, to: DVec2, aspect: f64) {
        let h = self.half_height_at_pivot();
        let delta = to - from;
        let shift = self.trackball.rotation * DVec3::new(-delta.x * h * aspect, -delta.y * h, 0.0);
        self.trackball.pivot += shift;
    }

    /// Zooms by `factor` (< 1 is closer) towards the point under the cursor at the pivot's depth.
    pub fn zoom_at(&mut self, ndc: DVec2, factor: f64, aspect: f64) {
        let factor = factor.clamp(0.01, 100.0);
        let h = self.half_height_at_pivot();
        let under_cursor =
            self.trackball.pivot + self.trackball.rotation * DVec3::new(ndc.x * h * aspect, ndc.y * h, 0.0);
        self.trackball.pivot = under_cursor + (self.trackball.pivot - under_cursor) * factor;
        self.trackball.distance = (self.trackball.distance * factor).clamp(1e-6, 1e12);
    }

    /// Fly mode: turns the camera in place (yaw about world up, pitch about its right axis).
    pub fn look(&mut self, yaw_rad: f64, pitch_rad: f64) {
        let eye = self.trackball.world_from_view().translation;
        self.trackball.orbit(yaw_rad, pitch_rad);
        // Keep the eye where it was; the pivot swings round it.
        self.trackball.pivot = eye - self.trackball.rotation * DVec3::new(0.0, 0.0, self.trackball.distance);
    }

    /// Fly mode: moves eye and pivot by `local` (x right, y up, -z forward) in view units.
    pub fn fly(&mut self, local: DVec3) {
        self.trackball.pivot += self.trackball.rotation * local;
    }

    /// Frames a box (world space): the pivot at its centre, far enough to see all of it.
    pub fn focus(&mut self, lo: DVec3, hi: DVec3) {
        let radius = ((hi - lo).length() / 2.0).max(1e-3);
        self.trackball.pivot = (lo + hi) / 2.0;
        self.trackball.distance = radius / (self.fov_y_deg.to_radians() / 2.0).sin() * 1.2;
    }

    /// Looks along an axis at the pivot, keeping the distance (orthographic too, where axis
    /// views are).
    pub fn axis_view(&mut self, view: AxisView) {
        if self.axis_views_orthographic && !self.orthographic {
            self.orthographic = true;
            self.ortho_from_axis_view = true;
        }
        self.trackball.rotation = match view {
            AxisView::Front => DQuat::IDENTITY,
            AxisView::Right => DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            AxisView::Top => DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
            AxisView::Back => DQuat::from_rotation_y(std::f64::consts::PI),
            AxisView::Left => DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2),
            AxisView::Bottom => DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
        };
    }

    /// Where a world point lands in the viewport, as a fraction of its size from the top-left
    /// corner (x right, y down); `None` behind the camera.
    pub fn project(&self, point: DVec3, aspect: f64) -> Option<DVec2> {
        let (view_from_world, projection) = self.gizmo_matrices(aspect);
        let clip = projection * view_from_world * point.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(DVec2::new(f64::midpoint(ndc.x, 1.0), f64::midpoint(1.0, -ndc.y)))
    }

    /// The view as the editor remembers it between sessions.
    pub fn saved(&self) -> SavedView {
        let t = &self.trackball;
        SavedView {
            pivot: t.pivot.to_array(),
            rotation_xyzw: t.rotation.to_array(),
            distance: t.distance,
            fov_y_deg: self.fov_y_deg,
            orthographic: self.orthographic,
        }
    }

    /// Goes back to a remembered view (ignored when its numbers are not usable).
    pub fn restore(&mut self, view: &SavedView) {
        let rotation = DQuat::from_array(view.rotation_xyzw);
        let pivot = DVec3::from_array(view.pivot);
        if !(pivot.is_finite() && rotation.is_finite() && rotation.length_squared() > 1e-12) {
            return;
        }
        if !(view.distance.is_finite() && view.distance > 0.0 && view.fov_y_deg > 0.0 && view.fov_y_deg < 180.0) {
            return;
        }
        self.trackball.pivot = pivot;
        self.trackball.rotation = rotation.normalize();
        self.trackball.distance = view.distance;
        self.fov_y_deg = view.fov_y_deg;
        self.orthographic = view.orthographic;
    }
}

impl ViewportCamera {
    /// `view_from_world` and a finite, OpenGL-style projection for the transform gizmo (which
    /// only needs where things land on screen).
    pub fn gizmo_matrices(&self, aspect: f64) -> (DMat4, DMat4) {
        let view_from_world = DMat4::from(self.trackball.world_from_view().inverse());
        let d = self.trackball.distance;
        let projection = if self.orthographic {
            let h = self.half_height_at_pivot();
            DMat4::orthographic_rh_gl(-h * aspect, h * aspect, -h, h, -100.0 * d, 100.0 * d)
        } else {
            DMat4::perspective_rh_gl(self.fov_y_deg.to_radians(), aspect, (d * 1e-3).max(1e-9), d * 1e4)
        };
        (view_from_world, projection)
    }

    /// `world_from_view` of the camera now.
    pub fn world_from_view(&self) -> DAffine3 {
        self.trackball.world_from_view()
    }
}

/// The editor's view of a scene, saved beside the editor's settings when the scene is saved.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedView {
    pub pivot: [f64; 3],
    pub rotation_xyzw: [f64; 4],
    pub distance: f64,
    pub fov_y_deg: f64,
    pub orthographic: bool,
}

impl SavedView {
    /// The file that keeps the view of the scene at `scene` (one per scene path).
    pub fn path(config_dir: &std::path::Path, scene: &std::path::Path) -> std::path::PathBuf {
        let recovery = super::autosave::recovery_path(config_dir, Some(scene));
        let name = recovery
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().replace(".recovery.ron", ".view.ron"));
        config_dir.join("views").join(name)
    }

    pub fn load(config_dir: &std::path::Path, scene: &std::path::Path) -> Option<Self> {
        // Never blocking on a FIFO, never reading a huge file: a view is a few hundred bytes.
        let text = super::layout::read_config(&Self::path(config_dir, scene), 1 << 20).ok()??;
        ron::from_str(&text).ok()
    }

    pub fn save(&self, config_dir: &std::path::Path, scene: &std::path::Path) -> std::io::Result<()> {
        let path = Self::path(config_dir, scene);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let text = ron::ser::to_string(self).map_err(std::io::Error::other)?;
        crate::atomic_write::write_atomic(&path, text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_ray_hits_the_pivot_and_zoom_keeps_the_point_under_the_cursor() {
        let mut camera = ViewportCamera::default();
        let aspect = 1.5;
        for orthographic in [false, true] {
            camera.orthographic = orthographic;
            let ray = camera.ray(DVec2::ZERO, aspect);
            let to_pivot = camera.trackball.pivot - ray.origin;
            assert!(to_pivot.normalize().abs_diff_eq(ray.direction.normalize(), 1e-12), "{orthographic}");
        }
        camera.orthographic = false;
        let cursor = DVec2::new(0.4, -0.3);
        let plane_point = |c: &ViewportCamera| {
            let ray = c.ray(cursor, aspect);
            let normal = c.trackball.rotation * DVec3::Z;
            let t = (c.trackball.pivot - ray.origin).dot(normal) / ray.direction.dot(normal);
            ray.origin + ray.direction * t
        };
        let before = plane_point(&camera);
        camera.zoom_at(cursor, 0.5, aspect);
        // The point that was under the cursor still is.
        let ray = camera.ray(cursor, aspect);
        assert!((before - ray.origin).normalize().abs_diff_eq(ray.direction.normalize(), 1e-12));
        assert!((camera.trackball.distance - 5.0).abs() < 1e-12);
    }

    #[test]
    fn pan_follows_the_cursor_and_focus_frames_the_box() {
        let mut camera = ViewportCamera::default();
        let aspect = 1.0;
        let pivot_ndc_before = camera.trackball.pivot;
        camera.pan(DVec2::ZERO, DVec2::new(0.5, 0.0), aspect);
        // The old pivot is now under the cursor's new place (x = 0.5).
        let ray = camera.ray(DVec2::new(0.5, 0.0), aspect);
        let to_old = (pivot_ndc_before - ray.origin).normalize();
        assert!(to_old.abs_diff_eq(ray.direction.normalize(), 1e-12));

        camera.focus(DVec3::splat(-1.0), DVec3::splat(1.0));
        assert_eq!(camera.trackball.pivot, DVec3::ZERO);
        let half_angle = (camera.fov_y_deg.to_radians() / 2.0).sin();
        assert!(camera.trackball.distance * half_angle > 3f64.sqrt(), "the bounding sphere fits");
    }
}
