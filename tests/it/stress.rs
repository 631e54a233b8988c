//! Numerical stability at the edges: extreme and degenerate scales, scenes far from the origin,
//! extreme light and camera parameters, hostile geometry, and random scenes. Every render is
//! checked for NaN/Inf pixels and against the f64 reference (the 1-step bound of
//! `lantern::accuracy`). `docs/robustness.md` lists the grid and what it found.

use crate::common::{Builder, Checked, artifact_dir, check_against_reference, facing, gpu};
use glam::{DMat3, DQuat, DVec3, Mat3, Vec3};
use lantern::accuracy::Comparison;
use lantern::image_io::LinearImage;
use lantern::render::headless::HeadlessRenderer;
use lantern::scene::mesh_ref::Shape;
use lantern::scene::view::{SceneView, ViewOptions, normal_matrix};
use lantern::scene::{Attenuation, LightKind, PhongMaterial, Projection, SceneFile, Transform};
use lantern::shading::linear_to_srgb8;

const SIZE: u32 = 48;

/// Renders on the GPU and the reference, asserts no NaN or Inf pixel in either and the 1-step
/// bound; returns the comparison.
fn check(gpu: &mut HeadlessRenderer, name: &str, view: &SceneView, width: u32, height: u32) -> Comparison {
    check_drawing(gpu, name, view, (width, height), 0.05)
}

/// [`check`], with at least `min_drawn` of the pixels showing something other than the background
/// (a render of nothing would pass trivially).
fn check_drawing(
    gpu: &mut HeadlessRenderer,
    name: &str,
    view: &SceneView,
    (width, height): (u32, u32),
    min_drawn: f64,
) -> Comparison {
    let Checked { image, comparison, .. } =
        check_against_reference(gpu, &format!("stress-{name}"), view, width, height);
    if std::env::var_os("LANTERN_SAVE_IMAGES").is_some() {
        image.save(&artifact_dir().join(format!("stress-{name}.png"))).unwrap();
    }
    let background = linear_to_srgb8(view.background.x);
    let drawn = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .filter(|&(x, y)| linear_to_srgb8(f64::from(image.pixel(x, y)[0])).abs_diff(background) > 1)
        .count();
    assert!(drawn as f64 >= min_drawn * f64::from(width * height), "{name}: only {drawn} pixels show anything");
    println!(
        "stress {name}: max {} steps, PSNR {:.1} dB, {drawn} pixels drawn",
        comparison.max_error(),
        comparison.psnr_db()
    );
    comparison
}

fn shiny() -> PhongMaterial {
    PhongMaterial {
        ambient: DVec3::new(0.05, 0.04, 0.03),
        diffuse: DVec3::new(0.6, 0.5, 0.4),
        specular: DVec3::splat(0.4),
        shininess: 32.0,
        ..PhongMaterial::default()
    }
}

/// A turned sphere scaled by `scale`, with a directional and a point light and a camera that
/// frames it; lengths follow `size`, the object's middle extent (so a needle or a ribbon
/// crosses the frame rather than shrinking to a pixel).
fn scaled_sphere(scale: DVec3) -> Builder {
    let mut b = Builder::new();
    let mut extents = scale.abs().to_array();
    extents.sort_by(f64::total_cmp);
    let size = extents[1].max(extents[2] * 1e-3);
    let rotation = DQuat::from_euler(glam::EulerRot::YXZ, 0.5, 0.3, 0.2);
    b.mesh(Shape::Sphere { segments: 24 }, Transform { translation: DVec3::ZERO, rotation, scale }, shiny());
    b.light(
        LightKind::Directional,
        DVec3::splat(0.6),
        Attenuation::NONE,
        Transform { rotation: facing(DVec3::new(-1.0, -2.0, -1.5)), ..Transform::IDENTITY },
    );
    b.light(
        LightKind::Point,
        DVec3::splat(0.5),
        Attenuation::NONE,
        Transform::from_translation(DVec3::new(2.0, 3.0, 4.0) * size),
    );
    let eye = DVec3::new(0.3, 0.4, 1.0).normalize() * 2.2 * size;
    b.camera(
        Projection::Perspective { fov_y_deg: 40.0, near: 0.05 * size },
        Transform { translation: eye, rotation: facing(-eye), scale: DVec3::ONE },
    );
    b
}

