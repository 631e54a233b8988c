//! The editor's panels driven by role and label with `egui_kittest`, on the same wgpu adapter the
//! other GPU tests use: add a spot light, change its cutoff in the inspector, undo, redo, save,
//! reopen; the file says what the UI showed.

use std::path::Path;

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use lantern::editor::EditorApp;
use lantern::editor::document::Document;
use lantern::scene::components::{Light, LightKind, Name};

/// A wgpu device for the UI and the viewport, or `None` (with a loud note) where there is no
/// adapter; under CI a missing adapter fails.
pub(crate) fn render_state() -> Option<egui_wgpu::RenderState> {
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

pub(crate) fn temp_dir(name: &str) -> crate::common::Scratch {
    crate::common::Scratch::new(&format!("editor-ui-{name}"))
}

pub(crate) fn editor(app: EditorApp, gpu: &egui_wgpu::RenderState) -> Harness<'static, EditorApp> {
    let gpu = gpu.clone();
    let renderer = egui_kittest::wgpu::WgpuTestRenderer::from_render_state(gpu.clone());
    // Up to 8 steps per `run`: a loaded machine (the whole suite at once, exact shadows in the
    // default scene on a software rasteriser) makes frames slow enough for a timed repaint (a
    // tooltip, autosave's idle timer) to fall inside one `run`.
    Harness::builder().with_size([1280.0, 1100.0]).with_max_steps(8).renderer(renderer).build_ui_state(
        move |ui, app: &mut EditorApp| {
            app.ui(ui);
            app.render_viewport(&gpu.device, &gpu.queue, &mut gpu.renderer.write());
        },
        app,
    )
}

/// The spot light's cutoff in the scene.
fn cutoff(app: &mut EditorApp, name: &str) -> Option<f64> {
    let world = &mut app.state.doc.scene_for_queries().world;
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
    assert_eq!(harness.state().state.session.layout_name, "lighting");
    let tabs = |dock: &egui_dock::DockState<lantern::editor::layout::Tab>| {
        dock.iter_all_tabs().map(|(path, tab)| (path.node, *tab)).collect::<Vec<_>>()
    };
    assert_eq!(tabs(&harness.state().dock), tabs(&lantern::editor::layout::lighting_layout()));
    drop(harness);
    let app = EditorApp::new(Document::default_scene(), config.clone());
    assert_eq!(app.state.session.layout_name, "lighting", "the last layout comes back");
    assert!(Path::new(&config).join("editor.ron").exists());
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
    // Ctrl+Q (Cmd+Q on a Mac) asks the same, as in Blender.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    harness.run();
    assert!(!harness.state().state.quit);
    harness.get_by_label("Don't save").click();
    harness.run();
    assert!(harness.state().state.quit, "don't save closes");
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
    let world = &mut harness.state_mut().state.doc.scene_for_queries().world;
    let meshes: Vec<_> = world.query::<&lantern::scene::MeshComponent>().iter(world).map(|m| m.0.clone()).collect();
    assert!(!meshes.is_empty() && !meshes.contains(&lantern::assets::library::MeshKey::Placeholder), "{meshes:?}");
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
    let world = &mut harness.state_mut().state.doc.scene_for_queries().world;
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
}

