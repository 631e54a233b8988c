//! Hostile input: files that declare far more data than they hold, broken containers and
//! nonsense values get an error naming the file and the place, never a panic, an abort or a
//! runaway allocation. Crashes found by the fuzz targets (`fuzz/`) are kept here too.

use std::fmt::Write as _;
use std::path::Path;

use lantern::import::{ImportOptions, load_model_bytes};
use lantern::scene::SceneFile;

/// A glTF whose accessor claims `count` VEC3 floats in a 36-byte buffer.
fn gltf_claiming(count: u64) -> String {
    format!(
        r#"{{"asset": {{"version": "2.0"}},
        "buffers": [{{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {count}, "type": "VEC3",
            "min": [0, 0, 0], "max": [1, 1, 1]}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "nodes": [{{"mesh": 0}}], "scenes": [{{"nodes": [0]}}], "scene": 0}}"#
    )
}

#[test]
fn a_gltf_declaring_four_billion_vertices_in_a_few_bytes_is_refused_before_reading() {
    let path = Path::new("claims.gltf");
    let ok = load_model_bytes(path, gltf_claiming(3).as_bytes(), &ImportOptions::default()).unwrap();
    assert_eq!(ok.triangle_count(), 1, "the honest file loads");
    for count in [4, 1 << 20, u64::from(u32::MAX), u64::MAX / 12] {
        let started = std::time::Instant::now();
        let error = load_model_bytes(path, gltf_claiming(count).as_bytes(), &ImportOptions::default()).unwrap_err();
        let message = error.to_string();
        assert!(message.starts_with("claims.gltf"), "{message}");
        assert!(message.contains("accessor 0"), "names the accessor: {message}");
        assert!(started.elapsed().as_secs() < 5, "refused at once, not after reading");
    }
}

#[test]
fn broken_glb_containers_are_refused_by_name() {
    let path = Path::new("broken.glb");
    let header = |length: u32, chunk: u32| {
        let mut bytes = b"glTF".to_vec();
        bytes.extend(2u32.to_le_bytes());
        bytes.extend(length.to_le_bytes());
        bytes.extend(chunk.to_le_bytes());
        bytes.extend(b"JSON");
        bytes.extend(b"{}  ");
        bytes
    };
    for bytes in [header(u32::MAX, 4), header(24, u32::MAX), b"glTF".to_vec(), Vec::new()] {
        let message = load_model_bytes(path, &bytes, &ImportOptions::default()).unwrap_err().to_string();
        assert!(message.starts_with("broken.glb"), "{message}");
    }
}

#[test]
fn obj_nonsense_is_an_error_with_a_line_or_a_warning_never_a_panic() {
    let path = Path::new("nonsense.obj");
    let cases: [&[u8]; 6] = [
        b"v 1 2\nf 1 2 3\n",
        b"f 1 2 3\n",
        b"v nan inf -inf\nv 0 0 0\nv 1 1 1\nf 1 2 3\n",
        b"v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 99999999999999999999\n",
        b"\xff\xfe\x00garbage\x00\n",
        b"mtllib ../../../../../../etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
    ];
    for bytes in cases {
        let case = String::from_utf8_lossy(bytes);
        match load_model_bytes(path, bytes, &ImportOptions::default()) {
            // Loaded: what could not be read is said (and at most the one good face is drawn).
            Ok(model) => {
                assert!(model.triangle_count() <= 1, "{case:?}: {} triangles", model.triangle_count());
                assert!(!model.warnings.is_empty(), "{case:?} loaded without a warning");
                assert!(model.warnings.iter().all(|w| w.contains("nonsense.obj")), "{case:?}: {:?}", model.warnings);
            }
            // Refused: the message names the file and the place.
            Err(e) => {
                let message = e.to_string();
                let line = message
                    .strip_prefix("nonsense.obj:")
                    .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()));
                // The place: the line, or (for numbers checked after the parse) the vertex.
                let place = message.contains("line") || message.contains("vertex");
                assert!(line || message.starts_with("nonsense.obj") && place, "{case:?}: {message}");
            }
        }
    }
}

#[test]
fn scene_file_nonsense_is_an_error_with_a_place() {
    let cases = [
        "(format_version: 1, entities: [(id: 1, scale: (1e400, 1, 1))])",
        "(format_version: 1, entities: [(id: 1), (id: 1)])",
        "(format_version: 1, entities: [(id: 1, parent: Some(1))])",
        "(format_version: 1, entities: [(id: 1, parent: Some(2)), (id: 2, parent: Some(1))])",
        "(format_version: 1, entities: [(id: 1, mesh: Some(Primitive(shape: Sphere(segments: 4000000000))))])",
        "(format_version: 99)",
        "(((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((",
        // Ids at u64's end, where the next id would overflow (found by the fuzzer).
        "(format_version: 1, entities: [(id: 18446744073709551615)])",
        "(format_version: 1, entities: [(id: 9007199254740993)])",
        "(format_version: 1, entities: [(id: 1, model: Some((path: \"m.obj\", first_id: 18446744073709551615)))])",
        "(format_version: 1, entities: [(id: 1, model: Some((path: \"m.obj\", first_id: 2, \
         nodes: [(id: 18446744073709551615, node: \"a\")])))])",
    ];
    for text in cases {
        let message = SceneFile::from_ron_str(text, "hostile.lantern.ron").unwrap_err().to_string();
        assert!(message.starts_with("hostile.lantern.ron"), "{text}: {message}");
    }
    // The largest id allowed loads, and the next id after it is allocated without overflow.
    let file = SceneFile::from_ron_str(
        "(format_version: 1, entities: [(id: 9007199254740992, name: \"last\")])",
        "edge.lantern.ron",
    )
    .unwrap();
    let mut scene = file.to_scene_at(Path::new("."));
    let ids: Vec<u64> =
        scene.world.query::<&lantern::scene::components::EntityId>().iter(&scene.world).map(|e| e.0).collect();
    assert!(ids.contains(&9_007_199_254_740_992), "{ids:?}");
}

/// In the child process of the test below: a save of 512 MiB, slow enough to be killed halfway.
const SLOW_SAVE: &str = "LANTERN_TEST_SLOW_SAVE";