const SCALES: [(&str, DVec3); 11] = [
    ("degenerate-y0", DVec3::new(1.0, 0.0, 1.0)),
    ("uniform-1e-6", DVec3::splat(1e-6)),
    ("uniform-1e-3", DVec3::splat(1e-3)),
    ("uniform-1", DVec3::ONE),
    ("uniform-1e3", DVec3::splat(1e3)),
    ("uniform-1e6", DVec3::splat(1e6)),
    ("ratio-1e6-xy", DVec3::new(1e3, 1e-3, 1.0)),
    ("ratio-1e6-x", DVec3::new(1.0, 1e-6, 1.0)),
    ("ratio-1e3", DVec3::new(1.0, 30.0, 1e3)),
    ("mirrored-x", DVec3::new(-1.0, 1.0, 1.0)),
    ("mirrored-all", DVec3::new(-1.0, -2.0, -0.5)),
];

#[test]
fn extreme_and_degenerate_scales_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    for (name, scale) in SCALES {
        let mut b = scaled_sphere(scale);
        let view = b.view(true);
        check(&mut gpu, &format!("scale-{name}"), &view, SIZE, SIZE);
    }
}

/// The angle between two directions, in radians (0 for two zero vectors).
fn angle(a: DVec3, b: DVec3) -> f64 {
    if a == DVec3::ZERO && b == DVec3::ZERO {
        return 0.0;
    }
    // atan2 of |a x b| and a.b: exact near 0, where acos of the dot product is not.
    let (a, b) = (a.normalize(), b.normalize());
    a.cross(b).length().atan2(a.dot(b))
}

#[test]
fn normals_stay_within_1e_5_rad_of_the_f64_normal() {
    let normals = [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(0.3, -0.8, 0.52),
        DVec3::new(-0.7, 0.1, 0.7),
    ];
    let rotation = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::YXZ, 0.5, 0.3, 0.2));
    for (name, scale) in SCALES {
        let m = rotation * DMat3::from_diagonal(scale);
        let n_matrix = normal_matrix(m);
        let exact = (m.determinant() != 0.0).then(|| m.inverse().transpose());
        for n in normals {
            let ours = n_matrix * n;
            // What the GPU does: the matrix and the normal in f32, then normalise.
            let gpu = (n_matrix.as_mat3() * n.as_vec3()).normalize_or_zero().as_dvec3();
            match exact {
                Some(exact) => {
                    let want = exact * n;
                    assert!(angle(ours, want) < 1e-12, "{name}: the f64 normal matrix is off for {n}");
                    assert!(angle(gpu, want) < 1e-5, "{name}: the f32 normal is {} rad off for {n}", angle(gpu, want));
                    // The orientation is kept on mirrored transforms (the normal still points out).
                    assert!(ours.dot(want) > 0.0, "{name}: flipped");
                }
                // The documented fallback: a singular transform has no normal matrix, only the
                // cofactor direction of its flat plane, and the GPU sees that same direction.
                None => assert!(angle(gpu, ours) < 1e-5, "{name}: fallback differs on the GPU"),
            }
        }
    }
    // A singular matrix of rank 1 (a line) has no normal at all: zero, and shading is ambient.
    let line = DMat3::from_diagonal(DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(normal_matrix(line), DMat3::ZERO);
    assert_eq!((Mat3::ZERO * Vec3::X).normalize_or_zero(), Vec3::ZERO);
}

/// The default scene with every root moved by `offset` (the camera too).
fn default_view_at(offset: DVec3) -> SceneView {
    let file = SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    let mut roots =
        scene.world.query_filtered::<&mut Transform, bevy_ecs::query::Without<bevy_ecs::hierarchy::ChildOf>>();
    for mut transform in roots.iter_mut(&mut scene.world) {
        transform.translation += offset;
    }
    SceneView::extract(&mut scene, &ViewOptions::default()).unwrap()
}

