//! glTF export: Lantern reads its own files back exactly (renders within a step of the
//! original, GPU and reference), the standard values follow `docs/export.md`, a file another tool
//! changed is derived from and says so, the command refuses to replace what it reads, and two
//! readers that are not Lantern (the Khronos validator, glTF Transform) accept every fixture.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::lantern;
use glam::DVec3;
use lantern::assets::library::MeshKey;
use lantern::elements::{Attenuation, Light, LightKind, Transform};
use lantern::export::gltf::{Container, export};
use lantern::scene::view::ViewOptions;
use lantern::scene::{Scene, SceneFile};

fn default_scene() -> Scene {
    SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap().to_scene()
}

fn scene_file(path: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path);
    lantern::cli::load_scene(Some(&path)).unwrap()
}

/// Exports `scene` as `NAME.glb` into `dir` and returns the path.
fn write_glb(scene: &mut Scene, dir: &Path, name: &str) -> PathBuf {
    let out = export(scene, name, Container::Glb, DVec3::ZERO).unwrap();
    let path = dir.join(format!("{name}.glb"));
    std::fs::write(&path, out.main_bytes()).unwrap();
    path
}

/// The largest difference in 8-bit sRGB steps between two reference renders, over pixels whose
/// 3x3 neighbourhood is the same surface in both (edges may move by a rounding of f32).
fn max_interior_steps(a: &lantern::image_io::LinearImage, b: &lantern::image_io::LinearImage) -> (u8, u32) {
    let (a, b) = (a.to_srgb8(), b.to_srgb8());
    assert_eq!(a.dimensions(), b.dimensions());
    let (w, h) = a.dimensions();
    let step =
        |x: u32, y: u32| (0..3).map(|c| a.get_pixel(x, y).0[c].abs_diff(b.get_pixel(x, y).0[c])).max().unwrap_or(0);
    let (mut worst, mut edge_pixels) = (0, 0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let s = step(x, y);
            if s <= 1 {
                continue;
            }
            // An edge pixel: some neighbour differs by much in the original itself.
            let centre = a.get_pixel(x, y).0;
            let is_edge = (y - 1..=y + 1)
                .any(|ny| (x - 1..=x + 1).any(|nx| (0..3).any(|c| a.get_pixel(nx, ny).0[c].abs_diff(centre[c]) > 24)));
            if is_edge {
                edge_pixels += 1;
            } else {
                worst = worst.max(s);
            }
        }
    }
    (worst, edge_pixels)
}

fn reference(scene: &mut Scene, width: u32, height: u32) -> lantern::image_io::LinearImage {
    let view = lantern::cli::scene_view(scene, &ViewOptions::default()).unwrap();
    lantern::reference::render(&view, width, height).to_linear_image()
}

/// Export, import, render: within a step of the original on every interior pixel, by the
/// reference and by the GPU, for the default scene and every closed-form scene.
#[test]
fn lantern_reads_its_own_exports_back_exactly() {
    let dir = crate::common::Scratch::new("export-round-trip");
    let mut cases: Vec<(String, Scene)> = vec![("default".into(), default_scene())];
    let closed = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/closed-form");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&closed).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for file in files.iter().filter(|f| f.to_string_lossy().ends_with(".lantern.ron")) {
        let name = file.file_name().unwrap().to_string_lossy().replace(".lantern.ron", "");
        cases.push((name, lantern::cli::load_scene(Some(file)).unwrap()));
    }
    assert!(cases.len() > 3, "the closed-form scenes are there: {}", cases.len());
    cases.push(("every-light-instancing-hierarchy".into(), fixture_scene()));
    let mut gpu = crate::common::gpu();
    for (name, mut original) in cases {
        let path = write_glb(&mut original, &dir, &name);
        let mut back = lantern::cli::load_scene(Some(&path)).unwrap();
        assert!(back.warnings().is_empty(), "{name}: {:?}", back.warnings());
        let (a, b) = (reference(&mut original, 96, 54), reference(&mut back, 96, 54));
        let (steps, edges) = max_interior_steps(&a, &b);
        assert!(steps <= 1, "{name}: reference renders {steps} steps apart inside surfaces");
        assert!(edges <= 96, "{name}: {edges} edge pixels moved");
        if let Some(gpu) = gpu.as_mut() {
            let view_a = lantern::cli::scene_view(&mut original, &ViewOptions::default()).unwrap();
            let view_b = lantern::cli::scene_view(&mut back, &ViewOptions::default()).unwrap();
            let (ga, gb) = (gpu.render(&view_a, 96, 54).unwrap(), gpu.render(&view_b, 96, 54).unwrap());
            let (steps, _) = max_interior_steps(&ga, &gb);
            assert!(steps <= 1, "{name}: GPU renders {steps} steps apart inside surfaces");
        }
        // What is drawn and what lights it are the same.
        let count = |scene: &mut Scene| {
            let world = &mut scene.world;
            let lights: Vec<Light> = world.query::<&Light>().iter(world).copied().collect();
            let meshes = world.query::<&lantern::scene::MeshComponent>().iter(world).count();
            (lights, meshes)
        };
        let ((mut la, ma), (mut lb, mb)) = (count(&mut original), count(&mut back));
        let key = |l: &Light| format!("{l:?}");
        la.sort_by_key(key);
        lb.sort_by_key(key);
        assert_eq!(la, lb, "{name}: every light exactly as it was");
        assert_eq!(ma, mb, "{name}: every mesh");
        // Every entity where it was, and every camera as it was, beyond f32.
        let placed = |scene: &mut Scene| {
            scene.update();
            let world = &mut scene.world;
            let mut out: Vec<(String, [f64; 12])> = world
                .query::<(&lantern::scene::GlobalTransform, &lantern::elements::Camera)>()
                .iter(world)
                .map(|(g, c)| (format!("{c:?}"), g.0.to_cols_array()))
                .collect();
            out.sort_by(|a, b| a.partial_cmp(b).unwrap());
            out
        };
        let (pa, pb) = (placed(&mut original), placed(&mut back));
        assert_eq!(pa.len(), pb.len(), "{name}: cameras");
        for ((ca, ta), (cb, tb)) in pa.iter().zip(&pb) {
            assert_eq!(ca, cb, "{name}: the camera exactly");
            for (a, b) in ta.iter().zip(tb) {
                assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{name}: {ca} placed at {ta:?}, back at {tb:?}");
            }
        }
    }
}

