//! Scene files: round trips, the default scene, and every load error with its message.

use lantern::scene::SceneFile;

const DEFAULT_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/default.lantern.ron");

#[test]
fn default_scene_is_canonical_and_embedded() {
    let text = std::fs::read_to_string(DEFAULT_PATH).unwrap();
    assert_eq!(text, lantern::DEFAULT_SCENE_RON, "the binary embeds assets/scenes/default.lantern.ron");
    let file = SceneFile::from_ron_str(&text, DEFAULT_PATH).unwrap();
    let saved = SceneFile::from_scene(&mut file.to_scene()).to_ron_string();
    if std::env::var_os("UPDATE_SCENES").is_some() {
        std::fs::write(DEFAULT_PATH, &saved).unwrap();
    }
    assert_eq!(saved, text, "default scene is not in canonical form; rerun with UPDATE_SCENES=1");
}

fn error_of(text: &str) -> String {
    SceneFile::from_ron_str(text, "test.lantern.ron").unwrap_err().to_string()
}

fn assert_error(text: &str, expected: &[&str]) {
    let message = error_of(text);
    for part in expected {
        assert!(message.contains(part), "message {message:?} lacks {part:?}");
    }
}

#[test]
fn save_load_save_gives_identical_bytes() {
    let dir = crate::common::Scratch::new("roundtrip");
    let path = dir.join("scene.lantern.ron");
    let file = SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap();
    let mut scene = file.to_scene();
    // An edit with values that do not print round: still stable.
    let mut query = scene.world.query::<&mut lantern::scene::Transform>();
    for mut t in query.iter_mut(&mut scene.world) {
        t.translation.x += 0.1;
        t.rotation = (t.rotation * glam::DQuat::from_rotation_y(0.3)).normalize();
    }
    SceneFile::from_scene(&mut scene).save(&path).unwrap();
    let first = std::fs::read(&path).unwrap();
    SceneFile::from_scene(&mut SceneFile::load(&path).unwrap().to_scene()).save(&path).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), first);
    assert_eq!(SceneFile::load(&path).unwrap(), SceneFile::from_scene(&mut scene));
}

/// Every scene file under `dir` (at any depth).
fn scene_files_under(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            scene_files_under(&path, out);
        } else if path.to_string_lossy().ends_with(".lantern.ron") {
            out.push(path);
        }
    }
}

#[test]
fn every_scene_in_the_repository_saves_loads_and_saves_the_same_bytes() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for folder in ["assets", "tests", "docs", "examples"] {
        scene_files_under(&root.join(folder), &mut paths);
    }
    let dir = crate::common::Scratch::new("every-scene");
    let mut checked = 0;
    for path in &paths {
        // Some files are there to be refused (tests/fuzz-regressions): their errors are tested
        // where they are used.
        let Ok(file) = SceneFile::load(path) else { continue };
        let folder = path.parent().unwrap();
        let first = SceneFile::from_scene(&mut file.to_scene_at(folder)).to_ron_string();
        let saved = dir.join("saved.lantern.ron");
        std::fs::write(&saved, &first).unwrap();
        let again = SceneFile::from_scene(&mut SceneFile::load(&saved).unwrap().to_scene_at(folder)).to_ron_string();
        assert_eq!(again, first, "{}: save, load, save changed the bytes", path.display());
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} of {} scene files loaded", paths.len());
}

#[test]
fn defaults_are_left_out_and_order_is_by_id() {
    let text = "(format_version: 1, entities: [(id: 9, name: \"b\"), (id: 2, name: \"a\", mesh: Some(Primitive(shape: Cube)))])";
    let file = SceneFile::from_ron_str(text, "t").unwrap();
    let saved = SceneFile::from_scene(&mut file.to_scene()).to_ron_string();
    assert!(!saved.contains("translation") && !saved.contains("rotation") && !saved.contains("scale"), "{saved}");
    assert!(!saved.contains("settings") && !saved.contains("shading"), "{saved}");
    assert!(saved.find("id: 2").unwrap() < saved.find("id: 9").unwrap(), "{saved}");
}

#[test]
fn an_empty_file_is_refused() {
    assert_error("", &["test.lantern.ron:1:1", "the file is empty"]);
    assert_error("  \n\n ", &["the file is empty"]);
}

#[test]
fn unknown_fields_are_refused_with_their_place() {
    assert_error(
        "(\n    format_version: 1,\n    entities: [(id: 1, colour: (1.0, 1.0, 1.0))],\n)",
        &["test.lantern.ron:3:", "colour"],
    );
}

