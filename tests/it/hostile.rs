//! Hostile input: files that declare far more data than they hold, broken containers and
//! nonsense values get an error naming the file and the place, never a panic, an abort or a
//! runaway allocation. Crashes found by the fuzz targets (`fuzz/`) are kept here too.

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
        match load_model_bytes(path, bytes, &ImportOptions::default()) {
            Ok(model) => assert!(model.triangle_count() <= 1),
            Err(e) => assert!(e.to_string().starts_with("nonsense.obj"), "{e}"),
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
    ];
    for text in cases {
        let message = SceneFile::from_ron_str(text, "hostile.lantern.ron").unwrap_err().to_string();
        assert!(message.starts_with("hostile.lantern.ron"), "{text}: {message}");
    }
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
    let dir = std::env::temp_dir().join(format!("lantern-killed-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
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
    let _ = std::fs::remove_dir_all(&dir);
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

#[test]
fn a_relative_index_before_the_start_of_the_file_is_refused_by_line() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf -3/-5 -2/-1 -1/-1\n";
    let message = load_model_bytes(Path::new("relative.obj"), text.as_bytes(), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(message.starts_with("relative.obj:5"), "{message}");
    assert!(message.contains("texture coordinate -5"), "{message}");
    // Relative indices that stay inside the file still load.
    let ok = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
    assert_eq!(
        load_model_bytes(Path::new("ok.obj"), ok.as_bytes(), &ImportOptions::default()).unwrap().triangle_count(),
        1
    );
}
