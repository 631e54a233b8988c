//! The importers on real files: every figure in `assets/models/expected.json`, every refused
//! file refused with a clear message, and the features each test asset exercises.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use lantern::import::{ImportOptions, Model, is_model_path, load_model};
use lantern::scene::components::{LightKind, Projection};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/models");

fn model_path(relative: &str) -> PathBuf {
    Path::new(MODELS).join(relative)
}

fn load(relative: &str) -> Model {
    let path = model_path(relative);
    load_model(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{relative}: {e}"))
}

fn all_model_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            all_model_files(&path, out);
        } else if is_model_path(&path) {
            out.push(path);
        }
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn every_listed_file_has_the_expected_triangles_instances_and_bounds() {
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model_path("expected.json")).unwrap()).unwrap();
    let entries = expected.as_object().unwrap();
    assert!(entries.len() >= 20, "expected.json lists {} files", entries.len());
    for (relative, want) in entries {
        let path = model_path(relative);
        let result = load_model(&path, &ImportOptions::default());
        if want["must_fail"].as_bool() == Some(true) {
            let error = result.err().unwrap_or_else(|| panic!("{relative} must be refused"));
            let message = error.to_string();
            let file_name = path.file_name().unwrap().to_string_lossy().into_owned();
            assert!(message.contains(&file_name), "{relative}: the message names the file: {message}");
            continue;
        }
        let model = result.unwrap_or_else(|e| panic!("{relative}: {e}"));
        assert_eq!(model.triangle_count() as u64, want["triangles"].as_u64().unwrap(), "{relative}: triangles");
        if let Some(instances) = want["mesh_instances"].as_u64() {
            let drawn = model.nodes.iter().filter(|n| n.mesh.is_some()).count() as u64;
            assert_eq!(drawn, instances, "{relative}: mesh instances");
        }
        if want["aabb"].is_null() {
            assert_eq!(model.bounds(), None, "{relative}: nothing is drawn");
        } else if let Some(aabb) = want.get("aabb") {
            let (lo, hi) = model.bounds().unwrap_or_else(|| panic!("{relative}: nothing drawn"));
            for (got, key) in [(lo, "min"), (hi, "max")] {
                let want: Vec<f64> = aabb[key].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
                for axis in 0..3 {
                    assert!(
                        close(got[axis], want[axis]),
                        "{relative}: bounds {key}[{axis}] = {} vs {}",
                        got[axis],
                        want[axis]
                    );
                }
            }
        }
    }
}

#[test]
fn every_other_model_file_loads_or_fails_with_a_message_naming_it() {
    let mut files = Vec::new();
    all_model_files(Path::new(MODELS), &mut files);
    assert!(files.len() >= 40, "found {} model files", files.len());
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model_path("expected.json")).unwrap()).unwrap();
    let mut must_fail: Vec<PathBuf> = expected
        .as_object()
        .unwrap()
        .iter()
        .filter(|(_, v)| v["must_fail"].as_bool() == Some(true))
        .map(|(k, _)| model_path(k))
        .collect();
    let mut failed = Vec::new();
    for path in &files {
        match load_model(path, &ImportOptions::default()) {
            Ok(model) => {
                for mesh in &model.meshes {
                    let count = mesh.positions.len() as u32;
                    assert!(mesh.indices.iter().all(|&i| i < count), "{}: index out of range", path.display());
                    assert_eq!(mesh.normals.len(), mesh.positions.len());
                    assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
                }
            }
            Err(e) => {
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                assert!(e.to_string().contains(&name), "{}: {e}", path.display());
                failed.push(path.clone());
            }
        }
    }
    failed.sort();
    must_fail.sort();
    assert_eq!(failed, must_fail, "exactly the files that must fail are refused");
}

