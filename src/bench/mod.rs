//! `lantern bench`: frame cost against scene size, the incremental renderer against a naive
//! one, and run time against error for each quality setting. `docs/performance.md` is its output.

pub mod naive;
pub mod shadow_counters;

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};

use crate::accuracy::Comparison;
use crate::assets::library::MeshKey;
use crate::render::PrepareStats;
use crate::render::RenderError;
use crate::render::headless::HeadlessRenderer;
use crate::render::settings::{RenderSettings, ShadingModel};
use crate::scene::components::{
    Attenuation, Camera, EntityId, GlobalTransform, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection,
    Transform,
};
use crate::scene::mesh_ref::{MeshRef, Shading, Shape};
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::{SceneView, ViewOptions, find_camera};
use crate::scene::{Scene, SceneFile, ShadowSettings, ShadowTechnique};

/// Image size of every benchmark frame.
pub const WIDTH: u32 = 640;
pub const HEIGHT: u32 = 360;

/// A grid of `objects` cubes and spheres on a ground plane, lit by one directional light and
/// `lights - 1` point and spot lights spread over the grid, seen from one corner so that part of the
/// grid is out of view.
pub fn grid_scene(objects: usize, lights: usize, sphere_segments: u32) -> Scene {
    shadowed_grid_scene(objects, lights, sphere_segments, false)
}

/// [`grid_scene`] with every light's shadows on or off.
pub fn shadowed_grid_scene(objects: usize, lights: usize, sphere_segments: u32, shadows: bool) -> Scene {
    let mut scene = Scene::new();
    let side = (objects as f64).sqrt().ceil().max(1.0);
    let spacing = 1.5;
    let extent = side * spacing;
    let mut id = 1;
    let mut spawn = |scene: &mut Scene, bundle: (Name, Transform)| {
        let entity = scene.world.spawn((EntityId(id), bundle.0, bundle.1, GlobalTransform::default())).id();
        id += 1;
        entity
    };
    let camera_at = DVec3::new(-4.0, extent * 0.35 + 4.0, -4.0);
    let target = DVec3::new(extent * 0.45, 0.0, extent * 0.45);
    let camera = spawn(
        &mut scene,
        (
            Name("Camera".into()),
            Transform {
                translation: camera_at,
                rotation: DQuat::from_rotation_arc(DVec3::NEG_Z, (target - camera_at).normalize()),
                scale: DVec3::ONE,
            },
        ),
    );
    scene
        .world
        .entity_mut(camera)
        .insert(Camera { projection: Projection::Perspective { fov_y_deg: 50.0, near: 0.1 } });
    let ground = spawn(
        &mut scene,
        (
            Name("Ground".into()),
            Transform {
                translation: DVec3::new(extent / 2.0, 0.0, extent / 2.0),
                rotation: DQuat::IDENTITY,
                scale: DVec3::new(extent + 4.0, 1.0, extent + 4.0),
            },
        ),
    );
    scene.world.entity_mut(ground).insert((
        MeshComponent(MeshKey::Ref(MeshRef::Primitive { shape: Shape::Plane, shading: Shading::Smooth })),
        PhongMaterial { specular: DVec3::ZERO, diffuse: DVec3::splat(0.5), ..PhongMaterial::default() },
    ));
    for i in 0..objects {
        let (x, z) = ((i as f64 % side) * spacing, (i as f64 / side).floor() * spacing);
        let entity = spawn(
            &mut scene,
            (
                Name(format!("Object {i}")),
                Transform {
                    translation: DVec3::new(x + 0.75, 0.5, z + 0.75),
                    rotation: DQuat::from_rotation_y(i as f64 * 0.7),
                    scale: DVec3::splat(0.8),
                },
            ),
        );
        let shape = if i % 2 == 0 { Shape::Cube } else { Shape::Sphere { segments: sphere_segments } };
        let hue = DVec3::new(0.3 + 0.6 * ((i * 7) % 10) as f64 / 10.0, 0.5, 0.3 + 0.6 * ((i * 3) % 10) as f64 / 10.0);
        let specular = if i % 3 == 0 { DVec3::ZERO } else { DVec3::splat(0.3) };
        scene.world.entity_mut(entity).insert((
            MeshComponent(MeshKey::Ref(MeshRef::Primitive { shape, shading: Shading::Smooth })),
            PhongMaterial {
                ambient: hue * 0.1,
                diffuse: hue * 0.8,
                specular,
                shininess: 24.0,
                ..PhongMaterial::default()
            },
        ));
    }
    add_grid_lights(&mut scene, &mut spawn, lights, extent, shadows);
    scene.update();
    scene
}