/// The largest 8-bit sRGB difference between two images of the same size.
fn max_step(a: &LinearImage, b: &LinearImage) -> u8 {
    let mut worst = 0;
    for y in 0..a.height {
        for x in 0..a.width {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            for c in 0..3 {
                let d = linear_to_srgb8(f64::from(p[c])).abs_diff(linear_to_srgb8(f64::from(q[c])));
                worst = worst.max(d);
            }
        }
    }
    worst
}

#[test]
fn far_from_the_origin_the_image_stays_within_1_step_of_the_untranslated_one() {
    let Some(mut gpu) = gpu() else { return };
    let (w, h) = (160, 90);
    let home = gpu.render(&default_view_at(DVec3::ZERO), w, h).unwrap();
    for offset in [1e3, 1e5, 1e6, 1e7] {
        let view = default_view_at(DVec3::new(offset, -0.37 * offset, 0.81 * offset));
        let image = gpu.render(&view, w, h).unwrap();
        assert_eq!(image.non_finite_count(), 0);
        let step = max_step(&home, &image);
        println!("offset {offset:e}: max {step} steps from the untranslated render");
        assert!(step <= 1, "at {offset:e} the image is {step} steps from the untranslated one");
        check(&mut gpu, &format!("far-{offset:e}"), &view, w, h);
    }
    // Beyond: where f64 itself runs out. The scene's positions are f64, and the camera is
    // subtracted before anything becomes f32, so the image only degrades once the spacing of
    // f64 at the offset (2^-52 of it) nears the scene's detail; docs/robustness.md has the figures.
    for offset in [1e9, 1e12, 1e13, 1e14, 1e15] {
        let view = default_view_at(DVec3::new(offset, -0.37 * offset, 0.81 * offset));
        let image = gpu.render(&view, w, h).unwrap();
        assert_eq!(image.non_finite_count(), 0, "no NaN even at {offset:e}");
        println!(
            "offset {offset:e}: max {} steps from the untranslated render (measured, not bounded)",
            max_step(&home, &image)
        );
    }
}

/// A large plane and a sphere under one light, with no camera yet.
fn plane_and_sphere(
    kind: LightKind,
    color: DVec3,
    attenuation: Attenuation,
    light: Transform,
    material: PhongMaterial,
) -> Builder {
    let mut b = Builder::new();
    b.mesh(Shape::Plane, Transform { scale: DVec3::splat(20.0), ..Transform::IDENTITY }, material.clone());
    b.mesh(Shape::Sphere { segments: 24 }, Transform::from_translation(DVec3::new(1.0, 0.5, 0.5)), material);
    b.light(kind, color, attenuation, light);
    b
}

/// The scene seen from above and in front.
fn with_front_camera(mut b: Builder) -> Builder {
    b.camera(
        Projection::Perspective { fov_y_deg: 50.0, near: 0.1 },
        Transform {
            translation: DVec3::new(0.0, 4.0, 4.0),
            rotation: facing(DVec3::new(0.0, -1.0, -1.0)),
            scale: DVec3::ONE,
        },
    );
    b
}

fn spot_down(cutoff_deg: f64, exponent: f64) -> (LightKind, Transform) {
    (
        LightKind::Spot { cutoff_deg, exponent },
        Transform { translation: DVec3::new(0.0, 2.0, 0.0), rotation: facing(DVec3::NEG_Y), scale: DVec3::ONE },
    )
}

