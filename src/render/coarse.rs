//! Coarse versions of big meshes, for previews whose geometry does not fit the frame budget:
//! the same vertices (the GPU's vertex buffer is shared), fewer triangles, made by
//! meshoptimizer's sloppy simplifier (`meshopt`). Only the viewport makes and draws them, and
//! only while the user drags (`render::budget`); every still picture and every render draws the
//! meshes in full.

use crate::assets::mesh::MeshData;

/// Meshes with more triangles than this get a coarse version (below it, the triangles are not
/// what a frame waits for).
pub const COARSE_ABOVE_TRIANGLES: usize = 4_096;

/// A coarse version has about a sixteenth of the mesh's triangles, within these bounds: a
/// preview is a quarter of the viewport's pixels or fewer, so more would be finer than it shows.
const TARGET_TRIANGLES: std::ops::RangeInclusive<usize> = 256..=16_384;

/// The index list of `mesh`'s coarse version (into `mesh`'s own vertices), or `None` where the
/// mesh is small enough as it is, or where simplifying would not halve it. Indices out of
/// range, a count not a multiple of 3 or positions that are not finite also give `None` (the
/// simplifier must not see them; the loaders refuse such meshes anyway).
pub fn coarse_indices(mesh: &MeshData) -> Option<Vec<u32>> {
    let triangles = mesh.triangle_count();
    let valid = mesh.indices.len().is_multiple_of(3)
        && mesh.indices.iter().all(|&i| (i as usize) < mesh.positions.len())
        && mesh.positions.iter().flatten().all(|c| c.is_finite());
    if triangles <= COARSE_ABOVE_TRIANGLES || !valid {
        return None;
    }
    let target = (triangles / 16).clamp(*TARGET_TRIANGLES.start(), *TARGET_TRIANGLES.end());
    let positions: &[u8] = bytemuck::cast_slice(&mesh.positions);
    let adapter = meshopt::VertexDataAdapter::new(positions, size_of::<[f32; 3]>(), 0).ok()?;
    // The error bound is the whole mesh (1): the triangle count is what the preview needs.
    let indices = meshopt::simplify_sloppy(&mesh.indices, &adapter, target * 3, 1.0, None);
    (!indices.is_empty() && indices.len() * 2 <= mesh.indices.len()).then_some(indices)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A `cells` x `cells` grid of quads in the z = 0 plane, two triangles each.
    pub(in crate::render) fn grid(cells: u32) -> MeshData {
        let side = cells + 1;
        let positions = (0..side * side).map(|i| [(i % side) as f32, (i / side) as f32, 0.0]).collect::<Vec<_>>();
        let mut indices = Vec::new();
        for y in 0..cells {
            for x in 0..cells {
                let a = y * side + x;
                indices.extend([a, a + 1, a + side, a + 1, a + side + 1, a + side]);
            }
        }
        MeshData {
            normals: vec![[0.0, 0.0, 1.0]; positions.len()],
            positions,
            uvs: Vec::new(),
            colors: Vec::new(),
            indices,
            closed: false,
        }
    }

    #[test]
    fn a_big_mesh_gets_a_coarse_version_of_its_own_vertices() {
        let mesh = grid(100); // 20,000 triangles
        let coarse = coarse_indices(&mesh).expect("big enough");
        assert_eq!(coarse.len() % 3, 0);
        let triangles = coarse.len() / 3;
        assert!((256..=2_500).contains(&triangles), "about a sixteenth: {triangles}");
        assert!(coarse.iter().all(|&i| (i as usize) < mesh.positions.len()), "indices into the mesh's vertices");
        // Still facing the same way: every coarse triangle's normal is +z, as the grid's.
        for t in coarse.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| glam::Vec3::from(mesh.positions[t[k] as usize]));
            assert!((b - a).cross(c - a).z >= 0.0, "a triangle flipped: {t:?}");
        }
    }

    #[test]
    fn small_or_broken_meshes_get_none() {
        assert!(coarse_indices(&grid(40)).is_none(), "3,200 triangles: drawn as they are");
        let mut out_of_range = grid(100);
        out_of_range.indices[7] = u32::MAX;
        assert!(coarse_indices(&out_of_range).is_none());
        let mut not_finite = grid(100);
        not_finite.positions[3][1] = f32::NAN;
        assert!(coarse_indices(&not_finite).is_none());
        let mut ragged = grid(100);
        ragged.indices.pop();
        assert!(coarse_indices(&ragged).is_none());
    }
}
