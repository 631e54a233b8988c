//! Fuzz target: the scene-file loader, from text to entities (models it names are looked up
//! in an empty folder, so they become placeholders).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(file) = lantern::scene::SceneFile::from_ron_str(text, "fuzz.lantern.ron") {
        let mut scene = file.to_scene_at(&std::env::temp_dir().join("lantern-fuzz-empty"));
        let _ = lantern::scene::SceneFile::from_scene(&mut scene).to_ron_string();
    }
});
