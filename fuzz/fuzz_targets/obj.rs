//! Fuzz target: OBJ import from bytes (files it names are looked up beside `fuzz.obj`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz-corpus-missing/fuzz.obj");
    let _ = lantern::import::load_model_bytes(path, data, &lantern::import::ImportOptions::default());
});
