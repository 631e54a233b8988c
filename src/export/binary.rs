//! The binary buffer of an export, laid out before a byte of it exists: a list of parts that
//! point into the scene's meshes and images, written straight to the file when the file is
//! written. An export so holds no copy of the meshes (only one mesh's unit normals at a time),
//! and a `.glb`'s JSON, which names every part's offset, comes first without a second pass.

use std::io::{self, Write};
use std::sync::Arc;

use glam::Vec3;

use crate::assets::mesh::MeshData;

/// One part of the buffer.
#[derive(Clone, Debug)]
pub enum Part {
    Positions(Arc<MeshData>),
    /// The mesh's normals made unit length (see [`unit_normals`]), computed as they are written.
    UnitNormals(Arc<MeshData>),
    Uvs(Arc<MeshData>),
    Colors(Arc<MeshData>),
    Indices(Arc<MeshData>),
    Bytes(Arc<[u8]>),
}

impl Part {
    /// Its length in bytes (before the padding to 4 that follows it).
    pub fn len(&self) -> u64 {
        let len = match self {
            Self::Positions(mesh) | Self::UnitNormals(mesh) => mesh.positions.len() * 12,
            Self::Uvs(mesh) => mesh.uvs.len() * 8,
            Self::Colors(mesh) => mesh.colors.len() * 12,
            Self::Indices(mesh) => mesh.indices.len() * 4,
            Self::Bytes(bytes) => bytes.len(),
        };
        len as u64
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn write(&self, out: &mut dyn Write) -> io::Result<()> {
        match self {
            Self::Positions(mesh) => out.write_all(bytemuck::cast_slice(&mesh.positions)),
            Self::UnitNormals(mesh) => out.write_all(bytemuck::cast_slice(&unit_normals(mesh))),
            Self::Uvs(mesh) => out.write_all(bytemuck::cast_slice(&mesh.uvs)),
            Self::Colors(mesh) => out.write_all(bytemuck::cast_slice(&mesh.colors)),
            Self::Indices(mesh) => out.write_all(bytemuck::cast_slice(&mesh.indices)),
            Self::Bytes(bytes) => out.write_all(bytes),
        }
    }
}

/// The buffer: its parts in order, each starting on a multiple of 4 bytes.
#[derive(Clone, Debug, Default)]
pub struct Binary {
    parts: Vec<(u64, Part)>,
    len: u64,
}

impl Binary {
    /// Appends `part` (after padding to 4) and returns its offset and length.
    pub fn push(&mut self, part: Part) -> (u64, u64) {
        let offset = self.len.next_multiple_of(4);
        let len = part.len();
        self.parts.push((offset, part));
        self.len = offset + len;
        (offset, len)
    }

    /// The buffer's length, padded to a multiple of 4.
    pub fn len(&self) -> u64 {
        self.len.next_multiple_of(4)
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Writes the buffer, calling `written` with the bytes done after each part.
    pub fn write_to(&self, out: &mut dyn Write, written: &mut dyn FnMut(u64) -> io::Result<()>) -> io::Result<()> {
        let mut at = 0;
        for (offset, part) in &self.parts {
            pad(out, offset - at)?;
            part.write(out)?;
            at = offset + part.len();
            written(at)?;
        }
        pad(out, self.len() - at)
    }

    /// The buffer as bytes (for data URIs and tests).
    pub fn to_vec(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.len() as usize);
        self.write_to(&mut out, &mut |_| Ok(())).expect("writing to memory does not fail");
        out
    }
}

fn pad(out: &mut dyn Write, count: u64) -> io::Result<()> {
    out.write_all(&[0; 4][..count as usize])
}

/// Normals of unit length, as glTF requires; a zero normal ("none") becomes the mean of its
/// triangles' face normals (what Lantern shades such a vertex with), or +Y where it has none.
pub fn unit_normals(mesh: &MeshData) -> Vec<[f32; 3]> {
    let mut normals: Vec<Vec3> = mesh.normals.iter().map(|n| Vec3::from(*n)).collect();
    normals.resize(mesh.positions.len(), Vec3::ZERO);
    let missing: Vec<bool> = normals.iter().map(|n| !(n.length_squared() > 0.0 && n.is_finite())).collect();
    if missing.iter().any(|m| *m) {
        let mut faces = vec![Vec3::ZERO; normals.len()];
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(mesh.positions[t[k] as usize]));
            let face = (b - a).cross(c - a);
            for &i in t {
                faces[i as usize] += face;
            }
        }
        for (i, n) in normals.iter_mut().enumerate() {
            if missing[i] {
                *n = faces[i];
            }
        }
    }
    normals.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Y).to_array()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_start_on_multiples_of_four_and_the_bytes_match_the_layout() {
        let mut binary = Binary::default();
        assert_eq!(binary.push(Part::Bytes(Arc::from(&b"abcde"[..]))), (0, 5));
        let mesh =
            Arc::new(MeshData { positions: vec![[1.0, 2.0, 3.0]], indices: vec![0, 0, 0], ..MeshData::default() });
        assert_eq!(binary.push(Part::Positions(mesh.clone())), (8, 12));
        assert_eq!(binary.push(Part::UnitNormals(mesh.clone())), (20, 12));
        assert_eq!(binary.push(Part::Bytes(Arc::from(&b"x"[..]))), (32, 1));
        assert_eq!(binary.len(), 36);
        let bytes = binary.to_vec();
        assert_eq!(bytes.len(), 36);
        assert_eq!(&bytes[..8], b"abcde\0\0\0");
        assert_eq!(&bytes[8..20], bytemuck::cast_slice::<f32, u8>(&[1.0, 2.0, 3.0]));
        // No normal: the degenerate triangle has no face either, so +Y.
        assert_eq!(&bytes[20..32], bytemuck::cast_slice::<f32, u8>(&[0.0, 1.0, 0.0]));
        assert_eq!(&bytes[32..], b"x\0\0\0");
    }
}
