//! Scenes whose image has a closed form: the reference renderer against the formula (to f64
//! rounding, or to the tessellation error for the sphere), and the GPU against the reference.

use crate::common::{Builder, assert_gpu_matches_reference, diffuse, facing, gpu, top_down_world_xz};
use glam::DVec3;
use lantern::reference::ReferenceImage;
use lantern::scene::mesh_ref::Shape;
use lantern::scene::{Attenuation, LightKind, PhongMaterial, Transform};
use lantern::shading::linear_to_srgb8;

const SIZE: (u32, u32) = (256, 192);
const VIEW_HEIGHT: f64 = 6.0;

/// A 400 x 400 ground plane with diffuse reflectance `k_d`, seen from above.
fn ground_scene(k_d: f64) -> Builder {
    let mut builder = Builder::new();
    let ground = Transform { scale: DVec3::new(400.0, 1.0, 400.0), ..Transform::IDENTITY };
    builder.mesh(Shape::Plane, ground, diffuse(k_d));
    builder.top_down_camera(10.0, VIEW_HEIGHT);
    builder
}

fn light_at(y: f64, direction: DVec3) -> Transform {
    Transform { translation: DVec3::new(0.0, y, 0.0), rotation: facing(direction), scale: DVec3::ONE }
}

/// Asserts every pixel of `reference` (grey: red channel checked, all equal) against `formula`
/// of world (x, z), within `tolerance` (linear), skipping pixels where `skip` holds.
fn assert_reference_matches(
    reference: &ReferenceImage,
    tolerance: f64,
    formula: impl Fn(f64, f64) -> f64,
    skip: impl Fn(f64, f64) -> bool,
) -> usize {
    let (w, h) = SIZE;
    let mut checked = 0;
    for py in 0..h {
        for px in 0..w {
            let (x, z) = top_down_world_xz(px, py, w, h, VIEW_HEIGHT);
            if skip(x, z) {
                continue;
            }
            let expected = formula(x, z);
            let got = reference.at(px, py);
            assert!(
                (got - DVec3::splat(expected)).abs().max_element() <= tolerance,
                "pixel ({px}, {py}) at ({x:.4}, {z:.4}): reference {got} but the formula gives {expected}"
            );
            checked += 1;
        }
    }
    checked
}

fn plane_under_point_light(name: &str, attenuation: Attenuation) {
    let (h, k_d) = (1.5, 0.8);
    let mut builder = ground_scene(k_d);
    builder.light(LightKind::Point, DVec3::ONE, attenuation, light_at(h, DVec3::NEG_Y));
    builder.check_scene_file(name);
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let formula = |x: f64, z: f64| {
        let d = (x * x + z * z + h * h).sqrt();
        k_d * (h / d) / (attenuation.constant + attenuation.linear * d + attenuation.quadratic * d * d)
    };
    let checked = assert_reference_matches(&reference, 1e-12, formula, |_, _| false);
    assert_eq!(checked, (SIZE.0 * SIZE.1) as usize);
    if let Some(mut gpu) = gpu() {
        let (image, _) = assert_gpu_matches_reference(&mut gpu, name, &view, SIZE.0, SIZE.1);
        // And directly against the formula, in 8-bit steps.
        for (i, p) in image.pixels.iter().enumerate() {
            let (x, z) = top_down_world_xz(i as u32 % SIZE.0, i as u32 / SIZE.0, SIZE.0, SIZE.1, VIEW_HEIGHT);
            let expected = i32::from(linear_to_srgb8(formula(x, z)));
            let got = i32::from(linear_to_srgb8(f64::from(p[0])));
            assert!((got - expected).abs() <= 1, "{name}: pixel {i}: GPU {got}, formula {expected}");
        }
    }
}

#[test]
fn plane_under_a_point_light_with_quadratic_attenuation() {
    plane_under_point_light("point-quadratic", Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.4 });
}

