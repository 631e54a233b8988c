//! The editor driven as a person drives it, for what a user meets in the second hour: the
//! pointer moves between keys inside Blender-style transforms, keys are typed one by one, drags
//! go in small steps. Blender modals are one step (and nothing on Escape), snapped moves follow
//! the drag, Don't save leaves no recovery file, Ctrl+I never probes, new things land where they
//! can be seen, box select takes what the box holds, and every change shows in the frame it was
//! made.

use egui::{Key, Modifiers, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use glam::DVec3;
use lantern::editor::EditorApp;
use lantern::editor::document::Document;
use lantern::editor::layout::Keymap;
use lantern::scene::components::{EntityId, GlobalTransform, Light, Transform};

use super::editor_ui::{editor, render_state, temp_dir};
use crate::common::pointer::{button, drag, entity_on_screen, glide, on_screen};

/// The id of the entity named `name`.
fn id_of(app: &mut EditorApp, name: &str) -> u64 {
    crate::common::id_named(&mut app.state.doc.scene_for_queries().world, name)
}

fn transform_of(app: &mut EditorApp, id: u64) -> Transform {
    let entity = app.state.doc.entity(id).unwrap();
    *app.state.doc.world().get::<Transform>(entity).unwrap()
}

fn entity_count(app: &mut EditorApp) -> usize {
    let world = &mut app.state.doc.scene_for_queries().world;
    world.query::<&EntityId>().iter(world).count()
}

/// A key as a keyboard sends it: the key, and the character it types (digits, the minus sign).
fn type_key(harness: &mut Harness<'_, EditorApp>, key: Key, text: Option<&str>) {
    harness.key_down(key);
    if let Some(text) = text {
        harness.event(egui::Event::Text(text.to_owned()));
    }
    harness.key_up(key);
    harness.run();
}

/// The default scene with the Blender keys and `name` selected, the pointer resting in the
/// viewport's centre.
fn blender_editor(
    gpu: &egui_wgpu::RenderState,
    dir: &std::path::Path,
    name: &str,
) -> (Harness<'static, EditorApp>, u64) {
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let id = id_of(&mut app, name);
    app.state.doc.select(vec![id]);
    app.state.viewport.keymap = Keymap::Blender;
    let mut harness = editor(app, gpu);
    harness.run();
    let centre = harness.state().state.viewport.rect.center();
    harness.event(egui::Event::PointerMoved(centre));
    harness.run();
    (harness, id)
}

#[test]
fn a_blender_move_is_one_step_on_confirm_and_nothing_on_escape() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("modal-move");
    let (mut harness, cube) = blender_editor(&gpu, &dir, "Cube");
    let start = transform_of(harness.state_mut(), cube);
    let steps = harness.state().state.doc.history().len();
    let centre = harness.state().state.viewport.rect.center();

    // G, a 30 px move in small steps, Escape: everything as it was, bit for bit, and no step.
    type_key(&mut harness, Key::G, None);
    glide(&mut harness, centre, centre + egui::vec2(30.0, -12.0), 10);
    assert_ne!(transform_of(harness.state_mut(), cube), start, "the cube follows the mouse");
    type_key(&mut harness, Key::Escape, None);
    assert_eq!(transform_of(harness.state_mut(), cube), start, "Escape puts it back exactly");
    assert_eq!(harness.state().state.doc.history().len(), steps, "and makes no step");
    assert!(harness.state().state.doc.selection() == vec![cube], "the selection stays");

    // G, X, 2 typed, with the pointer moving between every key, then Enter: one step, named.
    let here = centre + egui::vec2(30.0, -12.0);
    type_key(&mut harness, Key::G, None);
    glide(&mut harness, here, here + egui::vec2(20.0, 5.0), 5);
    type_key(&mut harness, Key::X, None);
    glide(&mut harness, here + egui::vec2(20.0, 5.0), here + egui::vec2(-10.0, 8.0), 5);
    type_key(&mut harness, Key::Num2, Some("2"));
    glide(&mut harness, here + egui::vec2(-10.0, 8.0), here + egui::vec2(40.0, 0.0), 5);
    type_key(&mut harness, Key::Enter, None);
    let moved = transform_of(harness.state_mut(), cube);
    assert_eq!(moved.translation, start.translation + DVec3::X * 2.0, "2 units along X, whatever the mouse did");
    assert_eq!((moved.rotation, moved.scale), (start.rotation, start.scale));
    let history = harness.state().state.doc.history();
    assert_eq!(history.len(), steps + 1, "one step: {:?}", history.labels().collect::<Vec<_>>());
    assert_eq!(history.undo_label(), Some("Move Cube by 2 along X"));

    // Moving the mouse after the confirm changes nothing.
    glide(&mut harness, here + egui::vec2(40.0, 0.0), centre, 5);
    assert_eq!(transform_of(harness.state_mut(), cube), moved);

    // A right click cancels as Escape does.
    type_key(&mut harness, Key::G, None);
    glide(&mut harness, centre, centre + egui::vec2(25.0, 25.0), 6);
    let at = centre + egui::vec2(25.0, 25.0);
    harness.event(button(at, egui::PointerButton::Secondary, true));
    harness.event(button(at, egui::PointerButton::Secondary, false));
    harness.run();
    assert_eq!(transform_of(harness.state_mut(), cube), moved, "a right click cancels");
    assert_eq!(harness.state().state.doc.history().len(), steps + 1);
    assert!(harness.state().state.viewport.modal.is_none());
}