#[test]
fn wrong_types_are_refused_with_their_place() {
    assert_error("(format_version: 1, entities: [(id: \"one\")])", &["test.lantern.ron:1:36", "Expected integer"]);
    assert_error("(format_version: 1,\nentities: [(id: 1,\n translation: (1.0, 2.0))])", &["test.lantern.ron:3:"]);
}

#[test]
fn non_finite_numbers_are_refused() {
    assert_error(
        "(format_version: 1,\nentities: [(id: 1,\n translation: (1.0, NaN, 0.0))])",
        &["test.lantern.ron:3:", "expected a finite number, at most 1e15 in magnitude, found NaN"],
    );
    assert_error(
        "(format_version: 1, entities: [(id: 1, light: Some(Directional(color: (inf, 1.0, 1.0))))])",
        &["test.lantern.ron:1:", "expected a finite number >= 0, at most 1e15, found inf"],
    );
}

#[test]
fn negative_and_all_zero_attenuation_are_refused() {
    assert_error(
        "(format_version: 1, entities: [(id: 1,\nlight: Some(Point(attenuation: (linear: -0.5))))])",
        &["test.lantern.ron:2:", "expected a finite number >= 0, at most 1e15, found -0.5"],
    );
    assert_error(
        "(format_version: 1, entities: [(id: 1,\nlight: Some(Point(attenuation: (constant: 0.0))))])",
        &["test.lantern.ron:2:", "all 0", "infinitely bright"],
    );
}

#[test]
fn spot_cutoff_outside_0_to_180_is_refused() {
    for bad in ["0.0", "-10.0", "180.5", "NaN"] {
        let text = format!("(format_version: 1, entities: [(id: 1,\nlight: Some(Spot(cutoff_deg: {bad}))))])");
        assert_error(&text, &["test.lantern.ron:2:", "expected a cutoff angle in degrees in [1e-15, 180]"]);
    }
    for good in ["0.001", "90.0", "180.0"] {
        let text = format!("(format_version: 1, entities: [(id: 1, light: Some(Spot(cutoff_deg: {good})))])");
        SceneFile::from_ron_str(&text, "t").unwrap();
    }
}

#[test]
fn broken_hierarchies_and_ids_are_refused_with_the_entity() {
    assert_error(
        "(format_version: 1, entities: [\n(\nid: 1),\n(\nid: 1)])",
        &["test.lantern.ron:5: entity 1", "unique"],
    );
    assert_error(
        "(format_version: 1, entities: [(id: 1, parent: Some(7))])",
        &["test.lantern.ron:1: entity 1", "parent 7"],
    );
    assert_error(
        "(format_version: 1, entities: [(id: 1, parent: Some(2)), (id: 2, parent: Some(1))])",
        &["entity 1", "loops"],
    );
    assert_error("(format_version: 1, entities: [(id: 1, rotation: (0.0, 0.0, 0.0, 0.0))])", &["zero quaternion"]);
    assert_error(
        "(format_version: 1, entities: [(id: 1, mesh: Some(Primitive(shape: Sphere(segments: 2))))])",
        &["2 segments", "3 to 1024"],
    );
}

#[test]
fn other_versions_and_missing_cameras_are_refused() {
    assert_error("(format_version: 2)", &["format_version 2 is not supported"]);
    assert_error(
        "(format_version: 1, settings: (active_camera: Some(\"Main\")))",
        &["active_camera \"Main\" is not the name of a camera"],
    );
}

#[test]
fn a_missing_file_names_its_path() {
    let err = SceneFile::load(std::path::Path::new("/nonexistent/x.lantern.ron")).unwrap_err().to_string();
    assert!(err.contains("/nonexistent/x.lantern.ron"), "{err}");
}

#[test]
fn hidden_entities_and_their_children_are_not_drawn_and_hidden_lights_give_no_light() {
    let text = r#"(format_version: 1, entities: [
        (id: 1, name: "Group", hidden: true),
        (id: 2, name: "Child", parent: Some(1), mesh: Some(Primitive(shape: Cube))),
        (id: 3, name: "Shown", mesh: Some(Primitive(shape: Cube))),
        (id: 4, name: "Off", light: Some(Point(color: (1, 1, 1))), hidden: true),
        (id: 5, name: "On", light: Some(Point(color: (0.5, 0.5, 0.5)))),
    ])"#;
    let file = SceneFile::from_ron_str(text, "hidden").unwrap();
    let mut scene = file.to_scene();
    let slots = scene.world.resource::<lantern::scene::render_sync::DrawSlots>();
    let drawn: Vec<u64> = slots.items.iter().flatten().map(|d| d.entity_id).collect();
    assert_eq!(drawn.iter().filter(|id| **id == 2 || **id == 4).count(), 0, "{drawn:?}");
    assert!(drawn.contains(&3) && drawn.contains(&5), "{drawn:?}");
    assert_eq!(slots.lights.len(), 1);
    assert_eq!(slots.lights[0].color.x, 0.5);
    // Saved as loaded.
    let saved = SceneFile::from_scene(&mut scene);
    assert!(saved.entities[0].hidden && saved.entities[3].hidden && !saved.entities[1].hidden);

    // Showing the group draws its child again.
    let group = scene
        .world
        .query::<(bevy_ecs::entity::Entity, &lantern::scene::components::EntityId)>()
        .iter(&scene.world)
        .find(|(_, id)| id.0 == 1)
        .unwrap()
        .0;
    scene.world.entity_mut(group).remove::<lantern::scene::components::Hidden>();
    scene.update();
    let slots = scene.world.resource::<lantern::scene::render_sync::DrawSlots>();
    assert!(slots.items.iter().flatten().any(|d| d.entity_id == 2));
}

