//! The layers of `src/lib.rs` have one direction: a module refers only to the layers before its
//! own (the drivers at the top refer to each other freely). Checked on the source text, so a new
//! `use crate::...` that reaches upwards fails here.

use std::path::Path;

/// The layers in order; each module may use the modules of earlier layers.
const LAYERS: &[&[&str]] = &[
    &["assets", "atomic_write"],
    &["elements"],
    &["import"],
    &["scene"],
    &["shading"],
    &["image_io"],
    &["render", "reference"],
    &["export"],
];
/// The top layer: comparisons, measurements, the command line and the editor.
const DRIVERS: &[&str] = &["accuracy", "bench", "plot", "probe", "cli", "editor"];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module)).or_else(|| DRIVERS.contains(&module).then_some(LAYERS.len()))
}

/// Every `.rs` file of a module (a file or a folder under `src/`).
fn sources(module: &str) -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let file = src.join(format!("{module}.rs"));
    if file.is_file() {
        return vec![(file.display().to_string(), std::fs::read_to_string(&file).unwrap())];
    }
    let mut out = Vec::new();
    let mut folders = vec![src.join(module)];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push((path.display().to_string(), std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
    out
}

/// The crate modules `text` names as `crate::NAME` (items of the crate root, such as
/// `crate::DEFAULT_SCENE_RON`, belong to no layer).
fn uses(text: &str) -> Vec<String> {
    let mut found: Vec<String> = text
        .match_indices("crate::")
        .map(|(at, _)| {
            text[at + "crate::".len()..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect()
        })
        .filter(|name: &String| name.starts_with(|c: char| c.is_ascii_lowercase()))
        .collect();
    found.sort();
    found.dedup();
    found
}

#[test]
fn every_module_uses_only_the_layers_before_its_own() {
    let mut wrong = Vec::new();
    for module in LAYERS.iter().flat_map(|l| l.iter()).chain(DRIVERS) {
        let own = layer_of(module).unwrap();
        for (file, text) in sources(module) {
            assert!(!text.is_empty(), "{file} is empty");
            for used in uses(&text) {
                if used == *module {
                    continue;
                }
                let Some(layer) = layer_of(&used) else {
                    wrong.push(format!("{file}: crate::{used} is in no layer of this test (add it to LAYERS)"));
                    continue;
                };
                let allowed = layer < own || (own == LAYERS.len() && layer == own);
                if !allowed {
                    wrong.push(format!("{file}: uses crate::{used}, a layer after its own"));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
}

#[test]
fn scene_data_knows_no_gpu_and_the_renderer_no_egui() {
    for module in ["elements", "assets", "import", "scene", "shading", "reference"] {
        for (file, text) in sources(module) {
            assert!(!text.contains("wgpu::"), "{file} refers to wgpu");
            assert!(!text.contains("egui::"), "{file} refers to egui");
        }
    }
    for (file, text) in sources("render") {
        assert!(!text.contains("egui::"), "{file} refers to egui");
    }
}

/// What writes an ECS world: spawning, despawning, inserting or removing components and
/// resources, or taking them mutably.
const WORLD_WRITES: &[&str] = &[
    "entity_mut(",
    "get_mut::<",
    "resource_mut",
    "insert_resource(",
    "remove_resource",
    "despawn",
    "world.spawn(",
    ".spawn((",
    ".insert((",
    "get_entity_mut(",
];

/// The editor files that may write the world: the document (the one gate), its edits and its
/// history.
fn writes_the_world_by_right(file: &str) -> bool {
    let file = file.replace('\\', "/");
    ["/editor/document/", "/editor/edit.rs", "/editor/edit_ops.rs", "/editor/history.rs"]
        .iter()
        .any(|own| file.contains(own))
}

#[test]
fn only_the_document_writes_the_world_in_the_editor() {
    let mut writers = Vec::new();
    for (file, text) in sources("editor") {
        if writes_the_world_by_right(&file) {
            continue;
        }
        for (number, line) in text.lines().enumerate() {
            if WORLD_WRITES.iter().any(|w| line.contains(w)) && !line.trim_start().starts_with("//") {
                writers.push(format!("{file}:{}: {}", number + 1, line.trim()));
            }
        }
    }
    assert!(
        writers.is_empty(),
        "the editor changes the scene only through the document's edits:\n{}",
        writers.join("\n")
    );
}

#[test]
fn the_world_write_check_sees_a_solo_written_directly() {
    let line = "state.doc.scene_for_queries().world.resource_mut::<SoloLight>().0 = Some(id);";
    assert!(WORLD_WRITES.iter().any(|w| line.contains(w)));
    assert!(writes_the_world_by_right("src/editor/document/lowering.rs"));
    assert!(!writes_the_world_by_right("src/editor/panels.rs"));
}

/// The most lines a file may have, by folder (issue 30: files a newcomer can read whole; a
/// file past its limit is split by what it does).
const LINE_LIMITS: &[(&str, usize)] = &[("editor", 500), ("scene", 460)];

#[test]
fn no_file_of_the_editor_or_the_scene_grows_past_its_limit() {
    let mut long = Vec::new();
    for (folder, limit) in LINE_LIMITS {
        for (file, text) in sources(folder) {
            let lines = text.lines().count();
            if lines > *limit {
                long.push(format!("{file}: {lines} lines (at most {limit} in src/{folder})"));
            }
        }
    }
    let phong = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/render/phong.rs")).unwrap();
    if phong.lines().count() > 460 {
        long.push(format!("src/render/phong.rs: {} lines (the pass only, at most 460)", phong.lines().count()));
    }
    assert!(long.is_empty(), "split these by what they do:\n{}", long.join("\n"));
}

#[test]
fn the_layer_check_sees_a_use_that_reaches_upwards() {
    // The check itself: a line as a scene file would write it is found.
    assert_eq!(uses("use crate::render::gpu_data::X;\nlet y = crate::scene::Scene::new();"), ["render", "scene"]);
}

/// The sibling modules `text` (a file of folder `folder` under `src/`) names: `super::NAME`,
/// `crate::FOLDER::NAME`, and each first segment inside `super::{...}` and
/// `crate::FOLDER::{...}`; only the names in `siblings` count.
fn sibling_uses(text: &str, folder: &str, siblings: &[String]) -> Vec<String> {
    sibling_uses_through(text, "super::", folder, siblings)
}

/// [`sibling_uses`] for a file that names its siblings as `parent` (`super::` from a file of the
/// folder, `super::super::` from a file inside a sibling folder); `folder` is a path under
/// `src/` such as `scene/file`.
fn sibling_uses_through(text: &str, parent: &str, folder: &str, siblings: &[String]) -> Vec<String> {
    let mut found = Vec::new();
    let ident = |s: &str| s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect::<String>();
    let crate_prefix = format!("crate::{}::", folder.replace('/', "::"));
    for prefix in [parent, crate_prefix.as_str()] {
        for (at, _) in text.match_indices(prefix) {
            // `crate::render::` also ends in `render::`; `super::super::` is not a sibling.
            let rest = &text[at + prefix.len()..];
            if let Some(group) = rest.strip_prefix('{') {
                let mut depth = 1;
                let mut segment_start = true;
                let mut i = 0;
                let bytes = group.as_bytes();
                while i < bytes.len() && depth > 0 {
                    match bytes[i] {
                        b'{' => depth += 1,
                        b'}' => depth -= 1,
                        b',' if depth == 1 => segment_start = true,
                        c if depth == 1 && segment_start && (c.is_ascii_alphabetic() || c == b'_') => {
                            found.push(ident(&group[i..]));
                            segment_start = false;
                        }
                        _ => {}
                    }
                    i += 1;
                }
            } else {
                found.push(ident(rest));
            }
        }
    }
    found.retain(|name| siblings.contains(name));
    found.sort();
    found.dedup();
    found
}

/// The cycles among the files of each folder under `src/` (its `mod.rs` aside: the parent may
/// name its children), at every depth: each a sorted list of `folder/file` with at least two,
/// found as the strongly connected components of "file names sibling". A folder inside a folder
/// is one node there, naming what any of its files name.
fn file_cycles() -> Vec<Vec<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut cycles = Vec::new();
    for entry in std::fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            folder_cycles(&path, &path.file_name().unwrap().to_string_lossy(), &mut cycles);
        }
    }
    cycles.sort();
    cycles
}

/// The cycles among the files and folders of `dir` (`folder` under `src/`), then of each folder
/// in it.
fn folder_cycles(dir: &Path, folder: &str, cycles: &mut Vec<Vec<String>>) {
    let rust_files = |dir: &Path| -> Vec<std::path::PathBuf> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "rs"))
            .collect();
        files.sort();
        files
    };
    // Each node: its name and its files' texts, each with how it names the node's siblings.
    let mut nodes: Vec<(String, Vec<(String, &str)>)> = Vec::new();
    let mut subfolders = Vec::new();
    for path in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()) {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            let texts = rust_files(&path)
                .iter()
                .map(|p| {
                    let parent = if p.file_stem().is_some_and(|s| s == "mod") { "super::" } else { "super::super::" };
                    (std::fs::read_to_string(p).unwrap(), parent)
                })
                .collect();
            nodes.push((name.clone(), texts));
            subfolders.push((path, format!("{folder}/{name}")));
        } else if path.extension().is_some_and(|e| e == "rs") && name != "mod" {
            nodes.push((name, vec![(std::fs::read_to_string(&path).unwrap(), "super::")]));
        }
    }
    nodes.sort();
    let names: Vec<String> = nodes.iter().map(|(n, _)| n.clone()).collect();
    let edges: Vec<Vec<usize>> = nodes
        .iter()
        .map(|(own, texts)| {
            let mut named: Vec<usize> = texts
                .iter()
                .flat_map(|(text, parent)| sibling_uses_through(text, parent, folder, &names))
                .filter(|n| n != own)
                .map(|n| names.iter().position(|m| *m == n).unwrap())
                .collect();
            named.sort_unstable();
            named.dedup();
            named
        })
        .collect();
    for component in strongly_connected(&edges) {
        if component.len() > 1 {
            let mut cycle: Vec<String> = component.iter().map(|&i| format!("{folder}/{}", names[i])).collect();
            cycle.sort();
            cycles.push(cycle);
        }
    }
    for (path, name) in subfolders {
        folder_cycles(&path, &name, cycles);
    }
}