#[test]
fn a_save_killed_halfway_leaves_the_previous_file() {
    if let Some(path) = std::env::var_os(SLOW_SAVE) {
        let big = vec![b'x'; 512 << 20];
        lantern::atomic_write::write_atomic(Path::new(&path), &big).unwrap();
        return;
    }
    let dir = crate::common::Scratch::new("killed-save");
    let path = dir.join("scene.lantern.ron");
    lantern::atomic_write::write_atomic(&path, lantern::DEFAULT_SCENE_RON.as_bytes()).unwrap();

    // This test again, by its full name in the test binary (`hostile::...`), in a child process.
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    let name = format!("{module}::a_save_killed_halfway_leaves_the_previous_file");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([name.as_str(), "--exact", "--nocapture"])
        .env(SLOW_SAVE, &path)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once the new data is on its way to disk.
    let started = std::time::Instant::now();
    let writing = || {
        std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().contains(".tmp-") && e.metadata().is_ok_and(|m| m.len() > 1 << 20))
    };
    while !writing() {
        assert!(started.elapsed().as_secs() < 60, "the child never started writing");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed before it finished");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), lantern::DEFAULT_SCENE_RON, "the previous file is intact");
    SceneFile::from_ron_str(&std::fs::read_to_string(&path).unwrap(), "after").unwrap();
}

/// Inputs the fuzz targets crashed on, kept as files (`tests/fuzz-regressions/`): each loads
/// or fails with an error naming it, and never panics.
#[test]
fn fuzz_regressions_are_errors_not_crashes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let result = if name.ends_with(".lantern.ron") {
            SceneFile::from_ron_str(&String::from_utf8_lossy(&bytes), &name).map(|_| ()).map_err(|e| e.to_string())
        } else {
            load_model_bytes(Path::new(&name), &bytes, &ImportOptions::default()).map(|_| ()).map_err(|e| e.to_string())
        };
        if let Err(message) = result {
            assert!(message.starts_with(&name), "{message}");
        }
        checked += 1;
    }
    assert!(checked >= 1);
}

/// Indices tobj reads wrong without an error of its own (its arithmetic wraps, or 0 counts as
/// no index) are refused by line: from memory and from a file, small and large, wherever the
/// line is.
#[test]
fn indices_tobj_would_misread_are_refused_by_line() {
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    let cases = [
        ("f -3/-5 -2/-1 -1/-1\n", "texture coordinate -5"),
        ("f 1//1 2//-2 3//1\n", "normal -2"),
        ("f 1/0 2/1 3/1\n", "texture coordinate 0"),
        ("f 1//1 2//1 3//6148914691236517207\n", "normal 6148914691236517207"),
    ];
    let dir = crate::common::Scratch::new("misread");
    for (face, named) in cases {
        // Alone; before another group (tobj builds a mesh at each group); after 2 MiB of
        // vertices (read from a file in blocks).
        let padding = "v 0 0 0\n".repeat(2 << 18);
        for (prefix, after) in [("", ""), ("", "g next\nf 1 2 3\n"), (padding.as_str(), "")] {
            let text = format!("{prefix}{head}{face}{after}");
            let line = prefix.lines().count() + 6;
            let file = dir.join("misread.obj");
            std::fs::write(&file, &text).unwrap();
            for message in [
                load_model_bytes(&file, text.as_bytes(), &ImportOptions::default()).unwrap_err().to_string(),
                lantern::import::load_model(&file, &ImportOptions::default()).unwrap_err().to_string(),
            ] {
                assert!(message.contains(&format!("misread.obj:{line}:")), "{face:?}: {message}");
                assert!(message.contains(named), "{face:?}: {message}");
            }
        }
    }
    // Relative indices that stay inside the file still load, and so do normal indices in a file
    // without normals (tobj skips them).
    for ok in ["v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//0 2//-9 3//1\n"] {
        let model = load_model_bytes(Path::new("ok.obj"), ok.as_bytes(), &ImportOptions::default());
        assert_eq!(model.unwrap().triangle_count(), 1, "{ok:?}");
    }
}

/// A pipe, a folder or a device named as a model is refused at once, without reading from it
/// (opening a pipe waits for a writer, so it is judged before it is opened).
#[cfg(unix)]
#[test]
fn a_model_that_is_not_a_regular_file_is_refused_without_waiting() {
    let dir = crate::common::Scratch::new("not-a-file");
    let pipe = dir.join("pipe.obj");
    assert!(std::process::Command::new("mkfifo").arg(&pipe).status().unwrap().success());
    std::fs::create_dir_all(dir.join("folder.obj")).unwrap();
    for path in [pipe, dir.join("folder.obj"), dir.join("pipe.gltf")] {
        if path.extension().is_some_and(|e| e == "gltf") {
            assert!(std::process::Command::new("mkfifo").arg(&path).status().unwrap().success());
        }
        let (done, finished) = std::sync::mpsc::channel();
        let loading = path.clone();
        std::thread::spawn(move || {
            let _ = done.send(lantern::import::load_model(&loading, &ImportOptions::default()).map(|_| ()));
        });
        let result = finished.recv_timeout(std::time::Duration::from_secs(10));
        let message = result.unwrap_or_else(|_| panic!("{} is still being read", path.display())).unwrap_err();
        assert!(message.to_string().contains("not a regular file"), "{}: {message}", path.display());
    }
}

