//! Export of a scene to other tools' formats: glTF 2.0 with `KHR_lights_punctual`
//! (`docs/export.md`). Reads scene data only; knows nothing of the renderer or the editor.

pub mod files;
pub mod gltf;
pub mod mapping;