#[test]
fn inspect_says_the_same_of_the_scene_and_of_its_export_imported() {
    let dir = crate::common::Scratch::new("export-inspect");
    let closed = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/closed-form");
    let default = dir.join("default.lantern.ron");
    std::fs::write(&default, lantern::DEFAULT_SCENE_RON).unwrap();
    let mut scenes = vec![default];
    scenes.extend(["spot-cone", "point-linear", "shadow-cube"].map(|n| closed.join(format!("{n}.lantern.ron"))));
    let inspect = |path: &Path| {
        let out = lantern().args(["inspect", path.to_str().unwrap(), "--json"]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    for scene in scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().replace(".lantern", "");
        let glb = dir.join(format!("{name}.glb"));
        let back = dir.join(format!("{name}-back.lantern.ron"));
        let export = lantern().args(["export", scene.to_str().unwrap(), "-o", glb.to_str().unwrap()]).output().unwrap();
        assert!(export.status.success(), "{}", String::from_utf8_lossy(&export.stderr));
        let import = lantern().args(["import", glb.to_str().unwrap(), "-o", back.to_str().unwrap()]).output().unwrap();
        assert!(import.status.success(), "{}", String::from_utf8_lossy(&import.stderr));
        let (a, b) = (inspect(&scene), inspect(&back));
        for figure in ["triangles", "bounds", "lights", "cameras", "warnings"] {
            assert_eq!(a[figure], b[figure], "{name}: {figure}");
        }
        let (mut ea, mut eb) = (Vec::new(), Vec::new());
        flat(&a["entities"], &mut ea);
        flat(&b["entities"], &mut eb);
        // The imported scene holds the file as one model: its root entity comes first.
        assert_eq!(eb.remove(0)["name"], json_name(&glb), "{name}");
        let key = |e: &serde_json::Value| e.to_string();
        ea.sort_by_key(key);
        eb.sort_by_key(key);
        assert_eq!(ea, eb, "{name}: every entity, material, mesh, light and camera");
    }
}

// The entities without what names them in one file or the other (ids, model nodes, labels),
// depth first.
fn flat(entities: &serde_json::Value, out: &mut Vec<serde_json::Value>) {
    for e in entities.as_array().into_iter().flatten() {
        let mut e = e.clone();
        let children = e.as_object_mut().unwrap().remove("children");
        for drop in ["id", "model_node", "model"] {
            e.as_object_mut().unwrap().remove(drop);
        }
        if let Some(mesh) = e.get_mut("mesh") {
            mesh.as_object_mut().unwrap().remove("label");
        }
        out.push(e);
        if let Some(children) = children {
            flat(&children, out);
        }
    }
}

fn json_name(path: &Path) -> serde_json::Value {
    serde_json::Value::String(path.file_stem().unwrap().to_string_lossy().into_owned())
}

fn light_scene() -> Scene {
    let mut scene = default_scene();
    let world = &mut scene.world;
    let mut spawn = |id: u64, name: &str, light: Light, at: DVec3| {
        world.spawn((
            lantern::scene::EntityId(id),
            lantern::scene::Name(name.into()),
            Transform::from_translation(at),
            lantern::scene::GlobalTransform::default(),
            light,
        ));
    };
    let base = Light {
        kind: LightKind::Point,
        color: DVec3::new(0.5, 1.0, 0.25),
        intensity: 4.0,
        attenuation: Attenuation { constant: 0.0, linear: 0.0, quadratic: 0.5 },
        shadows: false,
        muted: false,
    };
    spawn(900, "Quadratic", base, DVec3::new(0.0, 3.0, 0.0));
    spawn(
        901,
        "Wide spot",
        Light {
            kind: LightKind::Spot { cutoff_deg: 120.0, exponent: 4.0 },
            attenuation: Attenuation { constant: 1.0, linear: 0.5, quadratic: 0.0 },
            ..base
        },
        DVec3::new(1.0, 3.0, 0.0),
    );
    spawn(902, "Muted", Light { muted: true, ..base }, DVec3::new(-1.0, 3.0, 0.0));
    scene.world.flush();
    scene
}

/// Every light type with each kind of attenuation, a mesh shared by 40 entities in three
/// materials, and a chain of 12 nested entities each turned and scaled.
fn fixture_scene() -> Scene {
    use bevy_ecs::prelude::ChildOf;
    use lantern::scene::mesh_ref::{MeshRef, Shading, Shape};
    use lantern::scene::{EntityId, GlobalTransform, MeshComponent, Name, PhongMaterial};
    let mut scene = light_scene();
    let world = &mut scene.world;
    let attenuations = [
        Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.0 },
        Attenuation { constant: 0.0, linear: 0.7, quadratic: 0.0 },
        Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.05 },
        Attenuation { constant: 0.0, linear: 0.0, quadratic: 0.25 },
    ];
    let mut id = 1000;
    for (a, attenuation) in attenuations.into_iter().enumerate() {
        for (k, kind) in [
            LightKind::Point,
            LightKind::Spot { cutoff_deg: 25.0, exponent: 0.0 },
            LightKind::Spot { cutoff_deg: 60.0, exponent: 12.0 },
        ]
        .into_iter()
        .enumerate()
        {
            id += 1;
            let light = Light {
                kind,
                color: DVec3::new(0.3, 0.2, 0.1),
                intensity: 1.5,
                attenuation,
                shadows: k == 1,
                muted: false,
            };
            let at = DVec3::new(a as f64 * 1.5 - 2.0, 2.0 + k as f64 * 0.5, 2.0);
            let rotation = glam::DQuat::from_rotation_x(-1.2);
            world.spawn((
                EntityId(id),
                Name(format!("Light {a}-{k}")),
                Transform { translation: at, rotation, scale: DVec3::ONE },
                GlobalTransform::default(),
                light,
            ));
        }
    }
    let cube = MeshKey::Ref(MeshRef::Primitive { shape: Shape::Cube, shading: Shading::Flat });
    for i in 0..40 {
        id += 1;
        let material =
            PhongMaterial { diffuse: DVec3::new(0.2 + 0.3 * f64::from(i % 3), 0.5, 0.4), ..PhongMaterial::default() };
        world.spawn((
            EntityId(id),
            Name(format!("Crate {i}")),
            Transform {
                translation: DVec3::new(f64::from(i % 8) * 0.7 - 2.5, 0.15, f64::from(i / 8) * 0.7 - 3.0),
                rotation: glam::DQuat::from_rotation_y(f64::from(i) * 0.3),
                scale: DVec3::splat(0.3),
            },
            GlobalTransform::default(),
            MeshComponent(cube.clone()),
            material,
        ));
    }
    let mut parent = None;
    for depth in 0..12 {
        id += 1;
        let mut entity = world.spawn((
            EntityId(id),
            Name(format!("Link {depth}")),
            Transform {
                translation: DVec3::new(0.3, 0.2, 0.0),
                rotation: glam::DQuat::from_rotation_z(0.25),
                scale: DVec3::splat(0.9),
            },
            GlobalTransform::default(),
            MeshComponent(cube.clone()),
            PhongMaterial::default(),
        ));
        if let Some(parent) = parent {
            entity.insert(ChildOf(parent));
        }
        parent = Some(entity.id());
    }
    scene.world.flush();
    scene
}