/// One directional light and `lights - 1` point lights spread over a grid `extent` wide.
fn add_grid_lights(
    scene: &mut Scene,
    spawn: &mut impl FnMut(&mut Scene, (Name, Transform)) -> Entity,
    lights: usize,
    extent: f64,
    shadows: bool,
) {
    let sun = spawn(
        scene,
        (
            Name("Sun".into()),
            Transform {
                translation: DVec3::new(extent / 2.0, 6.0, extent / 2.0),
                rotation: DQuat::from_rotation_arc(DVec3::NEG_Z, DVec3::new(0.3, -1.0, 0.4).normalize()),
                scale: DVec3::ONE,
            },
        ),
    );
    scene.world.entity_mut(sun).insert(Light {
        kind: LightKind::Directional,
        color: DVec3::splat(0.35),
        intensity: 1.0,
        attenuation: Attenuation::NONE,
        shadows,
        muted: false,
    });
    let lamps = lights.saturating_sub(1);
    let lamp_side = (lamps as f64).sqrt().ceil().max(1.0);
    for k in 0..lamps {
        let (u, v) = ((k as f64 % lamp_side + 0.5) / lamp_side, ((k as f64 / lamp_side).floor() + 0.5) / lamp_side);
        // Every other lamp is a spot pointing down: stage lighting, each lighting a small pool.
        let spot = k % 2 == 0;
        let lamp = spawn(
            scene,
            (
                Name(format!("Lamp {k}")),
                Transform {
                    translation: DVec3::new(u * extent, if spot { 2.5 } else { 1.6 }, v * extent),
                    rotation: if spot { DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2) } else { DQuat::IDENTITY },
                    scale: DVec3::ONE,
                },
            ),
        );
        let color = DVec3::new(0.9, 0.6 + 0.3 * (k % 2) as f64, 0.4 + 0.5 * (k % 3) as f64 / 2.0);
        scene.world.entity_mut(lamp).insert(Light {
            kind: if spot { LightKind::Spot { cutoff_deg: 30.0, exponent: 4.0 } } else { LightKind::Point },
            color,
            intensity: 1.0,
            attenuation: Attenuation { constant: 1.0, linear: 0.7, quadratic: 1.8 },
            shadows,
            muted: false,
        });
    }
}

/// Moves `fraction` of the objects a little (frame `frame` of a steady animation).
fn move_objects(scene: &mut Scene, fraction: f64, frame: usize) {
    if fraction <= 0.0 {
        return;
    }
    let world = &mut scene.world;
    let mut query = world.query_filtered::<(&EntityId, &mut Transform), With<MeshComponent>>();
    let count = query.iter(world).count();
    let step = ((1.0 / fraction).round() as usize).max(1);
    for (id, mut transform) in query.iter_mut(world) {
        if (id.0 as usize + frame).is_multiple_of(step) && count > 1 {
            transform.translation.y = 0.5 + 0.1 * ((frame as f64) * 0.5 + id.0 as f64).sin();
        }
    }
}