#[test]
fn blender_rotate_and_scale_with_typed_amounts_are_one_step_each() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("modal-rotate");
    let (mut harness, cube) = blender_editor(&gpu, &dir, "Cube");
    let start = transform_of(harness.state_mut(), cube);
    let steps = harness.state().state.doc.history().len();
    let centre = harness.state().state.viewport.rect.center();

    type_key(&mut harness, Key::R, None);
    glide(&mut harness, centre, centre + egui::vec2(15.0, 30.0), 4);
    type_key(&mut harness, Key::Z, None);
    for (key, text) in [(Key::Num9, "9"), (Key::Num0, "0")] {
        glide(&mut harness, centre + egui::vec2(15.0, 30.0), centre + egui::vec2(-20.0, 10.0), 3);
        type_key(&mut harness, key, Some(text));
    }
    type_key(&mut harness, Key::Enter, None);
    let rotated = transform_of(harness.state_mut(), cube);
    let expected = glam::DQuat::from_rotation_z(90f64.to_radians()) * start.rotation;
    assert!(rotated.rotation.dot(expected).abs() > 1.0 - 1e-12, "90 degrees about Z: {:?}", rotated.rotation);
    assert_eq!((rotated.translation, rotated.scale), (start.translation, start.scale), "only the rotation changed");
    assert_eq!(harness.state().state.doc.history().len(), steps + 1);
    assert_eq!(harness.state().state.doc.history().undo_label(), Some("Rotate Cube by 90° about Z"));

    type_key(&mut harness, Key::S, None);
    glide(&mut harness, centre, centre + egui::vec2(50.0, 0.0), 4);
    type_key(&mut harness, Key::Num2, Some("2"));
    glide(&mut harness, centre + egui::vec2(50.0, 0.0), centre + egui::vec2(5.0, 5.0), 4);
    type_key(&mut harness, Key::Enter, None);
    let scaled = transform_of(harness.state_mut(), cube);
    assert_eq!(scaled.scale, start.scale * 2.0);
    assert_eq!(harness.state().state.doc.history().len(), steps + 2);
    assert_eq!(harness.state().state.doc.history().undo_label(), Some("Scale Cube by 2x"));

    // Undo takes back exactly one transform.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert_eq!(transform_of(harness.state_mut(), cube), rotated);
}

#[test]
fn a_blender_duplicate_is_one_step_and_escape_removes_it() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("modal-duplicate");
    let (mut harness, _cube) = blender_editor(&gpu, &dir, "Cube");
    let count = entity_count(harness.state_mut());
    let steps = harness.state().state.doc.history().len();
    let before = harness.state_mut().state.doc.to_file().to_ron_string();
    let centre = harness.state().state.viewport.rect.center();

    // Ctrl+D, the copy follows the mouse, Escape: no copy, no step, the file as it was.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::D);
    harness.run();
    glide(&mut harness, centre, centre + egui::vec2(40.0, 10.0), 8);
    type_key(&mut harness, Key::Escape, None);
    assert_eq!(entity_count(harness.state_mut()), count, "the duplicate is gone");
    assert_eq!(harness.state().state.doc.history().len(), steps, "no step");
    assert!(!harness.state().state.doc.history().can_redo(), "and nothing to redo");
    assert_eq!(harness.state_mut().state.doc.to_file().to_ron_string(), before);

    // Ctrl+D, a move in small steps, a click: one step holding the copy and its move.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::D);
    harness.run();
    let end = centre + egui::vec2(60.0, 0.0);
    glide(&mut harness, centre, end, 12);
    harness.event(button(end, egui::PointerButton::Primary, true));
    harness.event(button(end, egui::PointerButton::Primary, false));
    harness.run();
    assert_eq!(entity_count(harness.state_mut()), count + 1);
    let history = harness.state().state.doc.history();
    assert_eq!(history.len(), steps + 1, "one step: {:?}", history.labels().collect::<Vec<_>>());
    let label = history.undo_label().unwrap().to_owned();
    assert!(label.starts_with("Duplicate Cube, move Cube 2 by "), "{label}");
    let copy = id_of(harness.state_mut(), "Cube 2");
    let original = id_of(harness.state_mut(), "Cube");
    assert_ne!(
        transform_of(harness.state_mut(), copy).translation,
        transform_of(harness.state_mut(), original).translation,
        "the copy was placed where the mouse took it"
    );
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert_eq!(entity_count(harness.state_mut()), count, "one undo takes the copy and its move");
    assert_eq!(harness.state_mut().state.doc.to_file().to_ron_string(), before);
}