/// The standard values as `docs/export.md` gives them, read back by the `gltf` crate.
#[test]
fn exported_lights_follow_the_documented_mapping() {
    let mut scene = light_scene();
    let out = export(&mut scene, "lights", Container::Glb, DVec3::ZERO).unwrap();
    let gltf = gltf::Gltf::from_slice(&out.main_bytes()).unwrap();
    let lights: Vec<_> = gltf.document.lights().unwrap().collect();
    let named = |name: &str| lights.iter().find(|l| l.name() == Some(name)).unwrap();
    let quadratic = named("Quadratic");
    // c_l = (2, 4, 1): colour normalised by its peak 4, intensity pi * 4 / k_q.
    assert_eq!(quadratic.color(), [0.5, 1.0, 0.25]);
    assert!((f64::from(quadratic.intensity()) - PI * 4.0 / 0.5).abs() < 1e-4);
    let spot = named("Wide spot");
    match spot.kind() {
        gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            assert!((f64::from(outer_cone_angle) - PI / 2.0).abs() < 1e-6, "a cutoff past 90 degrees is written as 90");
            assert!(inner_cone_angle < outer_cone_angle && inner_cone_angle >= 0.0);
        }
        _ => panic!("Wide spot is not written as a spot"),
    }
    assert_eq!(named("Muted").intensity(), 0.0);
    let notes = out.summary.approximations.join("\n");
    for expected in [
        "light Wide spot: cutoff 120 degrees is past the format's 90",
        "light Wide spot: falloff",
        "light Muted: muted",
    ] {
        assert!(notes.contains(expected), "{expected:?} in:\n{notes}");
    }
    assert!(!notes.contains("light Quadratic: falloff"), "a purely quadratic falloff is exact:\n{notes}");
}