/// Medians of one configuration.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameFigures {
    pub cpu_prepare: Duration,
    /// GPU time of the frame's passes from timestamp queries, or the wall time where the adapter
    /// has none (see [`FrameFigures::timestamps`]).
    pub gpu_frame: Duration,
    /// Wall time around submit and wait.
    pub wall_frame: Duration,
    /// Whether `gpu_frame` came from timestamp queries.
    pub timestamps: bool,
    pub stats: PrepareStats,
    /// Shadow map views rendered, casters drawn into them, and shadow BVH bytes uploaded, per
    /// measured frame (means).
    pub shadow_passes: f64,
    pub shadow_casters: f64,
    pub shadow_bytes: f64,
}

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort_unstable();
    samples.get(samples.len() / 2).copied().unwrap_or_default()
}

/// Times `frames` frames (after 3 warm-up frames) of `prepare` (the CPU preparation) and of
/// drawing what it prepared (timestamps around the passes where the adapter has them, and the
/// wall time of submit and wait), moving `moving` of the objects before each.
fn measure(
    gpu: &mut HeadlessRenderer,
    scene: &mut Scene,
    moving: f64,
    frames: usize,
    mut prepare: impl FnMut(&mut HeadlessRenderer, &mut Scene) -> Result<(), RenderError>,
) -> Result<FrameFigures, RenderError> {
    let (mut cpu, mut gpu_times, mut walls, mut stats) = (Vec::new(), Vec::new(), Vec::new(), PrepareStats::default());
    let (mut shadow_passes, mut shadow_casters, mut shadow_bytes) = (0u64, 0u64, 0u64);
    let background = scene.settings().background_rgb();
    let timestamps = gpu.time_gpu();
    for frame in 0..frames + 3 {
        move_objects(scene, moving, frame);
        let start = Instant::now();
        prepare(gpu, scene)?;
        let prepared = start.elapsed();
        let start = Instant::now();
        gpu.draw_prepared(WIDTH, HEIGHT, background, false)?;
        let wall = start.elapsed();
        if frame >= 3 {
            cpu.push(prepared);
            walls.push(wall);
            gpu_times.push(gpu.last_gpu_time.unwrap_or(wall));
            stats = gpu.pass_mut().stats;
            shadow_passes += u64::from(stats.shadow_passes);
            shadow_casters += u64::from(gpu.pass_mut().shadow_map_stats().casters_drawn);
            shadow_bytes += stats.shadow_bytes_uploaded;
        }
    }
    let n = frames.max(1) as f64;
    Ok(FrameFigures {
        cpu_prepare: median(cpu),
        gpu_frame: median(gpu_times),
        wall_frame: median(walls),
        timestamps,
        stats,
        shadow_passes: shadow_passes as f64 / n,
        shadow_casters: shadow_casters as f64 / n,
        shadow_bytes: shadow_bytes as f64 / n,
    })
}

const ASPECT: f64 = WIDTH as f64 / HEIGHT as f64;

/// Frames of the incremental renderer: the scene update (propagation, draw slots) and the
/// pass's prepare from the slots change detection marked.
pub fn measure_incremental(
    gpu: &mut HeadlessRenderer,
    scene: &mut Scene,
    moving: f64,
    frames: usize,
) -> Result<FrameFigures, RenderError> {
    let camera = find_camera(scene, None).map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut seen = crate::render::phong::SlotsSeen::default();
    measure(gpu, scene, moving, frames, |gpu, scene| {
        scene.update();
        let slots = scene.world.resource::<DrawSlots>();
        let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
        gpu.pass_mut().prepare_slots(&device, &queue, slots, &mut seen, &camera, ASPECT, true);
        Ok(())
    })
}

