//! The GPU renderer against the f64 reference on the default scene, and the image following the
//! light entities as they move and turn.

use crate::common::{Builder, assert_gpu_matches_reference, facing, gpu};
use glam::{DQuat, DVec3};
use lantern::scene::mesh_ref::Shape;
use lantern::scene::view::{SceneView, ViewOptions};
use lantern::scene::{Attenuation, LightKind, PhongMaterial, SceneFile, Transform};
use lantern::shading::linear_to_srgb8;

#[test]
fn default_scene_matches_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    let file = SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    for hide_light_meshes in [false, true] {
        let options = ViewOptions { camera: None, hide_light_meshes, ..ViewOptions::default() };
        let view = SceneView::extract(&mut scene, &options).unwrap();
        let name = if hide_light_meshes { "default-no-light-meshes" } else { "default" };
        assert_gpu_matches_reference(&mut gpu, name, &view, 320, 180);
    }
}

#[test]
fn default_scene_far_from_the_origin_matches_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    let file = SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    let offset = DVec3::new(1e5, -3e4, 2e5);
    let mut roots =
        scene.world.query_filtered::<&mut Transform, bevy_ecs::query::Without<bevy_ecs::hierarchy::ChildOf>>();
    for mut transform in roots.iter_mut(&mut scene.world) {
        transform.translation += offset;
    }
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    assert_gpu_matches_reference(&mut gpu, "default-far", &view, 320, 180);
}

/// A plane under one light, seen from above, with the pixel at the centre read back.
struct LitPlane {
    builder: Builder,
    light: bevy_ecs::entity::Entity,
}

const K_D: f64 = 0.7;
const K_A: f64 = 0.1;

impl LitPlane {
    fn new(kind: LightKind, attenuation: Attenuation, light: Transform) -> Self {
        let mut builder = Builder::new();
        let material = PhongMaterial {
            ambient: DVec3::splat(K_A),
            diffuse: DVec3::splat(K_D),
            specular: DVec3::ZERO,
            ..PhongMaterial::default()
        };
        builder.mesh(Shape::Plane, Transform { scale: DVec3::splat(100.0), ..Transform::IDENTITY }, material);
        let light = builder.light(kind, DVec3::ONE, attenuation, light);
        builder.top_down_camera(10.0, 4.0);
        Self { builder, light }
    }

    fn transform(&mut self) -> bevy_ecs::world::Mut<'_, Transform> {
        self.builder.scene.world.get_mut::<Transform>(self.light).unwrap()
    }

    /// The centre pixel's red channel in 8-bit sRGB, checked against the reference image.
    fn centre(&mut self, gpu: &mut lantern::render::headless::HeadlessRenderer, name: &str) -> u8 {
        let view = self.builder.view(true);
        let (image, _) = assert_gpu_matches_reference(gpu, name, &view, 64, 64);
        linear_to_srgb8(f64::from(image.pixel(32, 32)[0]))
    }
}

#[test]
fn turning_a_directional_light_90_degrees_leaves_only_ambient() {
    let Some(mut gpu) = gpu() else { return };
    let straight_down = Transform { rotation: facing(DVec3::NEG_Y), ..Transform::IDENTITY };
    let mut plane = LitPlane::new(LightKind::Directional, Attenuation::NONE, straight_down);
    assert_eq!(plane.centre(&mut gpu, "directional-down"), linear_to_srgb8(K_D + K_A));
    // A quarter turn about X puts the light in the plane: L.n = 0.
    let turned = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2) * plane.transform().rotation;
    plane.transform().rotation = turned;
    assert_eq!(plane.centre(&mut gpu, "directional-turned-90"), linear_to_srgb8(K_A));
    // Half-way: L.n = cos 45 degrees.
    let back = DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_4) * plane.transform().rotation;
    plane.transform().rotation = back;
    let expected = K_D * std::f64::consts::FRAC_1_SQRT_2 + K_A;
    assert_eq!(plane.centre(&mut gpu, "directional-turned-45"), linear_to_srgb8(expected));
}

#[test]
fn moving_a_point_light_follows_the_attenuation() {
    let Some(mut gpu) = gpu() else { return };
    let attenuation = Attenuation { constant: 0.2, linear: 0.0, quadratic: 0.5 };
    let mut plane =
        LitPlane::new(LightKind::Point, attenuation, Transform::from_translation(DVec3::new(0.0, 1.0, 0.0)));
    for h in [1.0, 2.0, 3.5] {
        plane.transform().translation.y = h;
        let expected = (K_D + K_A) / (attenuation.constant + attenuation.quadratic * h * h);
        assert_eq!(plane.centre(&mut gpu, "point-moved"), linear_to_srgb8(expected), "light at height {h}");
    }
}

