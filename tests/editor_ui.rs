//! The editor's panels driven by role and label with `egui_kittest`, on the same wgpu adapter the
//! other GPU tests use: add a spot light, change its cutoff in the inspector, undo, redo, save,
//! reopen; the file says what the UI showed.
#![allow(clippy::unwrap_used, reason = "tests fail loudly")]

use std::path::{Path, PathBuf};

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use lantern::editor::EditorApp;
use lantern::editor::document::Document;
use lantern::scene::components::{Light, LightKind, Name};

/// A wgpu device for the UI and the viewport, or `None` (with a loud note) where there is no
/// adapter; under CI a missing adapter fails.
fn render_state() -> Option<egui_wgpu::RenderState> {
    let setup = egui_kittest::wgpu::default_wgpu_setup();
    let instance = pollster::block_on(setup.new_instance());
    let config = egui_wgpu::WgpuConfiguration { wgpu_setup: setup, ..Default::default() };
    match pollster::block_on(egui_wgpu::RenderState::create(
        &config,
        &instance,
        None,
        egui_wgpu::RendererOptions::PREDICTABLE,
    )) {
        Ok(state) => Some(state),
        Err(e) => {
            assert!(std::env::var_os("CI").is_none(), "no GPU adapter under CI: {e}");
            eprintln!("\n!!! SKIPPING GPU TEST: no GPU adapter on this machine ({e}).\n");
            None
        }
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lantern-editor-ui-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn editor(app: EditorApp, gpu: &egui_wgpu::RenderState) -> Harness<'static, EditorApp> {
    let gpu = gpu.clone();
    let renderer = egui_kittest::wgpu::WgpuTestRenderer::from_render_state(gpu.clone());
    Harness::builder().with_size([1280.0, 1100.0]).renderer(renderer).build_ui_state(
        move |ui, app: &mut EditorApp| {
            app.ui(ui);
            app.render_viewport(&gpu.device, &gpu.queue, &mut gpu.renderer.write());
        },
        app,
    )
}

/// The spot light's cutoff in the scene.
fn cutoff(app: &mut EditorApp, name: &str) -> Option<f64> {
    let world = &mut app.state.doc.scene.world;
    world.query::<(&Name, &Light)>().iter(world).find(|(n, _)| n.0 == name).and_then(|(_, l)| match l.kind {
        LightKind::Spot { cutoff_deg, .. } => Some(cutoff_deg),
        _ => None,
    })
}

/// The value the inspector's field labelled `label` shows.
fn field(harness: &Harness<'_, EditorApp>, label: &str) -> f64 {
    let text = harness.get_by_role_and_label(Role::SpinButton, label).value().unwrap();
    text.parse().unwrap_or_else(|_| panic!("field {label} shows {text:?}"))
}

/// Types `text` into the inspector field labelled `label`, as a user does: click, type, Enter.
fn type_into(harness: &mut Harness<'_, EditorApp>, label: &str, text: &str) {
    harness.get_by_role_and_label(Role::SpinButton, label).click();
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::A);
    harness.event(egui::Event::Text(text.to_owned()));
    harness.key_press(Key::Enter);
    harness.run();
}