/// Every kind of reference (a scene's model and texture, an OBJ's `mtllib` and `map_Kd`, a
/// glTF's buffer) through a symbolic link to a file or folder outside is refused unless allowed.
#[cfg(unix)]
#[test]
fn symbolic_links_out_of_the_folder_are_refused_for_every_kind_of_reference() {
    use std::os::unix::fs::symlink;
    let root = crate::common::Scratch::new("links");
    let (outside, inside) = (root.join("outside"), root.join("scene"));
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::create_dir_all(&inside).unwrap();
    let triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
    std::fs::write(outside.join("tri.obj"), format!("{triangle}f 1/1 2/2 3/3\n")).unwrap();
    std::fs::write(outside.join("red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([255, 0, 0, 255])).save(outside.join("tex.png")).unwrap();
    let vertices: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(outside.join("tri.bin"), vertices).unwrap();
    // Links inside the scene's folder: to files, and to the whole outside folder.
    for (link, target) in
        [("linked.obj", "tri.obj"), ("linked.mtl", "red.mtl"), ("linked.png", "tex.png"), ("linked.bin", "tri.bin")]
    {
        symlink(outside.join(target), inside.join(link)).unwrap();
    }
    symlink(&outside, inside.join("sub")).unwrap();
    // A model inside whose own references lead out through the links.
    std::fs::write(inside.join("own.obj"), format!("mtllib linked.mtl\n{triangle}usemtl red\nf 1/1 2/2 3/3\n"))
        .unwrap();
    std::fs::write(inside.join("own.mtl"), "newmtl t\nmap_Kd linked.png\n").unwrap();
    std::fs::write(inside.join("tex.obj"), format!("mtllib own.mtl\n{triangle}usemtl t\nf 1/1 2/2 3/3\n")).unwrap();
    std::fs::write(
        inside.join("own.gltf"),
        gltf_claiming(3).replace(
            "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA",
            "linked.bin",
        ),
    )
    .unwrap();
    let strict = ImportOptions::default();
    let allowed = ImportOptions { allow_outside_paths: true };
    let warnings_of = |file: &str, options: &ImportOptions| {
        lantern::import::load_model(&inside.join(file), options).map(|m| m.warnings.join("\n"))
    };
    for file in ["own.obj", "tex.obj"] {
        let warnings = warnings_of(file, &strict).unwrap();
        assert!(
            warnings.contains("outside the model's folder") && warnings.contains("symbolic link"),
            "{file}: {warnings}"
        );
        assert!(!warnings_of(file, &allowed).unwrap().contains("outside"), "{file}");
    }
    // A glTF image through a link: the texture is left out with a warning.
    let with_image = gltf_claiming(3).replace(
        "\"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 0}}]}]",
        "\"images\": [{\"uri\": \"linked.png\"}], \"textures\": [{\"source\": 0}], \
         \"materials\": [{\"pbrMetallicRoughness\": {\"baseColorTexture\": {\"index\": 0}}}], \
         \"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 0}, \"material\": 0}]}]",
    );
    assert!(with_image.contains("linked.png"));
    std::fs::write(inside.join("image.gltf"), with_image).unwrap();
    let warnings = warnings_of("image.gltf", &strict).unwrap();
    assert!(warnings.contains("linked.png") && warnings.contains("outside the model's folder"), "{warnings}");
    assert!(!warnings_of("image.gltf", &allowed).unwrap().contains("outside"));
    let refused = lantern::import::load_model(&inside.join("own.gltf"), &strict).unwrap_err().to_string();
    assert!(refused.contains("own.gltf") && refused.contains("outside the model's folder"), "{refused}");
    assert!(lantern::import::load_model(&inside.join("own.gltf"), &allowed).is_ok());

    // The scene's own references: a model through a file link and through a folder link, and a
    // texture through a file link.
    let scene = "(format_version: 1, entities: [\
        (id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\
        (id: 2, model: Some((path: \"linked.obj\", first_id: 10))),\
        (id: 3, model: Some((path: \"sub/tri.obj\", first_id: 20))),\
        (id: 4, mesh: Some(Primitive(shape: Cube)), material: Some((diffuse_texture: Some(\"linked.png\"))))])";
    let file = SceneFile::from_ron_str(scene, "links.lantern.ron").unwrap();
    let mut context = lantern::scene::model::LoadContext::new(&inside);
    file.to_scene_with(&mut context);
    let mut refused = context.refused.clone();
    refused.sort();
    assert_eq!(refused, ["linked.obj", "linked.png", "sub/tri.obj"]);
    let mut context = lantern::scene::model::LoadContext::new(&inside);
    context.import = allowed;
    file.to_scene_with(&mut context);
    assert!(context.refused.is_empty() && context.warnings.is_empty(), "{:?}", context.warnings);
}

/// Values finite in f64 but past what the GPU's f32 holds are refused in scene files and model
/// vertices (with their place), and replaced with a warning in materials.
#[test]
fn numbers_past_what_the_gpu_holds_are_refused_or_replaced_with_a_warning() {
    for (field, value) in [("color", "(1e39, 1.0, 1.0)"), ("color", "(1.0, 2e15, 1.0)")] {
        let text = format!(
            "(format_version: 1, entities: [(id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\
             (id: 2, light: Some(Point({field}: {value})))])"
        );
        let message = SceneFile::from_ron_str(&text, "big.lantern.ron").unwrap_err().to_string();
        assert!(message.contains("big.lantern.ron:1:") && message.contains("at most 1e15"), "{message}");
    }
    let triangle = |x: &str| format!("v {x} 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let message = load_model_bytes(Path::new("far.obj"), triangle("1e39").as_bytes(), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("far.obj") && message.contains("vertex 0") && message.contains("1e15"), "{message}");
    let message = load_model_bytes(Path::new("far.obj"), triangle("1e20").as_bytes(), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("position of 100000000000000000000"), "{message}");
    assert!(load_model_bytes(Path::new("near.obj"), triangle("1e7").as_bytes(), &ImportOptions::default()).is_ok());

    let dir = crate::common::Scratch::new("numbers");
    std::fs::write(dir.join("m.mtl"), "newmtl m\nKd 1e39 0 0\nKs nan 0 0\nNs 1e39\n").unwrap();
    std::fs::write(dir.join("m.obj"), format!("mtllib m.mtl\nusemtl m\n{}", triangle("0"))).unwrap();
    let model = lantern::import::load_model(&dir.join("m.obj"), &ImportOptions::default()).unwrap();
    let warnings = model.warnings.join("\n");
    assert!(warnings.contains("\"m\"") && warnings.contains("Kd, Ks, Ns"), "{warnings}");
    let material = model.nodes.iter().find_map(|n| n.mesh.as_ref()).map(|(_, m)| m.clone()).unwrap();
    let default = lantern::scene::components::PhongMaterial::default();
    assert_eq!((material.diffuse, material.shininess), (default.diffuse, default.shininess));
}

/// Parent chains 20,000 deep, in a scene file and in a glTF, load, propagate and report
/// without recursion (no stack overflow) and in time linear in the depth.
#[test]
fn a_parent_chain_twenty_thousand_deep_loads_and_is_reported() {
    const DEPTH: u64 = 20_000;
    let mut text = String::from(
        "(format_version: 1, entities: [(id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1)), translation: (0.0, 0.0, 5.0)),",
    );
    for id in 2..DEPTH + 2 {
        let parent = if id == 2 { String::new() } else { format!("parent: Some({}), ", id - 1) };
        let _ = write!(text, "(id: {id}, {parent}translation: (0.0, 0.0, -0.0001)),");
    }
    let _ = write!(text, "(id: {}, parent: Some({}), mesh: Some(Primitive(shape: Cube)))])", DEPTH + 2, DEPTH + 1);
    let file = SceneFile::from_ron_str(&text, "deep.lantern.ron").unwrap();
    let mut scene = file.to_scene();
    let view =
        lantern::scene::view::SceneView::extract(&mut scene, &lantern::scene::view::ViewOptions::default()).unwrap();
    assert_eq!(view.draws.len(), 1);
    // Each link moves 1e-4 along -z: the cube sits 2 units in front of the origin.
    assert!((view.draws[0].world_from_local.translation.z + DEPTH as f64 * 1e-4).abs() < 1e-9);

    // The same depth as glTF nodes, through `inspect` (the report nests every level).
    let dir = crate::common::Scratch::new("deep");
    let nodes: Vec<String> =
        (0..DEPTH).map(|i| format!("{{\"children\": [{}]}}", i + 1)).chain(["{\"mesh\": 0}".into()]).collect();
    let gltf = gltf_claiming(3).replace("\"nodes\": [{\"mesh\": 0}]", &format!("\"nodes\": [{}]", nodes.join(",")));
    let path = dir.join("deep.gltf");
    std::fs::write(&path, gltf).unwrap();
    for json in [false, true] {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_lantern"));
        command.arg("inspect").arg(&path);
        if json {
            command.arg("--json");
        }
        let out = command.output().unwrap();
        assert!(out.status.success(), "json {json}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stdout).contains("triangles"));
    }
}

/// A sparse accessor without a bufferView is zeros gltf allocates from its declared count:
/// under 1 KB may not ask for gigabytes; a small one is read.
#[test]
fn sparse_accessors_without_a_view_are_bounded_by_what_the_file_holds() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    for name in [
        "gltf-sparse-accessor-without-a-view-declaring-1e8.gltf",
        "gltf-sparse-accessor-without-a-view-declaring-2e32.gltf",
    ] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert!(bytes.len() < 1024);
        let message = load_model_bytes(Path::new(name), &bytes, &ImportOptions::default()).unwrap_err().to_string();
        assert!(message.starts_with(name) && message.contains("no bufferView"), "{message}");
    }
    let name = "gltf-sparse-accessor-without-a-view-small.gltf";
    let model =
        load_model_bytes(Path::new(name), &std::fs::read(dir.join(name)).unwrap(), &ImportOptions::default()).unwrap();
    assert_eq!(model.meshes[0].positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
}

/// An ordinary 8192 x 8192 texture is more than one storage buffer holds on lavapipe: its
/// largest level is left out (with a warning) and the image still matches the reference (the
/// texture is one colour, so the level drawn does not change it). An image too big to read
/// back in one buffer is refused by the GPU renderer with the limit, and `render` draws it with
/// the reference instead.
#[test]
fn textures_and_images_past_the_gpus_buffers_render_instead_of_panicking() {
    use std::sync::Arc;

    use glam::DVec3;
    use lantern::assets::texture::{Sampler, TextureData, TextureLevel, UvTransform};
    use lantern::scene::components::TextureBinding;
    use lantern::scene::mesh_ref::Shape;
    use lantern::scene::{Attenuation, LightKind, Transform};

    let Some(mut gpu) = crate::common::gpu() else { return };
    let side = 8192;
    let level = TextureLevel { width: side, height: side, texels: vec![[200, 120, 40, 255]; (side * side) as usize] };
    let texture = Arc::new(TextureData::from_level(level, "big.png".into()));
    let mut b = crate::common::Builder::new();
    let mut material = crate::common::diffuse(0.8);
    material.diffuse_texture =
        Some(TextureBinding { texture, path: None, sampler: Sampler::default(), uv_transform: UvTransform::default() });
    b.mesh(Shape::Plane, Transform { scale: DVec3::splat(4.0), ..Transform::default() }, material);
    b.light(
        LightKind::Directional,
        DVec3::ONE,
        Attenuation::NONE,
        Transform { rotation: crate::common::facing(DVec3::new(0.2, -1.0, 0.1)), ..Transform::default() },
    );
    b.top_down_camera(5.0, 5.0);
    let view = b.view(true);
    crate::common::assert_gpu_matches_reference(&mut gpu, "big-texture", &view, 64, 64);

    let max_bytes = gpu.context.device.limits().max_buffer_size;
    let side = ((max_bytes / 16) as f64).sqrt() as u32 + 64;
    if side <= gpu.context.device.limits().max_texture_dimension_2d {
        match gpu.render(&view, side, side) {
            Err(lantern::render::RenderError::TooManyPixels { max_bytes: reported, .. }) => {
                assert_eq!(reported, max_bytes);
            }
            other => panic!("expected TooManyPixels, got {:?}", other.map(|i| (i.width, i.height))),
        }
    }
}

/// More objects than one storage binding holds are drawn over pages of the object buffer, each
/// draw binding its page (lavapipe's bindings hold 128 MiB: 262,144 objects a page). The pass
/// here draws as a device whose bindings hold 2 KiB would: 4 objects a page, 512 shadow-map
/// casters a page, and no room for the exact technique's structure. A grid of 600 cubes, each
/// its own colour, on a ground: with pages every object keeps its own data (the paged image is
/// the one-page image, bit for bit, with shadow maps), draw calls split by page, exact shadows
/// past the structure's binding are drawn with maps (the image of maps), and the paged image
/// matches the reference.
#[test]
fn objects_past_one_binding_are_drawn_over_pages() {
    use glam::DVec3;
    use lantern::scene::mesh_ref::Shape;
    use lantern::scene::{Attenuation, LightKind, ShadowSettings, ShadowTechnique, Transform};

    let Some(mut one_page) = crate::common::gpu() else { return };
    let Some(mut paged) = crate::common::gpu() else { return };
    let device = paged.context.device.clone();
    paged.pass_mut().limit_bindings(&device, 2048);
    let mut b = crate::common::Builder::new();
    b.mesh(Shape::Plane, Transform { scale: DVec3::splat(30.0), ..Transform::default() }, crate::common::diffuse(0.5));
    for i in 0..600 {
        let (x, z) = (f64::from(i % 25), f64::from(i / 25));
        let mut material = crate::common::diffuse(0.0);
        material.diffuse =
            DVec3::new(f64::from(i % 7) / 7.0, f64::from(i % 5) / 5.0, f64::from(i % 3) / 3.0) * 0.8 + 0.1;
        let translation = DVec3::new(x - 12.0, 0.3, z - 12.0);
        b.mesh(Shape::Cube, Transform { translation, scale: DVec3::splat(0.5), ..Transform::default() }, material);
    }
    let sun = b.light(
        LightKind::Directional,
        DVec3::splat(0.9),
        Attenuation::NONE,
        Transform { rotation: crate::common::facing(DVec3::new(0.4, -1.0, 0.3)), ..Transform::default() },
    );
    b.shadows_on(sun);
    b.top_down_camera(10.0, 26.0);
    let mut view = b.view(true);
    let (width, height) = (100, 100);
    view.shadows = ShadowSettings { technique: ShadowTechnique::Maps, ..view.shadows };
    let maps = one_page.render(&view, width, height).unwrap();
    let pages = paged.render(&view, width, height).unwrap();
    assert!(maps.pixels == pages.pixels, "the paged image differs from the one-page image");
    let (calls_whole, calls_paged) = (one_page.pass_mut().stats.draw_calls, paged.pass_mut().stats.draw_calls);
    assert!(calls_paged >= 150 && calls_whole < 10, "{calls_paged} paged calls, {calls_whole} on one page");

    view.shadows.technique = ShadowTechnique::Exact;
    let exact = one_page.render(&view, width, height).unwrap();
    assert!(exact.pixels != maps.pixels, "the two techniques differ somewhere");
    let fallback = paged.render(&view, width, height).unwrap();
    assert!(fallback.pixels == maps.pixels, "exact shadows past the binding are drawn with maps");

    for light in &mut view.lights {
        light.shadows = false;
    }
    crate::common::assert_gpu_matches_reference(&mut paged, "paged-objects", &view, width, height);
}

/// Nodes sharing one mesh are counted without being built: past the documented total the file
/// is refused at once, naming the totals (100,001 nodes of a 1000-triangle mesh: 1.00001e8).
#[test]
fn nodes_sharing_a_mesh_cannot_ask_for_more_triangles_than_the_limit() {
    let dir = crate::common::Scratch::new("instances");
    let mut data: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    data.extend((0..3000u32).flat_map(|i| (i % 3).to_le_bytes()));
    std::fs::write(dir.join("mesh.bin"), &data).unwrap();
    let nodes = 100_001;
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}},
        "buffers": [{{"byteLength": {}, "uri": "mesh.bin"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 12000}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
            {{"bufferView": 1, "componentType": 5125, "count": 3000, "type": "SCALAR"}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
        "nodes": [{}], "scenes": [{{"nodes": [{}]}}], "scene": 0}}"#,
        data.len(),
        vec!["{\"mesh\": 0}"; nodes].join(","),
        (0..nodes).map(|i| i.to_string()).collect::<Vec<_>>().join(","),
    );
    let path = dir.join("many.gltf");
    std::fs::write(&path, gltf).unwrap();
    let message = lantern::import::load_model(&path, &ImportOptions::default()).unwrap_err().to_string();
    assert!(
        message.contains("many.gltf: nodes:") && message.contains("100001 nodes draw 100001000 triangles"),
        "{message}"
    );
}

/// Faces of 1 or 2 corners are left out with a warning; a polygon past the ear-clipping limit
/// is cut as a fan, with a warning, in time linear in its corners.
#[test]
fn short_faces_and_huge_polygons_are_reported_not_silent() {
    let short = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 3\nf 1 2 3\n";
    let model = load_model_bytes(Path::new("short.obj"), short.as_bytes(), &ImportOptions::default()).unwrap();
    assert_eq!(model.triangle_count(), 1);
    assert!(
        model.warnings.iter().any(|w| w.contains("short.obj") && w.contains("2 faces with fewer than 3 corners")),
        "{:?}",
        model.warnings
    );

    let corners = 20_000;
    let mut obj = String::new();
    for i in 0..corners {
        let a = std::f64::consts::TAU * f64::from(i) / f64::from(corners);
        let _ = writeln!(obj, "v {} {} 0", a.cos(), a.sin());
    }
    obj.push('f');
    for i in 1..=corners {
        let _ = write!(obj, " {i}");
    }
    obj.push('\n');
    let model = load_model_bytes(Path::new("disk.obj"), obj.as_bytes(), &ImportOptions::default()).unwrap();
    assert_eq!(model.triangle_count(), corners as usize - 2);
    assert!(model.warnings.iter().any(|w| w.contains("more than 10000 corners")), "{:?}", model.warnings);
}

/// A JPEG cut short decodes to grey without a word from the decoder: it is refused by name, and
/// a model using it is drawn without it, with a warning.
#[test]
fn a_truncated_jpeg_is_reported_not_drawn_grey() {
    use lantern::assets::texture::{TextureData, TextureError, is_truncated_jpeg};
    let jpeg = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/gltf/MorphPrimitivesTest/glTF/uv_texture.jpg"),
    )
    .unwrap();
    assert!(!is_truncated_jpeg(&jpeg));
    assert!(TextureData::decode(&jpeg, "whole.jpg".into()).is_ok());
    let cut = &jpeg[..jpeg.len() * 3 / 5];
    assert!(is_truncated_jpeg(cut));
    assert!(matches!(TextureData::decode(cut, "cut.jpg".into()), Err(TextureError::TruncatedJpeg { .. })));

    let dir = crate::common::Scratch::new("jpeg");
    std::fs::write(dir.join("cut.jpg"), cut).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl m\nmap_Kd cut.jpg\n").unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let model = lantern::import::load_model(&dir.join("m.obj"), &ImportOptions::default()).unwrap();
    let warnings = model.warnings.join("\n");
    assert!(
        warnings.contains("cut.jpg") && warnings.contains("cut short") && warnings.contains("drawn without it"),
        "{warnings}"
    );
}

