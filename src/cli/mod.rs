//! The command line: `lantern render`, `accuracy`, `import`, `inspect`, and what runs with no
//! command.

mod export;
mod inspect;
mod probe;
pub mod progress;

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::{Parser, Subcommand};

use crate::accuracy::Comparison;
use crate::image_io::LinearImage;
use crate::import::{ImportOptions, is_model_path, load_model_with};
use crate::render::RenderError;
use crate::render::headless::HeadlessRenderer;
use crate::scene::file::scene_for_model;
use crate::scene::model::LoadContext;
use crate::scene::view::{SceneView, ViewOptions};
use crate::scene::{Scene, SceneFile};

/// Lantern: light 3D scenes by hand with a classic Phong model, measured against an f64 reference.
#[derive(Parser, Debug)]
#[command(name = "lantern", version, args_conflicts_with_subcommands = true)]
pub struct Args {
    /// With no command: open the editor on this scene or model (the built-in default scene
    /// when left out).
    pub file: Option<PathBuf>,
    /// Read models and textures a scene refers to outside its own folder (absolute paths or
    /// `..`); without it they are refused with a warning (see docs/robustness.md).
    #[arg(long, global = true)]
    pub allow_outside_paths: bool,
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Shadow technique and quality instead of the scene's own (for lights with shadows on).
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct ShadowArgs {
    /// How the GPU draws shadows: `exact` (shadow rays, as the reference) or `maps`.
    #[arg(long, value_parser = parse_technique)]
    shadows: Option<crate::scene::ShadowTechnique>,
    /// Texels per side of each shadow map (256 to 4096).
    #[arg(long)]
    shadow_map_size: Option<u32>,
    /// Width of the shadow maps' PCF filter: 1 (off), 3 or 5.
    #[arg(long)]
    pcf: Option<u32>,
}

impl ShadowArgs {
    /// The scene's settings with these flags applied, checked.
    fn apply(&self, mut settings: crate::scene::ShadowSettings) -> anyhow::Result<crate::scene::ShadowSettings> {
        if let Some(technique) = self.shadows {
            settings.technique = technique;
        }
        if let Some(size) = self.shadow_map_size {
            settings.map_size = size;
        }
        if let Some(pcf) = self.pcf {
            settings.pcf = pcf;
        }
        if let Some(problem) = settings.problem() {
            bail!("{}", problem.replace("shadows: map_size", "--shadow-map-size").replace("shadows: pcf", "--pcf"));
        }
        Ok(settings)
    }
}

fn parse_technique(text: &str) -> Result<crate::scene::ShadowTechnique, String> {
    match text {
        "exact" => Ok(crate::scene::ShadowTechnique::Exact),
        "maps" => Ok(crate::scene::ShadowTechnique::Maps),
        _ => Err(format!("expected `exact` or `maps`, found {text:?}")),
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the interactive editor on a scene or model (the built-in default scene when left out).
    Edit { file: Option<PathBuf> },
    /// Render a scene or model file (or the built-in default scene) to PNG (8-bit sRGB) or EXR
    /// (linear float). A model is framed by a camera and two lights.
    Render {
        /// Scene file (`.lantern.ron`) or model (`.obj`, `.gltf`, `.glb`); the built-in default
        /// scene when left out.
        scene: Option<PathBuf>,
        /// Output image: `.png` or `.exr`.
        #[arg(short, long, default_value = "lantern.png")]
        output: PathBuf,
        /// Image size as `WIDTHxHEIGHT`.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Camera entity to render through (default: the scene's active camera).
        #[arg(long)]
        camera: Option<String>,
        /// Leave light meshes out of the image.
        #[arg(long)]
        hide_light_meshes: bool,
        /// Use the f64 reference renderer instead of the GPU.
        #[arg(long)]
        reference: bool,
        /// Light only with the light of this name (solo; repeat for several). The other lights'
        /// meshes still show.
        #[arg(long = "only-light", value_name = "NAME")]
        only_lights: Vec<String>,
        /// Draw a false-colour view instead, traced by the reference renderer: `brightest` (each
        /// pixel in the colour of the light adding most, with a legend) or `exposure` (clipping
        /// in red, under one 8-bit step in blue). PNG only.
        #[arg(long = "false-colour", value_name = "VIEW", value_parser = parse_false_colour)]
        false_colour: Option<crate::probe::FalseColour>,
        #[command(flatten)]
        shadows: ShadowArgs,
    },
    /// Why a pixel has its colour: the surface the reference renderer finds there, each light's
    /// ambient, diffuse and specular terms and share, the light mask's skips, and the GPU's value.
    Probe {
        /// Scene or model file; the built-in default scene when left out.
        scene: Option<PathBuf>,
        /// The pixel as `X,Y`, from the image's top-left pixel (0,0), as in the PNG.
        #[arg(long, value_parser = parse_pixel)]
        pixel: (u32, u32),
        /// Image size as `WIDTHxHEIGHT` (as `render` would draw it).
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Camera entity to look through.
        #[arg(long)]
        camera: Option<String>,
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Render on the GPU and with the f64 reference renderer, and report the difference.
    Accuracy {
        /// Scene or model file; the built-in default scene when left out.
        scene: Option<PathBuf>,
        /// Image size as `WIDTHxHEIGHT`.
        #[arg(long, default_value = "512x288", value_parser = parse_size)]
        size: (u32, u32),
        /// Camera entity to render through.
        #[arg(long)]
        camera: Option<String>,
        /// Write a picture of the per-pixel error here (PNG).
        #[arg(long)]
        heatmap: Option<PathBuf>,
        #[command(flatten)]
        shadows: ShadowArgs,
    },
    /// Make a scene file from a model: the model by reference, a camera and two lights framing it.
    Import {
        /// Model file: `.obj`, `.gltf` or `.glb`.
        model: PathBuf,
        /// Scene file to write (default: beside the model, named after it, `.lantern.ron`).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Replace the output file if it exists (never the model itself).
        #[arg(long)]
        force: bool,
    },
    /// Export a scene or model to glTF 2.0 (`KHR_lights_punctual` lights, Phong materials as
    /// metallic-roughness with `KHR_materials_specular`; docs/export.md): `.glb`, or `.gltf`
    /// with its buffer and images beside it. Prints what a standard reader will see differently.
    Export {
        /// Scene file or model; the built-in default scene when left out.
        scene: Option<PathBuf>,
        /// Output file: `.glb` or `.gltf`.
        #[arg(short, long)]
        output: PathBuf,
        /// Put the buffer and images into the `.gltf` as data URIs.
        #[arg(long)]
        embed: bool,
        /// Replace output files that exist (never a file the export reads).
        #[arg(long)]
        force: bool,
        /// Exit with success even where some entities' models are missing (they are left out).
        #[arg(long)]
        allow_missing: bool,
        /// Where the file's coordinates start: `world`, `scene` (the centre of what is drawn),
        /// `camera` (the active camera) or X,Y,Z; recorded in the file, restored on import.
        #[arg(long, default_value = "world", value_parser = export::parse_origin)]
        origin: export::Origin,
        /// Say how far a reader of the standard values alone (inverse-square falloff, the
        /// format's cone edge, no ambient) will be from Lantern's picture, per light, by the f64
        /// reference through the active camera.
        #[arg(long)]
        report: bool,
        /// Write the report's heatmaps here (PNG, one for all lights and one per light); implies
        /// --report.
        #[arg(long, value_name = "DIR")]
        heatmap: Option<PathBuf>,
        /// The report's image size as `WIDTHxHEIGHT`.
        #[arg(long, default_value = "320x180", value_parser = parse_size)]
        report_size: (u32, u32),
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Measure frame cost against scene size (and against a naive renderer) and run time against
    /// error for each quality setting; with `--write`, regenerate `docs/performance.md`.
    Bench {
        #[command(subcommand)]
        what: Option<BenchWhat>,
        /// Fewer configurations and frames (about a minute).
        #[arg(long)]
        quick: bool,
        /// Write the report here as Markdown (with the plot beside it, `*-pareto.png`).
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Print a scene's or model's entity tree, materials, lights, warnings, triangle count and bounds.
    Inspect {
        /// Scene or model file.
        file: PathBuf,
        /// Print JSON for scripts instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// An error and its causes on one line, each cause left out where the text before it already
/// says it (most of Lantern's errors name their cause in their own message).
pub fn error_message(error: &anyhow::Error) -> String {
    let mut message = error.to_string();
    for cause in error.chain().skip(1) {
        let cause = cause.to_string();
        if !message.contains(&cause) {
            message.push_str(": ");
            message.push_str(&cause);
        }
    }
    message
}

/// Parses `brightest` or `exposure` (`render --false-colour`).
fn parse_false_colour(text: &str) -> Result<crate::probe::FalseColour, String> {
    match text {
        "brightest" => Ok(crate::probe::FalseColour::BrightestLight),
        "exposure" => Ok(crate::probe::FalseColour::Exposure),
        _ => Err(format!("expected `brightest` or `exposure`, found {text:?}")),
    }
}

/// `lantern render --false-colour`: the view traced by the reference, written as PNG, and its
/// legend printed.
fn false_colour_command(
    mut loaded: Scene,
    output: &Path,
    size: (u32, u32),
    options: &ViewOptions,
    kind: crate::probe::FalseColour,
) -> anyhow::Result<()> {
    if !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        bail!("{}: a false-colour view is written as PNG; name a .png file", output.display());
    }
    crate::atomic_write::check_output(output).map_err(anyhow::Error::msg)?;
    let view = scene_view(&mut loaded, options)?;
    let (image, legend) = crate::probe::false_colour_image(&mut loaded, &view, size, kind);
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).context("encoding the PNG")?;
    crate::atomic_write::write_atomic(output, &bytes).with_context(|| format!("writing {}", output.display()))?;
    println!("wrote {} ({}x{}, false colour, f64 reference renderer)", output.display(), size.0, size.1);
    for ([r, g, b], meaning) in legend {
        println!("  rgb({r}, {g}, {b}): {meaning}");
    }
    Ok(())
}

/// `X,Y` pixel coordinates.
pub fn parse_pixel(text: &str) -> Result<(u32, u32), String> {
    let (x, y) = text.split_once(',').ok_or_else(|| format!("expected X,Y (such as 320,180), found {text:?}"))?;
    let number =
        |t: &str| t.trim().parse::<u32>().map_err(|_| format!("expected X,Y with whole numbers, found {text:?}"));
    Ok((number(x)?, number(y)?))
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let expected = || format!("expected WIDTHxHEIGHT such as 1280x720, found {text:?}");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(expected)?;
    let w: u32 = w.trim().parse().map_err(|_| expected())?;
    let h: u32 = h.trim().parse().map_err(|_| expected())?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("image size {w}x{h} is out of range; expected 1 to 16384 pixels on each side"));
    }
    Ok((w, h))
}

/// The folder holding `path` ("." for a bare file name).
fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// A model as a scene: the model alone, or framed by a camera and lights.
pub fn model_scene(path: &Path, frame: bool) -> anyhow::Result<Scene> {
    model_scene_with(path, frame, ImportOptions::default())
}

/// [`model_scene`] with import options.
pub fn model_scene_with(path: &Path, frame: bool, import: ImportOptions) -> anyhow::Result<Scene> {
    let (progress, bar) = progress::import(path);
    let model = load_model_with(path, &import, &progress);
    bar.finish_and_clear();
    let model = Arc::new(model?);
    let dir = folder_of(path);
    let file = scene_for_model(path, &model, dir, frame);
    let mut context = LoadContext::new(dir);
    context.import = import;
    context.preload(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()), model);
    Ok(file.to_scene_with(&mut context))
}

/// The scene at `path` (a scene file, or a model framed by a camera and lights), or the built-in
/// default scene. Warnings go to stderr.
pub fn load_scene(path: Option<&Path>) -> anyhow::Result<Scene> {
    load_scene_with(path, ImportOptions::default())
}

/// [`load_scene`] with import options (whether files outside the scene's folder are read).
pub fn load_scene_with(path: Option<&Path>, import: ImportOptions) -> anyhow::Result<Scene> {
    let scene = match path {
        None => SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "<built-in default scene>")?.to_scene(),
        Some(path) if is_model_path(path) => model_scene_with(path, true, import)?,
        Some(path) => {
            let mut context = LoadContext::new(folder_of(path));
            context.import = import;
            let (listener, bar) = progress::scene_models();
            context.import_progress = Some(listener);
            let scene = SceneFile::load(path)?.to_scene_with(&mut context);
            bar.finish_and_clear();
            scene
        }
    };
    for warning in scene.warnings() {
        eprintln!("warning: {warning}");
    }
    Ok(scene)
}

/// Extracts the view to render.
pub fn scene_view(scene: &mut Scene, options: &ViewOptions) -> anyhow::Result<SceneView> {
    Ok(SceneView::extract(scene, options)?)
}

/// Which renderer produced an image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Renderer {
    Gpu(String),
    /// The f64 reference; `fallback` when no GPU adapter was found.
    Reference {
        fallback: bool,
    },
}