#[test]
fn a_recovery_file_goes_once_the_scene_is_back_at_what_was_saved() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("recovery-stale");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let config = dir.join("config");
    let recovery_file = lantern::editor::autosave::recovery_path(&config, Some(&path));
    let mut harness = editor(EditorApp::new(Document::open(&path).unwrap(), config.clone()), &gpu);
    harness.run();
    let ctx = harness.ctx.clone();
    let autosaved_edit = |harness: &mut Harness<'_, EditorApp>| {
        harness.get_by_label("Create").click();
        harness.run();
        harness.get_by_label("Arrow").click();
        harness.run();
        let later = std::time::Instant::now() + std::time::Duration::from_secs(5);
        harness.state_mut().state.autosave_tick(&ctx, std::time::Instant::now());
        harness.state_mut().state.autosave_tick(&ctx, later);
        harness.state_mut().state.flush_autosave();
        assert!(recovery_file.exists(), "the edit was autosaved");
    };

    // Undone back to the saved scene: nothing is left to recover.
    autosaved_edit(&mut harness);
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert!(!harness.state().title().contains('*'), "back at the saved scene");
    harness.state_mut().state.autosave_tick(&ctx, std::time::Instant::now());
    assert!(!recovery_file.exists(), "a recovery file of a scene with nothing unsaved is removed");

    // Undone, then quit at once (no frame in between): the quit removes it.
    autosaved_edit(&mut harness);
    harness.state_mut().state.undo();
    harness.state_mut().state.before_exit();
    assert!(!recovery_file.exists(), "a clean quit leaves no recovery file");

    // Quit with the edit unsaved: the recovery file stays for the next start.
    harness.state_mut().state.redo();
    harness.state_mut().state.autosave_tick(&ctx, std::time::Instant::now() + std::time::Duration::from_secs(10));
    harness.state_mut().state.before_exit();
    assert!(recovery_file.exists(), "unsaved edits stay recoverable");
}

#[test]
fn the_file_dialog_keeps_its_size_while_it_is_open() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("dialog-size");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::I);
    harness.run();
    // The dialog's buttons sit at its lower right: they move if it grows. (In the real window
    // the resizable dialog grew by a few pixels a second; this harness's frames did not show it,
    // so this holds the fixed size, and the walkthrough in docs/editor.md saw the growth.)
    let cancel = |harness: &Harness<'_, EditorApp>| harness.get_by_label("\u{1f6ab} Cancel").rect();
    let first = cancel(&harness);
    for i in 0..120 {
        // The pointer over the file list, as a user reading it.
        harness.event(egui::Event::PointerMoved(first.center() - egui::vec2(200.0 + i as f32, 100.0)));
        harness.step();
    }
    assert_eq!(cancel(&harness), first, "the dialog kept its size over 120 frames");
    assert!(first.max.x <= 1280.0 && first.max.y <= 1100.0, "inside the window: {first:?}");
}

/// Types `keys` one character per frame, as a person types (each keystroke is its own frame).
pub(crate) fn type_slowly(harness: &mut Harness<'_, EditorApp>, label: &str, keys: &str) {
    harness.get_by_role_and_label(Role::SpinButton, label).click();
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::A);
    harness.run();
    for c in keys.chars() {
        harness.event(egui::Event::Text(c.to_string()));
        harness.run();
    }
}

/// Where each of the spot light's number fields is on screen, by label.
fn field_rects(harness: &Harness<'_, EditorApp>) -> Vec<(String, egui::Rect)> {
    ["Constant k_c", "Linear k_l", "Quadratic k_q", "Cutoff", "Exponent"]
        .iter()
        .map(|label| ((*label).to_owned(), harness.get_by_role_and_label(Role::SpinButton, label).rect()))
        .collect()
}

#[test]
fn a_typed_number_is_applied_once_on_enter_and_a_refusal_moves_no_field() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("typed");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    // Typing at human speed takes longer than autosave's idle time: its repaints would end
    // `Harness::run` early. Autosave has its own tests.
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Spot light").click();
    harness.run();
    let steps = harness.state().state.doc.history().current_index();

    // 4, 5 at human speed: nothing is applied while typing.
    type_slowly(&mut harness, "Cutoff", "45");
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(30.0), "not applied per keystroke");
    assert_eq!(harness.state().state.doc.history().current_index(), steps);
    harness.key_press(Key::Enter);
    harness.run();
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0), "applied on Enter");
    assert_eq!(harness.state().state.doc.history().current_index(), steps + 1, "one step for the typed value");

    // 2, 0, 0, Enter: refused once, the value and the scene as they were, no field moved.
    let before = field_rects(&harness);
    type_slowly(&mut harness, "Cutoff", "200");
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0), "2 and 20 were not applied on the way");
    harness.key_press(Key::Enter);
    harness.run();
    harness.run();
    assert_eq!(cutoff(harness.state_mut(), "Spot light"), Some(45.0), "200 is refused");
    assert_eq!(field(&harness, "Cutoff"), 45.0, "the field shows the value kept");
    assert_eq!(harness.state().state.doc.history().current_index(), steps + 1, "a refusal makes no step");
    assert!(harness.query_by_label_contains("found 200; the value was not changed").is_some());
    assert_eq!(field_rects(&harness), before, "the message moved no field");

    // The message goes with the next edit, undo, or a change of selection.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    harness.run();
    assert!(harness.query_by_label_contains("the value was not changed").is_none(), "undo clears the message");
    type_slowly(&mut harness, "Cutoff", "200");
    harness.key_press(Key::Enter);
    harness.run();
    assert!(harness.query_by_label_contains("the value was not changed").is_some());
    harness.get_by_label("Cube").click();
    harness.run();
    harness.get_by_label("Spot light").click();
    harness.run();
    assert!(harness.query_by_label_contains("the value was not changed").is_none(), "a selection change clears it");
}

