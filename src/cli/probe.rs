//! `lantern probe SCENE --pixel X,Y`: why a pixel has its colour. The reference renderer traces
//! the pixel's centre and reports the surface hit and every light's terms, which add up exactly
//! to the colour it renders; beside them, whether the GPU's light mask skips each light there,
//! and the GPU's own value for the pixel.

use glam::DVec3;
use serde_json::{Value, json};

use crate::reference::{Probe, Tracer};
use crate::scene::Scene;
use crate::scene::components::{EntityId, Light, LightKind, Name};
use crate::scene::view::{SceneView, ViewOptions};
use crate::shading::{LightTerms, linear_to_srgb8};

/// One light's row of the report.
struct LightRow {
    id: u64,
    name: String,
    kind: LightKind,
    terms: LightTerms,
    /// Skipped by the GPU's light mask for the draw hit (never for lights past 256).
    skipped: bool,
}

fn rgb(c: DVec3) -> Value {
    json!([c.x, c.y, c.z])
}

fn srgb8(c: DVec3) -> [u8; 3] {
    [c.x, c.y, c.z].map(linear_to_srgb8)
}

/// The share of `part` in `whole`: the sum of its channels over the whole's (0 for a black whole).
fn share(part: DVec3, whole: DVec3) -> f64 {
    let whole = whole.x + whole.y + whole.z;
    if whole > 0.0 { (part.x + part.y + part.z) / whole } else { 0.0 }
}

fn kind_name(kind: LightKind) -> &'static str {
    match kind {
        LightKind::Directional => "directional",
        LightKind::Point => "point",
        LightKind::Spot { .. } => "spot",
    }
}

/// Names of entities by id.
fn names(scene: &mut Scene) -> std::collections::HashMap<u64, String> {
    let world = &mut scene.world;
    world.query::<(&EntityId, &Name)>().iter(world).map(|(id, name)| (id.0, name.0.clone())).collect()
}

/// Everything the probe found, for either output.
struct Report {
    pixel: (u32, u32),
    size: (u32, u32),
    probe: Probe,
    entity: Option<(u64, String)>,
    rows: Vec<LightRow>,
    gpu: Option<[u8; 3]>,
    renderer: String,
}

impl Report {
    fn color(&self) -> DVec3 {
        self.probe.color()
    }

    fn what(&self) -> &'static str {
        match &self.probe {
            Probe::Surface(_) => "surface",
            Probe::Unlit { .. } => "light mesh (unlit)",
            Probe::Background { .. } => "background",
        }
    }

    fn difference(&self) -> Option<[i32; 3]> {
        let reference = srgb8(self.color());
        self.gpu.map(|g| [0, 1, 2].map(|c| i32::from(g[c]) - i32::from(reference[c])))
    }
}

/// Runs `lantern probe`.
pub fn run(
    scene: Scene,
    pixel: (u32, u32),
    size: (u32, u32),
    camera: Option<String>,
    json_output: bool,
) -> anyhow::Result<()> {
    let report = gather(scene, pixel, size, camera)?;
    if json_output {
        println!("{}", serde_json::to_string_pretty(&to_json(&report))?);
    } else {
        print_text(&report);
    }
    Ok(())
}

/// Traces the pixel, renders it on the GPU, and names what was found.
fn gather(
    mut scene: Scene,
    (x, y): (u32, u32),
    (width, height): (u32, u32),
    camera: Option<String>,
) -> anyhow::Result<Report> {
    if x >= width || y >= height {
        anyhow::bail!("pixel {x},{y} lies outside the {width}x{height} image (pixels count from 0,0 at the top left)");
    }
    let view = SceneView::extract(&mut scene, &ViewOptions { camera, ..ViewOptions::default() })?;
    let names = names(&mut scene);
    let kinds: std::collections::HashMap<u64, LightKind> = {
        let world = &mut scene.world;
        world.query::<(&EntityId, &Light)>().iter(world).map(|(id, l)| (id.0, l.kind)).collect()
    };
    let tracer = Tracer::new(&view, width, height);
    let probe = tracer.probe(f64::from(x) + 0.5, f64::from(y) + 0.5);

    let (gpu, renderer) = match super::render_with_fallback(&view, width, height) {
        Ok((image, super::Renderer::Gpu(name))) => {
            let [r, g, b, _] = image.pixel(x, y);
            (Some([r, g, b].map(|c| linear_to_srgb8(f64::from(c)))), name)
        }
        Ok((_, super::Renderer::Reference { .. })) => (None, "none (no GPU adapter)".to_owned()),
        Err(e) => (None, format!("none ({e})")),
    };

    let (entity, rows) = match &probe {
        Probe::Surface(surface) => {
            let draw = &view.draws[surface.draw as usize];
            let mask = crate::render::draw_list::light_mask_of_draw(&view, surface.draw as usize);
            let rows: Vec<LightRow> = surface
                .lights
                .iter()
                .zip(&view.light_ids)
                .enumerate()
                .map(|(i, (terms, &id))| LightRow {
                    id,
                    name: names.get(&id).cloned().unwrap_or_default(),
                    kind: kinds.get(&id).copied().unwrap_or(LightKind::Point),
                    terms: *terms,
                    skipped: i < 256 && mask.is_some_and(|m| m[i / 32] & (1 << (i % 32)) == 0),
                })
                .collect();
            (Some((draw.entity_id, names.get(&draw.entity_id).cloned().unwrap_or_default())), rows)
        }
        Probe::Unlit { draw, .. } => {
            let id = view.draws[*draw as usize].entity_id;
            (Some((id, names.get(&id).cloned().unwrap_or_default())), Vec::new())
        }
        Probe::Background { .. } => (None, Vec::new()),
    };
    Ok(Report { pixel: (x, y), size: (width, height), probe, entity, rows, gpu, renderer })
}

fn to_json(report: &Report) -> Value {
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
        "gpu_srgb8": report.gpu,
        "gpu_renderer": report.renderer,
        "difference": report.difference(),
    })
}

fn print_text(report: &Report) {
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
    match (report.gpu, report.difference()) {
        (Some(g), Some(d)) => println!("GPU sRGB8: {g:?} ({}); difference {d:?}", report.renderer),
        _ => println!("GPU sRGB8: {}", report.renderer),
    }
}