/// Renders on the GPU, or with the reference renderer when no adapter can (see
/// [`crate::render::headless_shortfall`]).
pub fn render_with_fallback(view: &SceneView, width: u32, height: u32) -> anyhow::Result<(LinearImage, Renderer)> {
    match HeadlessRenderer::new() {
        Ok(mut gpu) => match gpu.render(view, width, height) {
            Ok(image) => Ok((image, Renderer::Gpu(gpu.context.describe()))),
            // An image larger than the adapter draws or reads back: the reference renderer has no
            // such limit.
            Err(e @ (RenderError::BadSize { .. } | RenderError::TooManyPixels { .. } | RenderError::Gpu(_))) => {
                eprintln!("warning: {e}; rendering with the f64 reference renderer instead (slower, same image)");
                Ok((
                    progress::reference_render(view, width, height).to_linear_image(),
                    Renderer::Reference { fallback: true },
                ))
            }
            Err(e) => Err(e.into()),
        },
        Err(e @ RenderError::NoDevice(_)) => {
            // An adapter that cannot make a device (for want of memory, say): the reference
            // renderer needs none.
            eprintln!("warning: {e}; rendering with the f64 reference renderer instead (slower, same image)");
            Ok((
                progress::reference_render(view, width, height).to_linear_image(),
                Renderer::Reference { fallback: true },
            ))
        }
        Err(RenderError::NoAdapter(e)) => {
            eprintln!(
                "warning: no GPU adapter can render Lantern's images ({e}); rendering with the f64 reference renderer instead \
                 (slower, same image). Install mesa-vulkan-drivers for a software GPU."
            );
            Ok((
                progress::reference_render(view, width, height).to_linear_image(),
                Renderer::Reference { fallback: true },
            ))
        }
        Err(e) => Err(e.into()),
    }
}

