//! Scenes that refer to model files: the scene stores the path and the user's changes, reopening
//! rebuilds the same entities, and a model that goes missing or changes leaves the scene intact.

use std::path::{Path, PathBuf};

use bevy_ecs::prelude::{ChildOf, Entity};
use glam::DVec3;
use lantern::assets::library::MeshKey;
use lantern::import::{ImportOptions, load_model};
use lantern::scene::file::scene_for_model;
use lantern::scene::model::{ModelNodeOf, ModelRoot};
use lantern::scene::{EntityId, MeshComponent, Name, PhongMaterial, Scene, SceneFile, Transform};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/models");

/// A fresh folder holding `models/cube.obj` (with its MTL) and the scene path beside it.
fn workspace(name: &str) -> (crate::common::Scratch, PathBuf) {
    let dir = crate::common::Scratch::new(name);
    std::fs::create_dir_all(dir.join("models")).unwrap();
    for file in ["cube.obj", "cube.mtl"] {
        std::fs::copy(Path::new(MODELS).join("obj/CubeNoNormals").join(file), dir.join("models").join(file)).unwrap();
    }
    let scene = dir.join("scenes/cube.lantern.ron");
    std::fs::create_dir_all(scene.parent().unwrap()).unwrap();
    (dir, scene)
}

/// Opens a scene that keeps its models in a sibling folder (`../models`), which the user allows.
fn open(path: &Path) -> Scene {
    let mut context = lantern::scene::model::LoadContext::new(path.parent().unwrap());
    context.import.allow_outside_paths = true;
    SceneFile::load(path).unwrap().to_scene_with(&mut context)
}

fn save(scene: &mut Scene, path: &Path) -> String {
    SceneFile::from_scene(scene).save(path).unwrap();
    std::fs::read_to_string(path).unwrap()
}

fn entity_named(scene: &mut Scene, name: &str) -> Entity {
    crate::common::entity_named(&mut scene.world, name)
}

/// Name, id, translation and diffuse colour (both in millionths) of one entity.
type EntityState = (String, u64, [i64; 3], Option<[i64; 3]>);

/// The state of every entity, sorted: what a user sees.
fn state(scene: &mut Scene) -> Vec<EntityState> {
    let world = &mut scene.world;
    let mut rows: Vec<_> = world
        .query::<(&EntityId, Option<&Name>, &Transform, Option<&PhongMaterial>)>()
        .iter(world)
        .map(|(id, name, t, m)| {
            let q = |v: DVec3| (v * 1e6).round().as_i64vec3().to_array();
            (name.map(|n| n.0.clone()).unwrap_or_default(), id.0, q(t.translation), m.map(|m| q(m.diffuse)))
        })
        .collect();
    rows.sort();
    rows
}

/// Opens the cube as a scene, then moves one face, recolours another, deletes a third and
/// adds a child under a fourth; saves.
fn edited_scene(scene_path: &Path, model_path: &Path) -> Scene {
    let model = load_model(model_path, &ImportOptions::default()).unwrap();
    scene_for_model(model_path, &model, scene_path.parent().unwrap(), true).save(scene_path).unwrap();
    let mut scene = open(scene_path);
    assert!(scene.warnings().is_empty(), "{:?}", scene.warnings());

    let front = entity_named(&mut scene, "front cube");
    scene.world.get_mut::<Transform>(front).unwrap().translation = DVec3::new(0.0, 0.0, 0.5);
    let right = entity_named(&mut scene, "right cube");
    scene.world.get_mut::<PhongMaterial>(right).unwrap().diffuse = DVec3::new(0.1, 0.2, 0.3);
    let top = entity_named(&mut scene, "top cube");
    scene.world.despawn(top);
    let left = entity_named(&mut scene, "left cube");
    scene.world.spawn((
        EntityId(100),
        Name("Marker".into()),
        Transform::from_translation(DVec3::new(-1.0, 1.0, 1.0)),
        lantern::scene::GlobalTransform::default(),
        MeshComponent(MeshKey::Ref(lantern::scene::mesh_ref::MeshRef::Primitive {
            shape: lantern::scene::mesh_ref::Shape::Cube,
            shading: lantern::scene::mesh_ref::Shading::default(),
        })),
        ChildOf(left),
    ));
    scene
}

#[test]
fn a_scene_stores_the_model_path_and_only_the_changes() {
    let (dir, scene_path) = workspace("changes");
    let mut scene = edited_scene(&scene_path, &dir.join("models/cube.obj"));
    let text = save(&mut scene, &scene_path);
    assert!(text.contains("path: \"../models/cube.obj\""), "{text}");
    assert!(text.contains("deleted: [\n") && text.contains("\"top cube\""), "{text}");
    assert!(text.contains("node: \"front cube\""), "moved node written: {text}");
    assert!(text.contains("node: \"right cube\""), "recoloured node written: {text}");
    assert!(text.contains("node: \"left cube\""), "parent of an added entity written: {text}");
    assert!(!text.contains("node: \"back  cube\""), "unchanged nodes are left out: {text}");
    assert!(!text.contains("positions") && text.len() < 4000, "the model is referred to, not copied");

    let before = state(&mut scene);
    let mut reopened = open(&scene_path);
    assert_eq!(state(&mut reopened), before, "reopening rebuilds the same entities");
    assert_eq!(save(&mut reopened, &scene_path), text, "save, open, save is byte-identical");
}