#[test]
fn plane_under_a_point_light_with_linear_attenuation() {
    plane_under_point_light("point-linear", Attenuation { constant: 0.5, linear: 0.7, quadratic: 0.0 });
}

#[test]
fn sphere_under_a_directional_light_seen_along_the_light() {
    let radius = 2.0;
    let mut builder = Builder::new();
    let sphere = Transform { scale: DVec3::splat(2.0 * radius), ..Transform::IDENTITY };
    builder.mesh(Shape::Sphere { segments: 256 }, sphere, diffuse(1.0));
    builder.light(LightKind::Directional, DVec3::ONE, Attenuation::NONE, light_at(5.0, DVec3::NEG_Y));
    builder.top_down_camera(10.0, VIEW_HEIGHT);
    builder.check_scene_file("sphere-directional");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    // The tessellated sphere departs from the true one by its chord error: with 256 segments a
    // facet spans 1.4 degrees, so normals and hit points are within about (1.4 deg)^2 / 8 = 8e-5.
    // Near the rim sqrt(1 - rho^2 / R^2) is too steep for that to bound the value; stop at 0.9 R.
    let checked = assert_reference_matches(
        &reference,
        5e-4,
        |x, z| (1.0 - (x * x + z * z) / (radius * radius)).max(0.0).sqrt(),
        |x, z| (x * x + z * z).sqrt() > 0.9 * radius,
    );
    assert!(checked > 10_000, "{checked}");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "sphere-directional", &view, SIZE.0, SIZE.1);
    }
}

#[test]
fn spot_cone_on_a_plane() {
    let (h, cutoff_deg, exponent) = (2.0, 30.0_f64, 4.0);
    let mut builder = ground_scene(1.0);
    let kind = LightKind::Spot { cutoff_deg, exponent };
    builder.light(kind, DVec3::ONE, Attenuation::NONE, light_at(h, DVec3::NEG_Y));
    builder.check_scene_file("spot-cone");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let edge_radius = h * cutoff_deg.to_radians().tan();
    let pixel = VIEW_HEIGHT / f64::from(SIZE.1);
    // Inside the cone: (-L.d)^f from the spot times L.n from the plane, both cos(alpha).
    let formula = |x: f64, z: f64| {
        let r = (x * x + z * z).sqrt();
        if r < edge_radius { (h / (r * r + h * h).sqrt()).powf(exponent + 1.0) } else { 0.0 }
    };
    let near_edge = |x: f64, z: f64| ((x * x + z * z).sqrt() - edge_radius).abs() < 1.5 * pixel;
    let checked = assert_reference_matches(&reference, 1e-12, formula, near_edge);
    assert!(checked > 40_000, "{checked}");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "spot-cone", &view, SIZE.0, SIZE.1);
    }
}

#[test]
fn ambient_only_furnace() {
    let k_a = DVec3::new(0.6, 0.4, 0.2);
    let material =
        PhongMaterial { ambient: k_a, diffuse: DVec3::ZERO, specular: DVec3::ZERO, ..PhongMaterial::default() };
    let mut builder = Builder::new();
    for (shape, x) in [(Shape::Sphere { segments: 32 }, -1.5), (Shape::Cube, 0.0), (Shape::Cone { segments: 24 }, 1.5)]
    {
        let transform =
            Transform { translation: DVec3::new(x, 0.0, 0.0), scale: DVec3::splat(1.4), ..Transform::IDENTITY };
        builder.mesh(shape, transform, material.clone());
    }
    let colors = [DVec3::new(0.5, 0.5, 0.5), DVec3::new(0.25, 0.5, 1.0)];
    for (k, color) in colors.iter().enumerate() {
        let direction = if k == 0 { DVec3::NEG_Y } else { DVec3::new(1.0, -1.0, 0.3) };
        builder.light(LightKind::Directional, *color, Attenuation::NONE, light_at(3.0, direction));
    }
    builder.top_down_camera(10.0, VIEW_HEIGHT);
    builder.check_scene_file("furnace");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let expected = (colors[0] + colors[1]) * k_a;
    let mut surface = 0;
    for (c, hit) in reference.linear.iter().zip(&reference.hits) {
        if hit.draw != lantern::reference::BACKGROUND {
            assert!((*c - expected).abs().max_element() < 1e-15, "{c} vs {expected}");
            surface += 1;
        }
    }
    assert!(surface > 4_000, "{surface}");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "furnace", &view, SIZE.0, SIZE.1);
    }
}

