//! `lantern bench interactive`: the editor's frames while a person drags, orbits and moves the
//! gizmo, measured without a window but with everything a window frame does (the UI pass, the
//! viewport, egui painted into a 1280x800 target, the GPU waited for). Replays the same scripted
//! gestures with the frame budget on and off in one run, then how long the editor takes to show
//! the full picture after the last input, how far that picture is from the reference, and what
//! an idle editor costs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::{Event, Modifiers, PointerButton, Pos2};
use glam::DVec3;
use serde::Serialize;

use super::bench_driver::{Bench, button, key};
use super::document::Document;

/// What the benchmark prints as JSON.
#[derive(Clone, Debug, Default, Serialize)]
pub struct InteractiveFigures {
    pub adapter: String,
    pub window: [u32; 2],
    pub budget_ms: f64,
    /// Window frames an idle editor drew over 10 s (the default scene, after settling).
    pub idle_ui_frames_10s: u64,
    /// Process CPU seconds (every thread, the rasteriser's included) over those 10 s.
    pub idle_cpu_seconds_10s: f64,
    pub scenes: Vec<SceneFigures>,
}

/// One scene's figures, with the budget and without it, measured in the same run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SceneFigures {
    pub name: String,
    pub triangles: u64,
    /// Median and 95th percentile of the window frames of the three gestures.
    pub drag_frame_ms_p50: f64,
    pub drag_frame_ms_p95: f64,
    /// From the last input of a gesture to the full picture on screen (the gestures' median).
    pub settle_ms: f64,
    /// The settled viewport picture against the reference, in 8-bit steps (`None`: not measured).
    pub settled_max_error_steps: Option<u8>,
    /// Pixels of the settled picture more than one step from the reference.
    pub settled_pixels_over_one_step: Option<usize>,
    /// The viewport's part of the frames that drew it (its GPU work included), and what the
    /// rest of a window frame costs (the panels, egui's drawing), as the budget measured it.
    pub viewport_ms_p50: f64,
    pub ui_ms: f64,
    /// The render scales the previews used, lowest first, whether any dropped shadows and
    /// whether any drew the big meshes' coarse versions.
    pub preview_scales: Vec<f32>,
    pub previews_without_shadows: bool,
    pub previews_coarse: bool,
    pub without_budget: GestureFigures,
}

