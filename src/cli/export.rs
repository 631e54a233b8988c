//! `lantern export`: a scene (or model) to glTF 2.0, refusing outputs that would replace what
//! the run reads or a file that exists (unless `--force`), written atomically.

use std::path::Path;

use anyhow::{Context as _, bail};
use glam::DVec3;

use crate::export::files::{check_target, inputs, missing_models, targets, write_files};
use crate::export::gltf::{Container, ExportSnapshot};
use crate::scene::Scene;

/// The fidelity report through the active camera, light meshes hidden (the file has none), and
/// its heatmaps written into `heatmaps`.
fn fidelity_report(
    scene: &mut Scene,
    (width, height): (u32, u32),
    heatmaps: Option<&Path>,
) -> anyhow::Result<crate::export::report::FidelityReport> {
    let options = crate::scene::view::ViewOptions { hide_light_meshes: true, ..Default::default() };
    let view = super::scene_view(scene, &options)?;
    let report = crate::export::report::fidelity(scene, &view, width, height);
    if let Some(dir) = heatmaps {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot make the folder", dir.display()))?;
        let mut pictures = vec![("all-lights".to_owned(), &report.all_steps)];
        for (light, steps) in report.lights.iter().zip(&report.light_steps) {
            let name: String =
                light.name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
            pictures.push((format!("light-{name}"), steps));
        }
        for (name, steps) in pictures {
            let path = dir.join(format!("{name}.png"));
            let mut png = Vec::new();
            crate::export::report::heatmap(steps, width, height)
                .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
            crate::atomic_write::write_atomic(&path, &png)
                .with_context(|| format!("{}: cannot write it", path.display()))?;
        }
    }
    Ok(report)
}

/// Where the file's coordinates start (`--origin`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Origin {
    /// The world's origin: translations as they are.
    World,
    /// The centre of the box over everything drawn.
    Scene,
    /// The active camera's position.
    Camera,
    At(DVec3),
}

pub fn parse_origin(text: &str) -> Result<Origin, String> {
    match text {
        "world" => Ok(Origin::World),
        "scene" => Ok(Origin::Scene),
        "camera" => Ok(Origin::Camera),
        _ => {
            let parts: Vec<f64> =
                text.split(',').map(|p| p.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| {
                    format!("expected `world`, `scene`, `camera` or X,Y,Z (three numbers), found {text:?}")
                })?;
            match parts.as_slice() {
                [x, y, z] if parts.iter().all(|v| crate::elements::representable(*v)) => {
                    Ok(Origin::At(DVec3::new(*x, *y, *z)))
                }
                _ => {
                    Err(format!("expected `world`, `scene`, `camera` or X,Y,Z (three finite numbers), found {text:?}"))
                }
            }
        }
    }
}

/// What the command was asked.
#[expect(clippy::struct_excessive_bools, reason = "the command's independent flags")]
pub struct ExportArgs<'a> {
    pub scene_path: Option<&'a Path>,
    pub output: &'a Path,
    pub embed: bool,
    pub force: bool,
    pub allow_missing: bool,
    pub origin: Origin,
    /// The fidelity report's image size and heatmap folder, when asked for.
    pub report: Option<((u32, u32), Option<&'a Path>)>,
    pub json: bool,
}

pub fn run(mut scene: Scene, args: &ExportArgs<'_>) -> anyhow::Result<()> {
    let output = args.output;
    let container = match output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("glb") if args.embed => bail!("{}: --embed is for .gltf files (a .glb holds its data)", output.display()),
        Some("glb") => Container::Glb,
        Some("gltf") => Container::Gltf { embed: args.embed },
        _ => bail!("{}: the output must end in .glb or .gltf", output.display()),
    };
    let stem = output.file_stem().map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned());
    let folder = output.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !folder.is_dir() {
        bail!("{}: the folder {} does not exist", output.display(), folder.display());
    }
    let inputs = inputs(&mut scene, args.scene_path);
    let missing = missing_models(&mut scene);
    let snapshot = ExportSnapshot::take(&mut scene);
    let origin = match args.origin {
        Origin::World => DVec3::ZERO,
        Origin::At(at) => at,
        Origin::Scene => snapshot.bounds().map_or(DVec3::ZERO, |(lo, hi)| (lo + hi) / 2.0),
        Origin::Camera => crate::scene::view::find_camera(&mut scene, None)
            .map(|camera| camera.position())
            .map_err(|e| anyhow::anyhow!("--origin camera: {e}"))?,
    };
    let name = output.file_name().map_or_else(|| output.display().to_string(), |n| n.to_string_lossy().into_owned());
    let bar = super::progress::bar(1000, &name);
    let report = |stage: &'static str, fraction: f32| {
        bar.set_message(format!("{name}: {stage}"));
        bar.set_position((f64::from(fraction) * 1000.0) as u64);
        true
    };
    let exported = snapshot.build(&stem, container, origin, &report)?;
    let files = targets(&exported, output);
    // Every target is checked before any is written.
    for path in &files {
        check_target(path, &inputs, args.force).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    write_files(&exported, output, &report).map_err(|e| anyhow::anyhow!("{e}"))?;
    bar.finish_and_clear();
    drop(snapshot);
    let summary = &exported.summary;
    let fidelity = match args.report {
        Some(((width, height), heatmaps)) => Some(fidelity_report(&mut scene, (width, height), heatmaps)?),
        None => None,
    };
    if args.json {
        let report = serde_json::json!({
            "output": output.display().to_string(),
            "files": files.iter().zip(&exported.files).map(|(p, f)| serde_json::json!({ "path": p.display().to_string(), "bytes": f.len() })).collect::<Vec<_>>(),
            "summary": summary,
            "missing": missing,
            "fidelity": fidelity,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "wrote {} ({} nodes, {} meshes, {} materials, {} textures, {} lights, {} cameras, {} triangles{})",
            output.display(),
            summary.nodes,
            summary.meshes,
            summary.materials,
            summary.textures,
            summary.lights,
            summary.cameras,
            summary.triangles,
            if files.len() == 1 { String::new() } else { format!("; {} files beside it", files.len() - 1) },
        );
        if !summary.hidden.is_empty() {
            println!("left out, hidden: {}", summary.hidden.join(", "));
        }
        for note in &summary.approximations {
            println!("approximated: {note}");
        }
        if let Some(report) = &fidelity {
            println!(
                "a reader of the standard values alone against Lantern (f64 reference, {}x{}, 8-bit steps):",
                report.width, report.height
            );
            for light in report.lights.iter().chain([&report.all]) {
                println!(
                    "  {}: max {}, mean {:.3}, {} pixels over 1",
                    light.name, light.max_steps, light.mean_steps, light.pixels_over_one_step
                );
            }
        }
    }
    if !missing.is_empty() {
        let list = missing.join(", ");
        if args.allow_missing {
            eprintln!("warning: left out, their models are missing: {list}");
        } else {
            bail!("left out, their models are missing: {list} (the file was written; --allow-missing accepts this)");
        }
    }
    Ok(())
}