/// Samples `shadowed` at the pixel's centre and 1.5 pixels around it: `Some(value)` where they
/// agree (the pixel is clear of a shadow's edge), `None` where they do not.
fn clear_of_edge(x: f64, z: f64, shadowed: impl Fn(f64, f64) -> bool) -> Option<bool> {
    let pixel = VIEW_HEIGHT / f64::from(SIZE.1);
    let here = shadowed(x, z);
    let offsets = [-1.5, 0.0, 1.5];
    let agree = offsets.iter().all(|&dx| offsets.iter().all(|&dz| shadowed(x + dx * pixel, z + dz * pixel) == here));
    agree.then_some(here)
}

#[test]
fn sphere_above_a_plane_under_a_point_light_casts_a_disk() {
    // Light at height h straight above a sphere of radius r centred at height c: the tangent
    // cone has sin(alpha) = r / (h - c) and meets the ground in a disk of radius h tan(alpha).
    let (h, c, r, k_d) = (2.5_f64, 1.0, 0.5, 0.8);
    let mut builder = ground_scene(k_d);
    let sphere =
        Transform { translation: DVec3::new(0.0, c, 0.0), scale: DVec3::splat(2.0 * r), ..Transform::IDENTITY };
    builder.mesh(Shape::Sphere { segments: 256 }, sphere, diffuse(0.5));
    let light = builder.light(LightKind::Point, DVec3::ONE, Attenuation::NONE, light_at(h, DVec3::NEG_Y));
    builder.shadows_on(light);
    builder.check_scene_file("shadow-disk");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let alpha = (r / (h - c)).asin();
    let disk = h * alpha.tan();
    let pixel = VIEW_HEIGHT / f64::from(SIZE.1);
    let in_disk = |x: f64, z: f64| (x * x + z * z).sqrt() < disk;
    let formula = |x: f64, z: f64| if in_disk(x, z) { 0.0 } else { k_d * h / (x * x + z * z + h * h).sqrt() };
    // Skipped: the sphere itself (seen from above it covers radius r) and the disk's rim.
    let skip = |x: f64, z: f64| (x * x + z * z).sqrt() < r + 2.0 * pixel || clear_of_edge(x, z, in_disk).is_none();
    let checked = assert_reference_matches(&reference, 1e-12, formula, skip);
    let shadowed = (0..SIZE.1)
        .flat_map(|py| (0..SIZE.0).map(move |px| (px, py)))
        .map(|(px, py)| top_down_world_xz(px, py, SIZE.0, SIZE.1, VIEW_HEIGHT))
        .filter(|&(x, z)| !skip(x, z) && in_disk(x, z))
        .count();
    assert!(checked > 40_000 && shadowed > 400, "{checked} checked, {shadowed} in the shadow");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "shadow-disk", &view, SIZE.0, SIZE.1);
    }
}

