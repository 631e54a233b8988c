//! Fuzz target: glTF and GLB import from bytes (a binary container when the input starts like
//! one, else JSON).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let name = if data.starts_with(b"glTF") { "fuzz-corpus-missing/fuzz.glb" } else { "fuzz-corpus-missing/fuzz.gltf" };
    let _ =
        lantern::import::load_model_bytes(std::path::Path::new(name), data, &lantern::import::ImportOptions::default());
});