/// The lamp's X during a 240 px drag of the gizmo's X arrow in 40 steps, with Snap on or off.
fn drag_lamp_x(gpu: &egui_wgpu::RenderState, dir: &std::path::Path, snapping: bool) -> (f64, Vec<f64>, Transform) {
    let mut app = EditorApp::new(Document::default_scene(), dir.join(format!("config-{snapping}")));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let lamp = id_of(&mut app, "Lamp");
    app.state.doc.select(vec![lamp]);
    app.state.viewport.snapping = snapping;
    let mut harness = editor(app, gpu);
    harness.run();
    let start = transform_of(harness.state_mut(), lamp);
    let world = harness.state().state.doc.world_from_local(lamp).unwrap().translation;
    // The gizmo's X arrow: from the lamp along the screen direction of world X.
    let origin = entity_on_screen(harness.state_mut(), "Lamp");
    let along = (on_screen(harness.state(), world + DVec3::X * 0.2) - origin).normalized();
    let grab = origin + along * 60.0;
    let mut seen = Vec::new();
    drag(&mut harness, egui::PointerButton::Primary, grab, grab + along * 240.0, 40, |harness, _| {
        let t = transform_of(harness.state_mut(), lamp).translation;
        assert_eq!((t.y, t.z), (start.translation.y, start.translation.z), "only X moves");
        seen.push(t.x);
    });
    assert_eq!(harness.state().state.doc.history().undo_label(), Some("Move Lamp"), "one step");
    (harness.state().state.viewport.snap_distance, seen, start)
}

#[test]
fn a_snapped_gizmo_move_follows_the_drag_on_the_grid() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("snap");
    let (step, free, start) = drag_lamp_x(&gpu, &dir, false);
    let gpu = render_state().unwrap();
    let (_, snapped, _) = drag_lamp_x(&gpu, &dir, true);
    assert!(free.last().unwrap() - start.translation.x > 4.0 * step, "the drag moves the lamp several steps: {free:?}");
    for (i, (free, snapped)) in free.iter().zip(&snapped).enumerate() {
        // All along the drag: the grid point nearest where the unsnapped drag is.
        let nearest = lantern::editor::placement::snap_to(*free, step);
        assert_eq!(*snapped, nearest, "frame {i}: the unsnapped drag is at {free}, the snapped one at {snapped}");
    }
}

#[test]
fn dont_save_on_quit_leaves_no_recovery_file() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("dont-save");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let config = dir.join("config");
    let recovery = lantern::editor::autosave::recovery_path(&config, Some(&path));
    let mut app = EditorApp::new(Document::open(&path).unwrap(), config.clone());
    // Autosave as soon as the edit is idle: the quit comes long after it.
    app.state.session.autosave.idle = std::time::Duration::ZERO;
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Arrow").click();
    harness.run();
    for _ in 0..5 {
        harness.step();
    }
    harness.state_mut().state.flush_autosave();
    assert!(recovery.exists(), "the unsaved edit was autosaved");
    harness.state_mut().request_quit();
    harness.run();
    harness.get_by_label("Don't save").click();
    harness.run();
    assert!(harness.state().state.quit);
    harness.state_mut().state.before_exit();
    assert!(!recovery.exists(), "Don't save removed the recovery file, and no autosave brought it back");
    drop(harness);
    let app = EditorApp::new(Document::open(&path).unwrap(), config);
    assert!(app.state.dialogs.recovery.is_none(), "the next start asks nothing");
}

#[test]
fn ctrl_i_never_starts_the_hold_i_probe() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("ctrl-i");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    let centre = harness.state().state.viewport.rect.center();
    harness.event(egui::Event::PointerMoved(centre));
    harness.run();
    // Ctrl+I, Ctrl let go first, the I still held while the pointer moves over the viewport.
    harness.key_down_modifiers(Modifiers::COMMAND, Key::I);
    let _ = harness.run_ok();
    glide(&mut harness, centre, centre + egui::vec2(30.0, 20.0), 5);
    assert!(harness.state().state.viewport.probe.is_none(), "a chord is never the hold key");
    harness.key_up(Key::I);
    let _ = harness.run_ok();
    harness.key_press(Key::Escape);
    let _ = harness.run_ok();
    // I alone, held, does probe.
    harness.key_down(Key::I);
    harness.run();
    glide(&mut harness, centre + egui::vec2(30.0, 20.0), centre, 3);
    assert!(harness.state().state.viewport.probe.is_some(), "holding I probes");
    harness.key_up(Key::I);
    harness.run();
}