/// No command writes onto a file the run reads (the scene, a model, its material library, a
/// texture), by name, through a symbolic link or a hard link, nor onto a FIFO or a device; the
/// refusal comes before any work and leaves everything as it was.
#[cfg(unix)]
#[test]
fn no_output_replaces_an_input_or_a_device() {
    let dir = crate::common::Scratch::new("output-inputs");
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj");
    for file in ["cornell_box.obj", "cornell_box.mtl"] {
        std::fs::copy(models.join("CornellBox").join(file), dir.join(file)).unwrap();
    }
    std::fs::copy(models.join("Spot/spot_texture.png"), dir.join("texture.png")).unwrap();
    // A scene named like an image, so `render -o` could take it for one.
    let scene = dir.join("scene.png");
    std::fs::write(
        &scene,
        "(format_version: 1, entities: [\
         (id: 1, name: \"Camera\", camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1)), translation: (0.0, 1.0, 6.0)),\
         (id: 2, model: Some((path: \"cornell_box.obj\", first_id: 10))),\
         (id: 3, mesh: Some(Primitive(shape: Cube)), material: Some((diffuse_texture: Some(\"texture.png\")))),\
         (id: 4, light: Some(Point(color: (1.0, 1.0, 1.0))), translation: (0.0, 3.0, 0.0))])",
    )
    .unwrap();
    std::os::unix::fs::symlink(dir.join("texture.png"), dir.join("link.png")).unwrap();
    std::fs::hard_link(dir.join("cornell_box.obj"), dir.join("hard.png")).unwrap();
    std::fs::hard_link(dir.join("cornell_box.mtl"), dir.join("mtl-hard.png")).unwrap();
    std::os::unix::fs::symlink("/dev/null", dir.join("null.png")).unwrap();
    let fifo = dir.join("fifo.png");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let before: Vec<Vec<u8>> = ["scene.png", "cornell_box.obj", "cornell_box.mtl", "texture.png"]
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .into();
    let lantern = || {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_lantern"));
        command.env("XDG_RUNTIME_DIR", std::env::temp_dir()).current_dir(&*dir);
        command
    };
    let targets = ["scene.png", "texture.png", "link.png", "hard.png", "mtl-hard.png", "null.png", "fifo.png"];
    for target in targets {
        for args in [
            vec!["render", "scene.png", "-o", target, "--size", "32x18", "--reference"],
            vec!["render", "scene.png", "-o", target, "--size", "32x18", "--false-colour", "brightest"],
            vec!["export", "scene.png", "-o", &format!("{target}.glb")],
        ] {
            let out = lantern().args(&args).output().unwrap();
            let text = String::from_utf8_lossy(&out.stderr);
            if args[0] == "export" {
                // An export's name ends in .glb: none of these; it must succeed, and not touch them.
                assert!(out.status.success(), "{args:?}: {text}");
                continue;
            }
            assert!(!out.status.success(), "{args:?} was allowed");
            let expected = if target.starts_with("null") || target.starts_with("fifo") {
                "is not a regular file"
            } else {
                "is a file this run reads"
            };
            assert!(text.contains(expected) && text.contains(target), "{args:?}: {text}");
        }
    }
    let after: Vec<Vec<u8>> = ["scene.png", "cornell_box.obj", "cornell_box.mtl", "texture.png"]
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .into();
    assert!(before == after, "every input as it was");
    assert!(std::fs::symlink_metadata(dir.join("null.png")).unwrap().file_type().is_symlink());
    // The render's own output is still written, and written again.
    for _ in 0..2 {
        let out = lantern()
            .args(["render", "scene.png", "-o", "out.png", "--size", "32x18", "--reference"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
}

/// The editor's Save as onto the model its scene draws is refused and the model kept; Save onto
/// the scene's own file is what Save does.
#[test]
fn the_editor_never_saves_a_scene_over_its_model() {
    let dir = crate::common::Scratch::new("save-over-model");
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/Teapot");
    std::fs::copy(models.join("teapot.obj"), dir.join("teapot.obj")).unwrap();
    let scene = dir.join("scene.lantern.ron");
    std::fs::write(
        &scene,
        "(format_version: 1, entities: [(id: 1, model: Some((path: \"teapot.obj\", first_id: 10)))])",
    )
    .unwrap();
    let mut doc = lantern::editor::document::Document::open(&scene).unwrap();
    let model = std::fs::read(dir.join("teapot.obj")).unwrap();
    let error = doc.save(&dir.join("teapot.obj")).unwrap_err().to_string();
    assert!(error.contains("is a file this run reads"), "{error}");
    assert_eq!(std::fs::read(dir.join("teapot.obj")).unwrap(), model);
    doc.save(&scene).unwrap();
    doc.save(&scene).unwrap();
    assert!(std::fs::read_to_string(&scene).unwrap().contains("teapot.obj"));
}

/// One rule for small numbers, as for large ones: a magnitude below 1e-15 is 0 (it would vanish
/// or turn denormal in the GPU's f32 where the reference keeps it), and a field that must be
/// positive must be at least 1e-15; so a scene draws the same on the GPU and in the reference.
#[test]
fn numbers_that_would_vanish_in_f32_are_zero_or_refused() {
    let scene = |camera: &str, extra: &str| {
        format!(
            "(format_version: 1, entities: [(id: 1, camera: Some({camera})),\
             (id: 2, mesh: Some(Primitive(shape: Cube)){extra})])"
        )
    };
    for camera in [
        "Perspective(fov_y_deg: 45.0, near: 1e-300)",
        "Perspective(fov_y_deg: 45.0, near: 1e-46)",
        "Perspective(fov_y_deg: 1e-300, near: 0.1)",
        "Orthographic(height: 1e-40, near: 0.0, far: 10.0)",
    ] {
        let error = SceneFile::from_ron_str(&scene(camera, ""), "small.lantern.ron").unwrap_err().to_string();
        assert!(error.contains("at least 1e-15") && error.contains("small.lantern.ron"), "{camera}: {error}");
    }
    let text = scene(
        "Perspective(fov_y_deg: 45.0, near: 0.1)",
        ", translation: (1e-20, 2.0, -1e-300), scale: (1.0, 1e-300, 1.0), \
         material: Some((diffuse: (0.5, 1e-40, 0.5), shininess: 1e-30))",
    );
    let mut loaded = SceneFile::from_ron_str(&text, "tiny.lantern.ron").unwrap().to_scene();
    let world = &mut loaded.world;
    let (t, m) = world
        .query::<(&lantern::elements::Transform, &lantern::elements::PhongMaterial)>()
        .iter(world)
        .map(|(t, m)| (*t, m.clone()))
        .next()
        .unwrap();
    assert_eq!(t.translation, glam::DVec3::new(0.0, 2.0, 0.0));
    assert_eq!(t.scale, glam::DVec3::new(1.0, 0.0, 1.0));
    assert_eq!((m.diffuse.y, m.shininess), (0.0, 0.0));
    // The same rule in a glTF file's nodes and lights.
    let dir = crate::common::Scratch::new("tiny-gltf");
    let path = dir.join("tiny.gltf");
    std::fs::write(
        &path,
        r#"{"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 1e-40, 1]}]}},
            "scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"translation": [1e-30, 0, 0], "scale": [1, 1, 1e-300],
                       "extensions": {"KHR_lights_punctual": {"light": 0}}}]}"#,
    )
    .unwrap();
    let model = lantern::import::load_model(&path, &ImportOptions::default()).unwrap();
    let node = &model.nodes[0];
    assert_eq!(node.transform.translation.x, 0.0);
    assert_eq!(node.transform.scale.z, 0.0);
    assert_eq!(node.light.unwrap().color.y, 0.0);
}