#[test]
fn an_out_of_range_obj_index_names_the_line() {
    let error = load_model(&model_path("obj/Invalid_TobjIndexOutOfRange/invalid_index.obj"), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    let text = std::fs::read_to_string(model_path("obj/Invalid_TobjIndexOutOfRange/invalid_index.obj")).unwrap();
    let line = text.lines().position(|l| l.trim() == "f 4 5 7").unwrap() + 1;
    assert!(error.contains(&format!("invalid_index.obj:{line}:")), "{error}");
    assert!(error.contains("vertex 7") && error.contains("has 6"), "{error}");
}

#[test]
fn out_of_range_gltf_indices_name_mesh_primitive_and_accessor() {
    for file in ["IndexOutOfRange.gltf", "AllIndicesOutOfRange.gltf"] {
        let error = load_model(&model_path(&format!("gltf/Invalid_IndexOutOfRange/{file}")), &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("mesh 0 primitive 0 accessor 0") && error.contains("out of range for 24 vertices"),
            "{error}"
        );
    }
}

#[test]
fn a_missing_buffer_is_an_error_naming_both_files() {
    let error = load_model(&model_path("gltf/Invalid_MissingBin/BoxTextured.gltf"), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(error.contains("BoxTextured.gltf: buffer 0") && error.contains("BoxTextured0.bin"), "{error}");
}

/// Twice the signed area of polygon `corners` (in the plane z = const), by the shoelace formula.
fn shoelace(corners: &[DVec3]) -> f64 {
    (0..corners.len())
        .map(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}

#[test]
fn a_concave_polygon_is_triangulated_inside_its_outline() {
    let text = std::fs::read_to_string(model_path("obj/ConcavePolygon/concave_polygon.obj")).unwrap();
    let vertices: Vec<DVec3> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
            DVec3::new(c[0], c[1], c[2])
        })
        .collect();
    let face: Vec<DVec3> = text
        .lines()
        .find_map(|l| l.strip_prefix("f "))
        .unwrap()
        .split_whitespace()
        .map(|c| vertices[c.split('/').next().unwrap().parse::<usize>().unwrap() - 1])
        .collect();
    // The polygon lies in a plane of constant coordinate; project onto the other two.
    let spread = |axis: usize| {
        face.iter().map(|p| p[axis]).fold(f64::MIN, f64::max) - face.iter().map(|p| p[axis]).fold(f64::MAX, f64::min)
    };
    let flat_axis = (0..3).min_by(|&a, &b| spread(a).total_cmp(&spread(b))).unwrap();
    let project = |p: DVec3| {
        let [u, v] = match flat_axis {
            0 => [p.y, p.z],
            1 => [p.z, p.x],
            _ => [p.x, p.y],
        };
        DVec3::new(u, v, 0.0)
    };
    let outline: Vec<DVec3> = face.iter().map(|&p| project(p)).collect();
    let polygon_area = shoelace(&outline).abs() / 2.0;

    let model = load("obj/ConcavePolygon/concave_polygon.obj");
    let mesh = &model.meshes[0];
    assert_eq!(mesh.triangle_count(), face.len() - 2);
    let mut area = 0.0;
    let mut orientation = Vec::new();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| project(Vec3::from(mesh.positions[t[k] as usize]).as_dvec3()));
        let twice = (b - a).cross(c - a).z;
        orientation.push(twice.signum());
        area += twice.abs() / 2.0;
    }
    // Triangles inside the outline tile it exactly; a fan over a concave polygon overlaps and
    // spills out, so its total area exceeds the polygon's.
    // Positions are stored as f32 (relative precision 6e-8), hence the 1e-5 tolerance; a fan's
    // overlap would add whole triangles.
    assert!((area - polygon_area).abs() <= 1e-5 * polygon_area, "triangles {area} vs polygon {polygon_area}");
    assert!(orientation.iter().all(|&o| o == orientation[0]), "all triangles keep one winding");
}

#[test]
fn generated_normals_follow_smoothing_groups() {
    let model = load("obj/SmoothingGroupsNoNormals/smoothing-normal.obj");
    let front = model.nodes.iter().find(|n| n.name == "front cube").unwrap();
    let back = model.nodes.iter().find(|n| n.name == "back cube").unwrap();
    let mesh_of = |n: &lantern::import::ModelNode| &model.meshes[n.mesh.as_ref().unwrap().0 as usize];
    // "front cube" has two faces in group 1 sharing an edge: smooth normals there are blended.
    let front = mesh_of(front);
    let blended = front.normals.iter().any(|n| {
        let n = Vec3::from(*n);
        n.x.abs() < 0.99 && n.y.abs() < 0.99 && n.z.abs() < 0.99
    });
    assert!(blended, "smooth group normals are averaged across faces: {:?}", front.normals);
    // "back cube" is under `s off`: every normal is its face's.
    let back = mesh_of(back);
    for n in &back.normals {
        assert!(Vec3::from(*n).abs_diff_eq(Vec3::NEG_Z, 1e-6), "flat normal {n:?}");
    }
}