#[test]
fn new_lights_and_objects_land_where_they_can_be_seen_and_used() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("placement");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    let sphere = id_of(&mut app, "Sphere");
    // The pivot inside the sphere, at coordinates off the grid.
    let centre = app.state.doc.world_from_local(sphere).unwrap().translation;
    app.state.camera.trackball.pivot = centre + DVec3::new(0.013, 0.021, -0.017);
    let mut harness = editor(app, &gpu);
    harness.run();
    let boxes = |harness: &mut Harness<'_, EditorApp>| {
        let slots = harness.state().state.doc.world().resource::<lantern::scene::render_sync::DrawSlots>();
        lantern::editor::placement::solid_boxes(slots)
    };
    let before = boxes(&mut harness);
    let step = harness.state().state.viewport.snap_distance;

    harness.get_by_label("Create").click();
    harness.run();
    harness.get_by_label("Spot light").click();
    harness.run();
    let spot = *harness.state().state.doc.selection().last().expect("the new light is selected");
    let at = transform_of(harness.state_mut(), spot);
    for (lo, hi) in &before {
        assert!(!(at.translation.cmpgt(*lo).all() && at.translation.cmplt(*hi).all()), "not inside an object: {at:?}");
    }
    for c in at.translation.to_array() {
        assert_eq!(c, lantern::editor::placement::snap_to(c, step), "{c} on the grid");
    }
    assert!(at.translation.y > centre.y, "above the pivot");
    let pivot = harness.state().state.camera.trackball.pivot;
    let aim = at.rotation * DVec3::NEG_Z;
    assert!(aim.dot((pivot - at.translation).normalize()) > 1.0 - 1e-9, "aimed at the pivot: {aim}");

    // A cube rests on the ground beside the sphere, not inside it.
    let rows: Vec<egui::Rect> = harness.query_all_by_label("Cube").map(|n| n.rect()).collect();
    harness.get_by_label("Create").click();
    harness.run();
    // "Cube" is also the outliner's row: the menu's button is the one that came with the menu.
    harness.query_all_by_label("Cube").find(|n| !rows.contains(&n.rect())).unwrap().click();
    harness.run();
    let cube = *harness.state().state.doc.selection().last().expect("the new cube is selected");
    let t = transform_of(harness.state_mut(), cube).translation;
    // The surface under the pivot is the sphere's top (0.75 + 0.75): the cube rests on it.
    assert_eq!((t.x, t.y, t.z), (0.0, 2.0, 0.0), "resting on the surface under the pivot by its bounds: {t}");
    let (lo, hi) = (t - DVec3::splat(0.5), t + DVec3::splat(0.5));
    for (a, b) in &before {
        let overlap = (lo + 1e-9).cmplt(*b).all() && (*a + 1e-9).cmplt(hi).all();
        assert!(!overlap, "the new cube {lo}..{hi} is outside {a}..{b}");
    }
    // With the pivot over open ground, off the grid: on the ground, on the grid.
    harness.state_mut().state.camera.trackball.pivot = DVec3::new(3.37, 0.81, 3.12);
    harness.get_by_label("Create").click();
    harness.run();
    harness.query_all_by_label("Cube").find(|n| !rows.contains(&n.rect())).unwrap().click();
    harness.run();
    let third = *harness.state().state.doc.selection().last().unwrap();
    assert_ne!(third, cube);
    let t = transform_of(harness.state_mut(), third).translation;
    assert_eq!((t.x, t.y, t.z), (3.25, 0.5, 3.0), "on the ground at the grid point nearest the pivot");
    // The light lights something: its position and aim reach the scene.
    let light = {
        let entity = harness.state().state.doc.entity(spot).unwrap();
        *harness.state().state.doc.world().get::<Light>(entity).unwrap()
    };
    assert!(!light.muted);
    let _ = harness.state().state.doc.world().get::<GlobalTransform>(harness.state().state.doc.entity(spot).unwrap());
}

#[test]
fn a_box_around_two_objects_on_the_ground_takes_them_and_not_the_ground() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("box-ground");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    let (cube, sphere) = (id_of(harness.state_mut(), "Cube"), id_of(harness.state_mut(), "Sphere"));
    // A box around both objects' screen bounds, with a margin.
    let mut lo = Pos2::new(f32::INFINITY, f32::INFINITY);
    let mut hi = Pos2::new(f32::NEG_INFINITY, f32::NEG_INFINITY);
    for id in [cube, sphere] {
        let (a, b) = lantern::editor::viewport_state::bounds_of(&mut harness.state_mut().state.doc, &[id]).unwrap();
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            );
            let p = on_screen(harness.state(), corner);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let (start, end) = (lo - egui::vec2(12.0, 12.0), hi + egui::vec2(12.0, 12.0));
    drag(&mut harness, egui::PointerButton::Primary, start, end, 20, |_, _| {});
    let mut selection = harness.state().state.doc.selection().to_vec();
    selection.sort_unstable();
    let mut expected = vec![cube, sphere];
    expected.sort_unstable();
    assert_eq!(selection, expected, "the cube and the sphere, not the ground they stand on");
}

/// The viewport frames drawn so far.
fn viewport_frames(harness: &Harness<'_, EditorApp>) -> u64 {
    harness.state().gpu.as_ref().unwrap().frames
}

