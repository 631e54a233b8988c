//! Export of a scene to other tools' formats: glTF 2.0 with `KHR_lights_punctual`
//! (`docs/export.md`), and how far a glTF reader's picture will be from Lantern's (by the f64
//! reference). Reads scene data only; knows nothing of the GPU renderer or the editor.

pub mod binary;
pub mod files;
pub mod gltf;
pub mod images;
pub mod mapping;
pub mod report;