#[test]
fn vertex_colours_negative_indices_and_skipped_lines() {
    let model = load("obj/TobjTriangleColored/triangle_colored.obj");
    let mesh = &model.meshes[0];
    assert_eq!(mesh.triangle_count(), 1);
    let mut colors = mesh.colors.clone();
    colors.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(colors, [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]);

    let lines = load("obj/TobjLines/lines.obj");
    assert_eq!(lines.triangle_count(), 0);
    assert!(lines.warnings.iter().any(|w| w.contains("line")), "{:?}", lines.warnings);
}

#[test]
fn a_missing_material_library_is_a_warning_not_a_failure() {
    let model = load("obj/MissingMtlFiles/mtllib-multiple-files-issue-112.obj");
    assert_eq!(model.triangle_count(), 1);
    assert!(model.warnings.iter().any(|w| w.contains("invalid-file-aaa.mtl")), "{:?}", model.warnings);
    let ngon = load("obj/NgonMissingMtl/polygonfaces.obj");
    assert!(ngon.warnings.iter().any(|w| w.contains("surface.mtl")), "{:?}", ngon.warnings);
}

#[test]
fn mtl_maps_to_phong_and_materials_split_objects() {
    let model = load("obj/BlenderBoxTwoMaterials/box.obj");
    let meshes: Vec<_> = model.nodes.iter().filter_map(|n| n.mesh.as_ref()).collect();
    assert_eq!(meshes.len(), 2, "one child per material");
    let (_, m) = meshes[0];
    assert!((m.diffuse - DVec3::splat(0.8)).abs().max_element() < 1e-6);
    assert!((m.specular - DVec3::splat(0.5)).abs().max_element() < 1e-6);
    assert!((m.shininess - 324.0).abs() < 1e-3);
}

#[test]
fn gltf_primitive_modes_strips_fans_and_index_widths() {
    for (n, triangles) in [
        (0, 0),
        (1, 0),
        (2, 0),
        (3, 0),
        (4, 2),
        (5, 2),
        (6, 2),
        (7, 0),
        (8, 0),
        (9, 0),
        (10, 0),
        (11, 2),
        (12, 2),
        (13, 2),
        (14, 2),
        (15, 2),
    ] {
        let model = load(&format!("gltf/Mesh_PrimitiveMode/Mesh_PrimitiveMode_{n:02}.gltf"));
        assert_eq!(model.triangle_count(), triangles, "model {n:02}");
        if triangles == 0 {
            assert!(model.warnings.iter().any(|w| w.contains("skipped")), "model {n:02}: {:?}", model.warnings);
        } else {
            // Every mode makes the same square facing +Z, wound counter-clockwise.
            let mesh = &model.meshes[0];
            for t in mesh.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(mesh.positions[t[k] as usize]));
                assert!((b - a).cross(c - a).z > 0.0, "model {n:02}: winding");
            }
        }
    }
}

#[test]
fn gltf_meshes_are_shared_by_the_nodes_that_use_them() {
    let model = load("gltf/SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf");
    let used: Vec<u32> = model.nodes.iter().filter_map(|n| n.mesh.as_ref().map(|m| m.0)).collect();
    assert_eq!(used, [0, 0]);
    let truck = load("gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb");
    let instances = truck.nodes.iter().filter(|n| n.mesh.is_some()).count();
    assert_eq!(instances, 5);
    assert!(truck.meshes.len() < instances, "{} meshes for {instances} instances", truck.meshes.len());
    assert!(truck.warnings.iter().any(|w| w.contains("animations")), "{:?}", truck.warnings);
}

#[test]
fn gltf_cameras_become_cameras() {
    let model = load("gltf/Cameras/glTF-Embedded/Cameras.gltf");
    let cameras: Vec<Projection> = model.nodes.iter().filter_map(|n| n.camera.map(|c| c.projection)).collect();
    assert_eq!(cameras.len(), 2);
    assert!(cameras.iter().any(|p| matches!(p, Projection::Perspective { .. })));
    assert!(cameras.iter().any(|p| matches!(p, Projection::Orthographic { .. })));
}