fn millis(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// Runs the command line; the binary's `main` is a call to this.
pub fn run(args: Args) -> anyhow::Result<()> {
    let import = ImportOptions { allow_outside_paths: args.allow_outside_paths };
    match args.command {
        None => crate::editor::run(args.file.as_deref(), import),
        Some(Command::Edit { file }) => crate::editor::run(file.as_deref(), import),
        Some(Command::Render {
            scene,
            output,
            size,
            camera,
            hide_light_meshes,
            reference,
            only_lights,
            false_colour,
            shadows,
        }) => {
            let loaded = load_scene_with(scene.as_deref(), import)?;
            let options = ViewOptions { camera, hide_light_meshes, only_lights };
            match false_colour {
                Some(kind) => false_colour_command(loaded, &output, size, &options, kind),
                None => render_command(loaded, &output, size, (&options, shadows), reference),
            }
        }
        Some(Command::Probe { scene, pixel, size, camera, json }) => {
            probe::run(load_scene_with(scene.as_deref(), import)?, pixel, size, camera, json)
        }
        Some(Command::Accuracy { scene, size, camera, heatmap, shadows }) => accuracy_command(
            (load_scene_with(scene.as_deref(), import)?, scene.as_deref()),
            size,
            (&ViewOptions { camera, ..ViewOptions::default() }, shadows),
            heatmap.as_deref(),
        ),
        Some(Command::Import { model, output, force }) => import_command(&model, output.as_deref(), force),
        Some(Command::Export {
            scene,
            output,
            embed,
            force,
            allow_missing,
            origin,
            report,
            heatmap,
            report_size,
            json,
        }) => {
            let loaded = load_scene_with(scene.as_deref(), import)?;
            let args = export::ExportArgs {
                scene_path: scene.as_deref(),
                output: &output,
                embed,
                force,
                allow_missing,
                origin,
                report: (report || heatmap.is_some()).then_some((report_size, heatmap.as_deref())),
                json,
            };
            export::run(loaded, &args)
        }
        Some(Command::Inspect { file, json }) => inspect::run(&file, json, import),
        Some(Command::Bench { what: Some(BenchWhat::Editor { entities, repeats, model, json }), .. }) => {
            bench_editor_command(entities, repeats, &model, json)
        }
        Some(Command::Bench {
            what: Some(BenchWhat::Interactive { scenes, steps, idle_seconds, no_reference, big_model, json }),
            ..
        }) => bench_interactive_command(&scenes, steps, idle_seconds, !no_reference, big_model, json),
        Some(Command::Bench { what: Some(BenchWhat::Shadows { objects, lights, frames, counters }), .. }) => {
            if counters {
                print!("{}", crate::bench::shadow_counters::table(&[objects], lights)?);
            } else {
                print!("{}", crate::bench::shadow_frames(objects, lights, frames)?);
            }
            Ok(())
        }
        Some(Command::Bench { what: None, quick, write }) => bench_command(quick, write.as_deref()),
    }
}

/// What `lantern bench` measures besides frames and quality settings.
#[derive(Subcommand, Debug)]
pub enum BenchWhat {
    /// Frame cost with shadows on the object grid: none, shadow maps and exact, static and with
    /// 1% of the objects moving (shadow passes and BVH bytes per frame, GPU frame time).
    Shadows {
        #[arg(long, default_value_t = 10_000)]
        objects: usize,
        #[arg(long, default_value_t = 8)]
        lights: usize,
        #[arg(long, default_value_t = 10)]
        frames: usize,
        /// Only the exact shadows' counters (rays per pixel, the skip rule's hit rate, BVH
        /// nodes visited per ray) of one static frame, no timings.
        #[arg(long)]
        counters: bool,
    },
    /// The editor's frames while dragging the spot, orbiting and moving the gizmo on the default
    /// scene, with `FlightHelmet` and the teapot, and with a million-triangle OBJ, at 1280x800,
    /// with the frame budget and without it; how long the full picture takes after the last
    /// input, its error against the reference, and an idle editor's frames and CPU over 10 s.
    Interactive {
        /// Which scenes: 0 the default scene, 1 with `FlightHelmet` and the teapot, 2 with the big OBJ.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0, 1, 2])]
        scenes: Vec<usize>,
        /// Pointer moves per gesture.
        #[arg(long, default_value_t = 30)]
        steps: u32,
        /// How long the idle editor is watched (figures are scaled to 10 s).
        #[arg(long, default_value_t = 10.0)]
        idle_seconds: f64,
        /// Skip comparing the settled picture with the reference renderer.
        #[arg(long)]
        no_reference: bool,
        /// The big OBJ of scene 2 (default: a generated million-triangle torus).
        #[arg(long)]
        big_model: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The editor's edit path on a generated scene: undo and redo of a move, history memory,
    /// deleting a subtree, autosave and import frames, each beside the way it was before.
    Editor {
        /// Entities in the generated scene (meshes, 64 lights, a group holding a tenth).
        #[arg(long, default_value_t = 100_000)]
        entities: usize,
        /// Repeats per timed figure (medians are reported).
        #[arg(long, default_value_t = 15)]
        repeats: usize,
        /// A model imported while frames are timed.
        #[arg(long, default_value = "assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf")]
        model: PathBuf,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn bench_interactive_command(
    scenes: &[usize],
    steps: u32,
    idle_seconds: f64,
    reference: bool,
    big_model: Option<PathBuf>,
    json: bool,
) -> anyhow::Result<()> {
    let options = crate::editor::bench_interactive::InteractiveOptions {
        steps,
        idle_seconds,
        big_model,
        reference,
        ..Default::default()
    };
    let figures = crate::editor::bench_interactive::run(&options, scenes)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&figures)?);
        return Ok(());
    }
    println!(
        "adapter {}, window {}x{}, budget {} ms",
        figures.adapter, figures.window[0], figures.window[1], figures.budget_ms
    );
    println!("idle: {} UI frames and {:.3} CPU s in 10 s", figures.idle_ui_frames_10s, figures.idle_cpu_seconds_10s);
    println!(
        "{:44} {:>10} {:>10} {:>10} {:>8} | without budget: {:>8} {:>8} {:>8}",
        "scene", "p50 ms", "p95 ms", "settle ms", "steps", "p50", "p95", "settle"
    );
    for s in &figures.scenes {
        println!(
            "{:44} {:>10.1} {:>10.1} {:>10.0} {:>8} | {:>24.1} {:>8.1} {:>8.0}",
            s.name,
            s.drag_frame_ms_p50,
            s.drag_frame_ms_p95,
            s.settle_ms,
            s.settled_max_error_steps.map_or_else(|| "-".to_owned(), |e| e.to_string()),
            s.without_budget.drag_frame_ms_p50,
            s.without_budget.drag_frame_ms_p95,
            s.without_budget.settle_ms,
        );
    }
    Ok(())
}

fn bench_editor_command(entities: usize, repeats: usize, model: &Path, json: bool) -> anyhow::Result<()> {
    let most = crate::scene::file::MAX_SCENE_ENTITIES;
    if entities > most {
        bail!("--entities {entities}: a scene holds at most {most} entities (docs/robustness.md); choose fewer");
    }
    let figures = crate::editor::bench::run(entities, repeats, Some(model))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&figures)?);
        return Ok(());
    }
    let value = serde_json::to_value(&figures)?;
    if let Some(map) = value.as_object() {
        for (key, value) in map {
            println!("{key:40} {value}");
        }
    }
    Ok(())
}

