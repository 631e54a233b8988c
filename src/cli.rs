//! The command line: `lantern render`, `lantern accuracy`, and what runs with no command.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::{Parser, Subcommand};

use crate::accuracy::Comparison;
use crate::image_io::LinearImage;
use crate::render::RenderError;
use crate::render::headless::HeadlessRenderer;
use crate::scene::SceneFile;
use crate::scene::view::{SceneView, ViewOptions};

/// Lantern: light 3D scenes by hand with a classic Phong model, measured against an f64 reference.
#[derive(Parser, Debug)]
#[command(name = "lantern", version)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene file (or the built-in default scene) to PNG (8-bit sRGB) or EXR (linear float).
    Render {
        /// Scene file; the built-in default scene when left out.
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
    },
    /// Render on the GPU and with the f64 reference renderer, and report the difference.
    Accuracy {
        /// Scene file; the built-in default scene when left out.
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
    },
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

/// The scene file at `path`, or the built-in default scene.
pub fn load_scene(path: Option<&Path>) -> anyhow::Result<SceneFile> {
    match path {
        Some(path) => Ok(SceneFile::load(path)?),
        None => Ok(SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "<built-in default scene>")?),
    }
}

/// Extracts the view to render.
pub fn scene_view(file: &SceneFile, options: &ViewOptions) -> anyhow::Result<SceneView> {
    let mut scene = file.to_scene();
    Ok(SceneView::extract(&mut scene, options)?)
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

/// Renders on the GPU, or with the reference renderer when there is no adapter at all.
pub fn render_with_fallback(view: &SceneView, width: u32, height: u32) -> anyhow::Result<(LinearImage, Renderer)> {
    match HeadlessRenderer::new() {
        Ok(mut gpu) => {
            let image = gpu.render(view, width, height)?;
            Ok((image, Renderer::Gpu(gpu.context.describe())))
        }
        Err(RenderError::NoAdapter(e)) => {
            eprintln!(
                "warning: no GPU adapter ({e}); rendering with the f64 reference renderer instead \
                 (slower, same image). Install mesa-vulkan-drivers for a software GPU."
            );
            Ok((
                crate::reference::render(view, width, height).to_linear_image(),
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
    match args.command {
        None => {
            eprintln!(
                "The interactive editor is not built yet; rendering the built-in default scene instead \
                 (see `lantern --help`)."
            );
            render_command(None, Path::new("lantern.png"), (1280, 720), &ViewOptions::default(), false)
        }
        Some(Command::Render { scene, output, size, camera, hide_light_meshes, reference }) => {
            render_command(scene.as_deref(), &output, size, &ViewOptions { camera, hide_light_meshes }, reference)
        }
        Some(Command::Accuracy { scene, size, camera, heatmap }) => accuracy_command(
            scene.as_deref(),
            size,
            &ViewOptions { camera, hide_light_meshes: false },
            heatmap.as_deref(),
        ),
    }
}

fn render_command(
    scene: Option<&Path>,
    output: &Path,
    (width, height): (u32, u32),
    options: &ViewOptions,
    force_reference: bool,
) -> anyhow::Result<()> {
    let file = load_scene(scene)?;
    let view = scene_view(&file, options)?;
    let start = Instant::now();
    let (image, renderer) = if force_reference {
        (crate::reference::render(&view, width, height).to_linear_image(), Renderer::Reference { fallback: false })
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
    scene: Option<&Path>,
    (width, height): (u32, u32),
    options: &ViewOptions,
    heatmap: Option<&Path>,
) -> anyhow::Result<()> {
    let file = load_scene(scene)?;
    let view = scene_view(&file, options)?;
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
    let reference = tracer.render();
    let reference_time = start.elapsed();
    let comparison = Comparison::new(&gpu_image, &reference, &tracer);
    println!("scene: {}", scene.map_or_else(|| "<built-in default scene>".into(), |p| p.display().to_string()));
    println!("size: {width}x{height}, {} triangles, {} lights", view.triangle_count(), view.lights.len());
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
