//! `lantern inspect FILE [--json]`: what a scene or model holds, for people and for scripts.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use bevy_ecs::prelude::*;
use serde_json::{Value, json};

use crate::assets::mesh::{MeshKey, MeshLibrary};
use crate::import::is_model_path;
use crate::scene::components::{Camera, EntityId, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection};
use crate::scene::model::{ModelNodeOf, ModelRoot};
use crate::scene::{Scene, SceneFile};

fn rgb(c: glam::DVec3) -> Value {
    json!([c.x, c.y, c.z])
}

/// One entity as the report shows it.
fn entity_json(world: &World, entity: Entity, library: &mut MeshLibrary) -> Value {
    let e = world.entity(entity);
    let mut out = serde_json::Map::new();
    out.insert("id".into(), json!(e.get::<EntityId>().map(|i| i.0)));
    out.insert("name".into(), json!(e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default()));
    if let Some(node) = e.get::<ModelNodeOf>() {
        out.insert("model_node".into(), json!(node.key));
        if node.base.is_none() {
            out.insert("missing".into(), json!(true));
        }
    }
    if let Some(root) = e.get::<ModelRoot>() {
        out.insert(
            "model".into(),
            json!({ "path": root.path, "resolved": root.resolved.display().to_string(), "missing": root.missing }),
        );
    }
    if let Some(mesh) = e.get::<MeshComponent>() {
        let data = library.get_or_build(&mesh.0);
        let label = match &mesh.0 {
            MeshKey::Ref(r) => format!("{r:?}"),
            MeshKey::Model { index, .. } => format!("model mesh {index}"),
            other => format!("{other:?}"),
        };
        out.insert(
            "mesh".into(),
            json!({ "label": label, "triangles": data.triangle_count(), "vertices": data.positions.len(), "closed": data.closed }),
        );
    }
    if let Some(m) = e.get::<PhongMaterial>() {
        out.insert(
            "material".into(),
            json!({
                "ambient": rgb(m.ambient), "diffuse": rgb(m.diffuse), "specular": rgb(m.specular),
                "shininess": m.shininess, "emissive": rgb(m.emissive),
                "diffuse_texture": m.diffuse_texture.as_ref().map(|t| json!({
                    "label": t.texture.label, "width": t.texture.width(), "height": t.texture.height(),
                    "levels": t.texture.levels.len(),
                })),
            }),
        );
    }
    if let Some(light) = e.get::<Light>() {
        let kind = match light.kind {
            LightKind::Directional => json!({ "type": "directional" }),
            LightKind::Point => json!({ "type": "point" }),
            LightKind::Spot { cutoff_deg, exponent } => {
                json!({ "type": "spot", "cutoff_deg": cutoff_deg, "exponent": exponent })
            }
        };
        let a = light.attenuation;
        out.insert(
            "light".into(),
            json!({ "kind": kind, "color": rgb(light.color), "attenuation": [a.constant, a.linear, a.quadratic] }),
        );
    }
    if let Some(camera) = e.get::<Camera>() {
        let c = match camera.projection {
            Projection::Perspective { fov_y_deg, near } => {
                json!({ "perspective": { "fov_y_deg": fov_y_deg, "near": near } })
            }
            Projection::Orthographic { height, near, far } => {
                json!({ "orthographic": { "height": height, "near": near, "far": far } })
            }
        };
        out.insert("camera".into(), c);
    }
    Value::Object(out)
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
fn tree(world: &World, children: &HashMap<Option<Entity>, Vec<Entity>>, library: &mut MeshLibrary) -> Vec<Value> {
    let mut built: HashMap<Entity, Value> = HashMap::new();
    for &(entity, _) in depth_first(children).iter().rev() {
        let mut v = entity_json(world, entity, library);
        if let Some(kids) = children.get(&Some(entity)) {
            v["children"] = Value::Array(kids.iter().filter_map(|k| built.remove(k)).collect());
        }
        built.insert(entity, v);
    }
    children.get(&None).map(|roots| roots.iter().filter_map(|r| built.remove(r)).collect()).unwrap_or_default()
}

/// The whole report.
pub fn report(path: &Path, scene: &mut Scene) -> Value {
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
    json!({
        "file": path.display().to_string(),
        "kind": if is_model_path(path) { "model" } else { "scene" },
        "triangles": triangles,
        "bounds": bounds.map(|(lo, hi)| json!({ "min": [lo.x, lo.y, lo.z], "max": [hi.x, hi.y, hi.z] })),
        "entity_count": rows.len(),
        "lights": lights,
        "cameras": cameras,
        "entities": entities,
        "warnings": scene.warnings(),
    })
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

fn print_tree(roots: &[Value]) {
    let mut stack: Vec<(&Value, usize)> = roots.iter().rev().map(|e| (e, 0)).collect();
    while let Some((e, depth)) = stack.pop() {
        let mut line = format!("{:indent$}- ", "", indent = depth.min(INDENTED_DEPTH) * 2);
        if depth > INDENTED_DEPTH {
            let _ = write!(line, "[depth {depth}] ");
        }
        let _ = write!(line, "{} (id {})", e["name"].as_str().unwrap_or(""), e["id"]);
        if let Some(key) = e["model_node"].as_str() {
            let _ = write!(line, " [node {key}]");
        }
        if e["missing"].as_bool() == Some(true) {
            line.push_str(" MISSING");
        }
        if let Some(model) = e.get("model") {
            let _ = write!(line, " model {}", model["path"]);
            if !model["missing"].is_null() {
                line.push_str(" (could not be loaded)");
            }
        }
        if let Some(mesh) = e.get("mesh") {
            let _ = write!(line, " mesh: {} ({} triangles)", mesh["label"].as_str().unwrap_or(""), mesh["triangles"]);
        }
        if let Some(m) = e.get("material") {
            let _ = write!(line, " k_d {} k_s {} p {}", m["diffuse"], m["specular"], m["shininess"]);
            if let Some(t) = m["diffuse_texture"].as_object() {
                let _ = write!(line, " texture {} {}x{}", t["label"], t["width"], t["height"]);
            }
        }
        if let Some(l) = e.get("light") {
            let _ = write!(line, " light {} colour {}", l["kind"], l["color"]);
        }
        if let Some(c) = e.get("camera") {
            let _ = write!(line, " camera {c}");
        }
        println!("{}", printable(&line));
        if let Some(kids) = e["children"].as_array() {
            stack.extend(kids.iter().rev().map(|k| (k, depth + 1)));
        }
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
    println!("{} ({})", printable(&path.display().to_string()), report["kind"].as_str().unwrap_or(""));
    print_tree(report["entities"].as_array().map_or(&[], Vec::as_slice));
    println!("triangles: {}", report["triangles"]);
    match report["bounds"].as_object() {
        Some(b) => println!("bounds: min {} max {}", b["min"], b["max"]),
        None => println!("bounds: none (nothing drawn)"),
    }
    println!("lights: {}, cameras: {}", report["lights"], report["cameras"]);
    for warning in report["warnings"].as_array().into_iter().flatten() {
        println!("warning: {}", printable(warning.as_str().unwrap_or("")));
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