#[test]
fn opening_and_closing_the_colour_picker_changes_nothing() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("picker");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Cube").click();
    harness.run();
    let before = harness.state_mut().state.doc.to_file().to_ron_string();
    let steps = harness.state().state.doc.history().current_index();
    // The picker button is labelled by its row.
    // Opened and closed by its button, then opened and closed with Escape.
    for close_with_escape in [false, true] {
        harness.get_by_role_and_label(Role::ColorWell, "Diffuse k_d").click();
        harness.run();
        harness.run();
        if close_with_escape {
            harness.key_press(Key::Escape);
        } else {
            harness.get_by_role_and_label(Role::ColorWell, "Diffuse k_d").click();
        }
        harness.run();
    }
    harness.get_by_label("Cube").click();
    harness.run();
    harness.run();
    assert_eq!(harness.state().state.doc.history().current_index(), steps, "no step");
    assert_eq!(harness.state_mut().state.doc.to_file().to_ron_string(), before, "no value rewritten");
}

#[test]
fn an_imported_model_is_framed_and_the_users_own_scene_reopens_without_questions() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("own-work");
    let config = dir.join("config");
    let scene_path = dir.join("work/scene.lantern.ron");
    std::fs::create_dir_all(scene_path.parent().unwrap()).unwrap();
    // The model lives in another folder than the scene.
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/Teapot/teapot.obj");
    let app = EditorApp::new(Document::default_scene(), config.clone());
    let mut harness = editor(app, &gpu);
    harness.run();
    let before = harness.render().unwrap();
    harness.state_mut().state.import(&teapot);
    for _ in 0..2000 {
        // The progress window asks for frames while the worker runs.
        harness.step();
        if harness.state().state.jobs.import_job.is_none() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    harness.run();
    let state = &mut harness.state_mut().state;
    let id = *state.doc.selection().last().expect("the imported model is selected");
    assert_eq!(state.doc.display_name(id), "teapot");
    // Framed: the view looks at the model from outside it.
    let (lo, hi) = lantern::editor::viewport_state::bounds_of(&mut state.doc, &[id]).unwrap();
    let eye = state.camera.world_from_view().translation;
    let centre = (lo + hi) / 2.0;
    assert!(eye.distance(centre) > (hi - lo).length() / 2.0, "the camera is outside the teapot: {eye} vs {lo}..{hi}");
    assert!(state.camera.trackball.pivot.abs_diff_eq(centre, 1e-9), "the view turns about the model");
    harness.run();
    let shot = harness.render().unwrap();
    let artifacts = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/artifacts");
    std::fs::create_dir_all(&artifacts).unwrap();
    shot.save(artifacts.join("editor-ui-teapot-framed.png")).unwrap();
    // The picture shows the teapot, framed: much of the viewport changed, its centre most of all.
    let picture = harness.state().state.viewport.rect;
    let (x0, y0, x1, y1) = (picture.min.x as u32, picture.min.y as u32, picture.max.x as u32, picture.max.y as u32);
    let changed = |x: u32, y: u32| {
        let (a, b) = (before.get_pixel(x, y).0, shot.get_pixel(x, y).0);
        (0..3).any(|c| a[c].abs_diff(b[c]) > 8)
    };
    let all = (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y)));
    let fraction = all.clone().filter(|&(x, y)| changed(x, y)).count() as f64 / all.count() as f64;
    assert!(fraction > 0.1, "only {:.1}% of the viewport changed when the teapot came in", fraction * 100.0);
    let (cx, cy) = (x0.midpoint(x1), y0.midpoint(y1));
    let near_centre = (cy - 20..cy + 20).flat_map(|y| (cx - 20..cx + 20).map(move |x| (x, y)));
    let centre = near_centre.clone().filter(|&(x, y)| changed(x, y)).count() as f64 / near_centre.count() as f64;
    assert!(centre > 0.5, "the teapot is not at the centre of the view: {:.0}% changed there", centre * 100.0);
    assert!(harness.state_mut().state.save_to(&scene_path));
    let saved = std::fs::read_to_string(&scene_path).unwrap();
    assert!(saved.contains("../"), "the model is outside the scene's folder: {saved}");
    // The editor offers to copy the model beside the scene; this time the paths are kept.
    harness.run();
    harness.get_by_label("Keep the paths").click();
    harness.run();
    assert_eq!(std::fs::read_to_string(&scene_path).unwrap(), saved);
    drop(harness);

    // Reopened as the command line opens it: the folders this user imported from are trusted.
    let gpu = render_state().unwrap();
    let app = EditorApp::new(Document::open(&scene_path).unwrap(), config.clone());
    assert!(app.state.dialogs.outside.is_none(), "no question for the user's own work");
    assert!(app.state.doc.refused().is_empty());
    let mut app = app;
    let world = &mut app.state.doc.scene_for_queries().world;
    let meshes: Vec<_> = world.query::<&lantern::scene::MeshComponent>().iter(world).map(|m| m.0.clone()).collect();
    assert!(!meshes.contains(&lantern::assets::library::MeshKey::Placeholder), "no placeholder");
    let mut harness = editor(app, &gpu);
    harness.run();
    assert!(harness.query_by_label("Files outside the scene's folder").is_none());
    drop(harness);

    // The same scene from elsewhere (another user: no trusted folders) still asks.
    let app = EditorApp::new(Document::open(&scene_path).unwrap(), dir.join("someone-else"));
    assert!(app.state.dialogs.outside.is_some(), "a stranger's scene asks before reading outside files");

    // Saved again, and this time the model is copied beside the scene: the scene then names
    // the copy, and anyone can open it without a question.
    let gpu = render_state().unwrap();
    let mut harness = editor(EditorApp::new(Document::open(&scene_path).unwrap(), config), &gpu);
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::S);
    harness.run();
    harness.get_by_label("Copy into the scene's folder").click();
    harness.run();
    let copied = std::fs::read_to_string(&scene_path).unwrap();
    assert!(copied.contains("path: \"models/Teapot/teapot.obj\""), "{copied}");
    assert!(scene_path.parent().unwrap().join("models/Teapot/teapot.obj").is_file());
    drop(harness);
    let stranger = EditorApp::new(Document::open(&scene_path).unwrap(), dir.join("someone-else"));
    assert!(stranger.state.dialogs.outside.is_none(), "the copy is inside the scene's folder");
}