#[test]
fn a_spot_light_turned_away_leaves_the_centre_dark() {
    let Some(mut gpu) = gpu() else { return };
    let kind = LightKind::Spot { cutoff_deg: 20.0, exponent: 2.0 };
    let light = Transform { translation: DVec3::new(0.0, 2.0, 0.0), rotation: facing(DVec3::NEG_Y), scale: DVec3::ONE };
    let mut plane = LitPlane::new(kind, Attenuation::NONE, light);
    assert_eq!(plane.centre(&mut gpu, "spot-down"), linear_to_srgb8(K_D + K_A));
    // 30 degrees off the vertical puts the centre outside the 20-degree cone: no light at all.
    let turned = DQuat::from_rotation_z(30f64.to_radians()) * plane.transform().rotation;
    plane.transform().rotation = turned;
    assert_eq!(plane.centre(&mut gpu, "spot-turned"), 0);
}

#[test]
fn a_static_scene_uploads_nothing_and_a_moved_light_uploads_only_itself() {
    let Some(mut gpu) = gpu() else { return };
    let mut plane = LitPlane::new(LightKind::Point, Attenuation::NONE, Transform::from_translation(DVec3::Y));
    let view = plane.builder.view(false);
    gpu.render(&view, 64, 64).unwrap();
    assert!(gpu.stats().bytes_uploaded > 0);
    let view = plane.builder.view(false);
    gpu.render(&view, 64, 64).unwrap();
    assert_eq!(gpu.stats().bytes_uploaded, 0, "a static scene uploads nothing");
    plane.transform().translation.x = 0.5;
    let view = plane.builder.view(false);
    gpu.render(&view, 64, 64).unwrap();
    let expected = size_of::<lantern::render::gpu_data::GpuLight>() + size_of::<lantern::render::gpu_data::GpuObject>();
    assert_eq!(gpu.stats().bytes_uploaded, expected as u64, "the light and its mesh, nothing else");
}

#[test]
fn degenerate_parameters_give_no_nan_and_still_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    let mut builder = Builder::new();
    // Shininess 0 (x^0 = 1, including 0^0) on a plane lit from exactly on its surface (distance 0,
    // zero constant attenuation: the denominator floor keeps it finite).
    let shiny = PhongMaterial { shininess: 0.0, specular: DVec3::splat(0.3), ..PhongMaterial::default() };
    builder.mesh(Shape::Plane, Transform { scale: DVec3::splat(20.0), ..Transform::IDENTITY }, shiny);
    let on_surface = Attenuation { constant: 0.0, linear: 0.0, quadratic: 1.0 };
    builder.light(
        LightKind::Point,
        DVec3::splat(0.2),
        on_surface,
        Transform::from_translation(DVec3::new(1.0, 0.0, 0.5)),
    );
    // A sphere squashed flat (scale 0 on Y: singular normal matrix) and one mirrored.
    let flat =
        Transform { translation: DVec3::new(-1.0, 0.3, 0.0), scale: DVec3::new(1.0, 0.0, 1.0), ..Transform::IDENTITY };
    builder.mesh(Shape::Sphere { segments: 24 }, flat, PhongMaterial::default());
    let mirrored =
        Transform { translation: DVec3::new(0.5, 0.5, -1.0), scale: DVec3::new(-1.0, 1.0, 1.0), ..Transform::IDENTITY };
    builder.mesh(Shape::Cube, mirrored, PhongMaterial::default());
    // Spots at both ends of the cutoff range, one with a huge exponent.
    let down =
        |x: f64| Transform { translation: DVec3::new(x, 2.0, 0.0), rotation: facing(DVec3::NEG_Y), scale: DVec3::ONE };
    builder.light(
        LightKind::Spot { cutoff_deg: 180.0, exponent: 0.0 },
        DVec3::splat(0.2),
        Attenuation::NONE,
        down(-1.0),
    );
    builder.light(LightKind::Spot { cutoff_deg: 0.001, exponent: 1e4 }, DVec3::ONE, Attenuation::NONE, down(0.0));
    builder.light(
        LightKind::Spot { cutoff_deg: 120.0, exponent: 3.0 },
        DVec3::splat(0.3),
        Attenuation::NONE,
        down(1.0),
    );
    builder.top_down_camera(10.0, 6.0);
    let view = builder.view(false);
    let (image, _) = assert_gpu_matches_reference(&mut gpu, "degenerate", &view, 128, 128);
    assert_eq!(image.non_finite_count(), 0);
}
