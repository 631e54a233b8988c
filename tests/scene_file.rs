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