#[test]
fn shadows_default_off_for_lights_and_on_for_meshes_and_round_trip() {
    use lantern::scene::view::{SceneView, ViewOptions};
    // A file written before shadows existed: nothing casts a shadow, and saving it adds nothing.
    let old = "(format_version: 1, entities: [\
        (id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\
        (id: 2, mesh: Some(Primitive(shape: Cube))),\
        (id: 3, light: Some(Point(color: (1.0, 1.0, 1.0))))])";
    let file = SceneFile::from_ron_str(old, "old").unwrap();
    let mut scene = file.to_scene();
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    assert!(!view.lights[0].shadows && view.draws.iter().any(|d| d.casts_shadows) && !view.has_shadows());
    let saved = SceneFile::from_scene(&mut scene).to_ron_string();
    assert!(!saved.contains("shadows"), "{saved}");
    // Switched: written, and read back as written.
    let new = old
        .replace("Point(color: (1.0, 1.0, 1.0))", "Point(color: (1.0, 1.0, 1.0), shadows: true)")
        .replace("(id: 2, mesh", "(id: 2, casts_shadows: false, mesh")
        .replace(
            "(format_version: 1,",
            "(format_version: 1, settings: (shadows: (technique: Maps, map_size: 512, pcf: 5)),",
        );
    let file = SceneFile::from_ron_str(&new, "new").unwrap();
    let mut scene = file.to_scene();
    let view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    assert!(view.lights[0].shadows && view.draws.iter().all(|d| !d.casts_shadows));
    assert_eq!(view.shadows.map_size, 512);
    let saved = SceneFile::from_scene(&mut scene).to_ron_string();
    assert_eq!(SceneFile::from_ron_str(&saved, "saved").unwrap(), file);
}

#[test]
fn shadow_settings_out_of_range_are_refused() {
    let with = |s: &str| format!("(format_version: 1, settings: (shadows: ({s})))");
    assert_error(&with("map_size: 100"), &["test.lantern.ron", "map_size is 100", "256 to 4096"]);
    assert_error(&with("pcf: 4"), &["test.lantern.ron", "pcf is 4", "1, 3 or 5"]);
    assert_error(&with("technique: Raytraced"), &["test.lantern.ron", "Raytraced"]);
}

#[test]
fn a_byte_order_mark_before_the_text_is_not_an_error() {
    let text = format!("\u{feff}{}", lantern::DEFAULT_SCENE_RON);
    let with_mark = SceneFile::from_ron_str(&text, "bom.lantern.ron").unwrap();
    assert_eq!(with_mark, SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "plain").unwrap());
}

#[test]
fn quaternions_whose_squared_length_leaves_f64_keep_their_rotation_and_only_zero_is_refused() {
    use lantern::scene::components::Transform;
    let with_rotation = |q: &str| {
        format!(
            "(format_version: 1, entities: [(id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\
             (id: 2, rotation: {q}, mesh: Some(Primitive(shape: Cube)))])"
        )
    };
    // A quarter turn about X, written at 1e200 and at 1e-200: both squared lengths leave f64.
    let expected = glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    for q in ["(1e200, 0.0, 0.0, 1e200)", "(1e-200, 0.0, 0.0, 1e-200)", "(-3e-310, 0.0, 0.0, -3e-310)"] {
        let mut scene = SceneFile::from_ron_str(&with_rotation(q), "q").unwrap().to_scene();
        let world = &mut scene.world;
        let rotations: Vec<glam::DQuat> = world.query::<&Transform>().iter(world).map(|t| t.rotation).collect();
        assert!(rotations.iter().any(|r| r.dot(expected).abs() > 1.0 - 1e-12), "{q}: {rotations:?}");
    }
    assert_error(&with_rotation("(0.0, 0.0, -0.0, 0.0)"), &["entity 2", "zero quaternion"]);
}
