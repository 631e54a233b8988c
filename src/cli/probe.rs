//! `lantern probe SCENE --pixel X,Y`: why a pixel has its colour ([`crate::probe`]), with the
//! GPU's own value for the pixel beside the reference's, as text or JSON.

use glam::DVec3;
use serde_json::{Value, json};

use crate::probe::{Report, kind_name, share, srgb8};
use crate::reference::Probe;
use crate::scene::Scene;
use crate::scene::view::{SceneView, ViewOptions};
use crate::shading::linear_to_srgb8;

fn rgb(c: DVec3) -> Value {
    json!([c.x, c.y, c.z])
}

/// The GPU's sRGB value at the pixel (`None` without an adapter), and which renderer drew it.
struct Gpu {
    value: Option<[u8; 3]>,
    renderer: String,
}

fn difference(report: &Report, gpu: &Gpu) -> Option<[i32; 3]> {
    let reference = srgb8(report.color());
    gpu.value.map(|g| [0, 1, 2].map(|c| i32::from(g[c]) - i32::from(reference[c])))
}

/// Runs `lantern probe`.
pub fn run(
    scene: Scene,
    pixel: (u32, u32),
    size: (u32, u32),
    camera: Option<String>,
    json_output: bool,
) -> anyhow::Result<()> {
    let (report, gpu) = gather(scene, pixel, size, camera)?;
    if json_output {
        println!("{}", serde_json::to_string_pretty(&to_json(&report, &gpu))?);
    } else {
        print_text(&report, &gpu);
    }
    Ok(())
}

/// Probes the pixel and renders it on the GPU.
fn gather(
    mut scene: Scene,
    (x, y): (u32, u32),
    (width, height): (u32, u32),
    camera: Option<String>,
) -> anyhow::Result<(Report, Gpu)> {
    if x >= width || y >= height {
        anyhow::bail!("pixel {x},{y} lies outside the {width}x{height} image (pixels count from 0,0 at the top left)");
    }
    let view = SceneView::extract(&mut scene, &ViewOptions { camera, ..ViewOptions::default() })?;
    let report = crate::probe::probe(&mut scene, &view, (x, y), (width, height));
    let gpu = match super::render_with_fallback(&view, width, height) {
        Ok((image, super::Renderer::Gpu(name))) => {
            let [r, g, b, _] = image.pixel(x, y);
            Gpu { value: Some([r, g, b].map(|c| linear_to_srgb8(f64::from(c)))), renderer: name }
        }
        Ok((_, super::Renderer::Reference { .. })) => Gpu { value: None, renderer: "none (no GPU adapter)".to_owned() },
        Err(e) => Gpu { value: None, renderer: format!("none ({e})") },
    };
    Ok((report, gpu))
}

fn to_json(report: &Report, gpu: &Gpu) -> Value {
    let color = report.color();
    let lights: Vec<Value> = report
        .rows
        .iter()
        .map(|r| {
            let t = &r.terms;
            json!({
                "name": r.name, "id": r.id, "kind": kind_name(r.kind), "reaches": t.reaches,
                "n_dot_l": t.n_dot_l, "r_dot_e": t.r_dot_e, "distance": t.distance,
                "attenuation": t.attenuation, "spot_factor": t.spot_factor, "shadowed": t.shadowed,
                "ambient": rgb(t.ambient), "diffuse": rgb(t.diffuse), "specular": rgb(t.specular),
                "total": rgb(if t.reaches { t.total() } else { DVec3::ZERO }),
                "share": share(t.total(), color),
                "skipped_by_gpu_mask": r.skipped,
                "skip_cost": rgb(if r.skipped && t.reaches { t.total() } else { DVec3::ZERO }),
            })
        })
        .collect();
    let surface = match &report.probe {
        Probe::Surface(s) => json!({
            "position": rgb(s.position), "normal": rgb(s.normal), "eye": rgb(s.eye),
            "material": {
                "ambient": rgb(s.material.ambient), "diffuse": rgb(s.material.diffuse),
                "specular": rgb(s.material.specular), "shininess": s.material.shininess,
            },
            "emissive": rgb(s.emissive),
        }),
        _ => Value::Null,
    };
    json!({
        "pixel": [report.pixel.0, report.pixel.1], "size": [report.size.0, report.size.1], "hit": report.what(),
        "entity": report.entity.as_ref().map(|(_, name)| name.clone()),
        "entity_id": report.entity.as_ref().map(|(id, _)| *id),
        "surface": surface,
        "lights": lights,
        "total": rgb(color),
        "srgb8": srgb8(color),
        "gpu_srgb8": gpu.value,
        "gpu_renderer": gpu.renderer,
        "difference": difference(report, gpu),
    })
}

fn print_text(report: &Report, gpu: &Gpu) {
    let printable = super::inspect::printable;
    let ((x, y), (width, height), color) = (report.pixel, report.size, report.color());
    println!("pixel {x},{y} of {width}x{height}: {}", report.what());
    if let Some((id, name)) = &report.entity {
        println!("entity: {} (id {id})", printable(name));
    }
    if let Probe::Surface(s) = &report.probe {
        let v = |c: DVec3| format!("({:.4}, {:.4}, {:.4})", c.x, c.y, c.z);
        println!("position {}  normal {}", v(s.position), v(s.normal));
        println!(
            "material: k_a {}  k_d {}  k_s {}  p {}  emission {}",
            v(s.material.ambient),
            v(s.material.diffuse),
            v(s.material.specular),
            s.material.shininess,
            v(s.emissive)
        );
        println!();
        println!(
            "{:<16} {:>7} {:>7} {:>9} {:>8} {:>6} {:>6}  {:<26} {:<26} {:<26} {:>6}  gpu mask",
            "light", "L.n", "R.e", "distance", "atten.", "spot", "shadow", "ambient", "diffuse", "specular", "share"
        );
        for r in &report.rows {
            let t = &r.terms;
            let mask = if !r.skipped {
                "evaluated".to_owned()
            } else if t.reaches {
                format!("skipped, cost {}", v(t.total()))
            } else {
                "skipped (adds nothing)".to_owned()
            };
            println!(
                "{:<16} {:>7.4} {:>7.4} {:>9} {:>8.4} {:>6.3} {:>6}  {:<26} {:<26} {:<26} {:>5.1}%  {mask}",
                printable(&r.name),
                t.n_dot_l,
                t.r_dot_e,
                t.distance.map_or_else(|| "-".to_owned(), |d| format!("{d:.4}")),
                t.attenuation,
                t.spot_factor,
                if t.shadowed { "yes" } else { "no" },
                v(t.ambient),
                v(t.diffuse),
                v(t.specular),
                share(t.total(), color) * 100.0,
            );
        }
        println!();
    }
    println!("total (linear): ({:.6}, {:.6}, {:.6})", color.x, color.y, color.z);
    println!("reference sRGB8: {:?}", srgb8(color));
    match (gpu.value, difference(report, gpu)) {
        (Some(g), Some(d)) => println!("GPU sRGB8: {g:?} ({}); difference {d:?}", gpu.renderer),
        _ => println!("GPU sRGB8: {}", gpu.renderer),
    }
}