#[test]
fn cube_under_a_directional_light_casts_its_projection() {
    // A cube of side 1 standing on the ground, lit along `d`: a ground point is in shadow
    // exactly where the ray from it towards the light (along -d) passes through the cube.
    let d = DVec3::new(0.45, -1.0, 0.3).normalize();
    let k_d = 0.9;
    let mut builder = ground_scene(k_d);
    let cube = Transform { translation: DVec3::new(0.0, 0.5, 0.0), ..Transform::IDENTITY };
    builder.mesh(Shape::Cube, cube, diffuse(0.5));
    let light = builder.light(LightKind::Directional, DVec3::ONE, Attenuation::NONE, light_at(5.0, d));
    builder.shadows_on(light);
    builder.check_scene_file("shadow-cube");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let through_cube = |x: f64, z: f64| {
        // Slab test of the ray (x, 0, z) + t (-d), t > 0, against [-0.5, 0.5] x [0, 1] x [-0.5, 0.5].
        let (origin, dir) = (DVec3::new(x, 0.0, z), -d);
        let (lo, hi) = (DVec3::new(-0.5, 0.0, -0.5), DVec3::new(0.5, 1.0, 0.5));
        let (t0, t1) = ((lo - origin) / dir, (hi - origin) / dir);
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element();
        near < far
    };
    let formula = |x: f64, z: f64| if through_cube(x, z) { 0.0 } else { k_d * -d.y };
    let pixel = VIEW_HEIGHT / f64::from(SIZE.1);
    let on_cube = |x: f64, z: f64| x.abs() < 0.5 + 2.0 * pixel && z.abs() < 0.5 + 2.0 * pixel;
    let skip = |x: f64, z: f64| on_cube(x, z) || clear_of_edge(x, z, through_cube).is_none();
    let checked = assert_reference_matches(&reference, 1e-12, formula, skip);
    let shadowed = (0..SIZE.1)
        .flat_map(|py| (0..SIZE.0).map(move |px| (px, py)))
        .map(|(px, py)| top_down_world_xz(px, py, SIZE.0, SIZE.1, VIEW_HEIGHT))
        .filter(|&(x, z)| !skip(x, z) && through_cube(x, z))
        .count();
    assert!(checked > 40_000 && shadowed > 300, "{checked} checked, {shadowed} in the shadow");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "shadow-cube", &view, SIZE.0, SIZE.1);
    }
}

#[test]
fn spot_half_blocked_lights_half_its_pool() {
    // A spot high above the camera shines down; a board between them covers x < 0, so the pool
    // on the ground is lit only where x > 0. The camera (at height 10) does not see the board.
    let (h, cutoff_deg, exponent) = (12.0, 14.0_f64, 2.0);
    let mut builder = ground_scene(1.0);
    let board = Transform {
        translation: DVec3::new(-10.0, 11.0, 0.0),
        scale: DVec3::new(20.0, 1.0, 20.0),
        ..Transform::IDENTITY
    };
    builder.mesh(Shape::Plane, board, diffuse(0.5));
    let kind = LightKind::Spot { cutoff_deg, exponent };
    let light = builder.light(kind, DVec3::ONE, Attenuation::NONE, light_at(h, DVec3::NEG_Y));
    builder.shadows_on(light);
    builder.check_scene_file("shadow-spot-half");
    let view = builder.view(true);
    let reference = lantern::reference::render(&view, SIZE.0, SIZE.1);
    let edge_radius = h * cutoff_deg.to_radians().tan();
    let pixel = VIEW_HEIGHT / f64::from(SIZE.1);
    let formula = |x: f64, z: f64| {
        let r = (x * x + z * z).sqrt();
        if r < edge_radius && x > 0.0 { (h / (r * r + h * h).sqrt()).powf(exponent + 1.0) } else { 0.0 }
    };
    let near_edge =
        |x: f64, z: f64| ((x * x + z * z).sqrt() - edge_radius).abs() < 1.5 * pixel || x.abs() < 1.5 * pixel;
    let checked = assert_reference_matches(&reference, 1e-12, formula, near_edge);
    let lit = reference.linear.iter().filter(|c| c.x > 0.1).count();
    let pool = (std::f64::consts::PI * edge_radius * edge_radius / (pixel * pixel)) as usize;
    assert!(checked > 40_000, "{checked}");
    assert!(lit > pool * 4 / 10 && lit < pool * 6 / 10, "{lit} lit pixels of a pool of {pool}");
    if let Some(mut gpu) = gpu() {
        assert_gpu_matches_reference(&mut gpu, "shadow-spot-half", &view, SIZE.0, SIZE.1);
    }
}