#[test]
fn extreme_light_parameters_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    let above = Transform::from_translation(DVec3::new(-0.5, 2.0, 0.5));
    let falloff = Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 };
    for shininess in [0.0, 1e-4, 1.0, 128.0, 1e4, 1e6] {
        let material = PhongMaterial { shininess, ..shiny() };
        let mut b = with_front_camera(plane_and_sphere(LightKind::Point, DVec3::ONE, falloff, above, material));
        check(&mut gpu, &format!("shininess-{shininess:e}"), &b.view(true), SIZE, SIZE);
    }
    // A light on the surface and 1e-6 above it: the attenuation denominator is floored
    // (docs/lighting.md), so the point under it is white, never NaN.
    for height in [0.0, 1e-6] {
        let at = Transform::from_translation(DVec3::new(0.0, height, 0.0));
        let mut b = with_front_camera(plane_and_sphere(
            LightKind::Point,
            DVec3::splat(0.5),
            Attenuation { constant: 0.0, linear: 0.0, quadratic: 1.0 },
            at,
            shiny(),
        ));
        check(&mut gpu, &format!("touching-{height:e}"), &b.view(true), SIZE, SIZE);
    }
    for cutoff in [0.0, 0.5, 89.9, 90.0, 179.9, 180.0] {
        for exponent in [0.0, 1.0, 1e4] {
            let (kind, at) = spot_down(cutoff, exponent);
            let mut b = with_front_camera(plane_and_sphere(kind, DVec3::ONE, falloff, at, shiny()));
            check(&mut gpu, &format!("spot-{cutoff}-{exponent:e}"), &b.view(true), SIZE, SIZE);
        }
    }
    // Colours of 0 and 1e6: black adds nothing; 1e6 saturates to white (clamped at encoding).
    for color in [0.0, 1e6] {
        let mut b = with_front_camera(plane_and_sphere(LightKind::Point, DVec3::splat(color), falloff, above, shiny()));
        let view = b.view(true);
        check(&mut gpu, &format!("color-{color:e}"), &view, SIZE, SIZE);
        let image = gpu.render(&view, SIZE, SIZE).unwrap();
        let centre = image.pixel(SIZE / 2, SIZE / 2);
        let expected = if color == 0.0 { 0 } else { 255 };
        assert_eq!(linear_to_srgb8(f64::from(centre[0])), expected, "colour {color}");
    }
}

#[test]
fn all_zero_attenuation_and_a_zero_cutoff_are_refused_in_files() {
    let zero = r"(format_version: 1, entities: [(id: 1, light: Some(Point(color: (1, 1, 1),
        attenuation: (constant: 0.0, linear: 0.0, quadratic: 0.0))))])";
    let message = SceneFile::from_ron_str(zero, "zero.lantern.ron").unwrap_err().to_string();
    assert!(message.contains("zero.lantern.ron") && message.contains("infinitely bright"), "{message}");
    let cutoff = r"(format_version: 1, entities: [(id: 1, light: Some(Spot(color: (1, 1, 1),
        cutoff_deg: 0.0, exponent: 1.0)))])";
    let message = SceneFile::from_ron_str(cutoff, "cutoff.lantern.ron").unwrap_err().to_string();
    assert!(message.contains("cutoff.lantern.ron") && message.contains("[1e-15, 180]"), "{message}");
}

/// An OBJ file under `dir`, imported and framed as `lantern render MODEL` does.
fn model_view(dir: &std::path::Path, name: &str, text: &str) -> (SceneView, Vec<String>) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let mut scene = lantern::cli::model_scene(&path, true).unwrap();
    let warnings = scene.warnings().to_vec();
    (SceneView::extract(&mut scene, &ViewOptions::default()).unwrap(), warnings)
}

#[test]
fn hostile_geometry_renders_without_nan() {
    let Some(mut gpu) = gpu() else { return };
    let dir = crate::common::Scratch::new("stress");
    let quad = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n";
    let cases = [
        // Zero-area triangles (repeated and collinear corners) next to a real one.
        ("zero-area.obj", format!("{quad}v 0 0 0\nf 1 2 3\nf 1 1 1\nf 1 2 2\nf 1 5 3\n")),
        // Zero-length and non-finite normals in the file.
        (
            "bad-normals.obj",
            format!("{quad}vn 0 0 0\nvn nan 1 0\nvn inf 0 0\nvn 0 1 0\nf 1//1 2//2 3//3\nf 1//4 3//4 4//1\n"),
        ),
        // Coincident vertices: a triangle whose corners are distinct indices at one point.
        ("coincident.obj", format!("{quad}v 0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 0 0.5\nf 1 2 3\nf 1 3 4\nf 5 6 7\n")),
        // Vertices at 1e9 beside an ordinary triangle.
        ("far-vertices.obj", format!("{quad}v 1e9 0 0\nv 1e9 1e9 0\nf 1 2 3\nf 1 3 4\nf 2 5 6\n")),
    ];
    for (name, text) in cases {
        let (view, warnings) = model_view(&dir, name, &text);
        println!("{name}: warnings {warnings:?}");
        if name == "bad-normals.obj" {
            assert!(
                warnings.iter().any(|w| w.contains("4 face corners have zero-length or non-finite normals")),
                "{warnings:?}"
            );
        }
        check(&mut gpu, name, &view, SIZE, SIZE);
    }
}