/// A light whose standard values another tool changed is derived from them, with a warning;
/// untouched ones come back exactly.
#[test]
fn a_changed_standard_value_is_derived_from_and_said() {
    let dir = crate::common::Scratch::new("export-changed");
    let mut scene = light_scene();
    let out = export(&mut scene, "changed", Container::Gltf { embed: true }, DVec3::ZERO).unwrap();
    let mut json: serde_json::Value = serde_json::from_slice(&out.main_bytes()).unwrap();
    let lights = json["extensions"]["KHR_lights_punctual"]["lights"].as_array_mut().unwrap();
    let quadratic = lights.iter_mut().find(|l| l["name"] == "Quadratic").unwrap();
    quadratic["intensity"] = serde_json::json!(3.0);
    let path = dir.join("changed.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let mut back = lantern::cli::load_scene(Some(&path)).unwrap();
    let warnings = back.warnings().join("\n");
    assert!(warnings.contains("light \"Quadratic\": its standard values changed since Lantern wrote it"), "{warnings}");
    let world = &mut back.world;
    let lights: Vec<(String, Light)> =
        world.query::<(&lantern::scene::Name, &Light)>().iter(world).map(|(n, l)| (n.0.clone(), *l)).collect();
    let get = |name: &str| lights.iter().find(|(n, _)| n == name).unwrap().1;
    assert_eq!(
        get("Quadratic").radiance(),
        DVec3::new(1.5, 3.0, 0.75) / PI,
        "derived: colour x the new intensity / pi (docs/import.md)"
    );
    assert_eq!(get("Muted").attenuation.quadratic, 0.5, "untouched: exact");
    assert!(get("Muted").muted);
}

#[test]
fn the_command_writes_glb_and_gltf_and_refuses_to_replace_what_it_reads() {
    let dir = crate::common::Scratch::new("export-cli");
    let scene = dir.join("scene.lantern.ron");
    std::fs::write(&scene, lantern::DEFAULT_SCENE_RON).unwrap();
    let run = |args: &[&str]| lantern().args(args).output().unwrap();
    let text = |o: &std::process::Output| {
        format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
    };

    let glb = dir.join("out.glb");
    let first = run(&["export", scene.to_str().unwrap(), "-o", glb.to_str().unwrap()]);
    assert!(first.status.success(), "{}", text(&first));
    assert!(text(&first).contains("3 lights"), "{}", text(&first));
    assert_eq!(&std::fs::read(&glb).unwrap()[..4], b"glTF");
    let again = run(&["export", scene.to_str().unwrap(), "-o", glb.to_str().unwrap()]);
    assert!(!again.status.success() && text(&again).contains("already exists; pass --force"), "{}", text(&again));
    let forced = run(&["export", scene.to_str().unwrap(), "-o", glb.to_str().unwrap(), "--force"]);
    assert!(forced.status.success(), "{}", text(&forced));

    // The scene itself, under its own name, through a symbolic link and through a hard link.
    let before = std::fs::read(&scene).unwrap();
    let as_gltf = dir.join("scene.gltf");
    std::os::unix::fs::symlink(&scene, &as_gltf).unwrap();
    let hard = dir.join("hard.gltf");
    std::fs::hard_link(&scene, &hard).unwrap();
    for target in [&as_gltf, &hard] {
        let refused = run(&["export", scene.to_str().unwrap(), "-o", target.to_str().unwrap(), "--force"]);
        assert!(!refused.status.success(), "{}", text(&refused));
        assert!(text(&refused).contains("is a file this run reads"), "{}", text(&refused));
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before, "the scene is untouched");

    // A .gltf with its buffer beside it, and one with everything inside.
    let gltf = dir.join("my scene.gltf");
    let beside = run(&["export", scene.to_str().unwrap(), "-o", gltf.to_str().unwrap()]);
    assert!(beside.status.success(), "{}", text(&beside));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    assert_eq!(json["buffers"][0]["uri"], "my%20scene.bin");
    assert!(dir.join("my scene.bin").is_file());
    let embedded = dir.join("embedded.gltf");
    let inside = run(&["export", scene.to_str().unwrap(), "-o", embedded.to_str().unwrap(), "--embed"]);
    assert!(inside.status.success(), "{}", text(&inside));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&embedded).unwrap()).unwrap();
    assert!(json["buffers"][0]["uri"].as_str().unwrap().starts_with("data:application/octet-stream;base64,"));
    assert!(!dir.join("embedded.bin").exists());

    // A directory, a device, a folder that cannot be written: refused or an error, nothing left.
    let folder_named = dir.join("folder.glb");
    std::fs::create_dir(&folder_named).unwrap();
    let into_folder = run(&["export", scene.to_str().unwrap(), "-o", folder_named.to_str().unwrap(), "--force"]);
    assert!(
        !into_folder.status.success() && text(&into_folder).contains("is not a regular file"),
        "{}",
        text(&into_folder)
    );
    let device = dir.join("full.glb");
    std::os::unix::fs::symlink("/dev/full", &device).unwrap();
    let onto_device = run(&["export", scene.to_str().unwrap(), "-o", device.to_str().unwrap(), "--force"]);
    assert!(
        !onto_device.status.success() && text(&onto_device).contains("is not a regular file"),
        "{}",
        text(&onto_device)
    );
    assert!(std::fs::symlink_metadata(&device).unwrap().file_type().is_symlink(), "the link is left as it was");
    let locked = dir.join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::os::unix::fs::PermissionsExt::from_mode(0o555)).unwrap();
    let probe = locked.join("probe");
    let writable = std::fs::write(&probe, b"").is_ok(); // root writes anyway
    if !writable {
        let refused = run(&["export", scene.to_str().unwrap(), "-o", locked.join("x.glb").to_str().unwrap()]);
        assert!(!refused.status.success() && text(&refused).contains("cannot write it"), "{}", text(&refused));
        assert_eq!(std::fs::read_dir(&locked).unwrap().count(), 0, "no partial file");
    }
    std::fs::set_permissions(&locked, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let wrong = run(&["export", scene.to_str().unwrap(), "-o", dir.join("x.obj").to_str().unwrap()]);
    assert!(!wrong.status.success() && text(&wrong).contains("must end in .glb or .gltf"), "{}", text(&wrong));
    let folder = run(&["export", scene.to_str().unwrap(), "-o", dir.join("nowhere/x.glb").to_str().unwrap()]);
    assert!(!folder.status.success() && text(&folder).contains("does not exist"), "{}", text(&folder));
}