/// Frames of the naive baseline ([`naive::NaivePass`]): a full extraction of the scene and one
/// write and one draw per object, every frame.
pub fn measure_naive(
    gpu: &mut HeadlessRenderer,
    scene: &mut Scene,
    moving: f64,
    frames: usize,
) -> Result<FrameFigures, RenderError> {
    let mut naive = naive::NaivePass::new(&gpu.context.device, crate::render::headless::COLOR_FORMAT);
    let (mut cpu, mut gpu_times, mut walls) = (Vec::new(), Vec::new(), Vec::new());
    let background = scene.settings().background_rgb();
    let timestamps = gpu.time_gpu();
    for frame in 0..frames + 3 {
        move_objects(scene, moving, frame);
        let start = Instant::now();
        let view =
            SceneView::extract(scene, &ViewOptions::default()).map_err(|e| RenderError::Readback(e.to_string()))?;
        naive.prepare(&gpu.context.device, &gpu.context.queue, &view, ASPECT);
        let prepared = start.elapsed();
        let start = Instant::now();
        gpu.draw_other(WIDTH, HEIGHT, background, &|pass| naive.draw(pass))?;
        let wall = start.elapsed();
        if frame >= 3 {
            cpu.push(prepared);
            walls.push(wall);
            gpu_times.push(gpu.last_gpu_time.unwrap_or(wall));
        }
    }
    Ok(FrameFigures {
        cpu_prepare: median(cpu),
        gpu_frame: median(gpu_times),
        wall_frame: median(walls),
        timestamps,
        stats: naive.stats,
        shadow_passes: 0.0,
        shadow_casters: 0.0,
        shadow_bytes: 0.0,
    })
}

fn ms(d: Duration) -> String {
    format!("{:.3}", d.as_secs_f64() * 1e3)
}

/// The shadow techniques the benchmarks compare.
fn shadow_techniques() -> Vec<(&'static str, Option<ShadowSettings>)> {
    let maps = ShadowSettings { technique: ShadowTechnique::Maps, ..ShadowSettings::default() };
    vec![("none", None), ("maps 2048, PCF 3x3", Some(maps)), ("exact", Some(ShadowSettings::default()))]
}

/// Frame cost with shadows on the grid of `objects` x `lights`, static and with 1% of the
/// objects moving: no shadows, shadow maps and exact shadows, side by side in one run.
pub fn shadow_frames(objects: usize, lights: usize, frames: usize) -> Result<String, RenderError> {
    let mut report = String::new();
    let _ = writeln!(
        report,
        "| objects | lights | motion | shadows | CPU prepare (ms) | GPU time (ms) | x unshadowed | frame wall (ms) | shadow passes per frame | map casters drawn per frame | shadow BVH bytes per frame |"
    );
    let _ = writeln!(report, "|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for (motion, fraction) in [("static", 0.0), ("1% moving", 0.01)] {
        let mut unshadowed = None;
        for (name, shadows) in shadow_techniques() {
            let mut scene = shadowed_grid_scene(objects, lights, 16, shadows.is_some());
            let mut gpu = HeadlessRenderer::with_settings(RenderSettings { shadows, ..RenderSettings::default() })?;
            let figures = measure_incremental(&mut gpu, &mut scene, fraction, frames)?;
            let gpu_ms = figures.gpu_frame.as_secs_f64();
            let base = *unshadowed.get_or_insert(gpu_ms);
            let _ = writeln!(
                report,
                "| {objects} | {lights} | {motion} | {name} | {} | {} | {:.2}x | {} | {:.2} | {:.1} | {:.0} |",
                ms(figures.cpu_prepare),
                ms(figures.gpu_frame),
                gpu_ms / base.max(1e-9),
                ms(figures.wall_frame),
                figures.shadow_passes,
                figures.shadow_casters,
                figures.shadow_bytes,
            );
            eprintln!("bench: shadows {name}, {motion}: done");
        }
    }
    let _ = writeln!(report, "\nExact shadows' counters (one static frame, `SHADOW_COUNTERS`):\n");
    report.push_str(&shadow_counters::table(&[objects], lights)?);
    Ok(report)
}

/// Relative difference in frame time below which two settings count as equally fast.
pub const TIME_NOISE: f64 = 0.05;

