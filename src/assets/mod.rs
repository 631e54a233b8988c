//! Mesh data on the CPU and the built-in primitives; the importers join them here.

pub mod mesh;
pub mod primitives;
pub mod texture;
pub mod topology;