/// A model whose nodes would take ids past 2^53 is refused on load (a placeholder, with a
/// warning naming the first id that fits), and the scene still saves and reopens.
#[test]
fn a_model_whose_nodes_pass_the_id_limit_is_refused_on_load() {
    let dir = crate::common::Scratch::new("model-id-limit");
    // Two objects: two nodes, ids first_id and first_id + 1.
    let two = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/TwoObjects/two_objects.obj");
    std::fs::copy(&two, dir.join("teapot.obj")).unwrap();
    let max = lantern::scene::file::MAX_ENTITY_ID;
    let text =
        format!("(format_version: 1, entities: [(id: 1, model: Some((path: \"teapot.obj\", first_id: {max})))])");
    let file = SceneFile::from_ron_str(&text, "limit.lantern.ron").unwrap();
    let mut context = lantern::scene::model::LoadContext::new(&*dir);
    let mut scene = file.to_scene_with(&mut context);
    let warnings = scene.warnings().join("\n");
    assert!(
        warnings.contains("past the largest id") && warnings.contains("expected a first_id of at most"),
        "{warnings}"
    );
    let world = &mut scene.world;
    assert!(world.query::<&lantern::scene::EntityId>().iter(world).all(|i| i.0 <= max));
    let saved = SceneFile::from_scene(&mut scene).to_ron_string();
    SceneFile::from_ron_str(&saved, "saved").unwrap();
}