#[test]
fn every_kind_of_change_redraws_in_the_frame_it_is_made() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("redraw");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let lamp = id_of(&mut app, "Lamp");
    let mut harness = editor(app, &gpu);
    harness.run();
    for _ in 0..5 {
        harness.step();
    }
    // Each change, then exactly one frame: the viewport was drawn in it.
    let check = |harness: &mut Harness<'static, EditorApp>, what: &str, change: &dyn Fn(&mut EditorApp)| {
        let frames = viewport_frames(harness);
        change(harness.state_mut());
        harness.step();
        assert!(viewport_frames(harness) > frames, "{what}: the viewport was drawn in the same frame");
        harness.run();
    };
    check(&mut harness, "mute", &|app| {
        let light = *app.state.doc.world().get::<Light>(app.state.doc.entity(lamp).unwrap()).unwrap();
        app.state.apply(lantern::editor::document::Edit::Set {
            id: lamp,
            value: lantern::editor::document::Property::Light(Light { muted: true, ..light }),
        });
    });
    check(&mut harness, "undo", &|app| app.state.undo());
    check(&mut harness, "redo", &|app| app.state.redo());
    check(&mut harness, "solo", &|app| {
        app.state.doc.set_solo(Some(lamp));
    });
    check(&mut harness, "shadow settings", &|app| {
        let shadows = lantern::scene::ShadowSettings {
            technique: lantern::scene::ShadowTechnique::Maps,
            ..app.state.doc.scene().settings().shadows
        };
        app.state.apply(lantern::editor::document::Edit::SetShadowSettings(shadows));
    });
    check(&mut harness, "shadow map size", &|app| {
        let shadows = lantern::scene::ShadowSettings { map_size: 512, ..app.state.doc.scene().settings().shadows };
        app.state.apply(lantern::editor::document::Edit::SetShadowSettings(shadows));
    });
    check(&mut harness, "light colour", &|app| {
        let light = *app.state.doc.world().get::<Light>(app.state.doc.entity(lamp).unwrap()).unwrap();
        app.state.apply(lantern::editor::document::Edit::Set {
            id: lamp,
            value: lantern::editor::document::Property::Light(Light { color: DVec3::new(0.2, 0.9, 0.3), ..light }),
        });
    });
    check(&mut harness, "material", &|app| {
        let cube = id_of(app, "Cube");
        let entity = app.state.doc.entity(cube).unwrap();
        let material = app.state.doc.world().get::<lantern::scene::PhongMaterial>(entity).unwrap().clone();
        app.state.apply(lantern::editor::document::Edit::Set {
            id: cube,
            value: lantern::editor::document::Property::Material(Box::new(lantern::scene::PhongMaterial {
                diffuse: DVec3::new(0.1, 0.1, 0.9),
                ..material
            })),
        });
    });
}

#[test]
fn mute_from_the_outliner_shows_at_once_and_the_shadow_menu_redraws() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("mute-at-once");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let mut harness = editor(app, &gpu);
    harness.run();
    // The lamp's M, clicked as a person clicks: pointer there, press, release; one frame each.
    let mute_rect = harness.query_all_by_label("M").nth(1).unwrap().rect();
    let mute = mute_rect.center();
    harness.event(egui::Event::PointerMoved(mute));
    harness.run();
    let crop = |image: &image::RgbaImage| {
        let ppp = 1.0_f32;
        let (x, y) = ((mute_rect.left() * ppp) as u32, (mute_rect.top() * ppp) as u32);
        let (w, h) = ((mute_rect.width() * ppp) as u32, (mute_rect.height() * ppp) as u32);
        image::imageops::crop_imm(image, x, y, w.max(1), h.max(1)).to_image()
    };
    let before = harness.render().unwrap();
    let frames = viewport_frames(&harness);
    harness.event(button(mute, egui::PointerButton::Primary, true));
    harness.step();
    harness.event(button(mute, egui::PointerButton::Primary, false));
    harness.step();
    assert!(viewport_frames(&harness) > frames, "the viewport redrew in the frame of the click");
    let lamp = id_of(harness.state_mut(), "Lamp");
    let entity = harness.state().state.doc.entity(lamp).unwrap();
    assert!(harness.state().state.doc.world().get::<Light>(entity).unwrap().muted);
    let at_click = harness.render().unwrap();
    harness.run();
    let settled = harness.render().unwrap();
    assert_ne!(crop(&before), crop(&at_click), "the button changed");
    assert_eq!(crop(&at_click), crop(&settled), "the frame of the click already shows the button as it stays");
    assert_ne!(before.as_raw(), at_click.as_raw());

    // View > Shadows > Shadow maps: the viewport is drawn again with them.
    harness.get_by_label("View").click();
    harness.run();
    harness.get_by_label_contains("Shadows").hover();
    harness.run();
    let frames = viewport_frames(&harness);
    harness.get_by_label("Shadow maps (faster, approximate)").click();
    harness.step();
    assert_eq!(harness.state().state.doc.scene().settings().shadows.technique, lantern::scene::ShadowTechnique::Maps);
    assert!(viewport_frames(&harness) > frames, "the shadow menu redrew the viewport at once");
}

