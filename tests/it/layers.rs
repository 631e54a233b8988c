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

#[test]
fn the_layer_check_sees_a_use_that_reaches_upwards() {
    // The check itself: a line as a scene file would write it is found.
    assert_eq!(uses("use crate::render::gpu_data::X;\nlet y = crate::scene::Scene::new();"), ["render", "scene"]);
}
