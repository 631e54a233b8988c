//! Shadow maps patched in their damaged regions (`src/render/shadow_cache.rs`) against maps
//! drawn again whole: the same texels bit for bit and the same image, for a fraction of the
//! casters drawn.

use bevy_ecs::prelude::*;
use glam::DVec3;
use lantern::render::headless::HeadlessRenderer;
use lantern::render::phong::SlotsSeen;
use lantern::render::settings::RenderSettings;
use lantern::render::shadow_maps::MapStats;
use lantern::scene::render_sync::DrawSlots;
use lantern::scene::view::find_camera;
use lantern::scene::{EntityId, MeshComponent, Scene, ShadowSettings, ShadowTechnique, Transform};

const SIZE: (u32, u32) = (192, 108);

fn maps_renderer(whole: bool) -> Option<HeadlessRenderer> {
    crate::common::gpu()?;
    let shadows = ShadowSettings { technique: ShadowTechnique::Maps, map_size: 512, pcf: 3 };
    let mut gpu =
        HeadlessRenderer::with_settings(RenderSettings { shadows: Some(shadows), ..RenderSettings::default() })
            .unwrap();
    gpu.pass_mut().redraw_shadow_maps_whole(whole);
    Some(gpu)
}

/// Prepares and draws one frame from the scene's draw slots (as the editor does); returns the
/// image's pixels and what the maps did.
fn frame(gpu: &mut HeadlessRenderer, scene: &mut Scene, seen: &mut SlotsSeen) -> (Vec<f32>, MapStats) {
    scene.update();
    let camera = find_camera(scene, None).unwrap();
    let slots = scene.world.resource::<DrawSlots>();
    let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
    gpu.pass_mut().prepare_slots(&device, &queue, slots, seen, &camera, f64::from(SIZE.0) / f64::from(SIZE.1), true);
    let image = gpu.draw_prepared(SIZE.0, SIZE.1, scene.settings().background_rgb(), true).unwrap().unwrap();
    (image.pixels.iter().flatten().copied().collect(), gpu.pass_mut().shadow_map_stats())
}

fn map_bits(gpu: &mut HeadlessRenderer) -> Vec<Vec<u32>> {
    let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
    let texels = gpu.pass_mut().shadow_map_texels(&device, &queue);
    texels.iter().map(|layer| layer.iter().map(|t| t.to_bits()).collect()).collect()
}

/// Moves mesh entity `id` by `offset`.
fn nudge(scene: &mut Scene, id: u64, offset: DVec3) {
    let world = &mut scene.world;
    let mut query = world.query_filtered::<(&EntityId, &mut Transform), With<MeshComponent>>();
    if let Some((_, mut transform)) = query.iter_mut(world).find(|(e, _)| e.0 == id) {
        transform.translation += offset;
    }
}

/// Frame `frame`'s motion: one object dragged every frame, a few others moved once (as the
/// benchmark's 1%), and one thrown across the grid.
fn motion(scene: &mut Scene, frame: u64) {
    nudge(scene, 20, DVec3::new(0.11, 0.02 * (frame as f64).sin(), 0.07));
    for k in 0..4 {
        nudge(scene, 40 + frame * 13 + k * 97, DVec3::new(0.0, 0.05, 0.0));
    }
    if frame == 3 {
        nudge(scene, 150, DVec3::new(9.0, 0.3, -6.0));
    }
}

#[test]
fn patched_shadow_maps_are_bit_for_bit_maps_drawn_again_whole() {
    let (Some(mut patched), Some(mut whole)) = (maps_renderer(false), maps_renderer(true)) else { return };
    let mut scene_patched = lantern::bench::shadowed_grid_scene(400, 8, 16, true);
    let mut scene_whole = lantern::bench::shadowed_grid_scene(400, 8, 16, true);
    let (mut seen_patched, mut seen_whole) = (SlotsSeen::default(), SlotsSeen::default());
    let (mut drawn_patched, mut drawn_whole, mut patched_views) = (0, 0, 0);
    for frame_index in 0..8 {
        if frame_index > 0 {
            motion(&mut scene_patched, frame_index);
            motion(&mut scene_whole, frame_index);
        }
        let (image_patched, stats_patched) = frame(&mut patched, &mut scene_patched, &mut seen_patched);
        let (image_whole, stats_whole) = frame(&mut whole, &mut scene_whole, &mut seen_whole);
        assert_eq!(stats_patched.passes, stats_whole.passes, "frame {frame_index}: the same views are drawn");
        let (bits_patched, bits_whole) = (map_bits(&mut patched), map_bits(&mut whole));
        assert_eq!(bits_patched.len(), bits_whole.len());
        for (layer, (a, b)) in bits_patched.iter().zip(&bits_whole).enumerate() {
            let differing = a.iter().zip(b).filter(|(a, b)| a != b).count();
            assert_eq!(differing, 0, "frame {frame_index}, layer {layer}: {differing} texels differ");
        }
        assert!(image_patched == image_whole, "frame {frame_index}: the images differ");
        if frame_index > 0 {
            assert_eq!(stats_whole.whole, stats_whole.passes, "the whole redraw draws whole");
            drawn_patched += stats_patched.casters_drawn;
            drawn_whole += stats_whole.casters_drawn;
            patched_views += stats_patched.passes - stats_patched.whole;
        }
    }
    assert!(patched_views > 0, "some views were patched, not drawn whole");
    assert!(drawn_patched * 4 < drawn_whole, "{drawn_patched} casters drawn against {drawn_whole}");
}

#[test]
fn a_dragged_caster_draws_only_the_casters_near_it() {
    let Some(mut gpu) = maps_renderer(false) else { return };
    let mut scene = lantern::bench::shadowed_grid_scene(400, 8, 16, true);
    let mut seen = SlotsSeen::default();
    let (_, first) = frame(&mut gpu, &mut scene, &mut seen);
    assert_eq!(first.whole, first.passes, "the first frame draws every map whole");
    for step in 0..5 {
        nudge(&mut scene, 20, DVec3::new(0.05, 0.0, 0.03));
        let (_, stats) = frame(&mut gpu, &mut scene, &mut seen);
        assert!(stats.passes > 0, "the views that see it are patched");
        assert_eq!(stats.whole, 0, "step {step}: no view is drawn whole");
        // The dragged caster, its neighbours and the ground in each view that sees it: a tenth
        // of the 400 casters a view drawn whole would take at most.
        assert!(stats.casters_drawn <= stats.passes * 40, "step {step}: {stats:?}");
    }
}