#[test]
fn a_drag_on_empty_space_box_selects() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("box");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    // Something else is selected first (its gizmo is up).
    harness.get_by_label("Sun").click();
    harness.run();
    // Where the cube's centre is on screen, from the viewport's own camera.
    let state = &mut harness.state_mut().state;
    let cube = state
        .doc
        .scene_for_queries()
        .world
        .query::<(&lantern::scene::EntityId, &Name)>()
        .iter(state.doc.world())
        .find(|(_, n)| n.0 == "Cube")
        .map(|(id, _)| id.0)
        .unwrap();
    let (lo, hi) = lantern::editor::viewport_state::bounds_of(&mut state.doc, &[cube]).unwrap();
    let rect = harness.state().state.viewport.rect;
    let aspect = f64::from(rect.width()) / f64::from(rect.height());
    // A box a little larger than the cube on screen.
    let mut min = egui::pos2(f32::INFINITY, f32::INFINITY);
    let mut max = egui::pos2(f32::NEG_INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let corner = glam::DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let at = harness.state().state.camera.project(corner, aspect).unwrap();
        let p = egui::pos2(rect.left() + at.x as f32 * rect.width(), rect.top() + at.y as f32 * rect.height());
        min = min.min(p);
        max = max.max(p);
    }
    let start = min - egui::vec2(6.0, 6.0);
    let end = max + egui::vec2(6.0, 6.0);
    crate::common::pointer::drag(&mut harness, egui::PointerButton::Primary, start, end, 4, |_, _| {});
    assert_eq!(harness.state().state.doc.selection(), vec![cube], "the box holds the cube");
}