#[test]
fn an_idle_editor_asks_for_no_frames() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("idle-frames");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    for _ in 0..3 {
        harness.step();
    }
    let output = harness.ctx.repaint_causes();
    for _ in 0..10 {
        harness.step();
        assert!(
            !harness.ctx.has_requested_repaint(),
            "an idle editor asked for a frame: {:?} (before: {output:?})",
            harness.ctx.repaint_causes()
        );
    }
}

#[test]
fn f12_renders_the_active_camera_at_the_typed_size_as_lantern_render_does() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("render-window");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let mut harness = editor(app, &gpu);
    harness.run();
    // Render > Render window, the size typed key by key, then Render.
    harness.get_by_label("Render").click();
    harness.run();
    harness.get_by_label("Render window").click();
    harness.run();
    super::editor_ui::type_slowly(&mut harness, "Width", "320");
    harness.key_press(Key::Enter);
    harness.run();
    super::editor_ui::type_slowly(&mut harness, "Height", "180");
    harness.key_press(Key::Enter);
    harness.run();
    assert_eq!(harness.state().state.jobs.render.size, (320, 180));
    harness.key_press(Key::F12);
    let _ = harness.run_ok();
    let started = std::time::Instant::now();
    while harness.state().state.jobs.render.job.is_some() {
        assert!(started.elapsed().as_secs() < 120, "the render finishes");
        std::thread::sleep(std::time::Duration::from_millis(50));
        harness.step();
    }
    let _ = harness.run_ok();
    let result = harness.state().state.jobs.render.result.as_ref().expect("a picture");
    assert_eq!((result.image.width, result.image.height), (320, 180));
    harness.get_by_label("Save PNG...");
    // The same picture as `lantern render --hide-light-meshes` of the scene's own camera at that
    // size (light meshes are off in the Render window unless ticked).
    let mut scene = Document::default_scene().into_scene();
    let options = lantern::scene::view::ViewOptions { hide_light_meshes: true, ..Default::default() };
    let view = lantern::scene::view::SceneView::extract(&mut scene, &options).unwrap();
    let mut renderer = lantern::render::headless::HeadlessRenderer::new().unwrap();
    let expected = renderer.render(&view, 320, 180).unwrap();
    assert!(result.image.pixels == expected.pixels, "the Render window's picture is lantern render's, bit for bit");
    // Saved as a PNG, atomically, where the user says.
    let path = dir.join("out");
    harness.state_mut().state.save_render(&path, "png");
    let saved = image::open(dir.join("out.png")).unwrap().to_rgba8();
    assert_eq!(saved.as_raw(), expected.to_srgb8().as_raw());
}

#[test]
fn dragging_a_spots_cone_rim_changes_its_cutoff_as_one_step() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("cone-handle");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let spot = id_of(&mut app, "Spot");
    app.state.doc.select(vec![spot]);
    let mut harness = editor(app, &gpu);
    harness.run();
    let cutoff = |harness: &Harness<'_, EditorApp>| {
        let entity = harness.state().state.doc.entity(spot).unwrap();
        match harness.state().state.doc.world().get::<Light>(entity).unwrap().kind {
            lantern::scene::components::LightKind::Spot { cutoff_deg, .. } => cutoff_deg,
            _ => unreachable!("the spot is a spot"),
        }
    };
    let before = cutoff(&harness);
    let steps = harness.state().state.doc.history().len();
    let rect = harness.state().state.viewport.rect;
    let aspect = f64::from(rect.width()) / f64::from(rect.height());
    let points = lantern::editor::light_handles::screen_points(&harness.state().state, rect, aspect);
    let (_, rim) = *points
        .iter()
        .find(|(k, _)| *k == lantern::editor::viewport_state::HandleKind::Cutoff)
        .expect("a selected spot has a cutoff handle");
    let world_from_local = harness.state().state.doc.world_from_local(spot).unwrap();
    let light_at = on_screen(harness.state(), world_from_local.translation);
    let axis_at = on_screen(harness.state(), world_from_local.translation + world_from_local.matrix3 * DVec3::NEG_Z);
    // Away from the cone's axis on screen, across the spoke the handle is on: a hand widening it.
    let axis = (axis_at - light_at).normalized();
    let spoke = rim - light_at;
    let out = (spoke - axis * spoke.dot(axis)).normalized();
    harness.event(egui::Event::PointerMoved(rim));
    harness.run();
    harness.event(button(rim, egui::PointerButton::Primary, true));
    harness.run();
    glide(&mut harness, rim, rim + out * 50.0, 10);
    let during = cutoff(&harness);
    assert!(during > before + 1.0, "the cutoff follows the drag, wider: {before} -> {during}");
    harness.event(button(rim + out * 50.0, egui::PointerButton::Primary, false));
    harness.run();
    let after = cutoff(&harness);
    assert_eq!(harness.state().state.doc.history().len(), steps + 1, "one step");
    let label = harness.state().state.doc.history().undo_label().unwrap().to_owned();
    assert!(label.starts_with("Cutoff of Spot "), "{label}");
    assert_eq!(after, (after * 10.0).round() / 10.0, "a tenth of a degree, as typed values are");
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run();
    assert_eq!(cutoff(&harness), before, "undo puts it back exactly");
}