#[test]
fn add_a_spot_light_edit_its_cutoff_undo_redo_save_and_reopen() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("spot");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let config = dir.join("config");

    let app = EditorApp::new(Document::open(&path).unwrap(), config.clone());
    let mut harness = editor(app, &gpu);
    harness.run();

    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Spot light").click();
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(30.0), "a new spot light, selected");
    assert_eq!(field(&harness, "Cutoff"), 30.0);

    type_into(&mut harness, "Cutoff", "45");
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0));
    assert_eq!(field(&harness, "Cutoff"), 45.0);
    assert!(harness.state().title().contains('*'), "unsaved changes show in the title");

    // A value outside (0, 180] is refused with a message and changes nothing.
    type_into(&mut harness, "Cutoff", "200");
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0));
    assert!(harness.query_by_label_contains("the value was not changed").is_some());

    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(30.0), "undo the cutoff");
    assert_eq!(field(&harness, "Cutoff"), 30.0, "the inspector shows the undone value");
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), None, "undo the light's creation");
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0), "redo both");
    assert_eq!(field(&harness, "Cutoff"), 45.0, "the selection came back with the redo");

    harness.key_press_modifiers(Modifiers::COMMAND, Key::S);
    harness.run();
    assert!(!harness.state().title().contains('*'), "saved: {}", harness.state().title());
    let saved = std::fs::read_to_string(&path).unwrap();
    assert!(saved.contains("name: \"Spot light\""), "{saved}");
    assert!(saved.contains("cutoff_deg: 45.0"), "{saved}");
    drop(harness);

    // Reopen: select the light in the outliner, and the inspector shows what was saved.
    let app = EditorApp::new(Document::open(&path).unwrap(), config);
    // egui_kittest wants a fresh device for each harness.
    let gpu = render_state().unwrap();
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Spot light").click();
    harness.run();
    assert_eq!(field(&harness, "Cutoff"), 45.0);
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_idle_editor_draws_no_viewport_frames() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("idle");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    let frames = harness.state().gpu.as_ref().unwrap().frames;
    assert!(frames >= 1, "the first frame is drawn");
    for _ in 0..20 {
        harness.step();
    }
    assert_eq!(harness.state().gpu.as_ref().unwrap().frames, frames, "idle: no viewport frames");
    // A change to the scene draws exactly what it needs.
    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Arrow").click();
    harness.run();
    let after = harness.state().gpu.as_ref().unwrap().frames;
    assert!(after > frames);
    for _ in 0..20 {
        harness.step();
    }
    assert_eq!(harness.state().gpu.as_ref().unwrap().frames, after);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn layouts_switch_save_and_come_back_on_the_next_start() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("layouts");
    let config = dir.join("config");
    let app = EditorApp::new(Document::default_scene(), config.clone());
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Window").click();
    harness.run();
    harness.get_by_label("lighting").click();
    harness.run();
    assert_eq!(harness.state().state.layout_name, "lighting");
    let tabs = |dock: &egui_dock::DockState<lantern::editor::layout::Tab>| {
        dock.iter_all_tabs().map(|(path, tab)| (path.node, *tab)).collect::<Vec<_>>()
    };
    assert_eq!(tabs(&harness.state().dock), tabs(&lantern::editor::layout::lighting_layout()));
    drop(harness);
    let app = EditorApp::new(Document::default_scene(), config.clone());
    assert_eq!(app.state.layout_name, "lighting", "the last layout comes back");
    assert!(Path::new(&config).join("editor.ron").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn closing_with_unsaved_changes_asks_first() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("quit");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.state_mut().request_quit();
    harness.run();
    assert!(harness.state().state.quit, "a clean document closes at once");

    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let gpu = render_state().unwrap();
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Point light").click();
    harness.run();
    harness.state_mut().request_quit();
    harness.run();
    assert!(!harness.state().state.quit);
    harness.get_by_label_contains("Save them before closing Lantern");
    harness.get_by_label("Cancel").click();
    harness.run();
    assert!(!harness.state().state.quit && harness.query_by_label("Don't save").is_none(), "cancel keeps editing");
    harness.state_mut().request_quit();
    harness.run();
    harness.get_by_label("Don't save").click();
    harness.run();
    assert!(harness.state().state.quit, "don't save closes");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_with_files_outside_its_folder_asks_before_reading_them() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("outside");
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/CubeNoNormals");
    for file in ["cube.obj", "cube.mtl"] {
        std::fs::copy(models.join(file), dir.join("models").join(file)).unwrap();
    }
    let scene = dir.join("scenes/outside.lantern.ron");
    std::fs::write(
        &scene,
        "(format_version: 1, entities: [(id: 1, name: \"cube\", model: Some((path: \"../models/cube.obj\", first_id: 2)))])",
    )
    .unwrap();
    let app = EditorApp::new(Document::open(&scene).unwrap(), dir.join("config"));
    assert_eq!(app.state.doc.refused(), ["../models/cube.obj"]);
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Files outside the scene's folder");
    harness.get_by_label("Read them").click();
    harness.run();
    assert!(harness.state().state.doc.refused().is_empty(), "reopened reading the model");
    assert!(harness.query_by_label("Read them").is_none());
    let world = &mut harness.state_mut().state.doc.scene.world;
    let meshes: Vec<_> = world.query::<&lantern::scene::MeshComponent>().iter(world).map(|m| m.0.clone()).collect();
    assert!(!meshes.is_empty() && !meshes.contains(&lantern::assets::mesh::MeshKey::Placeholder), "{meshes:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unsaved_edits_are_autosaved_when_idle_and_offered_back_on_the_next_start() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("recovery");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let config = dir.join("config");
    let recovery_file = lantern::editor::autosave::recovery_path(&config, Some(&path));

    let app = EditorApp::new(Document::open(&path).unwrap(), config.clone());
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Arrow").click();
    harness.run();
    let ctx = harness.ctx.clone();
    let now = std::time::Instant::now();
    harness.state_mut().state.autosave_tick(&ctx, now);
    assert!(!recovery_file.exists(), "not while the user may still be working");
    harness.state_mut().state.autosave_tick(&ctx, now + std::time::Duration::from_secs(5));
    // Written on the autosave thread: wait for it.
    harness.state_mut().state.flush_autosave();
    assert!(recovery_file.exists(), "written after a few idle seconds");
    // The editor is killed here: the scene file is untouched, the recovery file is not.
    drop(harness);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), lantern::DEFAULT_SCENE_RON);

    let gpu = render_state().unwrap();
    let app = EditorApp::new(Document::open(&path).unwrap(), config.clone());
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Recover unsaved changes?");
    harness.get_by_label("Recover").click();
    harness.run();
    let world = &mut harness.state_mut().state.doc.scene.world;
    assert!(world.query::<&Name>().iter(world).any(|n| n.0 == "Arrow"), "the arrow is back");
    assert!(harness.state().title().contains('*'), "recovered edits are unsaved");
    harness.key_press_modifiers(Modifiers::COMMAND, Key::S);
    harness.run();
    assert!(!recovery_file.exists(), "saving removes the recovery file");
    assert!(std::fs::read_to_string(&path).unwrap().contains("Arrow"));
    drop(harness);

    // No recovery file, no question.
    let gpu = render_state().unwrap();
    let app = EditorApp::new(Document::open(&path).unwrap(), config);
    let mut harness = editor(app, &gpu);
    harness.run();
    assert!(harness.query_by_label("Recover unsaved changes?").is_none());
    let _ = std::fs::remove_dir_all(&dir);
}