/// The id and x position of the entity named `name`.
pub(crate) fn entity_x(app: &mut EditorApp, name: &str) -> Option<(u64, f64)> {
    let world = &mut app.state.doc.scene_for_queries().world;
    world
        .query::<(&lantern::scene::EntityId, &Name, &lantern::scene::Transform)>()
        .iter(world)
        .find(|(_, n, _)| n.0 == name)
        .map(|(id, _, t)| (id.0, t.translation.x))
}

#[test]
fn keys_typed_into_a_dialog_are_not_shortcuts_and_blender_keys_move_by_typed_amounts() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("keys");
    let config = dir.join("config");
    let mut app = EditorApp::new(Document::default_scene(), config.clone());
    let (cube, x) = entity_x(&mut app, "Cube").unwrap();
    app.state.doc.select(vec![cube]);
    let mut harness = editor(app, &gpu);
    harness.run();
    // With the Import dialog open, X (delete) and W, E, R, F, 1 belong to the dialog.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::I);
    harness.run();
    for key in [Key::X, Key::W, Key::F, Key::Num1, Key::Delete] {
        harness.key_press(key);
        harness.run();
    }
    assert!(entity_x(harness.state_mut(), "Cube").is_some(), "the cube was not deleted by a key meant for the dialog");
    harness.key_press(Key::Escape);
    harness.run();

    // The Blender keys: G, X, 2, Enter moves the selection 2 units along X, as one step.
    harness.state_mut().state.viewport.keymap = lantern::editor::layout::Keymap::Blender;
    let steps = harness.state().state.doc.history().current_index();
    let centre = harness.state().state.viewport.rect.center();
    harness.event(egui::Event::PointerMoved(centre));
    harness.run();
    // The pointer moves between the keys, as a person's does.
    let wiggle = |harness: &mut Harness<'_, EditorApp>, by: egui::Vec2| {
        for i in 1..=4 {
            harness.event(egui::Event::PointerMoved(centre + by * (i as f32 / 4.0)));
            harness.run();
        }
    };
    harness.key_press(Key::G);
    harness.run();
    wiggle(&mut harness, egui::vec2(25.0, -10.0));
    harness.key_press(Key::X);
    harness.run();
    wiggle(&mut harness, egui::vec2(-15.0, 12.0));
    harness.event(egui::Event::Text("2".into()));
    harness.run();
    wiggle(&mut harness, egui::vec2(30.0, 4.0));
    harness.key_press(Key::Enter);
    harness.run();
    let (_, moved) = entity_x(harness.state_mut(), "Cube").unwrap();
    assert_eq!(moved, x + 2.0, "moved by the typed amount along X");
    assert_eq!(harness.state().state.doc.history().current_index(), steps + 1, "one step");
    assert_eq!(harness.state().state.doc.history().undo_label(), Some("Move Cube by 2 along X"));
}

#[test]
fn the_editors_view_of_a_scene_comes_back_when_it_is_opened_again() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("view");
    let config = dir.join("config");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let mut app = EditorApp::new(Document::open(&path).unwrap(), config.clone());
    app.state.camera.trackball.pivot = glam::DVec3::new(1.5, 0.25, -3.0);
    app.state.camera.trackball.distance = 17.0;
    app.state.camera.orthographic = true;
    let view = app.state.camera.saved();
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::S);
    harness.run();
    drop(harness);
    let app = EditorApp::new(Document::open(&path).unwrap(), config);
    assert_eq!(app.state.camera.saved(), view, "the view came back");
    drop(gpu);
}