#[test]
fn extreme_cameras_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    let scene = |projection: Projection, eye: DVec3| {
        let mut b = plane_and_sphere(
            LightKind::Directional,
            DVec3::splat(0.8),
            Attenuation::NONE,
            Transform { rotation: facing(DVec3::new(-0.3, -1.0, -0.2)), ..Transform::IDENTITY },
            shiny(),
        );
        b.camera(
            projection,
            Transform { translation: eye, rotation: facing(DVec3::new(0.0, 0.5, 0.5) - eye), scale: DVec3::ONE },
        );
        b
    };
    let eye = DVec3::new(0.0, 3.0, 4.0);
    for near in [1e-6, 1e-3, 1.0] {
        let mut b = scene(Projection::Perspective { fov_y_deg: 50.0, near }, eye);
        check(&mut gpu, &format!("near-{near:e}"), &b.view(true), SIZE, SIZE);
    }
    // Orthographic near/far ratio 1e9: depth precision across the whole range.
    let mut b = scene(Projection::Orthographic { height: 8.0, near: 1e-3, far: 1e6 }, eye);
    check(&mut gpu, "ortho-near-far-1e9", &b.view(true), SIZE, SIZE);
    for fov in [0.01, 1.0, 179.0, 179.9] {
        let mut b = scene(Projection::Perspective { fov_y_deg: fov, near: 0.01 }, eye);
        check(&mut gpu, &format!("fov-{fov}"), &b.view(true), SIZE, SIZE);
    }
}

mod random {
    use proptest::prelude::*;

    use super::*;

