//! What a frame skips, and that skipping changes nothing it must not: uploads follow change
//! detection, objects out of view cost no draw, light budgets keep the 1-step bound, and
//! pipeline variants are built once.

use std::collections::HashSet;

use crate::common::{assert_gpu_matches_reference, gpu};
use bevy_ecs::prelude::*;
use glam::DVec3;
use lantern::bench::grid_scene;
use lantern::render::gpu_data::GpuObject;
use lantern::render::headless::HeadlessRenderer;
use lantern::render::phong::SlotsSeen;
use lantern::render::settings::{RenderSettings, ShadingModel};
use lantern::scene::render_sync::DrawSlots;
use lantern::scene::view::{DrawShading, SceneView, ViewOptions, find_camera};
use lantern::scene::{EntityId, MeshComponent, Scene, Transform};

/// Prepares one frame from the scene's draw slots, as the editor does, and returns the stats.
fn frame(gpu: &mut HeadlessRenderer, scene: &mut Scene, seen: &mut SlotsSeen) -> lantern::render::PrepareStats {
    scene.update();
    let camera = find_camera(scene, None).unwrap();
    let slots = scene.world.resource::<DrawSlots>();
    let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
    gpu.pass_mut().prepare_slots(&device, &queue, slots, seen, &camera, 16.0 / 9.0, true);
    gpu.draw_prepared(160, 90, DVec3::ZERO, false).unwrap();
    gpu.pass_mut().stats
}

#[test]
fn uploads_follow_change_detection() {
    let Some(mut gpu) = gpu() else { return };
    let mut scene = grid_scene(400, 8, 16);
    let mut generation = SlotsSeen::default();
    // A second consumer of the same slots (the editor's redraw check) does not take the changes
    // from the renderer.
    let other = scene.world.resource::<DrawSlots>().cursor();
    let first = frame(&mut gpu, &mut scene, &mut generation);
    assert!(first.bytes_uploaded > 400 * size_of::<GpuObject>() as u64, "{first:?}");
    for _ in 0..3 {
        assert_eq!(frame(&mut gpu, &mut scene, &mut generation).bytes_uploaded, 0, "a static scene uploads nothing");
    }
    // One object moves a little (staying in view): exactly its slot is written.
    let world = &mut scene.world;
    let mut query = world.query_filtered::<(&EntityId, &mut Transform), With<MeshComponent>>();
    let (_, mut transform) = query.iter_mut(world).find(|(id, _)| id.0 == 20).unwrap();
    transform.translation.y += 0.01;
    let moved = frame(&mut gpu, &mut scene, &mut generation);
    assert_eq!(moved.bytes_uploaded, size_of::<GpuObject>() as u64, "{moved:?}");
    assert_eq!(moved.slots_uploaded, 1);
    let slots = scene.world.resource::<DrawSlots>();
    assert!(slots.changed_since(Some(other)), "the other consumer still sees the changes");
    assert_eq!(frame(&mut gpu, &mut scene, &mut generation).bytes_uploaded, 0);
}

#[test]
fn objects_out_of_view_cost_no_draw_and_change_no_pixel() {
    let Some(mut gpu) = gpu() else { return };
    let mut scene = grid_scene(900, 8, 16);
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    let culled = gpu.render(&view, 320, 180).unwrap();
    let stats = gpu.stats();
    assert!(stats.culled_objects > 50, "the corner camera sees part of the grid: {stats:?}");
    // At most one draw per distinct (mesh, pipeline) among the visible objects; here the
    // pipeline follows the mesh's face mode and the material's specular and texture.
    let kinds: HashSet<(String, bool)> = view
        .draws
        .iter()
        .map(|d| {
            let specular = matches!(d.shading, DrawShading::Phong { specular, .. } if specular.max_element() > 0.0);
            (format!("{:?}", d.mesh), specular)
        })
        .collect();
    assert!(stats.draw_calls as usize <= kinds.len(), "{} draws for {} kinds", stats.draw_calls, kinds.len());

    let mut all =
        HeadlessRenderer::with_settings(RenderSettings { frustum_culling: false, ..RenderSettings::default() })
            .unwrap();
    let everything = all.render(&view, 320, 180).unwrap();
    assert_eq!(all.stats().culled_objects, 0);
    assert_eq!(culled.pixels, everything.pixels, "culling changes no pixel");
    assert_gpu_matches_reference(&mut gpu, "grid-culled", &view, 320, 180);
}

