//! `lantern inspect FILE [--json]`: what a scene or model holds, for people and for scripts.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use bevy_ecs::prelude::*;
use serde::Serialize;

use crate::assets::library::{MeshKey, MeshLibrary};
use crate::import::is_model_path;
use crate::scene::components::{Camera, EntityId, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection};
use crate::scene::model::{ModelNodeOf, ModelRoot};
use crate::scene::{Scene, SceneFile};

/// One entity as the report shows it: typed, its optional parts boxed, so a report of a million
/// entities takes what their fields take (a tree of `serde_json::Value` maps took 4 KB an entity).
#[derive(Serialize)]
struct EntityReport {
    id: Option<u64>,
    name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    model_node: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    missing: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    model: Option<Box<ModelReport>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<Box<MeshReport>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    material: Option<Box<MaterialReport>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    light: Option<Box<LightReport>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    camera: Option<Box<CameraReport>>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    children: Vec<EntityReport>,
}

#[derive(Serialize)]
struct ModelReport {
    path: String,
    resolved: String,
    missing: Option<String>,
}

#[derive(Serialize)]
struct MeshReport {
    label: String,
    triangles: usize,
    vertices: usize,
    closed: bool,
}

#[derive(Serialize)]
struct MaterialReport {
    ambient: [f64; 3],
    diffuse: [f64; 3],
    specular: [f64; 3],
    shininess: f64,
    emissive: [f64; 3],
    diffuse_texture: Option<TextureReport>,
}

#[derive(Serialize)]
struct TextureReport {
    label: String,
    width: u32,
    height: u32,
    levels: usize,
}

#[derive(Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum LightKindReport {
    Directional,
    Point,
    Spot { cutoff_deg: f64, exponent: f64 },
}

#[derive(Serialize)]
struct LightReport {
    kind: LightKindReport,
    color: [f64; 3],
    attenuation: [f64; 3],
}

#[derive(Serialize)]
#[serde(rename_all = "lowercase")]
enum CameraReport {
    Perspective { fov_y_deg: f64, near: f64 },
    Orthographic { height: f64, near: f64, far: f64 },
}

/// The whole report.
#[derive(Serialize)]
pub struct Report {
    file: String,
    kind: &'static str,
    triangles: usize,
    bounds: Option<BoundsReport>,
    entity_count: usize,
    lights: usize,
    cameras: usize,
    entities: Vec<EntityReport>,
    warnings: Vec<String>,
}

#[derive(Serialize)]
struct BoundsReport {
    min: [f64; 3],
    max: [f64; 3],
}

/// One entity, without its children.
fn entity_report(world: &World, entity: Entity, library: &mut MeshLibrary) -> EntityReport {
    let e = world.entity(entity);
    let node = e.get::<ModelNodeOf>();
    EntityReport {
        id: e.get::<EntityId>().map(|i| i.0),
        name: e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default(),
        model_node: node.map(|n| n.key.clone()),
        missing: node.filter(|n| n.base.is_none()).map(|_| true),
        model: e.get::<ModelRoot>().map(|root| {
            Box::new(ModelReport {
                path: root.path.clone(),
                resolved: root.resolved.display().to_string(),
                missing: root.missing.clone(),
            })
        }),
        mesh: e.get::<MeshComponent>().map(|mesh| {
            let data = library.get_or_build(&mesh.0);
            let label = match &mesh.0 {
                MeshKey::Ref(r) => format!("{r:?}"),
                MeshKey::Model { index, .. } => format!("model mesh {index}"),
                other => format!("{other:?}"),
            };
            Box::new(MeshReport {
                label,
                triangles: data.triangle_count(),
                vertices: data.positions.len(),
                closed: data.closed,
            })
        }),
        material: e.get::<PhongMaterial>().map(|m| {
            Box::new(MaterialReport {
                ambient: m.ambient.to_array(),
                diffuse: m.diffuse.to_array(),
                specular: m.specular.to_array(),
                shininess: m.shininess,
                emissive: m.emissive.to_array(),
                diffuse_texture: m.diffuse_texture.as_ref().map(|t| TextureReport {
                    label: t.texture.label.clone(),
                    width: t.texture.width(),
                    height: t.texture.height(),
                    levels: t.texture.levels.len(),
                }),
            })
        }),
        light: e.get::<Light>().map(|light| {
            let a = light.attenuation;
            Box::new(LightReport {
                kind: match light.kind {
                    LightKind::Directional => LightKindReport::Directional,
                    LightKind::Point => LightKindReport::Point,
                    LightKind::Spot { cutoff_deg, exponent } => LightKindReport::Spot { cutoff_deg, exponent },
                },
                color: light.color.to_array(),
                attenuation: [a.constant, a.linear, a.quadratic],
            })
        }),
        camera: e.get::<Camera>().map(|camera| {
            Box::new(match camera.projection {
                Projection::Perspective { fov_y_deg, near } => CameraReport::Perspective { fov_y_deg, near },
                Projection::Orthographic { height, near, far } => CameraReport::Orthographic { height, near, far },
            })
        }),
        children: Vec::new(),
    }
}

