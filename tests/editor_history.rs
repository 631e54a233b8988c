//! Undo as a property: any sequence of editor edits (create, move, rotate, scale, material and
//! light changes, rename, hide, delete, duplicate, copy and paste, reparent, import), undone
//! step by step, leaves the saved scene byte-identical to the start; redone, byte-identical to
//! the end. Runs on the document layer the UI calls, with no window.
#![allow(clippy::unwrap_used, reason = "tests fail loudly")]

use std::path::Path;

use glam::{DQuat, DVec3};
use lantern::editor::document::{Document, NewEntity};
use lantern::scene::components::{EntityId, Light, LightKind, PhongMaterial, Transform};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Edit {
    Create(usize, [i8; 3]),
    Move(usize, [i8; 3]),
    Rotate(usize, i8),
    Scale(usize, u8),
    Diffuse(usize, u8),
    Cutoff(usize, u8),
    Rename(usize, u8),
    Hide(usize),
    Delete(usize),
    Duplicate(usize),
    CopyPaste(usize),
    Reparent(usize, Option<usize>),
    Import,
    Undo,
}

fn edit() -> impl Strategy<Value = Edit> {
    let pick = 0..64usize;
    prop_oneof![
        (0..NewEntity::ALL.len(), any::<[i8; 3]>()).prop_map(|(k, p)| Edit::Create(k, p)),
        (pick.clone(), any::<[i8; 3]>()).prop_map(|(i, d)| Edit::Move(i, d)),
        (pick.clone(), any::<i8>()).prop_map(|(i, a)| Edit::Rotate(i, a)),
        (pick.clone(), 1..200u8).prop_map(|(i, s)| Edit::Scale(i, s)),
        (pick.clone(), any::<u8>()).prop_map(|(i, c)| Edit::Diffuse(i, c)),
        (pick.clone(), 1..180u8).prop_map(|(i, c)| Edit::Cutoff(i, c)),
        (pick.clone(), any::<u8>()).prop_map(|(i, n)| Edit::Rename(i, n)),
        pick.clone().prop_map(Edit::Hide),
        pick.clone().prop_map(Edit::Delete),
        pick.clone().prop_map(Edit::Duplicate),
        pick.clone().prop_map(Edit::CopyPaste),
        (pick.clone(), proptest::option::of(pick)).prop_map(|(i, p)| Edit::Reparent(i, p)),
        Just(Edit::Import),
        Just(Edit::Undo),
    ]
}

/// The ids of the scene's entities, sorted, for picking by index.
fn ids(doc: &mut Document) -> Vec<u64> {
    let world = &mut doc.scene.world;
    let mut ids: Vec<u64> = world.query::<&EntityId>().iter(world).map(|id| id.0).collect();
    ids.sort_unstable();
    ids
}

const MODEL: &str = "assets/models/gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb";