/// Tarjan's strongly connected components of the graph `edges` (node -> nodes it points at).
fn strongly_connected(edges: &[Vec<usize>]) -> Vec<Vec<usize>> {
    struct State<'a> {
        edges: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(s: &mut State<'_>, v: usize) {
        s.index[v] = Some(s.next);
        s.low[v] = s.next;
        s.next += 1;
        s.stack.push(v);
        s.on_stack[v] = true;
        for &w in &s.edges[v] {
            match s.index[w] {
                None => {
                    visit(s, w);
                    s.low[v] = s.low[v].min(s.low[w]);
                }
                Some(iw) if s.on_stack[w] => s.low[v] = s.low[v].min(iw),
                Some(_) => {}
            }
        }
        if Some(s.low[v]) == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            s.out.push(component);
        }
    }
    let n = edges.len();
    let mut s = State {
        edges,
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if s.index[v].is_none() {
            visit(&mut s, v);
        }
    }
    s.out
}

/// Import cycles among the files of a folder that are allowed: none since issue 30 took the last
/// ones apart (the editor's state out of `app.rs`, the render and scene shared items moved
/// down). A cycle not listed here fails, so no new one lands.
const KNOWN_CYCLES: &[&[&str]] = &[];

#[test]
fn no_new_import_cycle_between_the_files_of_a_folder() {
    let known: Vec<Vec<String>> = KNOWN_CYCLES.iter().map(|c| c.iter().map(|s| (*s).to_owned()).collect()).collect();
    let found = file_cycles();
    let new: Vec<&Vec<String>> = found.iter().filter(|c| !known.contains(c)).collect();
    assert!(new.is_empty(), "import cycles between files (take them apart):\n{new:#?}");
    let gone: Vec<&Vec<String>> = known.iter().filter(|c| !found.contains(c)).collect();
    assert!(gone.is_empty(), "cycles taken apart: remove them from KNOWN_CYCLES:\n{gone:#?}");
}

#[test]
fn the_cycle_check_sees_uses_through_super_and_groups() {
    let siblings: Vec<String> = ["phong", "pipelines", "draw_list"].iter().map(|s| (*s).to_owned()).collect();
    let text = "use super::{draw_list::X, pipelines::{A, B}};\nlet y = crate::render::phong::P;\nuse super::super::x;";
    assert_eq!(sibling_uses(text, "render", &siblings), ["draw_list", "phong", "pipelines"]);
    let components = strongly_connected(&[vec![1], vec![2], vec![0], vec![]]);
    assert!(components.iter().any(|c| c.len() == 3), "{components:?}");
    assert!(components.iter().any(|c| c == &[3]), "{components:?}");
}