#[test]
fn light_budgets_skip_lights_and_keep_the_one_step_bound() {
    let Some(mut gpu) = gpu() else { return };
    // Half the 63 lamps are spots lighting small pools; the others fall off with distance.
    let mut scene = grid_scene(100, 64, 16);
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    assert_gpu_matches_reference(&mut gpu, "grid-64-lights", &view, 320, 180);

    // Counted without frustum culling, over every lit object.
    let lit = view.draws.iter().filter(|d| matches!(d.shading, DrawShading::Phong { .. })).count() as u64;
    let every = lit * view.lights.len() as u64;
    let evaluations = |scale: f64| {
        let settings = RenderSettings { light_range_scale: scale, frustum_culling: false, ..RenderSettings::default() };
        let mut renderer = HeadlessRenderer::with_settings(settings).unwrap();
        let image = renderer.render(&view, 320, 180).unwrap();
        (renderer.stats().light_evaluations, image)
    };
    let (default, _) = evaluations(1.0);
    assert!(default * 10 < every * 6, "spots' cones and the budget skip over 40%: {default} of {every}");
    // A larger budget skips more, and the measured error grows: docs/performance.md.
    let (larger, _) = evaluations(4096.0);
    assert!(larger < default, "{larger} vs {default}");
}

#[test]
fn pipeline_variants_are_built_once() {
    let Some(mut gpu) = gpu() else { return };
    let mut scene = grid_scene(50, 8, 16);
    let mut generation = SlotsSeen::default();
    let first = frame(&mut gpu, &mut scene, &mut generation);
    // Cubes and spheres, with and without specular, and the unlit light meshes.
    assert!(first.pipelines >= 3, "{first:?}");
    for _ in 0..3 {
        assert_eq!(frame(&mut gpu, &mut scene, &mut generation).pipelines, first.pipelines);
    }
}

#[test]
fn per_vertex_shading_is_a_coarser_image_of_the_same_scene() {
    let Some(mut gpu) = gpu() else { return };
    let mut scene = grid_scene(16, 8, 16);
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    let phong = gpu.render(&view, 160, 90).unwrap();
    let mut gouraud = HeadlessRenderer::with_settings(RenderSettings {
        shading: ShadingModel::PerVertex,
        ..RenderSettings::default()
    })
    .unwrap();
    let coarse = gouraud.render(&view, 160, 90).unwrap();
    assert_eq!(coarse.non_finite_count(), 0);
    let (a, b) = (phong.to_srgb8(), coarse.to_srgb8());
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing > 100, "Gouraud differs where highlights and falloff are interpolated: {differing}");
    let close = a.pixels().zip(b.pixels()).filter(|(p, q)| (0..3).all(|c| p.0[c].abs_diff(q.0[c]) <= 40)).count();
    assert!(close * 10 > 9 * 160 * 90, "but it is the same picture: {close} pixels within 40 steps");
}

#[test]
fn msaa_blends_edges_and_leaves_interiors_alone() {
    let Some(mut gpu) = gpu() else { return };
    let file = lantern::scene::SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    let single = gpu.render(&view, 320, 180).unwrap().to_srgb8();
    let mut msaa = HeadlessRenderer::with_settings(RenderSettings { samples: 4, ..RenderSettings::default() }).unwrap();
    let image = msaa.render(&view, 320, 180).unwrap();
    assert_eq!(image.non_finite_count(), 0);
    let multi = image.to_srgb8();
    let within = |steps: u8| {
        single.pixels().zip(multi.pixels()).filter(|(a, b)| (0..3).all(|c| a.0[c].abs_diff(b.0[c]) <= steps)).count()
    };
    let total = 320 * 180;
    assert!(within(1) * 100 > total * 95, "interiors agree: {} of {total}", within(1));
    assert!(within(1) < total, "edges are blended");
}