/// The same gestures with the budget off.
#[derive(Clone, Debug, Default, Serialize)]
pub struct GestureFigures {
    pub drag_frame_ms_p50: f64,
    pub drag_frame_ms_p95: f64,
    pub settle_ms: f64,
    /// The viewport's part of the frames that drew it (its GPU work included).
    pub viewport_ms_p50: f64,
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct InteractiveOptions {
    pub window: [u32; 2],
    /// Pointer moves per gesture.
    pub steps: u32,
    pub idle_seconds: f64,
    /// Models added to the default scene for the second scene (`FlightHelmet`, the teapot).
    pub models: Vec<PathBuf>,
    /// The big OBJ of the third scene; generated (a million-triangle torus) when it is `None`.
    pub big_model: Option<PathBuf>,
    /// Compare the settled picture with the reference renderer (slow on big scenes).
    pub reference: bool,
}

impl Default for InteractiveOptions {
    fn default() -> Self {
        Self {
            window: [1280, 800],
            steps: 30,
            idle_seconds: 10.0,
            models: vec![
                PathBuf::from("assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf"),
                PathBuf::from("assets/models/obj/Teapot/teapot.obj"),
            ],
            big_model: None,
            reference: true,
        }
    }
}

/// The frames of one gesture and how long the full picture took after its last input.
#[expect(clippy::struct_field_names, reason = "every figure is in milliseconds, and says so")]
struct Gesture {
    frames_ms: Vec<f64>,
    /// The viewport's part of the frames that drew it.
    viewport_ms: Vec<f64>,
    settle_ms: f64,
}

/// Plays `script` one frame each, then waits for the full picture. Its first two frames set the
/// gesture up (the pointer there, the button or key down) and its last ends it (the release,
/// Enter): the frames between, the pointer's moves, are the drag frames timed; the last one's
/// frame is part of the settling.
fn play(bench: &mut Bench, script: Vec<Vec<Event>>) -> Gesture {
    let mut frames_ms = Vec::new();
    let mut viewport_ms = Vec::new();
    let last = script.len().saturating_sub(1);
    let mut last_input = Instant::now();
    for (i, events) in script.into_iter().enumerate() {
        if i == last {
            last_input = Instant::now();
        }
        let drawn = bench.app.gpu.as_ref().map_or(0, |g| g.frames);
        let ms = bench.frame(events, Modifiers::NONE);
        let gpu = bench.gpu();
        if (2..last).contains(&i) {
            frames_ms.push(ms);
            if gpu.frames > drawn {
                viewport_ms.push(gpu.render_ms);
            }
        }
        if std::env::var_os("LANTERN_BENCH_FRAMES").is_some() {
            eprintln!(
                "frame {i}: {ms:.1} ms, viewport {} ({:.1} ms)",
                if gpu.frames > drawn { gpu.mark(bench.app.state.doc.scene().settings().shadows) } else { "-".into() },
                gpu.render_ms
            );
        }
    }
    // The full picture: drawn in the last frame, or once the editor wakes to settle.
    let mut waited = 0;
    while !bench.gpu().shown.is_full() && waited < 20 {
        let at = bench.next_at.unwrap_or_else(Instant::now);
        std::thread::sleep(at.saturating_duration_since(Instant::now()).min(Duration::from_secs(1)));
        bench.frame(Vec::new(), Modifiers::NONE);
        waited += 1;
    }
    Gesture { frames_ms, viewport_ms, settle_ms: last_input.elapsed().as_secs_f64() * 1e3 }
}

/// The three gestures on the scene in `bench`: the spot dragged with G, an orbit, a gizmo move
/// of the cube (or the first object).
fn gestures(bench: &mut Bench, steps: u32) -> Vec<Gesture> {
    let rect = bench.app.state.viewport.rect;
    let centre = rect.center();
    let mut out = Vec::new();
    let lerp = |a: Pos2, b: Pos2, i: u32| a + (b - a) * (i as f32 / steps as f32);

    // The spot, moved with the mouse (G), confirmed with Enter.
    bench.app.state.viewport.keymap = super::layout::Keymap::Blender;
    if bench.select("Spot").is_some() {
        let mut script =
            vec![vec![Event::PointerMoved(centre)], vec![key(egui::Key::G, true), key(egui::Key::G, false)]];
        let end = centre + egui::vec2(rect.width() * 0.15, -rect.height() * 0.1);
        script.extend((1..=steps).map(|i| vec![Event::PointerMoved(lerp(centre, end, i))]));
        script.push(vec![key(egui::Key::Enter, true), key(egui::Key::Enter, false)]);
        out.push(play(bench, script));
    }
    bench.app.state.viewport.keymap = super::layout::Keymap::Gizmo;

    // An orbit: middle button held across the viewport.
    let from = centre - egui::vec2(rect.width() * 0.2, 0.0);
    let to = centre + egui::vec2(rect.width() * 0.2, rect.height() * 0.05);
    let mut script = vec![vec![Event::PointerMoved(from)], vec![button(from, PointerButton::Middle, true)]];
    script.extend((1..=steps).map(|i| vec![Event::PointerMoved(lerp(from, to, i))]));
    script.push(vec![button(to, PointerButton::Middle, false)]);
    out.push(play(bench, script));

    // A gizmo move of the cube along X.
    if let Some(id) = bench.select("Cube") {
        bench.frame(Vec::new(), Modifiers::NONE);
        let world = bench.app.state.doc.world_from_local(id).map(|m| m.translation);
        // The gizmo's arrow that is longest on screen from this view, grabbed along its length.
        let grab = world.and_then(|p| {
            let origin = bench.on_screen(p)?;
            let along = [DVec3::X, DVec3::Y, DVec3::Z]
                .into_iter()
                .filter_map(|axis| Some(bench.on_screen(p + axis * 0.2)? - origin))
                .max_by(|a, b| a.length().total_cmp(&b.length()))?
                .normalized();
            Some((origin + along * 60.0, along))
        });
        if let Some((grab, along)) = grab {
            let end = grab + along * (rect.width() * 0.15);
            let mut script = vec![vec![Event::PointerMoved(grab)], vec![button(grab, PointerButton::Primary, true)]];
            script.extend((1..=steps).map(|i| vec![Event::PointerMoved(lerp(grab, end, i))]));
            script.push(vec![button(end, PointerButton::Primary, false)]);
            out.push(play(bench, script));
        }
    }
    out
}

fn percentile(values: &[f64], fraction: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return 0.0;
    }
    v[((v.len() - 1) as f64 * fraction).round() as usize]
}