#[test]
fn missing_models_are_listed_and_fail_unless_allowed() {
    let dir = crate::common::Scratch::new("export-missing");
    let scene = dir.join("missing.lantern.ron");
    let text = lantern::DEFAULT_SCENE_RON.replacen(
        "entities: [",
        "entities: [\n        (id: 500, name: \"Gone\", model: Some((path: \"gone.glb\", first_id: 501))),",
        1,
    );
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("missing.glb");
    let failed = lantern().args(["export", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]).output().unwrap();
    let said = String::from_utf8_lossy(&failed.stderr).to_string();
    assert!(!failed.status.success(), "{said}");
    assert!(said.contains("left out, their models are missing: Gone"), "{said}");
    assert!(out.is_file(), "what is there is written");
    let allowed = lantern()
        .args(["export", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--force", "--allow-missing"])
        .output()
        .unwrap();
    assert!(allowed.status.success(), "{}", String::from_utf8_lossy(&allowed.stderr));
}

/// Where the checkers are: `tools/gltf-check` after `npm ci` (`.ci/run` installs them).
fn checker() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tools/gltf-check");
    if dir.join("node_modules/gltf-validator").is_dir() && Command::new("node").arg("--version").output().is_ok() {
        return Some(dir.join("check.mjs"));
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "under CI the glTF checkers must be installed (npm ci in tools/gltf-check)"
    );
    eprintln!("\n!!! SKIPPING the glTF-Validator and glTF Transform checks: run `npm ci` in tools/gltf-check.\n");
    None
}

/// The Khronos validator finds no error in any fixture (warnings only of the kinds
/// `docs/export.md` lists), and glTF Transform reads the values Lantern meant to write.
#[test]
fn readers_that_are_not_lantern_accept_every_fixture() {
    let Some(check) = checker() else { return };
    let dir = crate::common::Scratch::new("export-readers");
    let documented = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/export.md")).unwrap();
    let mut fixtures: Vec<(String, Scene)> = vec![
        ("default".into(), default_scene()),
        ("lights".into(), light_scene()),
        ("every-light-instancing-hierarchy".into(), fixture_scene()),
        ("flight-helmet".into(), scene_file("assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf")),
        ("far".into(), far_scene()),
    ];
    let closed = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/closed-form");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&closed).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for file in files.iter().filter(|f| f.to_string_lossy().ends_with(".lantern.ron")) {
        let name = file.file_name().unwrap().to_string_lossy().replace(".lantern.ron", "");
        fixtures.push((format!("closed-form-{name}"), lantern::cli::load_scene(Some(file)).unwrap()));
    }
    assert!(fixtures.len() > 8, "every closed-form scene is a fixture");
    for (name, scene) in &mut fixtures {
        // The far scene is written relative to where it is, as `--origin` would.
        let origin = if name == "far" { FAR } else { DVec3::ZERO };
        for container in [Container::Glb, Container::Gltf { embed: false }] {
            let out = export(scene, name, container, origin).unwrap();
            let file = dir.join(format!("{name}.{}", if container == Container::Glb { "glb" } else { "gltf" }));
            std::fs::write(&file, out.main_bytes()).unwrap();
            for (beside, bytes) in &out.beside_bytes() {
                std::fs::write(dir.join(beside), bytes).unwrap();
            }
            let run = Command::new("node").arg(&check).arg(&file).output().unwrap();
            assert!(run.status.success(), "{name}: {}", String::from_utf8_lossy(&run.stderr));
            let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
            let validator = &report["validator"];
            assert_eq!(validator["errors"], 0, "{name}: {}", validator["error_messages"]);
            for code in validator["warnings"].as_array().unwrap().iter().chain(validator["infos"].as_array().unwrap()) {
                let code = code.as_str().unwrap();
                assert!(documented.contains(&format!("`{code}`")), "{name}: {code} is not explained in docs/export.md");
            }
            // glTF Transform reads what was meant: every node, mesh, camera and light.
            let gltf = gltf::Gltf::from_slice(&std::fs::read(&file).unwrap()).unwrap();
            assert_eq!(report["nodes"].as_array().unwrap().len(), out.summary.nodes, "{name}");
            assert_eq!(report["meshes"].as_array().unwrap().len(), out.summary.meshes, "{name}");
            assert_eq!(report["cameras"].as_array().unwrap().len(), out.summary.cameras, "{name}");
            let lights = report["lights"].as_array().unwrap();
            assert_eq!(lights.len(), out.summary.lights, "{name}");
            if let Some(ours) = gltf.document.lights() {
                for light in ours {
                    let theirs = lights.iter().find(|l| l["name"] == light.name().unwrap_or("")).unwrap();
                    let kind = match light.kind() {
                        gltf::khr_lights_punctual::Kind::Directional => "directional",
                        gltf::khr_lights_punctual::Kind::Point => "point",
                        gltf::khr_lights_punctual::Kind::Spot { .. } => "spot",
                    };
                    assert_eq!(theirs["type"], kind, "{name}");
                    assert_eq!(theirs["intensity"].as_f64().unwrap() as f32, light.intensity(), "{name}");
                    let color: Vec<f32> =
                        theirs["color"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap() as f32).collect();
                    assert_eq!(color, light.color(), "{name}");
                }
            }
            if container == Container::Glb && out.summary.textures == 0 {
                three_reads(&check.with_file_name("three.mjs"), &file, &gltf, name);
            }
            let triangles: u64 = report["meshes"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|m| m["indices"].as_array().unwrap().iter().map(|i| i.as_u64().unwrap() / 3))
                .sum();
            assert!(triangles > 0, "{name}");
        }
    }
}

