//! Undo as a property: any sequence of editor edits (create, move, rotate, scale, material and
//! light changes, rename, hide, delete, duplicate, copy and paste, reparent, import), undone
//! step by step, leaves the saved scene byte-identical to the start; redone, byte-identical to
//! the end. The edits go through `Document::apply`, the gate the panels use, and after every
//! undo and redo the live world equals a world loaded from that step's file, draw slots included.

use std::collections::HashMap;
use std::path::Path;

use glam::{DQuat, DVec3};
use lantern::editor::document::{Document, Edit, NewEntity, Property};
use lantern::scene::SceneFile;
use lantern::scene::components::{EntityId, Light, LightKind, PhongMaterial, Transform};
use lantern::scene::model::LoadContext;
use lantern::scene::render_sync::DrawSlots;
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Action {
    Create(usize, [i8; 3]),
    Move(usize, [i8; 3]),
    MoveTwo(usize, usize, i8),
    Rotate(usize, i8),
    Scale(usize, u8),
    Diffuse(usize, u8),
    Cutoff(usize, u8),
    Rename(usize, u8),
    Hide(usize),
    CastShadows(usize),
    LightShadows(usize),
    Delete(usize),
    Duplicate(usize),
    CopyPaste(usize),
    Reparent(usize, Option<usize>),
    ParentTwo(usize, usize, usize),
    Import,
    Undo,
}

fn action() -> impl Strategy<Value = Action> {
    let pick = 0..64usize;
    prop_oneof![
        (0..NewEntity::ALL.len(), any::<[i8; 3]>()).prop_map(|(k, p)| Action::Create(k, p)),
        (pick.clone(), any::<[i8; 3]>()).prop_map(|(i, d)| Action::Move(i, d)),
        (pick.clone(), pick.clone(), any::<i8>()).prop_map(|(i, j, d)| Action::MoveTwo(i, j, d)),
        (pick.clone(), any::<i8>()).prop_map(|(i, a)| Action::Rotate(i, a)),
        (pick.clone(), 1..200u8).prop_map(|(i, s)| Action::Scale(i, s)),
        (pick.clone(), any::<u8>()).prop_map(|(i, c)| Action::Diffuse(i, c)),
        (pick.clone(), 1..180u8).prop_map(|(i, c)| Action::Cutoff(i, c)),
        (pick.clone(), any::<u8>()).prop_map(|(i, n)| Action::Rename(i, n)),
        pick.clone().prop_map(Action::Hide),
        pick.clone().prop_map(Action::CastShadows),
        pick.clone().prop_map(Action::LightShadows),
        pick.clone().prop_map(Action::Delete),
        pick.clone().prop_map(Action::Duplicate),
        pick.clone().prop_map(Action::CopyPaste),
        (pick.clone(), proptest::option::of(pick.clone())).prop_map(|(i, p)| Action::Reparent(i, p)),
        (pick.clone(), pick.clone(), pick).prop_map(|(i, j, p)| Action::ParentTwo(i, j, p)),
        Just(Action::Import),
        Just(Action::Undo),
    ]
}

/// The ids of the scene's entities, sorted, for picking by index.
fn ids(doc: &mut Document) -> Vec<u64> {
    let world = &mut doc.scene_for_queries().world;
    let mut ids: Vec<u64> = world.query::<&EntityId>().iter(world).map(|id| id.0).collect();
    ids.sort_unstable();
    ids
}

const MODEL: &str = "assets/models/gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb";