/// One quality setting's measurement against the reference.
#[derive(Clone, Debug)]
pub struct QualityPoint {
    pub scene: &'static str,
    pub setting: String,
    pub gpu_frame: Duration,
    pub max_error: u8,
    pub mean_error: f64,
    pub within_bound: bool,
    pub is_default: bool,
    pub pareto: bool,
}

/// The quality settings measured: shading model, MSAA, the light budget, sphere tessellation
/// and, where the scene has shadows, the shadow technique, map size and filter.
fn quality_settings(shadows: bool) -> Vec<(String, RenderSettings, u32, bool)> {
    let base = RenderSettings::default();
    let label = if shadows {
        "default (per fragment, budget 1, 64 segments, exact shadows)"
    } else {
        "default (per fragment, budget 1, 64 segments)"
    };
    let mut out = vec![(label.to_owned(), base, 64, true)];
    if shadows {
        for map_size in [512, 1024, 2048, 4096] {
            for pcf in ShadowSettings::PCF_WIDTHS {
                let shadows = ShadowSettings { technique: ShadowTechnique::Maps, map_size, pcf };
                let filter = if pcf == 1 { "PCF off".to_owned() } else { format!("PCF {pcf}x{pcf}") };
                out.push((
                    format!("shadow maps {map_size}, {filter}"),
                    RenderSettings { shadows: Some(shadows), ..base },
                    64,
                    false,
                ));
            }
        }
    }
    out.push(("per vertex (Gouraud)".into(), RenderSettings { shading: ShadingModel::PerVertex, ..base }, 64, false));
    out.push(("MSAA 4x".into(), RenderSettings { samples: 4, ..base }, 64, false));
    for scale in [0.0, 16.0, 256.0, 4096.0] {
        let label = if scale == 0.0 {
            "budget 0 (skip only lights adding nothing)".to_owned()
        } else {
            format!("light budget x{scale}")
        };
        out.push((label, RenderSettings { light_range_scale: scale, ..base }, 64, false));
    }
    for segments in [8, 16, 32] {
        out.push((format!("{segments} segments"), base, segments, false));
    }
    out
}

/// A scene for the quality measurements, its spheres tessellated with `segments`.
fn quality_scene(name: &str, segments: u32) -> Scene {
    let mut scene = if name == "default" {
        SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "default").map_or_else(|_| Scene::new(), |f| f.to_scene())
    } else {
        grid_scene(36, 64, segments)
    };
    let world = &mut scene.world;
    for mut mesh in world.query::<&mut MeshComponent>().iter_mut(world) {
        if let MeshKey::Ref(MeshRef::Primitive { shape: Shape::Sphere { segments: s }, .. }) = &mut mesh.0 {
            *s = segments;
        }
    }
    scene.update();
    scene
}