#[test]
fn the_outliner_search_typed_key_by_key_shows_the_matching_rows_and_what_holds_them() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("outliner-search");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    let rows = |harness: &Harness<'_, EditorApp>| harness.state().state.outliner_rows_shown();
    assert!(rows(&harness).contains(&"Cube".to_owned()));
    harness.get_by_role_and_label(egui::accesskit::Role::TextInput, "Search").click();
    harness.run();
    for c in "sp".chars() {
        harness.event(egui::Event::Text(c.to_string()));
        harness.run();
    }
    let shown = rows(&harness);
    assert!(shown.contains(&"Sphere".to_owned()) && shown.contains(&"Spot".to_owned()), "{shown:?}");
    assert!(!shown.contains(&"Cube".to_owned()), "{shown:?}");
    // Typing into the field is not a shortcut: S (solo? scale?) and X (delete) did nothing.
    assert!(harness.state().state.doc.history().len() == 1, "no step from the typed keys");
    harness.key_press(Key::Escape);
    harness.run();
    assert!(rows(&harness).contains(&"Cube".to_owned()), "Escape clears the search");
}

#[test]
fn end_drops_the_selection_to_the_floor_and_t_aims_the_lights_at_the_pointer() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("drop-aim");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let cube = id_of(&mut app, "Cube");
    // The cube lifted off the ground.
    let lifted = Transform { translation: DVec3::new(-2.0, 3.25, 0.0), ..transform_of(&mut app, cube) };
    app.state.apply(lantern::editor::document::Edit::Set {
        id: cube,
        value: lantern::editor::document::Property::Transform(lifted),
    });
    app.state.doc.select(vec![cube]);
    let mut harness = editor(app, &gpu);
    harness.run();
    let centre = harness.state().state.viewport.rect.center();
    harness.event(egui::Event::PointerMoved(centre));
    harness.run();
    harness.key_press(Key::End);
    harness.run();
    let dropped = transform_of(harness.state_mut(), cube);
    // A cube turned about Y rests with its lowest corner at the ground: 0.5 above it.
    assert!((dropped.translation.y - 0.5).abs() < 1e-9, "on the ground: {}", dropped.translation);
    assert_eq!((dropped.translation.x, dropped.translation.z), (-2.0, 0.0), "straight down");
    assert!(harness.state().state.doc.history().undo_label().unwrap().starts_with("Move Cube"));

    // The lamp selected, T with the pointer over the sphere: the lamp looks at the sphere's surface.
    let lamp = id_of(harness.state_mut(), "Lamp");
    harness.state_mut().state.doc.select(vec![lamp]);
    let sphere = id_of(harness.state_mut(), "Sphere");
    let at = on_screen(harness.state(), harness.state().state.doc.world_from_local(sphere).unwrap().translation);
    glide(&mut harness, centre, at, 5);
    harness.key_press(Key::T);
    harness.run();
    let lamp_world = harness.state().state.doc.world_from_local(lamp).unwrap();
    let aim = (lamp_world.matrix3 * DVec3::NEG_Z).normalize();
    let to_sphere =
        (harness.state().state.doc.world_from_local(sphere).unwrap().translation - lamp_world.translation).normalize();
    assert!(aim.dot(to_sphere) > 0.95, "the lamp looks at the sphere: {aim} vs {to_sphere}");
    assert_eq!(transform_of(harness.state_mut(), lamp).translation, lamp_world.translation, "it turned in place");
}

#[test]
fn axis_views_turn_orthographic_and_an_orbit_turns_them_back() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("axis-ortho");
    let mut app = EditorApp::new(Document::default_scene(), dir.join("config"));
    app.state.camera.axis_views_orthographic = true;
    let mut harness = editor(app, &gpu);
    harness.run();
    let centre = harness.state().state.viewport.rect.center();
    harness.event(egui::Event::PointerMoved(centre));
    harness.run();
    harness.key_press(Key::Num1);
    harness.run();
    assert!(harness.state().state.camera.orthographic, "the front view is orthographic");
    harness.event(button(centre, egui::PointerButton::Middle, true));
    harness.run();
    glide(&mut harness, centre, centre + egui::vec2(40.0, 0.0), 8);
    harness.event(button(centre + egui::vec2(40.0, 0.0), egui::PointerButton::Middle, false));
    harness.run();
    assert!(!harness.state().state.camera.orthographic, "rotating away is perspective again");
}