/// The edit a panel would make for `action`, read from the live scene as the panel reads it.
fn edit_for(doc: &mut Document, action: &Action) -> Option<Edit> {
    let all = ids(doc);
    let pick = |i: usize| all[i % all.len()];
    let world = doc.world();
    let get = |id: u64| doc.entity(id).unwrap();
    let transform = |id: u64| *world.get::<Transform>(get(id)).unwrap();
    Some(match *action {
        Action::Create(kind, p) => Edit::Create {
            kind: NewEntity::ALL[kind].1,
            position: DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 8.0,
            aim_at: (kind % 2 == 0).then_some(DVec3::ZERO),
        },
        Action::Move(i, d) => {
            let id = pick(i);
            let mut t = transform(id);
            t.translation += DVec3::new(f64::from(d[0]), f64::from(d[1]), f64::from(d[2])) / 16.0;
            Edit::Set { id, value: Property::Transform(t) }
        }
        Action::MoveTwo(i, j, d) => {
            let (a, b) = (pick(i), pick(j));
            let shift = |id: u64| {
                let mut t = transform(id);
                t.translation.y += f64::from(d) / 16.0;
                (id, Property::Transform(t))
            };
            Edit::SetMany(if a == b { vec![shift(a)] } else { vec![shift(a), shift(b)] })
        }
        Action::Rotate(i, a) => {
            let id = pick(i);
            let mut t = transform(id);
            t.rotation = (DQuat::from_rotation_y(f64::from(a) / 20.0) * t.rotation).normalize();
            Edit::Set { id, value: Property::Transform(t) }
        }
        Action::Scale(i, s) => {
            let id = pick(i);
            Edit::Set {
                id,
                value: Property::Transform(Transform { scale: DVec3::splat(f64::from(s) / 50.0), ..transform(id) }),
            }
        }
        Action::Diffuse(i, c) => {
            let id = pick(i);
            let mut m = world.get::<PhongMaterial>(get(id))?.clone();
            m.diffuse = DVec3::new(f64::from(c) / 255.0, 0.5, 0.25);
            Edit::Set { id, value: Property::Material(Box::new(m)) }
        }
        Action::Cutoff(i, c) => {
            let id = pick(i);
            let mut l = *world.get::<Light>(get(id))?;
            l.kind = LightKind::Spot { cutoff_deg: f64::from(c), exponent: 2.0 };
            Edit::Set { id, value: Property::Light(l) }
        }
        Action::Rename(i, n) => Edit::Set { id: pick(i), value: Property::Name(format!("Renamed {n}")) },
        Action::Hide(i) => {
            let id = pick(i);
            let hidden = world.get::<lantern::scene::components::Hidden>(get(id)).is_some();
            Edit::Set { id, value: Property::Hidden(!hidden) }
        }
        Action::CastShadows(i) => {
            let id = pick(i);
            world.get::<lantern::scene::MeshComponent>(get(id))?;
            let casts = world.get::<lantern::scene::components::CastsNoShadows>(get(id)).is_none();
            Edit::Set { id, value: Property::CastsShadows(!casts) }
        }
        Action::LightShadows(i) => {
            let id = pick(i);
            let l = *world.get::<Light>(get(id))?;
            Edit::Set { id, value: Property::Light(Light { shadows: !l.shadows, ..l }) }
        }
        Action::Delete(i) => Edit::Delete(vec![pick(i)]),
        Action::Duplicate(i) => Edit::Duplicate { ids: vec![pick(i)], offset: DVec3::X },
        Action::CopyPaste(i) => Edit::Paste { clipboard: doc.copy(&[pick(i)]).ok()?, offset: DVec3::ZERO },
        Action::Reparent(i, p) => Edit::Reparent { ids: vec![pick(i)], parent: p.map(pick) },
        Action::ParentTwo(i, j, p) => Edit::Reparent { ids: vec![pick(i), pick(j)], parent: Some(pick(p)) },
        Action::Import | Action::Undo => return None,
    })
}

fn text(doc: &mut Document) -> String {
    doc.to_file().to_ron_string()
}

/// Each drawn slot as (entity id, light mesh?, debug text), sorted: slot numbers and texture
/// indices depend on history, what is drawn does not.
fn drawn(slots: &DrawSlots) -> Vec<String> {
    let mut out: Vec<String> = slots
        .items
        .iter()
        .flatten()
        .map(|item| {
            let mut item = item.clone();
            if let lantern::scene::view::DrawShading::Phong { texture: Some(t), .. } = &mut item.shading {
                t.index = 0;
            }
            format!("{item:?}")
        })
        .collect();
    out.sort();
    out
}