/// three.js's `GLTFLoader` in Node: the lights arrive with their colour, intensity, decay 2 and
/// angles (three's penumbra is `1 - inner / outer`), the meshes with their vertex counts, and
/// every node's `extras.lantern` in its `userData`.
fn three_reads(script: &Path, file: &Path, gltf: &gltf::Gltf, name: &str) {
    let run = Command::new("node").arg(script).arg(file).output().unwrap();
    assert!(run.status.success(), "{name}: three.js: {}", String::from_utf8_lossy(&run.stderr));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let lights = report["lights"].as_array().unwrap();
    let ours: Vec<_> = gltf.document.lights().map(Iterator::collect).unwrap_or_default();
    assert_eq!(lights.len(), ours.len(), "{name}");
    // three.js names objects as `PropertyBinding.sanitizeNodeName` makes them.
    let sanitized = |n: &str| -> String {
        n.chars().filter(|c| !"[].:/".contains(*c)).map(|c| if c.is_whitespace() { '_' } else { c }).collect()
    };
    for light in &ours {
        let wanted = sanitized(light.name().unwrap_or(""));
        let theirs = lights.iter().find(|l| l["name"] == wanted.as_str()).unwrap_or_else(|| panic!("{name}: {wanted}"));
        assert_eq!(theirs["intensity"].as_f64().unwrap() as f32, light.intensity(), "{name}");
        let color: Vec<f32> = theirs["color"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap() as f32).collect();
        assert_eq!(color, light.color(), "{name}");
        match light.kind() {
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                assert_eq!(theirs["type"], "SpotLight");
                assert_eq!(theirs["decay"], 2, "{name}: inverse square");
                assert_eq!(theirs["angle"].as_f64().unwrap() as f32, outer_cone_angle, "{name}");
                let penumbra = theirs["penumbra"].as_f64().unwrap();
                let expected = 1.0 - f64::from(inner_cone_angle) / f64::from(outer_cone_angle);
                assert!((penumbra - expected).abs() < 1e-6, "{name}: penumbra {penumbra} for {expected}");
            }
            gltf::khr_lights_punctual::Kind::Point => {
                assert_eq!(theirs["type"], "PointLight");
                assert_eq!(theirs["decay"], 2, "{name}: inverse square");
            }
            gltf::khr_lights_punctual::Kind::Directional => assert_eq!(theirs["type"], "DirectionalLight"),
        }
    }
    let vertices: Vec<u64> =
        report["meshes"].as_array().unwrap().iter().map(|m| m["vertices"].as_u64().unwrap()).collect();
    let drawn = gltf.document.nodes().filter(|n| n.mesh().is_some()).count();
    assert_eq!(vertices.len(), drawn, "{name}: a three.js mesh per drawn node");
    assert!(vertices.iter().all(|v| *v > 0), "{name}");
    assert_eq!(report["nodes_with_lantern"].as_u64().unwrap() as usize, gltf.document.nodes().count(), "{name}");
}