/// An undo changes what its step changed and nothing else: one object's slot is uploaded, and
/// a hundred edits, undos and redos build no pipeline.
#[test]
fn undo_uploads_one_slot_and_edits_build_no_pipeline() {
    use lantern::editor::document::{Document, Edit, Property};
    let Some(mut gpu) = gpu() else { return };
    let scene = grid_scene(400, 8, 16);
    let mut scene = scene;
    let file = lantern::scene::SceneFile::from_scene(&mut scene);
    let mut doc = Document::from_file(&file, None, lantern::scene::model::LoadContext::new("."));
    let mut seen = SlotsSeen::default();
    let first = frame(&mut gpu, doc.scene_for_queries(), &mut seen);
    assert!(first.slots_uploaded >= 400, "{first:?}");
    let moved = |doc: &Document, dy: f64| {
        let entity = doc.entity(20).unwrap();
        let mut t = *doc.world().get::<Transform>(entity).unwrap();
        t.translation.y += dy;
        Edit::Set { id: 20, value: Property::Transform(t) }
    };
    doc.apply(moved(&doc, 0.01)).unwrap();
    assert_eq!(frame(&mut gpu, doc.scene_for_queries(), &mut seen).slots_uploaded, 1, "the move");
    assert!(doc.undo());
    let undone = frame(&mut gpu, doc.scene_for_queries(), &mut seen);
    assert_eq!(undone.slots_uploaded, 1, "the undo uploads the moved object only: {undone:?}");
    assert_eq!(undone.bytes_uploaded, size_of::<GpuObject>() as u64);
    let pipelines = undone.pipelines;
    for i in 0..34 {
        doc.apply(moved(&doc, 0.001 * f64::from(i + 1))).unwrap();
        assert!(doc.undo());
        assert!(doc.redo());
        frame(&mut gpu, doc.scene_for_queries(), &mut seen);
    }
    assert_eq!(frame(&mut gpu, doc.scene_for_queries(), &mut seen).pipelines, pipelines, "102 edits, undos and redos");
    // A delete and its undo of a tenth of the scene write exactly those slots.
    let ids: Vec<u64> = (40..80).collect();
    doc.apply(Edit::Delete(ids.clone())).unwrap();
    assert_eq!(frame(&mut gpu, doc.scene_for_queries(), &mut seen).slots_uploaded, 0, "freed slots are not drawn");
    assert!(doc.undo());
    assert_eq!(frame(&mut gpu, doc.scene_for_queries(), &mut seen).slots_uploaded as usize, ids.len());
}

fn shadow_renderer(technique: lantern::scene::ShadowTechnique) -> Option<HeadlessRenderer> {
    crate::common::gpu()?;
    let shadows = lantern::scene::ShadowSettings { technique, ..Default::default() };
    Some(
        HeadlessRenderer::with_settings(RenderSettings { shadows: Some(shadows), ..RenderSettings::default() })
            .unwrap(),
    )
}

/// Moves mesh entity `id` by `offset`.
fn nudge(scene: &mut Scene, id: u64, offset: DVec3) {
    let world = &mut scene.world;
    let mut query = world.query_filtered::<(&EntityId, &mut Transform), With<MeshComponent>>();
    let (_, mut transform) = query.iter_mut(world).find(|(e, _)| e.0 == id).unwrap();
    transform.translation += offset;
}

#[test]
fn exact_shadows_upload_nothing_for_a_static_scene_and_little_for_a_move() {
    let Some(mut gpu) = shadow_renderer(lantern::scene::ShadowTechnique::Exact) else { return };
    let mut scene = lantern::bench::shadowed_grid_scene(400, 8, 16, true);
    let mut seen = SlotsSeen::default();
    let first = frame(&mut gpu, &mut scene, &mut seen);
    let built = gpu.pass_mut().shadow_stats();
    assert!(built.casters >= 400, "{built:?}");
    assert!(first.shadow_bytes_uploaded > built.blas_bytes, "{first:?}");
    for _ in 0..3 {
        let stats = frame(&mut gpu, &mut scene, &mut seen);
        assert_eq!(stats.shadow_bytes_uploaded, 0, "a static scene uploads no BVH");
        assert_eq!(stats.bytes_uploaded, 0);
    }
    assert_eq!(gpu.pass_mut().shadow_stats().tlas_builds, built.tlas_builds, "nor builds one");
    // One object moves a little: its entry and the boxes above it, not the whole structure.
    nudge(&mut scene, 20, DVec3::new(0.0, 0.01, 0.0));
    let moved = frame(&mut gpu, &mut scene, &mut seen);
    let tlas_bytes = first.shadow_bytes_uploaded - built.blas_bytes;
    assert!(moved.shadow_bytes_uploaded > 0, "the move reaches the BVH");
    assert!(moved.shadow_bytes_uploaded * 10 < tlas_bytes, "{} of {tlas_bytes} bytes", moved.shadow_bytes_uploaded);
    assert_eq!(frame(&mut gpu, &mut scene, &mut seen).shadow_bytes_uploaded, 0);
}