/// Process CPU time, every thread: user and system, from `/proc/self/stat` (Linux; `None`
/// elsewhere).
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // The kernel's USER_HZ, 100 on Linux.
    Some(ticks / 100.0)
}

/// A torus OBJ of about `triangles` triangles in `dir` (the big scene when none is given).
fn torus_obj(dir: &Path, triangles: u64) -> anyhow::Result<PathBuf> {
    use std::io::Write as _;
    let n = ((triangles as f64 / 2.0).sqrt().ceil() as u64).max(3);
    let path = dir.join(format!("torus-{}.obj", 2 * n * n));
    let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
    let (major, minor) = (1.0_f64, 0.35_f64);
    for i in 0..n {
        let u = i as f64 / n as f64 * std::f64::consts::TAU;
        for j in 0..n {
            let v = j as f64 / n as f64 * std::f64::consts::TAU;
            let r = major + minor * v.cos();
            writeln!(out, "v {:.6} {:.6} {:.6}", r * u.cos(), minor * v.sin() + minor, r * u.sin())?;
        }
    }
    for i in 0..n {
        for j in 0..n {
            let at = |a: u64, b: u64| (a % n) * n + (b % n) + 1;
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            writeln!(out, "f {a} {d} {c}\nf {a} {c} {b}")?;
        }
    }
    out.flush()?;
    Ok(path)
}

/// The scene of each case: the default scene, with models added, or with the big model.
fn scene(case: usize, options: &InteractiveOptions, scratch: &Path) -> anyhow::Result<(String, Document)> {
    let mut doc = Document::default_scene();
    match case {
        0 => Ok(("default".to_owned(), doc)),
        1 => {
            let mut names = Vec::new();
            for (i, model) in options.models.iter().enumerate() {
                doc.import_model(model, DVec3::new(-2.5 + 5.0 * i as f64, 0.0, -2.0))
                    .map_err(|e| anyhow::anyhow!("{}: {e}", model.display()))?;
                names.push(model.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned()));
            }
            Ok((format!("default + {}", names.join(" + ")), doc))
        }
        _ => {
            let path = match &options.big_model {
                Some(p) => p.clone(),
                None => torus_obj(scratch, 1_000_000)?,
            };
            doc.import_model(&path, DVec3::new(0.0, 0.0, -1.5))
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            let name = path.file_name().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            Ok((format!("default + {name}"), doc))
        }
    }
}

/// Runs the gestures on one scene with the budget on or off.
fn measure(
    doc: Document,
    config: PathBuf,
    options: &InteractiveOptions,
    budget_on: bool,
) -> anyhow::Result<(Bench, Vec<Gesture>)> {
    let mut bench = Bench::new(doc, config, options.window, budget_on)?;
    // The first frames lay the dock out and draw the full picture.
    bench.frame(Vec::new(), Modifiers::NONE);
    bench.run_until_idle(20);
    let gestures = gestures(&mut bench, options.steps);
    Ok((bench, gestures))
}

/// The settled viewport picture, without the overlay, against the reference renderer.
fn settled_error(bench: &mut Bench) -> anyhow::Result<(u8, usize)> {
    bench.app.state.viewport.show_overlay = false;
    bench.app.state.doc.select(Vec::new());
    bench.frame(Vec::new(), Modifiers::NONE);
    bench.run_until_idle(20);
    anyhow::ensure!(bench.gpu().shown.is_full(), "the viewport did not settle");
    let texture = bench.gpu().texture().ok_or_else(|| anyhow::anyhow!("no viewport texture"))?.clone();
    let image = crate::render::viewport::read_back_rgba8(&bench.painter.device, &bench.painter.queue, &texture)
        .map_err(|e| anyhow::anyhow!("reading the viewport back: {e}"))?;
    let camera = bench.app.state.camera.view();
    let view = crate::scene::view::SceneView::extract_through(
        bench.app.state.doc.scene_for_queries(),
        &crate::scene::view::ViewOptions::default(),
        camera,
    )?;
    let tracer = crate::reference::Tracer::new(&view, image.width(), image.height());
    let reference = tracer.render();
    let comparison = crate::accuracy::Comparison::from_srgb8(&image, &reference, &tracer);
    let over = comparison.errors.iter().filter(|e| **e > 1).count();
    Ok((comparison.max_error(), over))
}