#[test]
fn gltf_textures_keep_their_sampler_and_transform() {
    use lantern::assets::texture::{Filter, Wrap};
    // The separate-file variant's sampler mirrors in u and clamps in v; the others repeat.
    for (file, wrap) in [
        ("glTF/BoxTextured.gltf", (Wrap::MirroredRepeat, Wrap::ClampToEdge)),
        ("glTF-Binary/BoxTextured.glb", (Wrap::Repeat, Wrap::Repeat)),
        ("glTF-Embedded/BoxTextured.gltf", (Wrap::Repeat, Wrap::Repeat)),
    ] {
        let model = load(&format!("gltf/BoxTextured/{file}"));
        let (_, material) = model.nodes.iter().find_map(|n| n.mesh.as_ref()).unwrap();
        let texture = material.diffuse_texture.as_ref().unwrap_or_else(|| panic!("{file}: no texture"));
        // CesiumLogoFlat.png is 211x211: levels 211, 105, 52, 26, 13, 6, 3, 1.
        assert_eq!((texture.texture.width(), texture.texture.height()), (211, 211), "{file}");
        assert_eq!(texture.texture.levels.len(), 8, "{file}: mips down to 1x1");
        assert_eq!(texture.sampler.mag, Filter::Linear);
        assert_eq!(texture.sampler.mipmap, Some(Filter::Linear));
        assert_eq!(texture.sampler.min, Filter::Nearest);
        assert_eq!((texture.sampler.wrap_u, texture.sampler.wrap_v), wrap, "{file}");
        assert!(!model.meshes[0].uvs.is_empty());
    }
    let transformed = load("gltf/TextureTransformTest/glTF/TextureTransformTest.gltf");
    let moved = transformed
        .nodes
        .iter()
        .filter_map(|n| n.mesh.as_ref()?.1.diffuse_texture.as_ref())
        .filter(|t| t.uv_transform != lantern::assets::texture::UvTransform::default())
        .count();
    assert!(moved >= 6, "{moved} texture transforms");
}

#[test]
fn skins_and_morph_targets_are_drawn_at_rest_with_a_note() {
    let fox = load("gltf/Fox/glTF-Binary/Fox.glb");
    assert!(fox.triangle_count() > 0);
    assert!(fox.warnings.iter().any(|w| w.contains("rest pose")), "{:?}", fox.warnings);
    let morph = load("gltf/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf");
    assert!(morph.warnings.iter().any(|w| w.contains("morph targets")), "{:?}", morph.warnings);
}

#[test]
fn khr_lights_punctual_become_lantern_lights() {
    let dir = crate::common::Scratch::new("lights");
    let path = dir.join("lights.gltf");
    std::fs::write(
        &path,
        r#"{
            "asset": {"version": "2.0"},
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "directional", "color": [1.0, 0.5, 0.25], "intensity": 2.0},
                {"type": "point", "intensity": 3.0},
                {"type": "spot", "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}
            ]}},
            "scene": 0,
            "scenes": [{"nodes": [0, 1, 2]}],
            "nodes": [
                {"extensions": {"KHR_lights_punctual": {"light": 0}}},
                {"translation": [0, 2, 0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
                {"extensions": {"KHR_lights_punctual": {"light": 2}}}
            ]
        }"#,
    )
    .unwrap();
    let model = load_model(&path, &ImportOptions::default()).unwrap();
    let lights: Vec<_> = model.nodes.iter().filter_map(|n| n.light).collect();
    assert_eq!(lights.len(), 3);
    assert_eq!(lights[0].kind, LightKind::Directional);
    // Colour times intensity over pi: Phong's k_d c_l is then a glTF viewer's base / pi times
    // the intensity.
    assert_eq!(lights[0].color, DVec3::new(2.0, 1.0, 0.5) / std::f64::consts::PI);
    assert_eq!(lights[1].kind, LightKind::Point);
    assert_eq!(lights[1].color, DVec3::splat(3.0) / std::f64::consts::PI);
    assert_eq!((lights[1].attenuation.constant, lights[1].attenuation.quadratic), (1.0, 1.0));
    let LightKind::Spot { cutoff_deg, exponent } = lights[2].kind else { panic!("{:?}", lights[2]) };
    assert!((cutoff_deg - 0.6f64.to_degrees()).abs() < 1e-4);
    // Halfway between the cones the spot factor is one half.
    assert!((0.4f64.cos().powf(exponent) - 0.5).abs() < 1e-6, "exponent {exponent}");
}

