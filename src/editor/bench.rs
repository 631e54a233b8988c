//! `lantern bench editor`: what the editor's edit path costs on a large scene, measured without
//! a window. Each figure is measured beside the way the editor worked before edits became ops
//! (every step held the scene file, undo rebuilt the world from it and made a new renderer), in
//! the same run, so the two can be compared.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::With;
use glam::DVec3;
use serde::Serialize;

use super::document::{Document, Edit, Property};
use crate::render::headless::HeadlessRenderer;
use crate::render::mesh_prep::Parts;
use crate::render::phong::{PhongPass, SlotsSeen};
use crate::scene::components::{EntityId, MeshComponent, Transform};
use crate::scene::model::LoadContext;
use crate::scene::render_sync::{DrawSlots, SlotChanges};
use crate::scene::view::find_camera;
use crate::scene::{Scene, SceneFile};

/// The figures, as `--json` prints them. Times are CPU milliseconds on the calling thread,
/// medians over the repeats unless named `longest`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct EditorFigures {
    pub entities: usize,
    pub lights: usize,
    pub repeats: usize,
    /// Undo of a one-entity move: the undo, the schedule run and the renderer's prepare.
    pub undo_move_ms: f64,
    pub redo_move_ms: f64,
    /// The same undo as it was: parse the step's scene file, rebuild the world, new renderer.
    pub undo_move_ms_rebuild_before: f64,
    /// Object slots the renderer wrote for the undo (the one moved object).
    pub undo_uploaded_slots: u64,
    /// Slots the rebuild wrote (every object).
    pub undo_uploaded_slots_rebuild_before: u64,
    /// Pipelines compiled by 100 edits, undos and redos (`null` without a GPU adapter).
    pub pipelines_built_by_undo: Option<u32>,
    /// The rebuild made a new renderer: every pipeline the scene uses again.
    pub pipelines_built_by_undo_rebuild_before: Option<u32>,
    /// Heap bytes a history of 1000 one-entity moves holds.
    pub history_bytes_1000_moves: usize,
    /// The same history as it was: a copy of the scene file per step, at most 500 kept.
    pub history_bytes_1000_moves_before: usize,
    /// Entities in the deleted subtree.
    pub subtree_entities: usize,
    pub delete_subtree_ms: f64,
    pub undo_delete_subtree_ms: f64,
    /// A UI frame with nothing to do (the schedule run), for the frames below.
    pub idle_frame_ms: f64,
    /// The longest UI-thread frame while a recovery file is written.
    pub autosave_longest_frame_ms: f64,
    /// The same frame as it was: serialise and write the scene on the UI thread.
    pub autosave_longest_frame_ms_before: f64,
    /// The longest frame while a model imports on the worker, the frame adding it included.
    pub import_longest_frame_ms: Option<f64>,
    /// The import done on the UI thread, as it was: one frame that long.
    pub import_frame_ms_before: Option<f64>,
    pub import_model: Option<String>,
    /// Which GPU adapter prepared the frames, if any.
    pub adapter: Option<String>,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The renderer side of a frame: the phong pass's prepare from the draw slots, when there is
/// a GPU adapter; else the slots the renderer would have written.
struct Frames {
    gpu: Option<HeadlessRenderer>,
    seen: SlotsSeen,
}

impl Frames {
    fn new() -> Self {
        let gpu = HeadlessRenderer::new().ok();
        Self { gpu, seen: SlotsSeen::default() }
    }

    /// Prepares a frame of `scene`; returns the slots written and the pipelines built so far.
    fn frame(&mut self, scene: &mut Scene) -> (u64, Option<u32>) {
        let Ok(camera) = find_camera(scene, None) else { return (0, None) };
        let slots = scene.world.resource::<DrawSlots>();
        if let Some(gpu) = &mut self.gpu {
            let (device, queue) = (gpu.context.device.clone(), gpu.context.queue.clone());
            gpu.pass_mut().prepare_slots(&device, &queue, slots, &mut self.seen, &camera, 16.0 / 9.0, true);
            let stats = gpu.pass_mut().stats;
            return (u64::from(stats.slots_uploaded), Some(stats.pipelines));
        }
        let written = match slots.changes_since(self.seen.slots) {
            SlotChanges::All => slots.items.len() as u64,
            SlotChanges::Slots(s) => s.len() as u64,
        };
        self.seen.slots = Some(slots.cursor());
        (written, None)
    }

    /// The old undo's renderer: a new pass, every slot uploaded.
    fn fresh_frame(&mut self, scene: &mut Scene) -> (u64, Option<u32>) {
        if let Some(gpu) = &mut self.gpu {
            *gpu.pass_mut() = PhongPass::new(&gpu.context.device, crate::render::headless::COLOR_FORMAT);
        }
        self.seen = SlotsSeen::default();
        self.frame(scene)
    }
}