/// Where the far fixture is: 1e7 from the world's origin.
const FAR: DVec3 = DVec3::new(1e7, 0.0, -1e7);

/// The default scene moved to [`FAR`].
fn far_scene() -> Scene {
    let mut scene = default_scene();
    let world = &mut scene.world;
    let mut roots = world.query_filtered::<&mut Transform, bevy_ecs::query::Without<bevy_ecs::prelude::ChildOf>>();
    for mut transform in roots.iter_mut(world) {
        transform.translation += FAR;
    }
    scene
}

/// A scene 1e7 from the world's origin keeps its precision when exported relative to it, and
/// Lantern puts it back where it was; exported as it is, the export says how much f32 loses.
#[test]
fn far_from_the_origin_the_file_is_relative_to_an_origin() {
    let dir = crate::common::Scratch::new("export-far");
    let mut scene = far_scene();
    let near = export(&mut scene, "far", Container::Glb, FAR).unwrap();
    assert!(!near.summary.approximations.iter().any(|a| a.contains("f32")), "{:?}", near.summary.approximations);
    let path = dir.join("far.glb");
    std::fs::write(&path, near.main_bytes()).unwrap();
    let mut back = lantern::cli::load_scene(Some(&path)).unwrap();
    let (a, b) = (reference(&mut scene, 96, 54), reference(&mut back, 96, 54));
    let (steps, _) = max_interior_steps(&a, &b);
    assert!(steps <= 1, "{steps} steps apart: the scene came back where it was");
    let as_is = export(&mut scene, "far", Container::Glb, DVec3::ZERO).unwrap();
    let notes = as_is.summary.approximations.join("\n");
    println!("{notes}");
    assert!(notes.contains("f32 keeps"), "{notes}");
}

/// Where glTF can say it exactly (a directional light, a point light with purely quadratic
/// falloff, no ambient term), a reader of the standard values draws Lantern's picture: 0 steps.
/// Where it cannot, the report says how far and where, per light.
#[test]
fn the_fidelity_report_is_zero_where_the_format_is_exact() {
    use lantern::scene::mesh_ref::Shape;
    use lantern::scene::{PhongMaterial, Projection};
    let mut builder = crate::common::Builder::new();
    let material = PhongMaterial { ambient: DVec3::ZERO, ..PhongMaterial::default() };
    builder.mesh(Shape::Plane, Transform { scale: DVec3::splat(8.0), ..Transform::default() }, material.clone());
    builder.mesh(Shape::Sphere { segments: 48 }, Transform::from_translation(DVec3::new(0.0, 0.5, 0.0)), material);
    builder.light(
        LightKind::Point,
        DVec3::new(1.0, 0.8, 0.6),
        Attenuation { constant: 0.0, linear: 0.0, quadratic: 0.3 },
        Transform::from_translation(DVec3::new(1.0, 2.0, 1.0)),
    );
    builder.light(
        LightKind::Directional,
        DVec3::splat(0.3),
        Attenuation::NONE,
        Transform { rotation: crate::common::facing(DVec3::new(-0.3, -1.0, -0.2)), ..Transform::default() },
    );
    builder.camera(
        Projection::Perspective { fov_y_deg: 50.0, near: 0.1 },
        Transform {
            translation: DVec3::new(0.0, 2.5, 5.0),
            rotation: crate::common::facing(DVec3::new(0.0, -0.4, -1.0)),
            scale: DVec3::ONE,
        },
    );
    let mut scene = builder.scene;
    let options = ViewOptions { hide_light_meshes: true, ..ViewOptions::default() };
    let view = lantern::cli::scene_view(&mut scene, &options).unwrap();
    let exact = lantern::export::report::fidelity(&mut scene, &view, 96, 54);
    assert_eq!(exact.all.max_steps, 0, "{exact:?}");
    assert!(exact.lights.iter().all(|l| l.max_steps == 0), "{exact:?}");

    // The default scene: ambient terms, a fitted falloff and a fitted cone.
    let mut scene = default_scene();
    let view = lantern::cli::scene_view(&mut scene, &options).unwrap();
    let report = lantern::export::report::fidelity(&mut scene, &view, 96, 54);
    assert_eq!(report.lights.len(), 3);
    assert!(report.all.max_steps > 1, "{report:?}");
    let spot = report.lights.iter().find(|l| l.name == "Spot").unwrap();
    assert!(spot.pixels_over_one_step > 0, "the spot's fitted falloff shows: {spot:?}");
    assert!(report.all.mean_steps.is_finite() && report.all.mean_steps > 0.0);
}