/// Measures the three scenes (`scenes`: which of them, 0 to 2) and the idle editor.
pub fn run(options: &InteractiveOptions, scenes: &[usize]) -> anyhow::Result<InteractiveFigures> {
    let scratch = std::env::temp_dir().join(format!("lantern-bench-interactive-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    let result = run_in(options, scenes, &scratch);
    std::fs::remove_dir_all(&scratch).ok();
    result
}

fn run_in(options: &InteractiveOptions, scenes: &[usize], scratch: &Path) -> anyhow::Result<InteractiveFigures> {
    let mut figures = InteractiveFigures {
        adapter: crate::render::GpuContext::new_headless()?.describe(),
        window: options.window,
        budget_ms: super::viewport_state::ViewportUi::default().frame_budget_ms,
        ..InteractiveFigures::default()
    };
    for &case in scenes {
        let (name, doc) = scene(case, options, scratch)?;
        let (_, doc_without) = scene(case, options, scratch)?;
        let mut doc = doc;
        doc.update();
        let triangles = {
            let slots = doc.world().resource::<crate::scene::render_sync::DrawSlots>();
            slots
                .items
                .iter()
                .flatten()
                .filter_map(|item| slots.meshes.get(&item.mesh).map(|m| m.indices.len() as u64 / 3))
                .sum()
        };
        let (_, without) = measure(doc_without, scratch.join("config-without"), options, false)?;
        let (mut bench, with) = measure(doc, scratch.join("config-with"), options, true)?;
        let frames = |g: &[Gesture]| g.iter().flat_map(|g| g.frames_ms.iter().copied()).collect::<Vec<_>>();
        let settle = |g: &[Gesture]| percentile(&g.iter().map(|g| g.settle_ms).collect::<Vec<_>>(), 0.5);
        let viewport = |g: &[Gesture]| g.iter().flat_map(|g| g.viewport_ms.iter().copied()).collect::<Vec<_>>();
        let mut scene_figures = SceneFigures {
            name,
            triangles,
            drag_frame_ms_p50: percentile(&frames(&with), 0.5),
            drag_frame_ms_p95: percentile(&frames(&with), 0.95),
            settle_ms: settle(&with),
            viewport_ms_p50: percentile(&viewport(&with), 0.5),
            ui_ms: bench.gpu().budget.ui_ms().unwrap_or(f64::NAN),
            preview_scales: bench.gpu().scales_used.clone(),
            previews_without_shadows: bench.gpu().previews_without_shadows,
            previews_coarse: bench.gpu().previews_coarse,
            without_budget: GestureFigures {
                drag_frame_ms_p50: percentile(&frames(&without), 0.5),
                drag_frame_ms_p95: percentile(&frames(&without), 0.95),
                settle_ms: settle(&without),
                viewport_ms_p50: percentile(&viewport(&without), 0.5),
            },
            ..SceneFigures::default()
        };
        if options.reference {
            let (max, over) = settled_error(&mut bench)?;
            scene_figures.settled_max_error_steps = Some(max);
            scene_figures.settled_pixels_over_one_step = Some(over);
        }
        if case == 0 {
            let (frames, cpu) = idle(&mut bench, options.idle_seconds);
            figures.idle_ui_frames_10s = frames;
            figures.idle_cpu_seconds_10s = cpu;
        }
        figures.scenes.push(scene_figures);
    }
    Ok(figures)
}

/// Frames an idle editor draws, and the CPU it takes, over `seconds` (scaled to 10 s).
fn idle(bench: &mut Bench, seconds: f64) -> (u64, f64) {
    bench.app.state.viewport.show_overlay = true;
    bench.frame(Vec::new(), Modifiers::NONE);
    bench.run_until_idle(50);
    let cpu_before = process_cpu_seconds();
    let started = Instant::now();
    let mut frames = 0u64;
    while started.elapsed().as_secs_f64() < seconds {
        match bench.wants_at {
            Some(at) if at <= Instant::now() => {
                bench.frame(Vec::new(), Modifiers::NONE);
                frames += 1;
            }
            Some(at) => std::thread::sleep(at.saturating_duration_since(Instant::now()).min(Duration::from_millis(50))),
            None => std::thread::sleep(Duration::from_millis(50)),
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let cpu = match (cpu_before, process_cpu_seconds()) {
        (Some(a), Some(b)) => (b - a) * 10.0 / elapsed,
        _ => f64::NAN,
    };
    ((frames as f64 * 10.0 / elapsed).round() as u64, cpu)
}