/// Measures the editor's edit path on a generated scene of `entities` entities; `model` is
/// imported while frames are timed (`FlightHelmet` by default), when it exists.
pub fn run(entities: usize, repeats: usize, model: Option<&Path>) -> anyhow::Result<EditorFigures> {
    let (file, group_id, subtree) = crate::bench::editor_scene(entities);
    let mut doc = Document::from_file(&file, None, LoadContext::new("."));
    let mut frames = Frames::new();
    let mut figures = EditorFigures {
        entities: doc.scene_for_queries().world.query::<&EntityId>().iter(doc.world()).count(),
        lights: doc.world().resource::<DrawSlots>().lights.len(),
        repeats,
        subtree_entities: subtree,
        adapter: frames.gpu.as_ref().map(|g| g.context.describe()),
        ..EditorFigures::default()
    };
    doc.update();
    frames.frame(doc.scene_for_queries());
    measure_undo(&mut doc, &mut frames, repeats, &mut figures)?;
    measure_history_and_delete(&mut doc, &mut frames, repeats, group_id, &mut figures)?;
    measure_autosave(&mut doc, repeats, &mut figures)?;
    if let Some(model) = model.filter(|m| m.is_file()) {
        measure_import(&mut doc, &mut frames, model, &mut figures)?;
    }
    Ok(figures)
}

/// A one-entity move, undone and redone, now and as it was (a rebuild from the step's file).
fn measure_undo(
    doc: &mut Document,
    frames: &mut Frames,
    repeats: usize,
    figures: &mut EditorFigures,
) -> anyhow::Result<()> {
    // A one-entity move, undone and redone.
    let target = doc
        .scene_for_queries()
        .world
        .query_filtered::<&EntityId, With<MeshComponent>>()
        .iter(doc.world())
        .last()
        .map_or(1, |id| id.0);
    let moved = |doc: &Document, dy: f64| {
        let mut t = *doc.world().get::<Transform>(doc.entity(target).expect("the target")).expect("a transform");
        t.translation.y += dy;
        Edit::Set { id: target, value: Property::Transform(t) }
    };
    let (_, pipelines_before) = frames.frame(doc.scene_for_queries());
    let (mut undo, mut redo, mut slots) = (Vec::new(), Vec::new(), 0);
    for i in 0..repeats.max(1) {
        doc.apply(moved(doc, 0.01 * (i as f64 + 1.0)))?;
        doc.update();
        frames.frame(doc.scene_for_queries());
        let t = Instant::now();
        doc.undo();
        doc.update();
        let (written, _) = frames.frame(doc.scene_for_queries());
        undo.push(ms(t.elapsed()));
        slots = slots.max(written);
        let t = Instant::now();
        doc.redo();
        doc.update();
        frames.frame(doc.scene_for_queries());
        redo.push(ms(t.elapsed()));
    }
    figures.undo_move_ms = median(undo);
    figures.redo_move_ms = median(redo);
    figures.undo_uploaded_slots = slots;
    // 100 edits, undos and redos build no pipeline.
    for i in 0..34 {
        doc.apply(moved(doc, 0.001 * f64::from(i)))?;
        doc.undo();
        doc.redo();
        doc.update();
        frames.frame(doc.scene_for_queries());
    }
    let (_, pipelines_after) = frames.frame(doc.scene_for_queries());
    figures.pipelines_built_by_undo = pipelines_after.zip(pipelines_before).map(|(a, b)| a - b);

    // The old undo: the step's file parsed, the world rebuilt, a new renderer.
    let snapshot: Arc<str> = doc.to_file().to_ron_string().into();
    let mut rebuild = Vec::new();
    let mut rebuilt_slots = 0;
    let mut rebuilt_pipelines = None;
    for _ in 0..repeats.clamp(1, 3) {
        let t = Instant::now();
        let file = SceneFile::from_ron_str(&snapshot, "<undo history>")?;
        let mut scene = file.to_scene_with(&mut LoadContext::new("."));
        let (written, pipelines) = frames.fresh_frame(&mut scene);
        rebuild.push(ms(t.elapsed()));
        rebuilt_slots = written;
        rebuilt_pipelines = pipelines;
    }
    figures.undo_move_ms_rebuild_before = median(rebuild);
    figures.undo_uploaded_slots_rebuild_before = rebuilt_slots;
    figures.pipelines_built_by_undo_rebuild_before = rebuilt_pipelines;
    frames.fresh_frame(doc.scene_for_queries());
    Ok(())
}