#[test]
fn the_command_reports_fidelity_and_writes_heatmaps() {
    let dir = crate::common::Scratch::new("export-report");
    let out = dir.join("report.glb");
    let maps = dir.join("maps");
    let run = lantern()
        .args(["export", "-o", out.to_str().unwrap(), "--heatmap", maps.to_str().unwrap(), "--report-size", "64x36"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&run.stdout).to_string();
    assert!(run.status.success(), "{said}{}", String::from_utf8_lossy(&run.stderr));
    assert!(said.contains("a reader of the standard values alone against Lantern (f64 reference, 64x36"), "{said}");
    assert!(said.contains("  Spot: max "), "{said}");
    assert!(said.contains("  all lights: max "), "{said}");
    for name in ["all-lights", "light-Sun", "light-Lamp", "light-Spot"] {
        let map = image::open(maps.join(format!("{name}.png"))).unwrap();
        assert_eq!((map.width(), map.height()), (64, 36), "{name}");
    }
}

/// A hidden entity is left out with everything under it, and the summary says so.
#[test]
fn hidden_entities_are_left_out_and_listed() {
    let mut scene = fixture_scene();
    let hide = |scene: &mut Scene, name: &str| {
        let entity = crate::common::entity_named(&mut scene.world, name);
        scene.world.entity_mut(entity).insert(lantern::scene::Hidden);
    };
    let all = export(&mut scene, "all", Container::Glb, DVec3::ZERO).unwrap().summary;
    hide(&mut scene, "Cube");
    hide(&mut scene, "Link 5");
    let out = export(&mut scene, "hidden", Container::Glb, DVec3::ZERO).unwrap();
    assert_eq!(out.summary.hidden, vec!["Cube".to_owned(), "Link 5".to_owned()]);
    // The Cube, and Link 5 with the six links under it.
    assert_eq!(out.summary.nodes, all.nodes - 1 - 7);
    let gltf = gltf::Gltf::from_slice(&out.main_bytes()).unwrap();
    let names: Vec<&str> = gltf.document.nodes().filter_map(|n| n.name()).collect();
    assert!(!names.contains(&"Cube") && !names.contains(&"Link 7") && names.contains(&"Link 4"), "{names:?}");
}

#[test]
fn the_file_streams_as_laid_out_and_a_cancelled_write_keeps_the_previous_file() {
    let dir = crate::common::Scratch::new("export-stream");
    let mut scene = scene_file("assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf");
    let out = export(&mut scene, "helmet", Container::Glb, DVec3::ZERO).unwrap();
    let path = dir.join("helmet.glb");
    let reports = std::sync::Mutex::new(Vec::new());
    let record = |stage: &'static str, fraction: f32| {
        reports.lock().unwrap().push((stage, fraction));
        true
    };
    lantern::export::files::write_files(&out, &path, &record).unwrap();
    let written = std::fs::read(&path).unwrap();
    assert_eq!(written.len() as u64, out.files[0].len(), "the length the header says");
    assert_eq!(u32::from_le_bytes(written[8..12].try_into().unwrap()) as usize, written.len());
    assert_eq!(written, out.main_bytes(), "streamed to the file as to memory");
    let reports = reports.into_inner().unwrap();
    assert!(reports.windows(2).all(|w| w[0].1 <= w[1].1), "progress only grows: {reports:?}");
    assert_eq!(reports.last().map(|r| r.1), Some(1.0), "{reports:?}");

    // Cancelled halfway (the first report past the JSON): the previous file stays, no temporary.
    let previous = b"the previous file".to_vec();
    std::fs::write(&path, &previous).unwrap();
    let cancelled = lantern::export::files::write_files(&out, &path, &|_, fraction| fraction < 0.2);
    assert!(cancelled.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), previous);
    let names: Vec<_> = std::fs::read_dir(&*dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn images_are_the_files_they_were_decoded_from_without_colour_profiles() {
    let dir = crate::common::Scratch::new("export-images");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/gltf/FlightHelmet/glTF");
    let mut scene = scene_file("assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf");
    let out = export(&mut scene, "helmet", Container::Gltf { embed: false }, DVec3::ZERO).unwrap();
    let originals: Vec<Vec<u8>> = std::fs::read_dir(&model)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with("_BaseColor.png"))
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let images: Vec<(String, Vec<u8>)> = out
        .beside_bytes()
        .into_iter()
        .filter(|(name, _)| Path::new(name).extension().is_some_and(|e| e == "png"))
        .collect();
    assert_eq!(images.len(), originals.len(), "one image per base-colour texture");
    // The first chunk after the header, whole, in a PNG.
    let idat = |png: &[u8]| {
        let at = png.windows(4).position(|w| w == b"IDAT").unwrap() - 4;
        let length = u32::from_be_bytes(png[at..at + 4].try_into().unwrap()) as usize;
        png[at..at + 12 + length].to_vec()
    };
    for (name, bytes) in &images {
        let original = originals
            .iter()
            .find(|o| image::load_from_memory(o).unwrap() == image::load_from_memory(bytes).unwrap())
            .unwrap_or_else(|| panic!("{name} has the pixels of one of the model's PNG files"));
        let written = bytes.windows(idat(original).len()).any(|w| w == idat(original).as_slice());
        assert!(written, "{name}: the compressed data copied, not encoded again");
        assert!(!bytes.windows(4).any(|w| w == b"iCCP"), "{name}: no colour profile (Lantern ignores it)");
    }
    let path = dir.join("helmet.gltf");
    lantern::export::files::write_files(&out, &path, &|_, _| true).unwrap();
    let gltf = gltf::Gltf::open(&path).unwrap();
    assert_eq!(gltf.document.images().count(), images.len());
}