    fn vec3(range: std::ops::Range<f64>) -> impl Strategy<Value = DVec3> {
        (range.clone(), range.clone(), range).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    fn transform() -> impl Strategy<Value = Transform> {
        (vec3(-2.0..2.0), vec3(-3.2..3.2), vec3(0.05..3.0), any::<[bool; 3]>()).prop_map(|(t, euler, s, flip)| {
            let sign = |f: bool| if f { -1.0 } else { 1.0 };
            Transform {
                translation: t,
                rotation: DQuat::from_euler(glam::EulerRot::YXZ, euler.x, euler.y, euler.z),
                scale: s * DVec3::new(sign(flip[0]), sign(flip[1]), sign(flip[2])),
            }
        })
    }

    fn material() -> impl Strategy<Value = PhongMaterial> {
        (vec3(0.0..0.3), vec3(0.0..1.0), vec3(0.0..1.0), 0.0..200.0f64).prop_map(|(a, d, s, p)| PhongMaterial {
            ambient: a,
            diffuse: d,
            specular: s,
            shininess: p,
            ..PhongMaterial::default()
        })
    }

    fn light() -> impl Strategy<Value = (LightKind, DVec3, Attenuation, DVec3)> {
        (0..3u8, vec3(0.0..1.5), 0.2..2.0f64, 0.0..0.5f64, 0.0..0.3f64, 1.0..170.0f64, 0.0..50.0f64, vec3(-4.0..4.0))
            .prop_map(|(kind, color, c, l, q, cutoff, exponent, at)| {
                let kind = match kind {
                    0 => LightKind::Directional,
                    1 => LightKind::Point,
                    _ => LightKind::Spot { cutoff_deg: cutoff, exponent },
                };
                (kind, color, Attenuation { constant: c, linear: l, quadratic: q }, at)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        #[test]
        fn random_scenes_match_the_reference(
            objects in proptest::collection::vec((0..4u8, transform(), material()), 1..4),
            lights in proptest::collection::vec(light(), 1..4),
        ) {
            let Some(mut gpu) = gpu() else { return Ok(()) };
            let mut b = Builder::new();
            // A floor under the random objects, so every image shows something: it glows a
            // little, since a random light may miss it (one below it, or one aimed along it).
            let floor = PhongMaterial { emissive: DVec3::splat(0.08), ..shiny() };
            b.mesh(Shape::Plane, Transform { translation: DVec3::new(0.0, -2.0, 0.0), rotation: DQuat::IDENTITY, scale: DVec3::splat(30.0) }, floor);
            for (shape, t, m) in objects {
                let shape = match shape {
                    0 => Shape::Cube,
                    1 => Shape::Sphere { segments: 16 },
                    2 => Shape::Cylinder { segments: 16 },
                    _ => Shape::Cone { segments: 16 },
                };
                b.mesh(shape, t, m);
            }
            for (kind, color, attenuation, at) in lights {
                let rotation = facing(-at + DVec3::new(0.1, 0.0, 0.0));
                b.light(kind, color, attenuation, Transform { translation: at, rotation, scale: DVec3::ONE });
            }
            let eye = DVec3::new(3.0, 4.0, 7.0);
            b.camera(Projection::Perspective { fov_y_deg: 55.0, near: 0.1 }, Transform { translation: eye, rotation: facing(-eye), scale: DVec3::ONE });
            check_drawing(&mut gpu, "random", &b.view(true), (32, 32), 0.05);
        }
    }
}

/// Turns every light of `view` to shadows on.
fn shadows_on(mut view: SceneView) -> SceneView {
    for light in &mut view.lights {
        light.shadows = true;
    }
    view
}

/// A ground plane, a sphere, a cube resting on the ground and a thin board above it, lit by a
/// directional, a point and a spot light with shadows on, all lengths times `scale` and moved by
/// `offset`; the camera frames it from above and in front.
fn shadowed_scene(scale: f64, offset: DVec3) -> SceneView {
    let mut b = Builder::new();
    let at = |p: DVec3| offset + p * scale;
    let placed = |p: DVec3, s: DVec3| Transform { translation: at(p), scale: s * scale, ..Transform::IDENTITY };
    b.mesh(Shape::Plane, placed(DVec3::ZERO, DVec3::splat(12.0)), shiny());
    b.mesh(Shape::Sphere { segments: 24 }, placed(DVec3::new(0.8, 0.6, 0.0), DVec3::ONE), shiny());
    // Touching the ground (coplanar bottom face) and a thin board (1e-3 thick) above it.
    b.mesh(Shape::Cube, placed(DVec3::new(-1.0, 0.4, 0.3), DVec3::splat(0.8)), shiny());
    b.mesh(Shape::Cube, placed(DVec3::new(-0.4, 1.6, -0.6), DVec3::new(1.2, 1e-3, 0.5)), shiny());
    let sun = Transform { rotation: facing(DVec3::new(-0.5, -1.0, -0.3)), ..Transform::IDENTITY };
    b.light(
        LightKind::Directional,
        DVec3::splat(0.5),
        Attenuation::NONE,
        Transform { translation: at(DVec3::Y), ..sun },
    );
    b.light(
        LightKind::Point,
        DVec3::splat(0.5),
        Attenuation::NONE,
        Transform::from_translation(at(DVec3::new(1.5, 2.5, 1.0))),
    );
    let (spot, mut spot_at) = spot_down(35.0, 2.0);
    spot_at.translation = at(DVec3::new(-0.6, 3.0, 0.4));
    b.light(spot, DVec3::splat(0.6), Attenuation::NONE, spot_at);
    let eye = DVec3::new(0.0, 3.5, 4.5);
    b.camera(
        Projection::Perspective { fov_y_deg: 50.0, near: 0.05 * scale },
        Transform { translation: at(eye), rotation: facing(-eye), scale: DVec3::ONE },
    );
    shadows_on(b.view(true))
}

#[test]
fn exact_shadows_hold_at_extreme_scales_and_far_from_the_origin() {
    let Some(mut gpu) = gpu() else { return };
    for scale in [1e-3, 1.0, 1e4] {
        let view = shadowed_scene(scale, DVec3::ZERO);
        let comparison = check(&mut gpu, &format!("shadows-scale-{scale:e}"), &view, 96, 64);
        assert!(comparison.passes_one_step_bound());
    }
    let far = DVec3::new(1e7, -0.37e7, 0.81e7);
    check(&mut gpu, "shadows-far-1e7", &shadowed_scene(1.0, far), 96, 64);
    check(&mut gpu, "shadows-default-far-1e7", &shadows_on(default_view_at(far)), 96, 64);
}

#[test]
fn grazing_light_gives_no_shadow_acne() {
    // A plane alone under lights a fraction of a degree above its horizon: with shadows on it
    // must look exactly as with them off, in both renderers (nothing casts onto it but itself).
    let Some(mut gpu) = gpu() else { return };
    for (elevation_deg, scale) in [(1.0_f64, 1.0), (0.1, 1.0), (0.5, 1e-3), (0.5, 1e4)] {
        let direction = DVec3::new(1.0, -elevation_deg.to_radians().tan(), 0.3);
        let mut b = Builder::new();
        b.mesh(Shape::Plane, Transform { scale: DVec3::splat(20.0 * scale), ..Transform::IDENTITY }, shiny());
        let sun = Transform { rotation: facing(direction), ..Transform::IDENTITY };
        b.light(LightKind::Directional, DVec3::ONE, Attenuation::NONE, sun);
        let point = Transform::from_translation(DVec3::new(0.0, 0.01, 0.0) * scale);
        b.light(LightKind::Point, DVec3::splat(0.5), Attenuation::NONE, point);
        b.camera(
            Projection::Perspective { fov_y_deg: 50.0, near: 0.1 * scale },
            Transform {
                translation: DVec3::new(0.0, 4.0, 4.0) * scale,
                rotation: facing(DVec3::new(0.0, -1.0, -1.0)),
                scale: DVec3::ONE,
            },
        );
        let unshadowed = b.view(true);
        let shadowed = shadows_on(unshadowed.clone());
        let name = format!("acne-{elevation_deg}deg-{scale:e}");
        let plain = gpu.render(&unshadowed, 64, 48).unwrap();
        let with_shadows = gpu.render(&shadowed, 64, 48).unwrap();
        assert_eq!(max_step(&plain, &with_shadows), 0, "{name}: the GPU's plane shadows itself");
        let (a, b) = (lantern::reference::render(&unshadowed, 64, 48), lantern::reference::render(&shadowed, 64, 48));
        assert_eq!(a.linear, b.linear, "{name}: the reference's plane shadows itself");
        check(&mut gpu, &name, &shadowed, 64, 48);
    }
}

#[test]
fn a_light_inside_a_closed_mesh_lights_nothing_outside() {
    let Some(mut gpu) = gpu() else { return };
    let light = Transform::from_translation(DVec3::new(1.0, 0.5, 0.5));
    let b = plane_and_sphere(LightKind::Point, DVec3::ONE, Attenuation::NONE, light, shiny());
    let view = shadows_on(with_front_camera(b).view(true));
    let reference = lantern::reference::render(&view, 64, 48);
    // Every surface seen from outside gets the light's ambient term only.
    let ambient = shiny().ambient;
    for (c, hit) in reference.linear.iter().zip(&reference.hits) {
        if hit.draw != lantern::reference::BACKGROUND {
            assert!(c.abs_diff_eq(ambient, 1e-12), "{c} is lit; expected only the ambient {ambient}");
        }
    }
    check_drawing(&mut gpu, "light-inside-sphere", &view, (64, 48), 0.0);
}

#[test]
fn shadow_maps_stay_finite_at_the_edges_and_their_error_is_reported() {
    // Shadow maps are approximate: no bound is asserted, only no NaN and a figure per case
    // (docs/robustness.md lists them).
    if gpu().is_none() {
        return;
    }
    let maps =
        lantern::scene::ShadowSettings { technique: lantern::scene::ShadowTechnique::Maps, ..Default::default() };
    let far = DVec3::new(1e7, -0.37e7, 0.81e7);
    let cases = [
        ("scale-1e-3", shadowed_scene(1e-3, DVec3::ZERO)),
        ("scale-1", shadowed_scene(1.0, DVec3::ZERO)),
        ("scale-1e4", shadowed_scene(1e4, DVec3::ZERO)),
        ("far-1e7", shadowed_scene(1.0, far)),
        ("default-far-1e7", shadows_on(default_view_at(far))),
    ];
    for (name, view) in cases {
        for pcf in [1, 3, 5] {
            let settings = lantern::scene::ShadowSettings { pcf, ..maps };
            let mut gpu = HeadlessRenderer::with_settings(lantern::render::settings::RenderSettings {
                shadows: Some(settings),
                ..Default::default()
            })
            .unwrap();
            let image = gpu.render(&view, 96, 64).unwrap();
            assert_eq!(image.non_finite_count(), 0, "{name}: NaN with shadow maps");
            let tracer = lantern::reference::Tracer::new(&view, 96, 64);
            let comparison = Comparison::new(&image, &tracer.render(), &tracer);
            println!(
                "shadow maps {name}, PCF {pcf}: max {} steps, mean {:.3}, within 1 step: {}",
                comparison.max_error(),
                comparison.mean_error(),
                comparison.passes_one_step_bound()
            );
        }
    }
}

/// A case the random scenes found: a cone flattened by a scale of (2.08, -0.67, -1.31), lit from
/// the side. Its side triangles each have their own apex vertex, so along the edge two of them
/// share the normal jumps by about 7 degrees; pixel (12, 12)'s centre lies on that line, and the
/// rasteriser lit it from one triangle and the ray from the other: 7 steps apart, on a pixel the
/// comparison took for interior (the crease was under 20 degrees). The comparison now treats a
/// line between smooth patches as an edge (`reference::smooth_patches`).
#[test]
#[expect(clippy::unreadable_literal, reason = "the values proptest printed, to the last digit")]
fn a_pixel_on_a_jump_of_the_normal_field_is_an_edge() {
    let Some(mut gpu) = gpu() else { return };
    let mut b = Builder::new();
    let floor = PhongMaterial { emissive: DVec3::splat(0.08), ..shiny() };
    let ground =
        Transform { translation: DVec3::new(0.0, -2.0, 0.0), rotation: DQuat::IDENTITY, scale: DVec3::splat(30.0) };
    b.mesh(Shape::Plane, ground, floor);
    let cone = Transform {
        translation: DVec3::new(0.06021292872179958, 1.9845420587372915, 1.7798497603066037),
        rotation: DQuat::from_xyzw(0.9574594422926361, 0.13219741899680176, 0.05856924143110599, -0.24972965929869662),
        scale: DVec3::new(2.077538502844665, -0.6694193562395961, -1.3146002401807548),
    };
    let green = PhongMaterial { diffuse: DVec3::new(0.0, 0.468782941286668, 0.0), ..PhongMaterial::default() };
    b.mesh(Shape::Cone { segments: 16 }, cone, green);
    let at = DVec3::new(3.63393580492064, 0.0, 3.874171706482216);
    let light = Transform { translation: at, rotation: facing(-at + DVec3::new(0.1, 0.0, 0.0)), scale: DVec3::ONE };
    let attenuation = Attenuation { constant: 0.2, linear: 0.0, quadratic: 0.0 };
    b.light(LightKind::Directional, DVec3::new(0.0, 1.0971663594264616, 0.0), attenuation, light);
    let eye = DVec3::new(3.0, 4.0, 7.0);
    let camera = Transform { translation: eye, rotation: facing(-eye), scale: DVec3::ONE };
    b.camera(Projection::Perspective { fov_y_deg: 55.0, near: 0.1 }, camera);
    let comparison = check_drawing(&mut gpu, "normal-jump", &b.view(true), (32, 32), 0.05);
    assert!(comparison.edge[12 * 32 + 12], "the pixel on the jump is an edge pixel");
    let edges = comparison.edge.iter().filter(|&&e| e).count();
    assert!(edges < 32 * 32 * 15 / 100, "{edges} of 1024 pixels are edges: the rule marks only the lines");
}