/// The live world equals a world loaded from its own file: the same file back, the same draws.
/// `context` keeps the models loaded, so each check reads no file.
fn assert_live_equals_loaded(
    doc: &mut Document,
    expected: &str,
    context: &mut LoadContext,
) -> Result<(), TestCaseError> {
    let live = text(doc);
    prop_assert_eq!(&live, expected);
    // The autosave's file, kept entry by entry, is the same file.
    prop_assert_eq!(&doc.file_snapshot().to_file().to_ron_string(), expected);
    let file = SceneFile::from_ron_str(&live, "step").unwrap();
    context.warnings.clear();
    let mut loaded = file.to_scene_with(context);
    prop_assert_eq!(SceneFile::from_scene(&mut loaded).to_ron_string(), live);
    doc.update();
    loaded.update();
    prop_assert_eq!(drawn(doc.world().resource::<DrawSlots>()), drawn(loaded.world.resource::<DrawSlots>()));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn undoing_every_edit_restores_the_scene_byte_for_byte(actions in proptest::collection::vec(action(), 1..14)) {
        undo_and_redo_all_of(&actions)?;
    }
}

/// Applies `actions`, undoes them one by one, then redoes them, checking every state's file.
fn undo_and_redo_all_of(actions: &[Action]) -> Result<(), TestCaseError> {
    let mut doc = Document::default_scene();
    doc.import_model(Path::new(MODEL), DVec3::new(0.0, 0.0, -3.0)).unwrap();
    let start_step = doc.history().current_index();
    let mut context = LoadContext::new(doc.base_dir());
    // The file after each state, by history index.
    let mut files: HashMap<usize, String> = HashMap::from([(start_step, text(&mut doc))]);
    for action in actions {
        match action {
            Action::Undo => {
                // Undo within the sequence, never past its start.
                if doc.history().current_index() > start_step {
                    prop_assert!(doc.undo());
                    let expected = files[&doc.history().current_index()].clone();
                    assert_live_equals_loaded(&mut doc, &expected, &mut context)?;
                }
                continue;
            }
            Action::Import => {
                doc.import_model(Path::new(MODEL), DVec3::X).unwrap();
            }
            other => {
                let before = doc.history().current_index();
                if let Some(edit) = edit_for(&mut doc, other) {
                    // Refused edits (a model node cannot be reparented) change nothing.
                    let stepped = doc.apply(edit).is_ok_and(|s| s.step.is_some());
                    prop_assert_eq!(
                        doc.history().current_index(),
                        before + usize::from(stepped),
                        "one step per action"
                    );
                }
            }
        }
        files.retain(|index, _| *index < doc.history().current_index());
        files.insert(doc.history().current_index(), text(&mut doc));
    }
    let end_step = doc.history().current_index();
    let end = text(&mut doc);
    while doc.history().current_index() > start_step {
        prop_assert!(doc.undo());
        let expected = files[&doc.history().current_index()].clone();
        assert_live_equals_loaded(&mut doc, &expected, &mut context)?;
    }
    while doc.history().current_index() < end_step {
        prop_assert!(doc.redo());
        let expected = files[&doc.history().current_index()].clone();
        assert_live_equals_loaded(&mut doc, &expected, &mut context)?;
    }
    prop_assert_eq!(text(&mut doc), end, "redo all of {:?}", actions);
    // The history panel's jump goes straight back too.
    doc.jump(start_step);
    prop_assert_eq!(text(&mut doc), files[&start_step].clone());
    Ok(())
}

/// A case the property found on CI (proptest draws new cases on every machine), kept as a plain
/// test: the Spot moved under the truck and the Cube under the Spot got a local x of -8.9e-16,
/// which the saved file reads back as 0.
#[test]
fn a_reparent_whose_new_local_translation_is_tiny_reads_back_as_saved() {
    let found = [Action::Reparent(44, Some(45)), Action::Reparent(0, None), Action::Reparent(56, Some(62))];
    undo_and_redo_all_of(&found).unwrap();
}