/// A scene file of more entities than a scene holds is refused while it is read (before the
/// entities take memory), and `bench editor` refuses to make one.
#[test]
fn scenes_past_the_entity_limit_are_refused_while_read() {
    use std::fmt::Write as _;
    let most = lantern::scene::file::MAX_SCENE_ENTITIES;
    let mut text = String::from("(format_version: 1, entities: [");
    for id in 1..=most + 1 {
        let _ = write!(text, "(id: {id}),");
    }
    text.push_str("])");
    let error = SceneFile::from_ron_str(&text, "many.lantern.ron").unwrap_err().to_string();
    assert!(error.contains("many.lantern.ron") && error.contains(&format!("more than {most} entities")), "{error}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lantern"))
        .args(["bench", "editor", "--entities", "2000000000"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains(&format!("at most {most} entities")), "{stderr}");
}

/// `--only-light` with a name two lights share is refused, naming both, instead of lighting both.
#[test]
fn only_light_refuses_a_name_two_lights_share() {
    let text = "(format_version: 1, entities: [(id: 1, camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\
        (id: 2, name: \"Lamp\", light: Some(Point(color: (1.0, 1.0, 1.0)))),\
        (id: 3, name: \"Lamp\", light: Some(Point(color: (1.0, 0.0, 0.0)))),\
        (id: 4, name: \"Key\", light: Some(Point(color: (0.0, 1.0, 0.0))))])";
    let mut scene = SceneFile::from_ron_str(text, "shared").unwrap().to_scene();
    let options =
        |name: &str| lantern::scene::view::ViewOptions { only_lights: vec![name.into()], ..Default::default() };
    let error = lantern::scene::view::SceneView::extract(&mut scene, &options("Lamp")).unwrap_err().to_string();
    assert!(error.contains("2 lights are named \"Lamp\" (ids 2, 3)"), "{error}");
    let view = lantern::scene::view::SceneView::extract(&mut scene, &options("Key")).unwrap();
    assert_eq!(view.lights.iter().filter(|l| l.color != glam::DVec3::ZERO).count(), 1);
}