/// The entities in depth-first order, each with its depth, walked with an explicit stack.
fn depth_first(children: &HashMap<Option<Entity>, Vec<Entity>>) -> Vec<(Entity, usize)> {
    let mut order = Vec::new();
    let mut stack: Vec<(Entity, usize)> =
        children.get(&None).map(|roots| roots.iter().rev().map(|&e| (e, 0)).collect()).unwrap_or_default();
    while let Some((entity, depth)) = stack.pop() {
        order.push((entity, depth));
        if let Some(kids) = children.get(&Some(entity)) {
            stack.extend(kids.iter().rev().map(|&k| (k, depth + 1)));
        }
    }
    order
}

/// The root entities, each with its children, built bottom up (no recursion, so a chain of any
/// depth is fine here).
fn tree(
    world: &World,
    children: &HashMap<Option<Entity>, Vec<Entity>>,
    library: &mut MeshLibrary,
) -> Vec<EntityReport> {
    let mut built: HashMap<Entity, EntityReport> = HashMap::new();
    for &(entity, _) in depth_first(children).iter().rev() {
        let mut v = entity_report(world, entity, library);
        if let Some(kids) = children.get(&Some(entity)) {
            v.children = kids.iter().filter_map(|k| built.remove(k)).collect();
        }
        built.insert(entity, v);
    }
    children.get(&None).map(|roots| roots.iter().filter_map(|r| built.remove(r)).collect()).unwrap_or_default()
}

/// The whole report.
pub fn report(path: &Path, scene: &mut Scene) -> Report {
    let (triangles, bounds) = scene.mesh_stats();
    let world = &mut scene.world;
    let mut rows: Vec<(u64, Entity, Option<Entity>)> = world
        .query::<(Entity, &EntityId, Option<&ChildOf>)>()
        .iter(world)
        .map(|(e, id, parent)| (id.0, e, parent.map(ChildOf::parent)))
        .collect();
    rows.sort_by_key(|r| r.0);
    let mut children: HashMap<Option<Entity>, Vec<Entity>> = HashMap::new();
    for (_, e, parent) in &rows {
        children.entry(*parent).or_default().push(*e);
    }
    let mut library = std::mem::take(&mut *world.resource_mut::<MeshLibrary>());
    let entities = tree(world, &children, &mut library);
    *world.resource_mut::<MeshLibrary>() = library;
    let lights = world.query::<&Light>().iter(world).count();
    let cameras = world.query::<&Camera>().iter(world).count();
    Report {
        file: path.display().to_string(),
        kind: if is_model_path(path) { "model" } else { "scene" },
        triangles,
        bounds: bounds.map(|(lo, hi)| BoundsReport { min: lo.to_array(), max: hi.to_array() }),
        entity_count: rows.len(),
        lights,
        cameras,
        entities,
        warnings: scene.warnings().to_vec(),
    }
}