#[test]
fn a_saved_document_is_clean_and_an_edit_makes_it_dirty() {
    let dir = crate::common::Scratch::new("history");
    let path = dir.join("scene.lantern.ron");
    let mut doc = Document::default_scene();
    assert!(!doc.is_dirty());
    let cube = NewEntity::Primitive(lantern::scene::mesh_ref::Shape::Cube);
    let id = doc.apply(Edit::Create { kind: cube, position: DVec3::ZERO, aim_at: None }).unwrap().created[0];
    assert!(doc.is_dirty());
    doc.save(&path).unwrap();
    assert!(!doc.is_dirty());
    doc.apply(Edit::Set { id, value: Property::Name("Box".into()) }).unwrap();
    assert!(doc.is_dirty());
    doc.undo();
    assert!(!doc.is_dirty(), "undo back to the saved state is clean");
    let reopened = Document::open(&path).unwrap();
    assert!(!reopened.is_dirty());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text(&mut doc));
}

#[test]
fn renaming_or_deleting_the_active_camera_keeps_the_file_valid() {
    let mut doc = Document::default_scene();
    doc.apply(Edit::Set { id: 1, value: Property::Name("Main camera".into()) }).unwrap();
    assert_eq!(doc.scene().settings().active_camera.as_deref(), Some("Main camera"));
    SceneFile::from_ron_str(&text(&mut doc), "renamed").unwrap();
    doc.apply(Edit::Delete(vec![1])).unwrap();
    assert_eq!(doc.scene().settings().active_camera, None);
    SceneFile::from_ron_str(&text(&mut doc), "deleted").unwrap();
    doc.undo();
    doc.undo();
    assert_eq!(doc.scene().settings().active_camera.as_deref(), Some("Camera"));
}

#[test]
fn one_action_on_many_entities_is_one_step_named_for_them() {
    let mut doc = Document::default_scene();
    let mut made = Vec::new();
    for _ in 0..10 {
        let cube = NewEntity::Primitive(lantern::scene::mesh_ref::Shape::Cube);
        made.push(doc.apply(Edit::Create { kind: cube, position: DVec3::ZERO, aim_at: None }).unwrap().created[0]);
    }
    let lamp = doc
        .apply(Edit::Create { kind: NewEntity::Light(LightKind::Point), position: DVec3::Y, aim_at: None })
        .unwrap()
        .created[0];
    let before = doc.history().current_index();
    let summary = doc.apply(Edit::Reparent { ids: made.clone(), parent: Some(lamp) }).unwrap();
    assert_eq!(doc.history().current_index(), before + 1, "ten reparents are one step");
    assert_eq!(summary.step.as_deref(), Some("Parent 10 entities to Point light"));
    let moved_by_x = |doc: &Document, id: u64| {
        let mut t = *doc.world().get::<Transform>(doc.entity(id).unwrap()).unwrap();
        t.translation += DVec3::X;
        (id, Property::Transform(t))
    };
    let moved = doc.apply(Edit::SetMany(made.iter().map(|&id| moved_by_x(&doc, id)).collect()));
    assert_eq!(moved.unwrap().step.as_deref(), Some("Move 10 entities"));
    assert_eq!(doc.history().current_index(), before + 2);
    let (id, value) = moved_by_x(&doc, made[0]);
    let single = doc.apply(Edit::Set { id, value: value.clone() });
    assert_eq!(single.unwrap().step.as_deref(), Some("Move Cube 2"), "the default scene has a Cube");
    // Setting a value to what it is makes no step.
    let same = doc.apply(Edit::Set { id, value });
    assert_eq!(same.unwrap().step, None);
    assert_eq!(doc.history().current_index(), before + 3);
}

#[test]
fn a_drag_is_one_step_and_a_refused_value_changes_nothing() {
    let mut doc = Document::default_scene();
    let spot =
        doc.apply(Edit::Create { kind: NewEntity::ALL[8].1, position: DVec3::ZERO, aim_at: None }).unwrap().created[0];
    let light = *doc.world().get::<Light>(doc.entity(spot).unwrap()).unwrap();
    let before = doc.history().current_index();
    for cutoff in [31.0, 35.0, 40.0] {
        let kind = LightKind::Spot { cutoff_deg: cutoff, exponent: 2.0 };
        doc.apply_live(Edit::Set { id: spot, value: Property::Light(Light { kind, ..light }) }).unwrap();
    }
    assert_eq!(doc.history().current_index(), before, "nothing recorded while dragging");
    assert!(doc.is_dirty());
    assert_eq!(doc.commit_live().as_deref(), Some("Cutoff of Spot light 30° -> 40°"), "the field, from and to");
    assert_eq!(doc.history().current_index(), before + 1);
    let bad = LightKind::Spot { cutoff_deg: 200.0, exponent: 2.0 };
    let refused = doc.apply(Edit::Set { id: spot, value: Property::Light(Light { kind: bad, ..light }) });
    assert!(refused.unwrap_err().to_string().contains("found 200"));
    let now = *doc.world().get::<Light>(doc.entity(spot).unwrap()).unwrap();
    assert_eq!(now.kind, LightKind::Spot { cutoff_deg: 40.0, exponent: 2.0 });
    assert_eq!(doc.history().current_index(), before + 1);
    doc.undo();
    let undone = *doc.world().get::<Light>(doc.entity(spot).unwrap()).unwrap();
    assert_eq!(undone, light, "one undo takes back the whole drag");
}

