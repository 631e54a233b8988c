//! The viewport's overlay: the grid and axes, selection boxes, light gizmos (ranges, cones,
//! directions) and camera frames, as lines over the picture.

use super::state::EditorState;
use super::viewport_state::{SceneExtent, with_descendants};
use crate::render::overlay::Lines;
use crate::scene::components::{Camera, GlobalTransform, Light, LightKind};
use crate::scene::render_sync::DrawSlots;
use glam::{DVec3, Vec4};
use std::collections::HashSet;

/// The highlight colour of selected entities (the active one is brighter).
pub(super) const SELECTED: Vec4 = Vec4::new(1.0, 0.15, 0.0, 1.0);

pub(super) const ACTIVE: Vec4 = Vec4::new(1.0, 0.35, 0.0, 1.0);

/// A grid on the ground whose spacing follows the zoom, and the world axes.
pub(super) fn grid_lines(lines: &mut Lines, camera: &super::camera::ViewportCamera) {
    // A grid on the ground whose spacing follows the zoom, in powers of ten.
    let distance = camera.trackball.distance;
    let step = 10f64.powf((distance / 2.0).log10().floor()).max(1e-6);
    let count = 20;
    let centre = (camera.trackball.pivot / step).round() * step;
    let half = step * f64::from(count);
    let grid = Vec4::new(0.5, 0.5, 0.5, 0.35);
    for i in -count..=count {
        let o = f64::from(i) * step;
        lines.line(
            DVec3::new(centre.x + o, 0.0, centre.z - half),
            DVec3::new(centre.x + o, 0.0, centre.z + half),
            grid,
            false,
        );
        lines.line(
            DVec3::new(centre.x - half, 0.0, centre.z + o),
            DVec3::new(centre.x + half, 0.0, centre.z + o),
            grid,
            false,
        );
    }
    let far = half * 4.0;
    lines.line(DVec3::new(-far, 0.0, 0.0), DVec3::new(far, 0.0, 0.0), Vec4::new(0.9, 0.2, 0.2, 0.9), false);
    lines.line(DVec3::new(0.0, 0.0, -far), DVec3::new(0.0, 0.0, far), Vec4::new(0.2, 0.4, 0.95, 0.9), false);
    lines.line(DVec3::ZERO, DVec3::new(0.0, step, 0.0), Vec4::new(0.3, 0.85, 0.3, 0.9), false);
}

/// The overlay for this frame: grid and axes, selection boxes, light cones, camera frustums.
/// Reads the draw slots and world transforms as the frame's schedule run left them.
pub fn overlay_lines(state: &EditorState) -> Lines {
    let mut lines = Lines::default();
    if !state.viewport.show_overlay {
        return lines;
    }
    grid_lines(&mut lines, &state.camera);
    let eye = state.camera.world_from_view().translation;
    let doc = &state.doc;
    // Found over every slot only in frames that draw a light gizmo.
    let mut scene: Option<SceneExtent> = None;
    let selection: Vec<u64> = doc.selection().to_vec();
    let active = selection.last().copied();
    let color_of = |id: u64| if Some(id) == active { ACTIVE } else { SELECTED };
    let selected: HashSet<u64> = selection.iter().copied().collect();
    // A selected model root or group shows the boxes of what it draws below it.
    let boxed = with_descendants(doc, &selection);
    {
        let slots = doc.world().resource::<DrawSlots>();
        for item in slots.items.iter().flatten() {
            if !boxed.contains(&item.entity_id) {
                continue;
            }
            if let Some((lo, hi)) = slots.local_bounds(&item.mesh) {
                lines.oriented_box(item.world_from_local, lo, hi, color_of(item.entity_id), true);
            }
        }
    }
    // Cameras show their frustum; selected lights show their beam.
    let world = doc.world();
    // Only cameras and lights: the filter matches their archetypes, so meshes cost nothing here.
    let Some(mut query) = world.try_query_filtered::<
        (&crate::scene::components::EntityId, &GlobalTransform, Option<&Camera>, Option<&Light>),
        bevy_ecs::query::Or<(bevy_ecs::query::With<Camera>, bevy_ecs::query::With<Light>)>,
    >() else {
        return lines;
    };
    for (id, global, camera, light) in query.iter(world) {
        let is_selected = selected.contains(&id.0);
        let m = global.0;
        let (_, rotation, position) = m.to_scale_rotation_translation();
        // A camera's frustum, unless the viewport looks from where it is (it would fill the view).
        if camera.is_some() && (position - eye).length() > 1.0 {
            let color = if is_selected { color_of(id.0) } else { Vec4::new(0.7, 0.7, 0.7, 0.8) };
            let (w, h, d) = (0.4, 0.3, 0.6);
            let corners = [(-w, -h), (w, -h), (w, h), (-w, h)].map(|(x, y)| position + rotation * DVec3::new(x, y, -d));
            for i in 0..4 {
                lines.line(position, corners[i], color, false);
                lines.line(corners[i], corners[(i + 1) % 4], color, false);
            }
            lines.line(
                corners[3] + rotation * DVec3::new(0.1, 0.05, 0.0),
                corners[2] + rotation * DVec3::new(-0.1, 0.05, 0.0),
                color,
                false,
            );
        }
        if let Some(light) = light
            && (is_selected || state.viewport.show_all_light_ranges)
        {
            let color = if is_selected { color_of(id.0) } else { Vec4::new(0.95, 0.85, 0.35, 0.6) };
            let view = crate::scene::render_sync::light_view(global, light);
            let scene = scene.get_or_insert_with(|| SceneExtent::of(doc.world().resource::<DrawSlots>()));
            light_gizmo(&mut lines, &view, scene, color);
        }
    }
    lines
}