#[test]
fn files_outside_the_models_folder_are_refused_unless_allowed() {
    let dir = crate::common::Scratch::new("outside");
    std::fs::create_dir_all(dir.join("inner")).unwrap();
    std::fs::copy(model_path("gltf/Box/glTF/Box0.bin"), dir.join("Box0.bin")).unwrap();
    let text = std::fs::read_to_string(model_path("gltf/Box/glTF/Box.gltf"))
        .unwrap()
        .replace("\"Box0.bin\"", "\"../Box0.bin\"");
    let path = dir.join("inner/Box.gltf");
    std::fs::write(&path, text).unwrap();
    let error = load_model(&path, &ImportOptions::default()).unwrap_err().to_string();
    assert!(error.contains("outside the model's folder"), "{error}");
    let allowed = load_model(&path, &ImportOptions { allow_outside_paths: true }).unwrap();
    assert_eq!(allowed.triangle_count(), 12);
}

/// A generated OBJ grid of `n` x `n` quads, big enough to arrive in several blocks.
fn grid_obj(n: usize) -> String {
    use std::fmt::Write as _;
    let mut text = String::new();
    for j in 0..=n {
        for i in 0..=n {
            writeln!(text, "v {i} {j} {}", (i * j) % 7).unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            writeln!(text, "f {a} {} {} {}", a + 1, a + n + 2, a + n + 1).unwrap();
        }
    }
    text
}

#[test]
fn an_import_reports_its_stages_in_order_and_stops_when_cancelled() {
    use std::sync::{Arc, Mutex};

    use lantern::import::{ImportError, Progress, load_model_with};
    let dir = crate::common::Scratch::new("progress");
    let path = dir.join("grid.obj");
    std::fs::write(&path, grid_obj(300)).unwrap();

    let reports: Arc<Mutex<Vec<(&'static str, f32)>>> = Arc::default();
    let seen = reports.clone();
    let progress = Progress::with_listener(move |stage, fraction| seen.lock().unwrap().push((stage, fraction)));
    let model = load_model_with(&path, &ImportOptions::default(), &progress).unwrap();
    assert_eq!(model.triangle_count(), 2 * 300 * 300);
    let reports = reports.lock().unwrap().clone();
    assert!(reports.windows(2).all(|w| w[0].1 <= w[1].1), "the fraction never goes back: {reports:?}");
    let parsing = reports.iter().filter(|(stage, _)| *stage == "parsing").count();
    assert!(parsing >= 4, "the parse reports as its blocks arrive ({parsing} reports)");
    let stages: Vec<&str> = reports.iter().map(|(s, _)| *s).fold(Vec::new(), |mut v, s| {
        if v.last() != Some(&s) {
            v.push(s);
        }
        v
    });
    assert_eq!(stages, ["reading", "parsing", "materials and textures", "building meshes", "done"]);
    assert_eq!(reports.last().unwrap().1, 1.0);

    // Cancelled while parsing (by its own listener, as the editor's Cancel button would): the
    // import stops with `Cancelled` at its next block.
    let own = Arc::new(std::sync::OnceLock::<Arc<Progress>>::new());
    let own_for_listener = own.clone();
    let cancelling = Arc::new(Progress::with_listener(move |stage, fraction| {
        if stage == "parsing"
            && fraction > 0.2
            && let Some(p) = own_for_listener.get()
        {
            p.cancel();
        }
    }));
    own.set(cancelling.clone()).ok().unwrap();
    match load_model_with(&path, &ImportOptions::default(), &cancelling) {
        Err(ImportError::Cancelled { path: p }) => assert_eq!(p, path),
        other => panic!("expected a cancelled import, got {:?}", other.map(|m| m.triangle_count())),
    }
}
