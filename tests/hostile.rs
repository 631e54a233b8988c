//! Hostile input: files that declare far more data than they hold, broken containers and
//! nonsense values get an error naming the file and the place, never a panic, an abort or a
//! runaway allocation. Crashes found by the fuzz targets (`fuzz/`) are kept here too.

#![allow(clippy::unwrap_used, reason = "a test fails loudly by unwrapping, helpers included")]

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