/// `text` with control characters (terminal escape sequences among them) and bidirectional
/// formatting characters (which reorder what a terminal shows, "Trojan Source") written as
/// `\u{1b}`, so a name in a file cannot drive or disguise the terminal it is printed on.
pub fn printable(text: &str) -> String {
    let bidi =
        |c: char| matches!(c, '\u{061C}' | '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}');
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() || bidi(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

/// A value as JSON text, as the text report quotes it.
fn json_text(value: &impl Serialize) -> String {
    serde_json::to_string(value).unwrap_or_default()
}

fn print_tree(roots: &[EntityReport]) {
    let mut stack: Vec<(&EntityReport, usize)> = roots.iter().rev().map(|e| (e, 0)).collect();
    while let Some((e, depth)) = stack.pop() {
        let mut line = format!("{:indent$}- ", "", indent = depth.min(INDENTED_DEPTH) * 2);
        if depth > INDENTED_DEPTH {
            let _ = write!(line, "[depth {depth}] ");
        }
        let _ = write!(line, "{} (id {})", e.name, json_text(&e.id));
        if let Some(key) = &e.model_node {
            let _ = write!(line, " [node {key}]");
        }
        if e.missing == Some(true) {
            line.push_str(" MISSING");
        }
        if let Some(model) = &e.model {
            let _ = write!(line, " model {}", json_text(&model.path));
            if model.missing.is_some() {
                line.push_str(" (could not be loaded)");
            }
        }
        if let Some(mesh) = &e.mesh {
            let _ = write!(line, " mesh: {} ({} triangles)", mesh.label, mesh.triangles);
        }
        if let Some(m) = &e.material {
            let _ = write!(
                line,
                " k_d {} k_s {} p {}",
                json_text(&m.diffuse),
                json_text(&m.specular),
                json_text(&m.shininess)
            );
            if let Some(t) = &m.diffuse_texture {
                let _ = write!(line, " texture {} {}x{}", json_text(&t.label), t.width, t.height);
            }
        }
        if let Some(l) = &e.light {
            let _ = write!(line, " light {} colour {}", json_text(&l.kind), json_text(&l.color));
        }
        if let Some(c) = &e.camera {
            let _ = write!(line, " camera {}", json_text(c.as_ref()));
        }
        println!("{}", printable(&line));
        stack.extend(e.children.iter().rev().map(|k| (k, depth + 1)));
    }
}

/// Runs `lantern inspect`.
pub fn run(path: &Path, json_output: bool, import: crate::import::ImportOptions) -> anyhow::Result<()> {
    let mut scene = if is_model_path(path) {
        super::model_scene_with(path, false, import)?
    } else {
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let mut context = crate::scene::model::LoadContext::new(dir);
        context.import = import;
        SceneFile::load(path)?.to_scene_with(&mut context)
    };
    // The report nests children in their parents, and serde_json writes (and drops) nesting
    // recursively: the report is made on a thread whose stack fits the scene's depth.
    let depth = tree_depth(&mut scene);
    if depth > MAX_REPORT_DEPTH {
        anyhow::bail!(
            "{}: the entity tree is {depth} levels deep; inspect reports at most {MAX_REPORT_DEPTH} levels",
            path.display()
        );
    }
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("inspect".into())
            .stack_size(STACK_BYTES_BASE + depth * STACK_BYTES_PER_LEVEL)
            .spawn_scoped(scope, || print_report(path, &mut scene, json_output))
            .map_err(|e| {
                anyhow::anyhow!("{}: could not start the report for a tree {depth} deep: {e}", path.display())
            })?
            .join()
            .map_err(|_| anyhow::anyhow!("{}: the report failed", path.display()))?
    })
}

/// The deepest entity's depth (roots are 0), walked with an explicit stack.
fn tree_depth(scene: &mut Scene) -> usize {
    let world = &mut scene.world;
    let mut children: HashMap<Option<Entity>, Vec<Entity>> = HashMap::new();
    for (e, parent) in world.query::<(Entity, Option<&ChildOf>)>().iter(world) {
        children.entry(parent.map(ChildOf::parent)).or_default().push(e);
    }
    depth_first(&children).iter().map(|&(_, d)| d).max().unwrap_or(0)
}

/// Deepest tree `inspect --json` indents; deeper ones are written compact.
const PRETTY_JSON_DEPTH: usize = 64;
/// Deepest level the text tree indents; deeper lines say their depth instead.
const INDENTED_DEPTH: usize = 32;

/// Deepest entity tree `inspect` reports (docs/robustness.md).
pub const MAX_REPORT_DEPTH: usize = 100_000;
const STACK_BYTES_BASE: usize = 16 << 20;
const STACK_BYTES_PER_LEVEL: usize = 4 << 10;

fn print_report(path: &Path, scene: &mut Scene, json_output: bool) -> anyhow::Result<()> {
    let report = report(path, scene);
    if json_output {
        // Pretty JSON indents each level further, so a deep tree's text grows with the square
        // of its depth (5 GB for a chain 20,000 deep): past PRETTY_JSON_DEPTH it is compact.
        // Either way it is streamed, not built in memory first.
        let mut out = std::io::BufWriter::new(std::io::stdout().lock());
        if tree_depth(scene) <= PRETTY_JSON_DEPTH {
            serde_json::to_writer_pretty(&mut out, &report)?;
        } else {
            serde_json::to_writer(&mut out, &report)?;
        }
        writeln!(out)?;
        out.flush()?;
        return Ok(());
    }
    println!("{} ({})", printable(&path.display().to_string()), report.kind);
    print_tree(&report.entities);
    println!("triangles: {}", report.triangles);
    match &report.bounds {
        Some(b) => println!("bounds: min {} max {}", json_text(&b.min), json_text(&b.max)),
        None => println!("bounds: none (nothing drawn)"),
    }
    println!("lights: {}, cameras: {}", report.lights, report.cameras);
    for warning in &report.warnings {
        println!("warning: {}", printable(warning));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(super::printable("Lamp \u{1b}[31mred\u{7} é"), "Lamp \\u{1b}[31mred\\u{7} é");
        assert_eq!(super::printable("Key\u{202E}thgil\u{2066}"), "Key\\u{202e}thgil\\u{2066}");
    }
}