/// A glTF node matrix that shears is drawn by its decomposition with a warning; a matrix that is
/// translation, rotation and scale gets none.
#[test]
fn a_sheared_gltf_matrix_is_said() {
    let dir = crate::common::Scratch::new("shear");
    let file = |matrix: &str| {
        let path = dir.join("m.gltf");
        std::fs::write(
            &path,
            format!(
                r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
                    "nodes": [{{"name": "n", "matrix": {matrix}}}]}}"#
            ),
        )
        .unwrap();
        lantern::import::load_model(&path, &ImportOptions::default()).unwrap().warnings.join("\n")
    };
    let sheared = file("[1, 0, 0, 0,  0.5, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]");
    assert!(sheared.contains("node 0") && sheared.contains("shears"), "{sheared}");
    let trs = file("[0, 2, 0, 0,  -2, 0, 0, 0,  0, 0, 2, 0,  1, 2, 3, 1]");
    assert!(!trs.contains("shears"), "{trs}");
}

/// Images (and buffers) that name one file are read and decoded once, however many there are:
/// every material gets the same decoded texture.
#[test]
fn one_file_named_many_times_is_decoded_once() {
    use base64::Engine as _;
    let dir = crate::common::Scratch::new("decoded-once");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj/Spot/spot_texture.png"),
        dir.join("t.png"),
    )
    .unwrap();
    let floats: [f32; 15] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let data = base64::engine::general_purpose::STANDARD.encode(bytemuck::cast_slice::<f32, u8>(&floats));
    let count = 64;
    let list = |f: &dyn Fn(usize) -> String| (0..count).map(f).collect::<Vec<_>>().join(",");
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
            "buffers": [{buffers}],
            "bufferViews": [{{"buffer": 0, "byteLength": 36}}, {{"buffer": {last}, "byteOffset": 36, "byteLength": 24}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
                          {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}}],
            "images": [{images}], "textures": [{textures}], "materials": [{materials}],
            "meshes": [{{"primitives": [{primitives}]}}]}}"#,
        buffers = list(&|_| format!(r#"{{"byteLength": 60, "uri": "data:application/octet-stream;base64,{data}"}}"#)),
        last = count - 1,
        images = list(&|i| format!(r#"{{"uri": "{}t.png"}}"#, if i % 2 == 0 { "" } else { "./" })),
        textures = list(&|i| format!(r#"{{"source": {i}}}"#)),
        materials = list(&|i| format!(r#"{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": {i}}}}}}}"#)),
        primitives = list(&|i| format!(r#"{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "material": {i}}}"#)),
    );
    let path = dir.join("many.gltf");
    std::fs::write(&path, gltf).unwrap();
    let model = lantern::import::load_model(&path, &ImportOptions::default()).unwrap();
    let textures: Vec<_> = model
        .nodes
        .iter()
        .filter_map(|n| n.mesh.as_ref()?.1.diffuse_texture.as_ref().map(|t| t.texture.clone()))
        .collect();
    assert_eq!(textures.len(), count, "{:?}", model.warnings);
    assert!(textures.iter().all(|t| std::sync::Arc::ptr_eq(t, &textures[0])), "one decode shared by all");
}

/// The worst sum the limits allow: 400 point lights of the largest colour at the attenuation
/// floor on a material of the largest reflectance. Every term is finite in f32, their sum is
/// not; both renderers bound it (`shading::LIGHT_SUM_MAX`, `RADIANCE_MAX`), so every output is
/// finite and the 8-bit pictures agree.
#[test]
fn sums_over_many_bright_lights_stay_finite_everywhere() {
    use std::fmt::Write as _;
    let mut text = String::from(
        "(format_version: 1, entities: [(id: 1, name: \"Camera\", camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1)), \
         translation: (0.0, 0.0, 4.0)),\
         (id: 2, mesh: Some(Primitive(shape: Sphere(segments: 24))), \
         material: Some((ambient: (1e15, 1e15, 1e15), diffuse: (1e15, 1e15, 1e15), specular: (1e15, 1e15, 1e15), shininess: 1.0)))",
    );
    for i in 0..400 {
        let _ = write!(
            text,
            ",(id: {}, light: Some(Point(color: (1e15, 1e15, 1e15), attenuation: (constant: 1e-15, linear: 0.0, quadratic: 0.0))), \
             translation: (0.0, 0.0, 2.0))",
            i + 3
        );
    }
    text.push_str("])");
    let mut scene = SceneFile::from_ron_str(&text, "bright.lantern.ron").unwrap().to_scene();
    let options = lantern::scene::view::ViewOptions { hide_light_meshes: true, ..Default::default() };
    let view = lantern::cli::scene_view(&mut scene, &options).unwrap();
    let (width, height) = (48, 32);
    let reference = lantern::reference::Tracer::new(&view, width, height).render().to_linear_image();
    assert!(reference.pixels.iter().flatten().all(|c| c.is_finite()), "reference: an Inf or NaN");
    let probe = lantern::reference::Tracer::new(&view, width, height).probe(24.5, 16.5);
    if let lantern::reference::Probe::Surface(surface) = probe {
        assert!(surface.total.is_finite() && surface.total.max_element() as f32 <= f32::MAX);
    } else {
        panic!("the probe misses the sphere");
    }
    if let Some(mut gpu) = crate::common::gpu() {
        let image = gpu.render(&view, width, height).unwrap();
        assert!(image.pixels.iter().flatten().all(|c| c.is_finite()), "GPU: an Inf or NaN");
        let (a, b) = (image.to_srgb8(), reference.to_srgb8());
        let worst = a.pixels().zip(b.pixels()).map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap()).max();
        assert!(worst.unwrap() <= 1, "GPU {worst:?} steps from the reference");
    }
}

/// A scene with more objects than the GPU's largest storage buffer binding holds (lavapipe:
/// 128 MiB, 262,144 objects) renders: the GPU's error is caught and reported, and `render`
/// draws it with the reference instead of panicking inside wgpu.
#[test]
fn more_objects_than_a_gpu_buffer_holds_never_panic() {
    use std::fmt::Write as _;
    let dir = crate::common::Scratch::new("many-objects");
    let mut text = String::from(
        "(format_version: 1, entities: [(id: 1, name: \"Camera\", camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1)), \
         translation: (0.0, 0.0, 800.0)), (id: 2, light: Some(Directional(color: (1.0, 1.0, 1.0))))",
    );
    let side = 548;
    for i in 0..300_000 {
        let (x, y) = (i % side - side / 2, i / side - side / 2);
        let _ = write!(
            text,
            ",(id: {}, mesh: Some(Primitive(shape: Plane)), translation: ({x}.0, {y}.0, 0.0), rotation: (0.7071068, 0.0, 0.0, 0.7071068))",
            i + 3
        );
    }
    text.push_str("])");
    let scene = dir.join("many.lantern.ron");
    std::fs::write(&scene, text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lantern"))
        .args(["render", scene.to_str().unwrap(), "-o", dir.join("many.png").to_str().unwrap(), "--size", "32x32"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let image = image::open(dir.join("many.png")).unwrap().into_rgb8();
    assert!(image.pixels().any(|p| p.0 != [0, 0, 0]), "the planes are drawn");
    if stderr.contains("the GPU could not draw it") {
        assert!(stderr.contains("rendering with the f64 reference renderer instead"), "{stderr}");
    }
}

/// A caster scaled to 0 on an axis casts no shadow with shadow maps either, as with exact shadows
/// and in the reference (docs/lighting.md): the maps' picture is the reference's.
#[test]
fn a_caster_scaled_flat_casts_no_shadow_map_shadow() {
    let Some(mut gpu) = crate::common::gpu() else { return };
    let closed = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/closed-form/shadow-cube.lantern.ron");
    let text = std::fs::read_to_string(closed)
        .unwrap()
        .replace(
            "show_light_meshes: false,",
            "show_light_meshes: false, shadows: (technique: Maps, map_size: 1024, pcf: 1),",
        )
        .replace("translation: (0.0, 0.5, 0.0),", "translation: (0.0, 0.5, 0.0), scale: (1.0, 0.0, 1.0),");
    assert!(text.contains("scale: (1.0, 0.0, 1.0)") && text.contains("technique: Maps"));
    let mut scene = SceneFile::from_ron_str(&text, "flat-caster").unwrap().to_scene();
    let view = lantern::cli::scene_view(&mut scene, &lantern::scene::view::ViewOptions::default()).unwrap();
    let (width, height) = (64, 64);
    let reference = lantern::reference::Tracer::new(&view, width, height).render().to_linear_image().to_srgb8();
    let maps = gpu.render(&view, width, height).unwrap().to_srgb8();
    let worst =
        maps.pixels().zip(reference.pixels()).map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap()).max();
    assert!(worst.unwrap() <= 1, "shadow maps {worst:?} steps from the reference: the flat cube casts");
}

/// OBJ normal indices as `docs/import.md` says: past the file's normals an error naming the
/// line; in a file without normals, ignored (the normals generated).
#[test]
fn obj_normal_indices_behave_as_documented() {
    let past = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//5\n";
    let error = load_model_bytes(Path::new("past.obj"), past.as_bytes(), &ImportOptions::default()).unwrap_err();
    let error = error.to_string();
    assert!(error.contains("past.obj:5") && error.contains("refers to normal 5, but the file has 1"), "{error}");
    let none = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n";
    let model = load_model_bytes(Path::new("none.obj"), none.as_bytes(), &ImportOptions::default()).unwrap();
    assert_eq!(model.triangle_count(), 1);
    let normal = model.meshes[0].normals[0];
    assert!((normal[2].abs() - 1.0).abs() < 1e-6, "generated: {normal:?}");
}

/// An MTL of more materials than a library may have is refused before tobj parses it (its
/// materials drawn with the default, with a warning), so memory stays near the file's size.
#[test]
fn a_material_library_past_the_limit_is_refused_before_it_is_parsed() {
    use std::fmt::Write as _;
    let dir = crate::common::Scratch::new("big-mtl");
    let most = lantern::import::MAX_MTL_MATERIALS;
    let mut mtl = String::new();
    for i in 0..=most {
        let _ = writeln!(mtl, "newmtl m{i}\nKd 0.5 0.25 0.125");
    }
    std::fs::write(dir.join("big.mtl"), mtl).unwrap();
    std::fs::write(dir.join("big.obj"), "mtllib big.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m1\nf 1 2 3\n").unwrap();
    let model = lantern::import::load_model(&dir.join("big.obj"), &ImportOptions::default()).unwrap();
    let warnings = model.warnings.join("\n");
    assert!(warnings.contains(&format!("holds {} materials, more than the {most}", most + 1)), "{warnings}");
    assert_eq!(
        model.nodes.iter().find_map(|n| n.mesh.as_ref()).unwrap().1.diffuse,
        lantern::elements::PhongMaterial::default().diffuse
    );
}