#[test]
fn without_a_shadowed_light_shadows_cost_nothing() {
    for technique in [lantern::scene::ShadowTechnique::Exact, lantern::scene::ShadowTechnique::Maps] {
        let Some(mut gpu) = shadow_renderer(technique) else { return };
        let mut scene = grid_scene(400, 8, 16);
        let mut seen = SlotsSeen::default();
        for _ in 0..2 {
            let stats = frame(&mut gpu, &mut scene, &mut seen);
            assert_eq!((stats.shadow_bytes_uploaded, stats.shadow_passes), (0, 0), "{technique:?}");
        }
        let built = gpu.pass_mut().shadow_stats();
        assert_eq!((built.casters, built.blas_bytes, built.tlas_builds), (0, 0, 0), "{technique:?}: nothing built");
        assert_eq!(gpu.pass_mut().shadow_map_stats().passes_total, 0, "{technique:?}: no map drawn");
    }
}

#[test]
fn shadow_maps_are_drawn_again_only_where_something_changed() {
    let Some(mut gpu) = shadow_renderer(lantern::scene::ShadowTechnique::Maps) else { return };
    let mut scene = lantern::bench::shadowed_grid_scene(400, 8, 16, true);
    let mut seen = SlotsSeen::default();
    let first = frame(&mut gpu, &mut scene, &mut seen);
    let views = gpu.pass_mut().shadow_map_stats().views;
    assert!(views >= 8, "{views} views");
    assert_eq!(first.shadow_passes, views, "every map is drawn once");
    for _ in 0..3 {
        assert_eq!(frame(&mut gpu, &mut scene, &mut seen).shadow_passes, 0, "a static scene draws no shadow pass");
    }
    // A caster moves: only the views that see it (before or after) are drawn again.
    nudge(&mut scene, 20, DVec3::new(0.0, 0.01, 0.0));
    let moved = frame(&mut gpu, &mut scene, &mut seen);
    assert!(moved.shadow_passes > 0 && moved.shadow_passes < views, "{} of {views} views", moved.shadow_passes);
    assert!(gpu.pass_mut().shadow_map_stats().casters_drawn < moved.shadow_passes * 400, "casters are culled per view");
    assert_eq!(frame(&mut gpu, &mut scene, &mut seen).shadow_passes, 0);
}

#[test]
fn switching_one_light_s_shadows_off_keeps_the_others() {
    // The incremental path (the editor's) after a light edit draws what a fresh render draws.
    let Some(mut gpu) = gpu() else { return };
    let file = lantern::scene::SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    let mut seen = SlotsSeen::default();
    frame(&mut gpu, &mut scene, &mut seen);
    let world = &mut scene.world;
    let mut lights = world.query::<(&lantern::scene::components::Name, &mut lantern::scene::Light)>();
    for (name, mut light) in lights.iter_mut(world) {
        if name.0 == "Lamp" {
            light.shadows = false;
        }
    }
    scene.update();
    let camera = find_camera(&mut scene, None).unwrap();
    let slots = scene.world.resource::<DrawSlots>();
    let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
    gpu.pass_mut().prepare_slots(&device, &queue, slots, &mut seen, &camera, 160.0 / 90.0, true);
    let incremental = gpu.draw_prepared(160, 90, scene.settings().background_rgb(), true).unwrap().unwrap();
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    let fresh = HeadlessRenderer::new().unwrap().render(&view, 160, 90).unwrap();
    assert_eq!(view.lights.iter().filter(|l| l.shadows).count(), 2);
    assert!(incremental.pixels == fresh.pixels, "the edited scene draws as a fresh render of it");
}