/// Run time against error for every quality setting on the default scene and a scene with 64
/// lights. The reference always sees spheres of 256 segments, so tessellation error counts.
pub fn measure_quality(frames: usize) -> Result<Vec<QualityPoint>, RenderError> {
    let (w, h) = (320, 180);
    let mut points = Vec::new();
    for scene_name in ["default", "64 lights"] {
        let mut truth_scene = quality_scene(scene_name, 256);
        let truth = SceneView::extract(&mut truth_scene, &ViewOptions::default())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let tracer = crate::reference::Tracer::new(&truth, w, h);
        let reference = tracer.render();
        // Render and compare every setting, then time them in interleaved rounds, so drift
        // (rayon's threads winding down after the reference, the CPU's clock) falls on all alike.
        let mut runs = Vec::new();
        for (label, settings, segments, is_default) in quality_settings(truth.has_shadows()) {
            let mut scene = quality_scene(scene_name, segments);
            let view = SceneView::extract(&mut scene, &ViewOptions::default())
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            let mut gpu = HeadlessRenderer::with_settings(settings)?;
            gpu.time_gpu();
            let image = gpu.render(&view, w, h)?;
            let comparison = Comparison::new(&image, &reference, &tracer);
            runs.push((label, is_default, gpu, view.background, comparison, Vec::new()));
        }
        for round in 0..frames + 3 {
            // Each round starts one setting further on, so no setting is always timed first.
            let count = runs.len();
            for k in 0..count {
                let (_, _, gpu, background, _, times) = &mut runs[(k + round) % count];
                let start = Instant::now();
                gpu.draw_prepared(w, h, *background, false)?;
                let wall = start.elapsed();
                if round >= 3 {
                    times.push(gpu.last_gpu_time.unwrap_or(wall));
                }
            }
        }
        for (label, is_default, _, _, comparison, times) in runs {
            points.push(QualityPoint {
                scene: if scene_name == "default" { "default" } else { "64 lights" },
                setting: label,
                gpu_frame: median(times),
                max_error: comparison.max_error(),
                mean_error: comparison.mean_error(),
                within_bound: comparison.passes_one_step_bound(),
                is_default,
                pareto: false,
            });
        }
    }
    // Pareto front per scene: no other point is both faster and at least as accurate, or both
    // more accurate and at least as fast. Times within TIME_NOISE of each other count as equal:
    // llvmpipe shares the CPU, and a 3% difference between settings doing the same work is noise.
    let snapshot = points.clone();
    let faster =
        |q: &QualityPoint, p: &QualityPoint| q.gpu_frame.as_secs_f64() < p.gpu_frame.as_secs_f64() * (1.0 - TIME_NOISE);
    let no_slower = |q: &QualityPoint, p: &QualityPoint| !faster(p, q);
    for p in &mut points {
        p.pareto = !snapshot.iter().any(|q| {
            q.scene == p.scene
                && ((faster(q, p) && q.mean_error <= p.mean_error) || (no_slower(q, p) && q.mean_error < p.mean_error))
        });
    }
    Ok(points)
}

/// Runs the benchmarks and returns the report (Markdown).
/// Steps [`run`] reports to its `step` callback: one per grid measurement, the shadow table and
/// the quality table.
pub fn run_steps(quick: bool) -> usize {
    let (objects, lights) = grid_sizes(quick);
    objects.len() * lights.len() * 2 + 2
}

fn grid_sizes(quick: bool) -> (&'static [usize], &'static [usize]) {
    if quick { (&[1, 1000, 10_000], &[1, 8]) } else { (&[1, 1000, 10_000, 100_000], &[1, 8, 64, 256]) }
}