/// The probe: with the toolbar's Probe on, a click on the sphere opens a window listing the
/// lights at that pixel; muting the lamp in the outliner (one undo step) takes it out there and
/// changes the viewport; solo saves nothing.
#[test]
fn the_probe_shows_the_lights_at_the_pixel_and_follows_a_mute() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("probe");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Probe").click();
    harness.run();
    let state = &mut harness.state_mut().state;
    let sphere = state
        .doc
        .scene_for_queries()
        .world
        .query::<(&lantern::scene::EntityId, &Name)>()
        .iter(state.doc.world())
        .find(|(_, n)| n.0 == "Sphere")
        .map(|(id, _)| id.0)
        .unwrap();
    let (lo, hi) = lantern::editor::viewport_state::bounds_of(&mut state.doc, &[sphere]).unwrap();
    let rect = harness.state().state.viewport.rect;
    let aspect = f64::from(rect.width()) / f64::from(rect.height());
    let at = harness.state().state.camera.project((lo + hi) / 2.0, aspect).unwrap();
    let centre = egui::pos2(rect.left() + at.x as f32 * rect.width(), rect.top() + at.y as f32 * rect.height());
    crate::common::pointer::click(&mut harness, centre, egui::PointerButton::Primary);
    harness.get_by_label("Entity: Sphere");
    for light in ["Sun", "Lamp"] {
        assert!(harness.query_all_by_label(light).count() >= 2, "{light} in the outliner and the probe's table");
    }
    let lamp_rows_before = harness.query_all_by_label("Lamp").count();
    let pixels_before = harness.render().unwrap();

    // Mute the lamp from its outliner row: the probe drops it, the viewport darkens, one step.
    let steps = harness.state().state.doc.history().len();
    let mute = harness.query_all_by_label("M").nth(1).expect("the lamp's mute button (Sun, Lamp, Spot)");
    mute.click();
    harness.run();
    assert_eq!(harness.state().state.doc.history().len(), steps + 1, "muting is one undo step");
    assert_eq!(harness.query_all_by_label("Lamp").count(), lamp_rows_before - 1, "the probe no longer lists it");
    let pixels_after = harness.render().unwrap();
    assert_ne!(pixels_before.as_raw(), pixels_after.as_raw(), "the viewport changed");

    // Solo the sun: view state only, not saved.
    harness.query_all_by_label("S").next().expect("the sun's solo button").click();
    harness.run();
    let saved = harness.state_mut().state.doc.to_file().to_ron_string();
    assert!(saved.contains("muted: true"), "the mute is saved");
    assert!(!saved.to_lowercase().contains("solo"), "solo is not saved");
    assert_eq!(harness.state().state.doc.history().len(), steps + 1, "solo makes no step");
}

/// View > Light view > Exposure draws the false-colour view over the viewport; Lit takes it away.
#[test]
fn the_light_view_menu_draws_a_false_colour_view() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("light-view");
    let app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let mut harness = editor(app, &gpu);
    harness.run();
    let lit = harness.render().unwrap();
    harness.get_by_label("View").click();
    harness.run();
    harness.get_by_label_contains("Light view").hover();
    harness.run();
    harness.get_by_label("Exposure").click();
    harness.run();
    assert_eq!(harness.state().state.viewport.false_colour, Some(lantern::probe::FalseColour::Exposure));
    let exposure = harness.render().unwrap();
    // The default scene clips on the cone's lit side: pure red pixels appear.
    let red = exposure.pixels().filter(|p| p.0[0] == 255 && p.0[1] == 0 && p.0[2] == 0).count();
    assert!(red > 20, "{red} clipping pixels drawn");
    assert_ne!(lit.as_raw(), exposure.as_raw());
    harness.get_by_label("View").click();
    harness.run();
    harness.get_by_label_contains("Light view").hover();
    harness.run();
    harness.get_by_label("Lit").click();
    harness.run();
    assert_eq!(harness.state().state.viewport.false_colour, None);
}