/// The truth about a light, drawn: for point and spot lights the sphere beyond which it adds
/// under half an 8-bit step to the brightest material (the range light culling uses); for a
/// spot its true cutoff cone and the cone where its falloff halves the intensity; for a
/// directional light its direction through the scene's box.
pub(super) fn light_gizmo(lines: &mut Lines, light: &crate::scene::view::LightView, scene: &SceneExtent, color: Vec4) {
    let reach = crate::render::culling::light_reaches(std::slice::from_ref(light))[0];
    let range = crate::render::culling::light_range(&reach, scene.brightest);
    let forward = light.direction;
    let (right, up) = forward.any_orthonormal_pair();
    let circle = |lines: &mut Lines, centre: DVec3, a: DVec3, b: DVec3, radius: f64, color: Vec4| {
        let n = 48;
        let at = |i: i32| {
            let t = f64::from(i) / f64::from(n) * std::f64::consts::TAU;
            centre + (a * t.cos() + b * t.sin()) * radius
        };
        for i in 0..n {
            lines.line(at(i), at(i + 1), color, true);
        }
    };
    let faint = Vec4::new(color.x, color.y, color.z, color.w * 0.5);
    if let Some(r) = range.filter(|r| *r > 0.0 && r.is_finite()) {
        for (a, b) in [(DVec3::X, DVec3::Y), (DVec3::Y, DVec3::Z), (DVec3::Z, DVec3::X)] {
            circle(lines, light.position, a, b, r, faint);
        }
    }
    match light.kind {
        LightKind::Directional => {
            // Rays across the scene's box, along the light's direction.
            let (lo, hi) = scene.bounds.unwrap_or((light.position - DVec3::ONE, light.position + DVec3::ONE));
            let centre = (lo + hi) / 2.0;
            let radius = ((hi - lo).length() / 2.0).max(0.5);
            for offset in [DVec3::ZERO, right, -right, up, -up] {
                let through = centre + offset * radius * 0.5;
                lines.line(through - forward * radius, through + forward * radius, faint, true);
            }
            lines.line(light.position, light.position + forward * radius * 0.5, color, true);
        }
        LightKind::Spot { cutoff_deg, exponent } => {
            let length = range.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(5.0);
            let cone = |lines: &mut Lines, angle: f64, color: Vec4, spokes: bool| {
                let (s, c) = angle.sin_cos();
                let ring_centre = light.position + forward * length * c;
                circle(lines, ring_centre, right, up, length * s, color);
                if spokes {
                    for k in 0..4 {
                        let t = f64::from(k) * std::f64::consts::FRAC_PI_2;
                        let edge = forward * c + (right * t.cos() + up * t.sin()) * s;
                        lines.line(light.position, light.position + edge * length, color, true);
                    }
                }
            };
            // The cone as the light model has it, at any cutoff up to 180 degrees.
            cone(lines, cutoff_deg.to_radians(), color, true);
            if exponent > 0.0 {
                // (-L.d)^f = 1/2: the half-intensity cone.
                let half = 0.5f64.powf(1.0 / exponent).acos();
                if half < cutoff_deg.to_radians() {
                    cone(lines, half, faint, false);
                }
            }
        }
        LightKind::Point => {}
    }
}