/// Runs every measurement and returns the report; `step` is called with the name of each of
/// [`run_steps`] steps as it starts.
pub fn run(quick: bool, plot: Option<&std::path::Path>, step: &dyn Fn(&str)) -> anyhow::Result<String> {
    let (objects, lights) = grid_sizes(quick);
    let frames = if quick { 8 } else { 20 };
    let mut gpu_probe = HeadlessRenderer::new()?;
    let adapter = gpu_probe.context.describe();
    let gpu_time = if gpu_probe.time_gpu() {
        "GPU time is from timestamp queries around the frame's passes (shadow maps and the main pass); frame wall is the wall time around submit and wait"
    } else {
        "GPU time is wall time around submit and wait (the adapter has no timestamp queries)"
    };
    let mut report = String::new();
    let _ = writeln!(
        report,
        "Machine: {} CPU threads; GPU adapter: {adapter}.",
        std::thread::available_parallelism().map_or(1, usize::from)
    );
    let _ =
        writeln!(report, "Frames: {WIDTH}x{HEIGHT}, medians of {frames} frames after 3 warm-up frames. {gpu_time}.\n");
    let _ = writeln!(
        report,
        "| objects | lights | motion | CPU prepare (ms) | GPU time (ms) | draw calls | visible | bytes uploaded | naive CPU (ms) | naive GPU time (ms) | naive draws | CPU speed-up |"
    );
    let _ = writeln!(report, "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in objects {
        for &l in lights {
            for (motion, fraction) in [("static", 0.0), ("1% moving", 0.01)] {
                step(&format!("{n} objects, {l} lights, {motion}"));
                let mut scene = grid_scene(n, l, 16);
                let mut gpu = HeadlessRenderer::new()?;
                let fast = measure_incremental(&mut gpu, &mut scene, fraction, frames)?;
                let mut scene = grid_scene(n, l, 16);
                let mut naive_gpu = HeadlessRenderer::new()?;
                let naive_frames = if n >= 100_000 { frames.min(5) } else { frames };
                let naive = measure_naive(&mut naive_gpu, &mut scene, fraction, naive_frames)?;
                let ratio = naive.cpu_prepare.as_secs_f64() / fast.cpu_prepare.as_secs_f64().max(1e-9);
                let _ = writeln!(
                    report,
                    "| {n} | {l} | {motion} | {} | {} | {} | {} | {} | {} | {} | {} | {ratio:.1}x |",
                    ms(fast.cpu_prepare),
                    ms(fast.gpu_frame),
                    fast.stats.draw_calls,
                    fast.stats.visible_objects,
                    fast.stats.bytes_uploaded,
                    ms(naive.cpu_prepare),
                    ms(naive.gpu_frame),
                    naive.stats.draw_calls,
                );
            }
        }
    }
    let shadow_objects = if quick { 1000 } else { 10_000 };
    let _ = writeln!(report, "\n### Shadows ({shadow_objects} objects, 8 lights, every light's shadows on)\n");
    step("shadows");
    report.push_str(&shadow_frames(shadow_objects, 8, frames.min(10))?);
    step("run time against error");
    let points = measure_quality(if quick { 5 } else { 15 })?;
    let _ = writeln!(
        report,
        "\n### Run time against error (320x180, against the f64 reference with 256-segment spheres)\n"
    );
    let _ = writeln!(
        report,
        "| scene | setting | GPU time (ms) | max error (steps) | mean error (steps) | within 1 step | Pareto front |"
    );
    let _ = writeln!(report, "|---|---|---:|---:|---:|---|---|");
    for p in &points {
        let _ = writeln!(
            report,
            "| {} | {}{} | {} | {} | {:.4} | {} | {} |",
            p.scene,
            p.setting,
            if p.is_default { " **(default)**" } else { "" },
            ms(p.gpu_frame),
            p.max_error,
            p.mean_error,
            if p.within_bound { "yes" } else { "no" },
            if p.pareto { "yes" } else { "" },
        );
    }
    if let Some(path) = plot {
        crate::plot::pareto(path, &points)?;
        let _ = writeln!(
            report,
            "\n![Run time against error]({})",
            path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        );
    }
    Ok(report)
}

/// A scene of `entities` entities for the editor figures: the benchmark grid (cubes and
/// spheres, 64 lights, a camera and a ground), with a tenth of the objects, at least one,
/// under one group, so there is a large subtree to delete.
pub fn editor_scene(entities: usize) -> (SceneFile, u64, usize) {
    let lights = 64;
    let objects = entities.saturating_sub(lights + 3).max(2);
    let mut scene = grid_scene(objects, lights, 12);
    let group_id = scene.world.query::<&EntityId>().iter(&scene.world).map(|id| id.0).max().unwrap_or(0) + 1;
    let group = scene
        .world
        .spawn((
            EntityId(group_id),
            crate::scene::components::Name("Group".into()),
            Transform::IDENTITY,
            crate::scene::components::GlobalTransform::default(),
        ))
        .id();
    let members: Vec<Entity> = {
        let world = &mut scene.world;
        let mut q = world.query_filtered::<Entity, With<MeshComponent>>();
        q.iter(world).take((objects / 10).max(1)).collect()
    };
    for &member in &members {
        scene.world.entity_mut(member).insert(bevy_ecs::prelude::ChildOf(group));
    }
    scene.update();
    let file = SceneFile::from_scene(&mut scene);
    (file, group_id, members.len() + 1)
}