/// Applies one edit as the UI does: change the live scene, then commit one step. Edits the
/// document refuses (a model node cannot be reparented) change nothing.
fn apply(doc: &mut Document, edit: &Edit) {
    let all = ids(doc);
    let pick = |i: usize| all[i % all.len()];
    let live = |doc: &mut Document, id: u64, label: &str, f: &dyn Fn(&mut bevy_ecs::world::EntityWorldMut<'_>)| {
        let entity = doc.entity(id).unwrap();
        f(&mut doc.scene.world.entity_mut(entity));
        doc.selection = vec![id];
        doc.commit(label);
    };
    match *edit {
        Edit::Create(kind, p) => {
            let at = DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 8.0;
            doc.create(NewEntity::ALL[kind].1, at);
        }
        Edit::Move(i, d) => live(doc, pick(i), "Move", &|e| {
            let mut t = *e.get::<Transform>().unwrap();
            t.translation += DVec3::new(f64::from(d[0]), f64::from(d[1]), f64::from(d[2])) / 16.0;
            e.insert(t);
        }),
        Edit::Rotate(i, a) => live(doc, pick(i), "Rotate", &|e| {
            let mut t = *e.get::<Transform>().unwrap();
            t.rotation = (DQuat::from_rotation_y(f64::from(a) / 20.0) * t.rotation).normalize();
            e.insert(t);
        }),
        Edit::Scale(i, s) => live(doc, pick(i), "Scale", &|e| {
            let mut t = *e.get::<Transform>().unwrap();
            t.scale = DVec3::splat(f64::from(s) / 50.0);
            e.insert(t);
        }),
        Edit::Diffuse(i, c) => live(doc, pick(i), "Diffuse", &|e| {
            if let Some(mut m) = e.get::<PhongMaterial>().cloned() {
                m.diffuse = DVec3::new(f64::from(c) / 255.0, 0.5, 0.25);
                e.insert(m);
            }
        }),
        Edit::Cutoff(i, c) => live(doc, pick(i), "Cutoff", &|e| {
            if let Some(mut l) = e.get::<Light>().copied() {
                l.kind = LightKind::Spot { cutoff_deg: f64::from(c), exponent: 2.0 };
                e.insert(l);
            }
        }),
        Edit::Rename(i, n) => {
            let _ = doc.rename(pick(i), &format!("Renamed {n}"));
        }
        Edit::Hide(i) => {
            let id = pick(i);
            let entity = doc.entity(id).unwrap();
            let hidden = doc.scene.world.get::<lantern::scene::components::Hidden>(entity).is_some();
            doc.set_hidden(id, !hidden).unwrap();
        }
        Edit::Delete(i) => doc.delete(&[pick(i)]).unwrap(),
        Edit::Duplicate(i) => {
            let _ = doc.duplicate(&[pick(i)]);
        }
        Edit::CopyPaste(i) => {
            if let Ok(clipboard) = doc.copy(&[pick(i)]) {
                doc.paste(&clipboard, "Paste").unwrap();
            }
        }
        Edit::Reparent(i, p) => {
            let _ = doc.reparent(pick(i), p.map(pick));
        }
        Edit::Import => {
            doc.import_model(Path::new(MODEL), DVec3::X).unwrap();
        }
        Edit::Undo => {
            doc.undo();
        }
    }
}

fn text(doc: &mut Document) -> String {
    doc.to_file().to_ron_string()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn undoing_every_edit_restores_the_scene_byte_for_byte(edits in proptest::collection::vec(edit(), 1..14)) {
        let mut doc = Document::default_scene();
        doc.import_model(Path::new(MODEL), DVec3::new(0.0, 0.0, -3.0)).unwrap();
        let start = text(&mut doc);
        let start_step = doc.history.current_index();
        for edit in &edits {
            // Undo within the sequence, never past its start.
            if matches!(edit, Edit::Undo) && doc.history.current_index() == start_step {
                continue;
            }
            apply(&mut doc, edit);
        }
        let end = text(&mut doc);
        let end_step = doc.history.current_index();
        while doc.history.current_index() > start_step {
            prop_assert!(doc.undo());
        }
        prop_assert_eq!(text(&mut doc), start.clone(), "undo all of {:?}", edits);
        while doc.history.current_index() < end_step {
            prop_assert!(doc.redo());
        }
        prop_assert_eq!(text(&mut doc), end, "redo all of {:?}", edits);
        // The history panel's jump goes straight back too.
        doc.jump(start_step);
        prop_assert_eq!(text(&mut doc), start);
    }
}

#[test]
fn a_saved_document_is_clean_and_an_edit_makes_it_dirty() {
    let dir = std::env::temp_dir().join(format!("lantern-history-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scene.lantern.ron");
    let mut doc = Document::default_scene();
    assert!(!doc.is_dirty());
    let id = doc.create(NewEntity::Primitive(lantern::scene::mesh_ref::Shape::Cube), DVec3::ZERO);
    assert!(doc.is_dirty());
    doc.save(&path).unwrap();
    assert!(!doc.is_dirty());
    doc.rename(id, "Box").unwrap();
    assert!(doc.is_dirty());
    doc.undo();
    assert!(!doc.is_dirty(), "undo back to the saved state is clean");
    let reopened = Document::open(&path).unwrap();
    assert!(!reopened.is_dirty());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text(&mut doc));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn renaming_or_deleting_the_active_camera_keeps_the_file_valid() {
    let mut doc = Document::default_scene();
    doc.rename(1, "Main camera").unwrap();
    assert_eq!(doc.scene.settings().active_camera.as_deref(), Some("Main camera"));
    let file = text(&mut doc);
    lantern::scene::SceneFile::from_ron_str(&file, "renamed").unwrap();
    doc.delete(&[1]).unwrap();
    assert_eq!(doc.scene.settings().active_camera, None);
    lantern::scene::SceneFile::from_ron_str(&text(&mut doc), "deleted").unwrap();
    doc.undo();
    doc.undo();
    assert_eq!(doc.scene.settings().active_camera.as_deref(), Some("Camera"));
}