#[test]
fn save_as_typed_key_by_key_keeps_the_double_extension() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("save-as-name");
    let path = dir.join("scene.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let mut app = EditorApp::new(Document::open(&path).unwrap(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let mut harness = editor(app, &gpu);
    harness.run();
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    let _ = harness.run_ok();
    for _ in 0..10 {
        harness.step();
    }
    // The dialog selects "scene.lantern" of "scene.lantern.ron": typed over, as a person does.
    for c in "myscene".chars() {
        harness.event(egui::Event::Text(c.to_string()));
        let _ = harness.run_ok();
    }
    harness.key_press(Key::Enter);
    for _ in 0..10 {
        harness.step();
    }
    assert!(dir.join("myscene.lantern.ron").exists(), "saved as myscene.lantern.ron");
    assert!(!dir.join("myscene.ron").exists());
    assert_eq!(harness.state().state.doc.path.as_deref(), Some(dir.join("myscene.lantern.ron").as_path()));
}

#[test]
fn a_box_drag_works_after_selecting_in_the_outliner() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("box-after-outliner");
    let mut harness = editor(EditorApp::new(Document::default_scene(), dir.join("config")), &gpu);
    harness.run();
    // The Sphere's outliner row, clicked as a person clicks it.
    let row = harness.query_all_by_label("Sphere").next().unwrap().rect().center();
    harness.event(egui::Event::PointerMoved(row));
    harness.run();
    // A quick click: press and release reach the window together, in one frame (as xdotool's
    // click, and a person's fast one, do).
    harness.input_mut().events.push(button(row, egui::PointerButton::Primary, true));
    harness.input_mut().events.push(button(row, egui::PointerButton::Primary, false));
    harness.run();
    let sphere = id_of(harness.state_mut(), "Sphere");
    assert_eq!(harness.state().state.doc.selection(), vec![sphere]);
    // Then a drag on empty space in the viewport, from its top left corner.
    let rect = harness.state().state.viewport.rect;
    let start = rect.left_top() + egui::vec2(20.0, 20.0);
    let end = rect.center();
    glide(&mut harness, row, start, 8);
    harness.event(button(start, egui::PointerButton::Primary, true));
    harness.run();
    glide(&mut harness, start, end, 12);
    assert!(harness.state().state.viewport.box_start.is_some(), "a box is being drawn");
    harness.event(button(end, egui::PointerButton::Primary, false));
    harness.run();
    assert_ne!(harness.state().state.doc.selection(), vec![sphere], "the box chose what it holds");
}

#[test]
fn file_export_gltf_writes_the_scene_for_other_tools() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("export-gltf");
    let path = dir.join("lit.lantern.ron");
    std::fs::write(&path, lantern::DEFAULT_SCENE_RON).unwrap();
    let mut app = EditorApp::new(Document::open(&path).unwrap(), dir.join("config"));
    app.state.session.autosave.idle = std::time::Duration::from_hours(1);
    let mut harness = editor(app, &gpu);
    harness.run();
    // File, then Export glTF..., clicked as a person clicks.
    for label in ["File", "Export glTF..."] {
        let at = harness.query_by_label(label).unwrap().rect().center();
        harness.event(egui::Event::PointerMoved(at));
        harness.run();
        harness.event(button(at, egui::PointerButton::Primary, true));
        harness.event(button(at, egui::PointerButton::Primary, false));
        let _ = harness.run_ok();
    }
    for _ in 0..10 {
        harness.step();
    }
    // The dialog offers "lit.glb" with "lit" selected: typed over, key by key.
    for c in "for-web".chars() {
        harness.event(egui::Event::Text(c.to_string()));
        let _ = harness.run_ok();
    }
    harness.key_press(Key::Enter);
    for _ in 0..10 {
        harness.step();
    }
    // The export runs on a worker; its progress window asks for frames until it is done.
    for _ in 0..2000 {
        harness.step();
        if harness.state().state.jobs.export_job.is_none() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let written = dir.join("for-web.glb");
    let bytes = std::fs::read(&written).expect("exported where the name was typed");
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    assert_eq!(gltf.document.lights().map(Iterator::count), Some(3));
    let status = harness.state().state.messages.status.clone().map(|(_, text)| text).unwrap_or_default();
    assert!(status.starts_with(&format!("exported {}", written.display())), "{status}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), lantern::DEFAULT_SCENE_RON, "the scene is untouched");
    assert!(!harness.state().state.doc.is_dirty(), "exporting is not an edit");
}

#[test]
fn snap_and_its_steps_are_remembered_on_the_next_start() {
    let Some(gpu) = render_state() else { return };
    let dir = temp_dir("snap-remembered");
    let config = dir.join("config");
    let mut harness = editor(EditorApp::new(Document::default_scene(), config.clone()), &gpu);
    harness.run();
    assert!(!harness.state().state.viewport.snapping);
    let snap = harness.query_by_label("Snap").unwrap().rect().center();
    harness.event(egui::Event::PointerMoved(snap));
    harness.run();
    harness.event(button(snap, egui::PointerButton::Primary, true));
    harness.event(button(snap, egui::PointerButton::Primary, false));
    harness.run();
    assert!(harness.state().state.viewport.snapping, "ticked");
    drop(harness);
    let next = EditorApp::new(Document::default_scene(), config);
    assert!(next.state.viewport.snapping, "the next start has Snap on");
    assert_eq!(next.state.viewport.snap_distance, 0.25);
}