#[test]
fn a_deleted_model_leaves_a_placeholder_and_keeps_the_changes() {
    let (dir, scene_path) = workspace("missing");
    let mut scene = edited_scene(&scene_path, &dir.join("models/cube.obj"));
    let text = save(&mut scene, &scene_path);
    std::fs::remove_file(dir.join("models/cube.obj")).unwrap();

    let mut reopened = open(&scene_path);
    let warnings = reopened.warnings().join("\n");
    assert!(warnings.contains("../models/cube.obj") && warnings.contains("placeholder"), "{warnings}");
    let root = entity_named(&mut reopened, "cube");
    assert_eq!(reopened.world.get::<MeshComponent>(root).unwrap().0, MeshKey::Placeholder);
    assert!(reopened.world.get::<ModelRoot>(root).unwrap().missing.is_some());
    // What the user added is still there, under a stand-in for its model parent.
    let marker = entity_named(&mut reopened, "Marker");
    let parent = reopened.world.get::<ChildOf>(marker).unwrap().parent();
    assert_eq!(reopened.world.get::<ModelNodeOf>(parent).unwrap().key, "left cube");
    for name in ["Camera", "Key light", "Fill light"] {
        entity_named(&mut reopened, name);
    }
    // Saving now loses nothing: the file is what it was.
    assert_eq!(save(&mut reopened, &scene_path), text);
    // And once the model is back, the scene is whole again.
    std::fs::copy(Path::new(MODELS).join("obj/CubeNoNormals/cube.obj"), dir.join("models/cube.obj")).unwrap();
    let mut restored = open(&scene_path);
    assert!(restored.warnings().is_empty(), "{:?}", restored.warnings());
    assert_eq!(state(&mut restored), state(&mut scene));
}

#[test]
fn a_model_replaced_by_another_shape_keeps_the_rest_of_the_scene() {
    let (dir, scene_path) = workspace("replaced");
    let mut scene = edited_scene(&scene_path, &dir.join("models/cube.obj"));
    let text = save(&mut scene, &scene_path);
    // Same file name, different model: one object called "Triangle".
    std::fs::copy(Path::new(MODELS).join("obj/TobjTriangleColored/triangle_colored.obj"), dir.join("models/cube.obj"))
        .unwrap();

    let mut reopened = open(&scene_path);
    let warnings = reopened.warnings().join("\n");
    for node in ["front cube", "right cube", "left cube"] {
        assert!(warnings.contains(&format!("node {node:?}")), "{warnings}");
    }
    entity_named(&mut reopened, "Triangle");
    let marker = entity_named(&mut reopened, "Marker");
    let parent = reopened.world.get::<ChildOf>(marker).unwrap().parent();
    assert!(reopened.world.get::<ModelNodeOf>(parent).unwrap().base.is_none(), "a stand-in for the lost node");
    let (triangles, _) = reopened.mesh_stats();
    assert_eq!(triangles, 1 + 12, "the new model's triangle and the user's cube");
    // The user's changes to the lost nodes survive a save.
    let resaved = save(&mut reopened, &scene_path);
    for needle in ["node: \"front cube\"", "node: \"right cube\"", "node: \"left cube\"", "\"top cube\"", "Marker"] {
        assert!(resaved.contains(needle), "{needle} kept: {resaved}");
    }
    assert!(text.contains("Marker"));
}

#[test]
fn files_outside_the_scene_folder_are_refused_unless_allowed() {
    let (dir, scene_path) = workspace("outside");
    let mut scene = edited_scene(&scene_path, &dir.join("models/cube.obj"));
    let text = save(&mut scene, &scene_path);
    assert!(text.contains("../models/cube.obj"));

    // By default the model is not read: a placeholder and a warning that names the path.
    let mut refused = SceneFile::load(&scene_path).unwrap().to_scene_at(scene_path.parent().unwrap());
    let warnings = refused.warnings().join("\n");
    assert!(warnings.contains("\"../models/cube.obj\" is outside the scene's folder"), "{warnings}");
    let root = entity_named(&mut refused, "cube");
    assert_eq!(refused.world.get::<MeshComponent>(root).unwrap().0, MeshKey::Placeholder);
    // Nothing the user made is lost: saving the refused scene writes the same file.
    assert_eq!(SceneFile::from_scene(&mut refused).to_ron_string(), text);

    // An absolute path (here a device that never ends) is refused the same way, and even when
    // allowed a device is not read.
    let hostile = text.replace("../models/cube.obj", "/dev/zero");
    let hostile_file = SceneFile::from_ron_str(&hostile, "hostile").unwrap();
    let scene = hostile_file.to_scene_at(&dir);
    assert!(scene.warnings().join("\n").contains("\"/dev/zero\" is outside the scene's folder"));
    let mut context = lantern::scene::model::LoadContext::new(&dir);
    context.import.allow_outside_paths = true;
    let scene = hostile_file.to_scene_with(&mut context);
    assert!(scene.warnings().join("\n").contains("not a regular file"), "{:?}", scene.warnings());

    // Allowed, the model loads.
    let mut allowed = open(&scene_path);
    let front = entity_named(&mut allowed, "front cube");
    assert_ne!(allowed.world.get::<MeshComponent>(front).unwrap().0, MeshKey::Placeholder);
}
