//! Mesh data on the CPU, what mesh an entity draws (`mesh_ref`), textures and the built-in
//! primitives; the importers and the scene both build on them.

pub mod library;
pub mod mesh;
pub mod mesh_ref;
pub mod primitives;
pub mod texture;
pub mod topology;