/// The viewport's coarse meshes (previews whose geometry does not fit the frame budget): a big
/// mesh gets one, a coarse frame draws a fraction of its triangles and still shows the object
/// where it is, and the next full frame is the full picture again, bit for bit.
#[test]
fn coarse_previews_draw_fewer_triangles_and_leave_the_full_picture_intact() {
    use lantern::render::overlay::Lines;
    use lantern::render::viewport::{ViewportFrame, ViewportRenderer, read_back_rgba8};
    use lantern::scene::mesh_ref::Shape;
    use lantern::scene::{Attenuation, LightKind, Projection};

    let Some(gpu) = gpu() else { return };
    let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
    let mut builder = crate::common::Builder::new();
    // 128 segments: 128 x 64 quads, over 16,000 triangles (coarse versions start above 4,096).
    let sphere = Shape::Sphere { segments: 128 };
    builder.mesh(sphere, Transform::default(), crate::common::diffuse(0.8));
    builder.light(
        LightKind::Directional,
        DVec3::ONE,
        Attenuation::default(),
        Transform { rotation: crate::common::facing(DVec3::new(-0.3, -0.5, -1.0)), ..Transform::default() },
    );
    builder.camera(
        Projection::Perspective { fov_y_deg: 35.0, near: 0.1 },
        Transform {
            translation: DVec3::new(0.0, 0.0, 2.5),
            rotation: crate::common::facing(DVec3::NEG_Z),
            scale: DVec3::ONE,
        },
    );
    let mut scene = builder.scene;
    scene.update();
    let camera = find_camera(&mut scene, None).unwrap();
    let shadows = scene.settings().shadows;
    let slots = scene.world.resource::<DrawSlots>();
    let lines = Lines::default();
    let mut renderer = ViewportRenderer::new(&device, &queue);
    let mut draw = |coarse: bool| {
        let frame = ViewportFrame {
            camera: &camera,
            size: (160, 160),
            background: DVec3::ZERO,
            lines: &lines,
            show_light_meshes: false,
            shadows,
            frame_shadows: !coarse,
            frame_coarse: coarse,
        };
        renderer.render(&device, &queue, slots, &frame);
        let picture = read_back_rgba8(&device, &queue, renderer.texture().unwrap()).unwrap();
        (renderer.stats.triangles, renderer.coarse_in_view(), picture)
    };
    let (full_triangles, coarse_in_view, full) = draw(false);
    assert!(full_triangles > 16_000, "{full_triangles}");
    assert!(coarse_in_view, "the sphere is big enough for a coarse version");
    let (coarse_triangles, _, coarse) = draw(true);
    assert!(coarse_triangles * 4 <= full_triangles, "{coarse_triangles} of {full_triangles}");
    assert!(coarse_triangles >= 256, "{coarse_triangles}");
    // The same object where it was: lit pixels agree but for the silhouette's and shading's
    // small changes.
    let lit = |p: &image::Rgba<u8>| p.0[..3].iter().any(|&c| c > 8);
    let (full_lit, coarse_lit) = (full.pixels().filter(|p| lit(p)).count(), coarse.pixels().filter(|p| lit(p)).count());
    assert!(full_lit > 5_000, "{full_lit}");
    assert!(full_lit.abs_diff(coarse_lit) * 20 < full_lit, "{coarse_lit} lit pixels against {full_lit}");
    assert_ne!(full.as_raw(), coarse.as_raw(), "the coarse frame drew other triangles");
    let (again_triangles, _, again) = draw(false);
    assert_eq!(again_triangles, full_triangles);
    assert_eq!(again.as_raw(), full.as_raw(), "the full picture after a coarse one is the full picture");
}

/// The benchmark's naive baseline skips nothing, through pipelines and buffers of its own:
/// every frame writes every object and draws each with a call of its own, none culled.
#[test]
fn the_naive_baseline_writes_and_draws_every_object_every_frame() {
    let Some(mut gpu) = gpu() else { return };
    let mut scene = grid_scene(64, 2, 8);
    let draws = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap().draws.len();
    let stats = lantern::bench::measure_naive(&mut gpu, &mut scene, 0.0, 1).unwrap().stats;
    assert_eq!(stats.draw_calls as usize, draws, "{stats:?}");
    assert_eq!(stats.slots_uploaded as usize, draws, "{stats:?}");
    assert_eq!(stats.culled_objects, 0, "{stats:?}");
    assert!(stats.bytes_uploaded >= (draws * size_of::<GpuObject>()) as u64, "{stats:?}");
}

#[test]
fn the_exact_shadows_counters_see_the_rays_traced_and_skipped() {
    // `lantern bench shadows --counters` on a small grid: every shaded pixel counted, some rays
    // traced and some left out by the skip rule, at most one candidate per light and pixel, and
    // every traced ray starts at the top level's root.
    if gpu().is_none() {
        return;
    }
    let c = lantern::bench::shadow_counters::measure(100, 8).unwrap();
    assert!(c.pixels > 10_000, "{c:?}");
    assert!(c.traced > 0 && c.skipped > 0 && c.blocked > 0 && c.blocked <= c.traced, "{c:?}");
    assert!(c.traced + c.skipped <= 8 * c.pixels, "{c:?}");
    assert!(c.tlas_nodes >= c.traced && c.blas_nodes > 0, "{c:?}");
}