fn bench_command(quick: bool, write: Option<&Path>) -> anyhow::Result<()> {
    let plot = write.map(|path| {
        path.with_file_name(format!("{}-pareto.png", path.file_stem().unwrap_or_default().to_string_lossy()))
    });
    for path in write.iter().copied().chain(plot.as_deref()) {
        crate::atomic_write::check_output(path).map_err(anyhow::Error::msg)?;
    }
    let bar = progress::bar(crate::bench::run_steps(quick) as u64, "bench");
    let report = crate::bench::run(quick, plot.as_deref(), &|step| {
        bar.inc(1);
        bar.set_message(step.to_owned());
    });
    bar.finish_and_clear();
    let report = report?;
    match write {
        Some(path) => {
            let text = format!("{}\n{report}", PERFORMANCE_HEADER.trim_end());
            crate::atomic_write::write_atomic(path, text.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            println!("wrote {}", path.display());
        }
        None => println!("{report}"),
    }
    Ok(())
}

/// The hand-written part of `docs/performance.md`, above the measured tables.
const PERFORMANCE_HEADER: &str = include_str!("performance_header.md");

fn import_command(model_path: &Path, output: Option<&Path>, force: bool) -> anyhow::Result<()> {
    if !is_model_path(model_path) {
        bail!("{}: not a model file; expected a .obj, .gltf or .glb file", model_path.display());
    }
    let output = output.map_or_else(
        || {
            let stem = model_path.file_stem().unwrap_or_default().to_string_lossy();
            folder_of(model_path).join(format!("{stem}.lantern.ron"))
        },
        Path::to_path_buf,
    );
    check_import_output(model_path, &output, force)?;
    let (progress, bar) = progress::import(model_path);
    let model = load_model_with(model_path, &ImportOptions::default(), &progress);
    bar.finish_and_clear();
    let model = model?;
    for warning in &model.warnings {
        eprintln!("warning: {warning}");
    }
    let file = scene_for_model(model_path, &model, folder_of(&output), true);
    // What import writes, render reads: a model so large that its framing camera lands past
    // what a scene holds is refused here, not by the next command.
    if let Err(e) = SceneFile::from_ron_str(&file.to_ron_string(), &output.display().to_string()) {
        bail!("{}: the scene made for this model would not load: {e}", model_path.display());
    }
    file.save(&output)?;
    let written = file.entities[0].model.as_ref().map_or("", |m| m.path.as_str());
    if LoadContext::new(folder_of(&output)).refuse_outside(written).is_some() {
        eprintln!(
            "warning: the model {written:?} is outside the scene's folder; opening the scene will need \
             --allow-outside-paths (or put the scene beside the model)"
        );
    }
    println!(
        "wrote {} ({} nodes, {} triangles, referring to {})",
        output.display(),
        model.nodes.len(),
        model.triangle_count(),
        file.entities[0].model.as_ref().map_or("", |m| m.path.as_str())
    );
    Ok(())
}

/// Refuses, before any work, an import output that is not a scene file, that is the model
/// itself (through any link), or that exists when `force` is not given.
fn check_import_output(model_path: &Path, output: &Path, force: bool) -> anyhow::Result<()> {
    let is_scene = output.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if !is_scene {
        bail!("{}: the output must be a scene file ending in .lantern.ron", output.display());
    }
    if let (Ok(model), Ok(out)) = (fs::canonicalize(model_path), fs::canonicalize(output))
        && model == out
    {
        bail!("{}: the output is the model being imported; choose another file with -o", output.display());
    }
    if !force && fs::symlink_metadata(output).is_ok() {
        bail!("{}: already exists; pass --force to replace it, or choose another file with -o", output.display());
    }
    Ok(())
}

fn render_command(
    mut loaded: Scene,
    output: &Path,
    (width, height): (u32, u32),
    (options, shadows): (&ViewOptions, ShadowArgs),
    force_reference: bool,
) -> anyhow::Result<()> {
    // Refused before the render, not after it (the write refuses too).
    crate::atomic_write::check_output(output).map_err(anyhow::Error::msg)?;
    let mut view = scene_view(&mut loaded, options)?;
    view.shadows = shadows.apply(view.shadows)?;
    let start = Instant::now();
    let (image, renderer) = if force_reference {
        (progress::reference_render(&view, width, height).to_linear_image(), Renderer::Reference { fallback: false })
    } else {
        render_with_fallback(&view, width, height)?
    };
    let elapsed = start.elapsed();
    image.save(output)?;
    let by = match renderer {
        Renderer::Gpu(name) => format!("GPU: {name}"),
        Renderer::Reference { .. } => "f64 reference renderer".into(),
    };
    println!("wrote {} ({width}x{height}, {by}, {})", output.display(), millis(elapsed));
    Ok(())
}

fn accuracy_command(
    (mut loaded, scene): (Scene, Option<&Path>),
    (width, height): (u32, u32),
    (options, shadows): (&ViewOptions, ShadowArgs),
    heatmap: Option<&Path>,
) -> anyhow::Result<()> {
    if let Some(path) = heatmap {
        crate::atomic_write::check_output(path).map_err(anyhow::Error::msg)?;
    }
    let mut view = scene_view(&mut loaded, options)?;
    view.shadows = shadows.apply(view.shadows)?;
    let mut gpu = match HeadlessRenderer::new() {
        Ok(gpu) => gpu,
        Err(e) => bail!("accuracy compares the GPU with the reference and needs a GPU adapter: {e}"),
    };
    // The first frame pays for pipeline compilation and uploads; time a second, steady one.
    gpu.render(&view, width, height)?;
    let start = Instant::now();
    let gpu_image = gpu.render(&view, width, height)?;
    let gpu_time = start.elapsed();
    let start = Instant::now();
    let tracer = crate::reference::Tracer::new(&view, width, height);
    let reference = progress::reference_render_with(&tracer, height);
    let reference_time = start.elapsed();
    let comparison = Comparison::new(&gpu_image, &reference, &tracer);
    println!("scene: {}", scene.map_or_else(|| "<built-in default scene>".into(), |p| p.display().to_string()));
    println!("size: {width}x{height}, {} triangles, {} lights", view.triangle_count(), view.lights.len());
    let shadowed = view.lights.iter().filter(|l| l.shadows).count();
    if shadowed > 0 {
        let s = view.shadows;
        let technique = match s.technique {
            crate::scene::ShadowTechnique::Exact => "exact".to_owned(),
            crate::scene::ShadowTechnique::Maps => format!("maps of {} texels, PCF {}", s.map_size, s.pcf),
        };
        println!("shadows: {shadowed} lights, GPU {technique}, reference exact");
    }
    println!("GPU ({}): {} per frame", gpu.context.describe(), millis(gpu_time));
    println!("reference (f64, {} threads): {}", rayon::current_num_threads(), millis(reference_time));
    println!("{}", comparison.report());
    if let Some(path) = heatmap {
        let mut bytes = Vec::new();
        comparison
            .heatmap(&reference)
            .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .context("encoding the heatmap")?;
        crate::atomic_write::write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
        println!("heatmap: {}", path.display());
    }
    Ok(())
}