/// History memory of 1000 moves, then deleting a tenth of the scene and undoing it.
fn measure_history_and_delete(
    doc: &mut Document,
    frames: &mut Frames,
    repeats: usize,
    group_id: u64,
    figures: &mut EditorFigures,
) -> anyhow::Result<()> {
    let snapshot_len = doc.to_file().to_ron_string().len();

    // History memory of 1000 moves.
    let bytes_before = doc.history().heap_bytes();
    let ids: Vec<u64> = doc
        .scene_for_queries()
        .world
        .query_filtered::<&EntityId, With<MeshComponent>>()
        .iter(doc.world())
        .map(|id| id.0)
        .collect();
    let old_limit = doc.history().limit_steps;
    doc.limit_history_steps(old_limit.max(2000));
    for i in 0..1000 {
        let id = ids[(i * 7919) % ids.len()];
        let mut t = *doc.world().get::<Transform>(doc.entity(id).expect("listed")).expect("a transform");
        t.translation.x += 0.125;
        doc.apply(Edit::Set { id, value: Property::Transform(t) })?;
    }
    figures.history_bytes_1000_moves = doc.history().heap_bytes() - bytes_before;
    // It kept at most 500 steps, each a copy of the scene file.
    figures.history_bytes_1000_moves_before = 500 * snapshot_len;
    doc.update();
    frames.frame(doc.scene_for_queries());

    // Delete a 10%-of-the-scene subtree, and undo.
    let (mut delete, mut undelete) = (Vec::new(), Vec::new());
    for _ in 0..repeats.clamp(1, 5) {
        let t = Instant::now();
        doc.apply(Edit::Delete(vec![group_id]))?;
        doc.update();
        delete.push(ms(t.elapsed()));
        frames.frame(doc.scene_for_queries());
        let t = Instant::now();
        doc.undo();
        doc.update();
        undelete.push(ms(t.elapsed()));
        frames.frame(doc.scene_for_queries());
    }
    figures.delete_subtree_ms = median(delete);
    figures.undo_delete_subtree_ms = median(undelete);
    Ok(())
}

/// UI-thread frames while a recovery file is written, now (the writer thread) and as it was.
fn measure_autosave(doc: &mut Document, repeats: usize, figures: &mut EditorFigures) -> anyhow::Result<()> {
    let target = doc
        .scene_for_queries()
        .world
        .query_filtered::<&EntityId, With<MeshComponent>>()
        .iter(doc.world())
        .last()
        .map_or(1, |id| id.0);

    // Autosave: the UI thread gathers the file and hands it over; the writer does the rest.
    let mut idle = Vec::new();
    for _ in 0..repeats.max(3) {
        let t = Instant::now();
        doc.update();
        idle.push(ms(t.elapsed()));
    }
    figures.idle_frame_ms = median(idle);
    let config = std::env::temp_dir().join(format!("lantern-bench-editor-{}", std::process::id()));
    let mut writer = super::autosave::Writer::default();
    let recovery = super::autosave::Recovery {
        original: None,
        base_dir: ".".into(),
        saved_at_unix_s: super::autosave::now_unix_s(),
        scene: String::new(),
    };
    let mut longest: f64 = 0.0;
    // Twice: after everything above (10,000-entity deletes among it), then after one move.
    for round in 0..2 {
        if round == 1 {
            let mut t = *doc.world().get::<Transform>(doc.entity(target).expect("listed")).expect("a transform");
            t.translation.y += 0.5;
            doc.apply(Edit::Set { id: target, value: Property::Transform(t) })?;
            doc.update();
        }
        let t = Instant::now();
        let file = doc.file_snapshot();
        writer.write(&config, recovery.clone(), file);
        doc.update();
        longest = longest.max(ms(t.elapsed()));
        while writer.busy() {
            let t = Instant::now();
            doc.update();
            writer.finished();
            longest = longest.max(ms(t.elapsed()));
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    figures.autosave_longest_frame_ms = longest;
    let t = Instant::now();
    let text = doc.to_file().to_ron_string();
    super::autosave::write(&config, &super::autosave::Recovery { scene: text, ..recovery })?;
    doc.update();
    figures.autosave_longest_frame_ms_before = ms(t.elapsed());
    let _ = std::fs::remove_dir_all(&config);
    Ok(())
}

/// The longest frame while `model` imports on the worker, and the one frame it took before.
fn measure_import(
    doc: &mut Document,
    frames: &mut Frames,
    model: &Path,
    figures: &mut EditorFigures,
) -> anyhow::Result<()> {
    {
        figures.import_model = Some(model.display().to_string());
        // As the editor does: the worker prepares the big meshes' uploads (the benchmark's
        // renderer makes no coarse versions).
        let parts = Parts { coarse: false, shadow_bvh: true };
        let job = super::import_job::ImportJob::start(model, doc.import_options(), DVec3::ZERO, parts);
        let mut longest: f64 = 0.0;
        loop {
            let t = Instant::now();
            let mut outcome = job.poll();
            if let Some(super::import_job::ImportOutcome::Loaded(model, prepared)) = outcome.as_mut() {
                if let Some(gpu) = &mut frames.gpu {
                    for prepared in prepared.drain(..) {
                        gpu.pass_mut().prepared_meshes().add(prepared);
                    }
                }
                doc.apply(Edit::AddModel { path: job.path.clone(), model: model.clone(), position: DVec3::ZERO })?;
            }
            doc.update();
            frames.frame(doc.scene_for_queries());
            longest = longest.max(ms(t.elapsed()));
            if outcome.is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        figures.import_longest_frame_ms = Some(longest);
        let t = Instant::now();
        doc.import_model(model, DVec3::X)?;
        doc.update();
        frames.frame(doc.scene_for_queries());
        figures.import_frame_ms_before = Some(ms(t.elapsed()));
    }
    Ok(())
}