#[test]
fn typing_a_new_name_for_the_active_camera_keeps_it_active() {
    let mut doc = Document::default_scene();
    // The inspector's Name field renames live, a keystroke at a time.
    for name in ["M", "Ma", "Main"] {
        doc.apply_live(Edit::Set { id: 1, value: Property::Name(name.into()) }).unwrap();
    }
    assert_eq!(doc.commit_live().as_deref(), Some("Rename Camera to Main"));
    assert_eq!(doc.scene().settings().active_camera.as_deref(), Some("Main"));
    SceneFile::from_ron_str(&text(&mut doc), "renamed live").unwrap();
    doc.undo();
    assert_eq!(doc.scene().settings().active_camera.as_deref(), Some("Camera"));
}

#[test]
fn shadow_switches_are_one_named_step_each_and_saved() {
    let mut doc = Document::default_scene();
    let world = &mut doc.scene_for_queries().world;
    let (cube, lamp) = (crate::common::id_named(world, "Cube"), crate::common::id_named(world, "Lamp"));
    let start = text(&mut doc);
    let summary = doc.apply(Edit::Set { id: cube, value: Property::CastsShadows(false) }).unwrap();
    assert_eq!(summary.step.as_deref(), Some("Cast no shadows from Cube"));
    let light = *doc.world().get::<Light>(doc.entity(lamp).unwrap()).unwrap();
    let summary = doc.apply(Edit::Set { id: lamp, value: Property::Light(Light { shadows: false, ..light }) }).unwrap();
    assert_eq!(summary.step.as_deref(), Some("Turn shadows off for Lamp"));
    let saved = text(&mut doc);
    assert!(saved.contains("casts_shadows: false"), "{saved}");
    // The scene as saved loads with the same switches.
    let reloaded = lantern::scene::SceneFile::from_ron_str(&saved, "saved").unwrap();
    assert_eq!(reloaded.to_ron_string(), saved);
    let mut scene = reloaded.to_scene();
    let view =
        lantern::scene::view::SceneView::extract(&mut scene, &lantern::scene::view::ViewOptions::default()).unwrap();
    assert_eq!(view.lights.iter().filter(|l| l.shadows).count(), 2, "the lamp's shadows are off");
    assert_eq!(view.draws.iter().filter(|d| d.entity_id == cube && d.casts_shadows).count(), 0);
    doc.undo();
    doc.undo();
    assert_eq!(text(&mut doc), start, "two undos take both back");
}

