//! The viewport camera's virtual trackball (the course notes' trackball): a drag rotates about
//! the axis perpendicular to it on a virtual sphere, about a pivot. Rotations are accumulated
//! in f64 and renormalised after every step, so they never drift.

use glam::{DAffine3, DQuat, DVec2, DVec3};

/// A camera orbiting `pivot` at `distance`, looking at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trackball {
    pub pivot: DVec3,
    /// Rotation from the camera's frame to the world's.
    pub rotation: DQuat,
    pub distance: f64,
}

impl Default for Trackball {
    fn default() -> Self {
        Self { pivot: DVec3::ZERO, rotation: DQuat::IDENTITY, distance: 5.0 }
    }
}

/// The point of the virtual sphere (radius 1, in the camera's frame) under a point of the
/// viewport in normalised coordinates (-1..1, y up). Outside the sphere the point lies on the
/// hyperbolic sheet `z = 1 / (2 r)` (Bell's trackball), so drags past the rim stay smooth.
pub fn sphere_point(ndc: DVec2) -> DVec3 {
    let r2 = ndc.length_squared();
    let z = if r2 <= 0.5 { (1.0 - r2).sqrt() } else { 0.5 / r2.sqrt() };
    DVec3::new(ndc.x, ndc.y, z).normalize()
}

impl Trackball {
    /// Rotates for a drag from `from` to `to` (normalised viewport coordinates): the scene
    /// turns with the cursor, about the axis perpendicular to the drag.
    pub fn drag(&mut self, from: DVec2, to: DVec2) {
        let (a, b) = (sphere_point(from), sphere_point(to));
        let axis_view = a.cross(b);
        let sin = axis_view.length();
        if sin <= 1e-15 {
            return;
        }
        let angle = sin.atan2(a.dot(b));
        // Turning the scene by +angle is turning the camera by -angle about the same axis.
        let axis_world = self.rotation * (axis_view / sin);
        self.rotation = (DQuat::from_axis_angle(axis_world, -angle) * self.rotation).normalize();
    }

    /// Orbits by `yaw_rad` about the world's up axis and `pitch_rad` about the camera's right.
    pub fn orbit(&mut self, yaw_rad: f64, pitch_rad: f64) {
        let yaw = DQuat::from_axis_angle(DVec3::Y, yaw_rad);
        let pitch = DQuat::from_axis_angle(self.rotation * DVec3::X, pitch_rad);
        self.rotation = (yaw * pitch * self.rotation).normalize();
    }

    /// `world_from_view`: the camera at `pivot + rotation * (0, 0, distance)`, looking at the pivot.
    pub fn world_from_view(&self) -> DAffine3 {
        DAffine3::from_rotation_translation(
            self.rotation,
            self.pivot + self.rotation * DVec3::new(0.0, 0.0, self.distance),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizontal_drag_turns_about_the_vertical_axis() {
        let mut trackball = Trackball::default();
        trackball.drag(DVec2::new(-0.1, 0.0), DVec2::new(0.1, 0.0));
        let (axis, angle) = trackball.rotation.to_axis_angle();
        assert!(angle > 0.0 && axis.abs().abs_diff_eq(DVec3::Y, 1e-9), "{axis} {angle}");
        // The camera moves against the drag, so the scene follows the cursor.
        assert!(trackball.world_from_view().translation.x < 0.0);
    }

    #[test]
    fn a_million_small_rotations_do_not_drift() {
        let mut trackball = Trackball::default();
        let mut at = DVec2::new(0.01, -0.02);
        for i in 0..1_000_000u32 {
            let step = DVec2::new((f64::from(i) * 0.37).sin(), (f64::from(i) * 0.23).cos()) * 1e-3;
            let next = (at + step).clamp(DVec2::splat(-0.9), DVec2::splat(0.9));
            trackball.drag(at, next);
            if i % 7 == 0 {
                trackball.orbit(1e-4, -2e-4);
            }
            at = next;
        }
        let q = trackball.rotation;
        assert!((q.length() - 1.0).abs() < 1e-6, "|q| = {}", q.length());
        let m = trackball.world_from_view().matrix3;
        let product = m.transpose() * m;
        for (c, axis) in
            [product.x_axis, product.y_axis, product.z_axis].into_iter().zip([DVec3::X, DVec3::Y, DVec3::Z])
        {
            assert!(c.abs_diff_eq(axis, 1e-6), "view matrix not orthonormal: {product}");
        }
    }
}