/// Muting is an edit (one undo step, saved in the file, the light gives no light but its mesh
/// stays); solo is view state (no step, never saved).
#[test]
fn muting_is_a_saved_step_and_solo_is_view_state() {
    let mut doc = Document::default_scene();
    let world = &mut doc.scene_for_queries().world;
    let lamp = crate::common::id_named(world, "Lamp");
    let start = text(&mut doc);
    doc.update();
    let lights_before = doc.world().resource::<DrawSlots>().lights.len();
    let drawn_before = drawn(doc.world().resource::<DrawSlots>());

    let light = *doc.world().get::<Light>(doc.entity(lamp).unwrap()).unwrap();
    let summary = doc.apply(Edit::Set { id: lamp, value: Property::Light(Light { muted: true, ..light }) }).unwrap();
    assert_eq!(summary.step.as_deref(), Some("Mute Lamp"));
    doc.update();
    let slots = doc.world().resource::<DrawSlots>();
    assert_eq!(slots.lights.len(), lights_before - 1, "a muted light gives no light");
    assert!(!slots.light_ids.contains(&lamp));
    assert_eq!(drawn(slots), drawn_before, "its mesh still shows");
    let saved = text(&mut doc);
    assert!(saved.contains("muted: true"), "{saved}");
    let mut reloaded = SceneFile::from_ron_str(&saved, "saved").unwrap().to_scene();
    let view =
        lantern::scene::view::SceneView::extract(&mut reloaded, &lantern::scene::view::ViewOptions::default()).unwrap();
    assert_eq!(view.lights.len(), lights_before - 1, "the file keeps it muted");
    doc.undo();
    assert_eq!(text(&mut doc), start, "one undo unmutes");

    // Solo: only the lamp lights the view; the history and the file do not change.
    let steps = (doc.history().len(), doc.history().serial());
    doc.set_solo(Some(lamp));
    doc.update();
    assert_eq!(doc.world().resource::<DrawSlots>().light_ids, [lamp]);
    assert_eq!((doc.history().len(), doc.history().serial()), steps, "no undo step");
    assert_eq!(text(&mut doc), start, "solo is not saved");
    doc.set_solo(None);
    doc.update();
    assert_eq!(doc.world().resource::<DrawSlots>().lights.len(), lights_before);
}

/// What an edit may do near the largest id a scene file holds (2^53).
#[derive(Clone, Debug)]
enum NearLimit {
    Create,
    Duplicate(usize),
    Delete(usize),
    AddModel,
}

fn near_limit_action() -> impl Strategy<Value = NearLimit> {
    prop_oneof![
        Just(NearLimit::Create),
        (0usize..8).prop_map(NearLimit::Duplicate),
        (0usize..8).prop_map(NearLimit::Delete),
        Just(NearLimit::AddModel),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// Random edits on a scene whose ids reach the limit: every edit is refused or keeps every
    /// id within it, so every save reopens.
    #[test]
    fn every_save_reopens_after_edits_near_the_id_limit(actions in proptest::collection::vec(near_limit_action(), 1..12)) {
        let max = lantern::scene::file::MAX_ENTITY_ID;
        let text = format!(
            "(format_version: 1, entities: [(id: 1, name: \"Low\", mesh: Some(Primitive(shape: Cube))),\
             (id: {}, name: \"High\", mesh: Some(Primitive(shape: Cube))),\
             (id: {max}, name: \"Top\", mesh: Some(Primitive(shape: Cube)))])",
            max - 3
        );
        let file = SceneFile::from_ron_str(&text, "near-limit").unwrap();
        let mut doc = Document::from_file(&file, None, LoadContext::new("."));
        let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/Teapot/teapot.obj");
        let model = std::sync::Arc::new(
            lantern::import::load_model(&teapot, &lantern::import::ImportOptions::default()).unwrap(),
        );
        for action in actions {
            let world = &mut doc.scene_for_queries().world;
            let mut ids: Vec<u64> = world.query::<&EntityId>().iter(world).map(|i| i.0).collect();
            ids.sort_unstable();
            // Everything deleted: pick nothing (the edit is refused).
            let pick = |i: usize| ids.get(i % ids.len().max(1)).copied().into_iter().collect::<Vec<_>>();
            let edit = match action {
                NearLimit::Create => Edit::Create { kind: NewEntity::Empty, position: DVec3::ZERO, aim_at: None },
                NearLimit::Duplicate(i) => Edit::Duplicate { ids: pick(i), offset: DVec3::X },
                NearLimit::Delete(i) => Edit::Delete(pick(i)),
                NearLimit::AddModel => Edit::AddModel { path: teapot.clone(), model: model.clone(), position: DVec3::ZERO },
            };
            let _ = doc.apply(edit);
            let saved = doc.to_file().to_ron_string();
            let reopened = SceneFile::from_ron_str(&saved, "saved");
            prop_assert!(reopened.is_ok(), "the save does not reopen: {:?}", reopened.err());
            let world = &mut doc.scene_for_queries().world;
            prop_assert!(world.query::<&EntityId>().iter(world).all(|i| i.0 <= max));
        }
    }
}
