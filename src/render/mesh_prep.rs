//! A mesh's upload prepared ahead, on any thread (an import's worker): its interleaved vertices,
//! its coarse version's indices and its shadow BVH, the CPU work the first frame that draws a new
//! mesh did on the UI thread (for a million triangles about 0.9 s on the development machine).
//! The renderer takes them on that frame instead of computing them, and builds the same buffers.

use std::sync::{Arc, Weak};

use super::gpu_data::GpuVertex;
use super::shadow::MeshBvh;
use crate::assets::mesh::MeshData;

/// Meshes with fewer triangles than this are not worth preparing ahead: their upload is quick.
pub const PREPARE_ABOVE_TRIANGLES: usize = 20_000;

/// What uploading one mesh needs computed, made from the mesh it is for.
pub struct PreparedMesh {
    /// The mesh these were made from (a weak link: a prepared mesh keeps nothing alive).
    source: Weak<MeshData>,
    vertices: Option<Vec<GpuVertex>>,
    coarse: Coarse,
    shadow_bvh: Option<MeshBvh>,
}

/// A mesh's coarse version as prepared.
#[derive(Debug, Default, PartialEq, Eq)]
pub(crate) enum Coarse {
    /// Not asked for, or taken.
    #[default]
    NotMade,
    /// Made: its indices, or `None` where the mesh gets no coarse version.
    Made(Option<Vec<u32>>),
}

/// Which parts to prepare beside the vertices: those the renderer will ask for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Parts {
    /// The coarse version (the viewport makes them, for previews).
    pub coarse: bool,
    /// The exact shadows' BVH (where the scene's shadows are exact).
    pub shadow_bvh: bool,
}

impl PreparedMesh {
    /// Computes what the renderer's first upload of `mesh` needs: the vertices and `parts`
    /// (the BVH, most of the work, beside the rest).
    pub fn new(mesh: &Arc<MeshData>, parts: Parts) -> Self {
        let ((vertices, coarse), shadow_bvh) = rayon::join(
            || {
                let coarse =
                    if parts.coarse { Coarse::Made(super::coarse::coarse_indices(mesh)) } else { Coarse::NotMade };
                (gpu_vertices(mesh), coarse)
            },
            || parts.shadow_bvh.then(|| super::shadow::mesh_bvh(mesh)),
        );
        Self { source: Arc::downgrade(mesh), vertices: Some(vertices), coarse, shadow_bvh }
    }

    fn is_for(&self, mesh: &Arc<MeshData>) -> bool {
        std::ptr::eq(self.source.as_ptr(), Arc::as_ptr(mesh)) && self.source.strong_count() > 0
    }

    fn is_used_up(&self) -> bool {
        self.source.strong_count() == 0
            || (self.vertices.is_none() && self.coarse == Coarse::NotMade && self.shadow_bvh.is_none())
    }
}

/// The interleaved vertices of `mesh`, as the vertex buffer holds them.
pub(crate) fn gpu_vertices(mesh: &MeshData) -> Vec<GpuVertex> {
    (0..mesh.positions.len() as u32)
        .map(|i| GpuVertex {
            position: mesh.positions[i as usize],
            normal: mesh.normals[i as usize],
            uv: mesh.uv(i),
            color: mesh.color(i),
        })
        .collect()
}

/// Prepared meshes waiting for the frame that uploads them.
#[derive(Default)]
pub struct PreparedMeshes {
    waiting: Vec<PreparedMesh>,
}

impl PreparedMeshes {
    pub fn add(&mut self, prepared: PreparedMesh) {
        self.waiting.retain(|p| !p.is_used_up());
        self.waiting.push(prepared);
    }

    /// How many are waiting.
    pub fn len(&self) -> usize {
        self.waiting.len()
    }

    pub fn is_empty(&self) -> bool {
        self.waiting.is_empty()
    }

    /// Takes `part` of what was prepared for `mesh` (the next call gives the default), and lets
    /// go of preparations used up or whose mesh is gone.
    fn take<T: Default>(&mut self, mesh: &Arc<MeshData>, part: impl FnOnce(&mut PreparedMesh) -> &mut T) -> T {
        let taken = self.waiting.iter_mut().find(|p| p.is_for(mesh)).map(|p| std::mem::take(part(p)));
        self.waiting.retain(|p| !p.is_used_up());
        taken.unwrap_or_default()
    }

    /// The vertices prepared for `mesh`, if any.
    pub(crate) fn take_vertices(&mut self, mesh: &Arc<MeshData>) -> Option<Vec<GpuVertex>> {
        self.take(mesh, |p| &mut p.vertices)
    }

    /// The coarse version prepared for `mesh`, if one was.
    pub(crate) fn take_coarse(&mut self, mesh: &Arc<MeshData>) -> Coarse {
        self.take(mesh, |p| &mut p.coarse)
    }

    /// The shadow BVH prepared for `mesh`, if one was.
    pub(crate) fn take_shadow_bvh(&mut self, mesh: &Arc<MeshData>) -> Option<MeshBvh> {
        self.take(mesh, |p| &mut p.shadow_bvh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::super::coarse::tests::grid;

    #[test]
    fn parts_are_what_the_renderer_computes_and_are_given_once_to_their_own_mesh() {
        let mesh = Arc::new(grid(71)); // 10,082 triangles
        let twin = Arc::new((*mesh).clone());
        let mut waiting = PreparedMeshes::default();
        waiting.add(PreparedMesh::new(&mesh, Parts { coarse: true, shadow_bvh: true }));
        // A mesh with the same contents is another mesh: nothing prepared is given to it.
        assert!(waiting.take_vertices(&twin).is_none());
        let vertices = waiting.take_vertices(&mesh).expect("prepared");
        assert_eq!(bytemuck::cast_slice::<_, u8>(&vertices), bytemuck::cast_slice::<_, u8>(&gpu_vertices(&mesh)));
        assert!(waiting.take_vertices(&mesh).is_none(), "taken once");
        assert_eq!(waiting.take_coarse(&mesh), Coarse::Made(super::super::coarse::coarse_indices(&mesh)));
        assert_eq!(waiting.take_shadow_bvh(&mesh), Some(super::super::shadow::mesh_bvh(&mesh)));
        assert!(waiting.is_empty(), "a used-up preparation is let go");

        // Parts not asked for are not made, and a preparation whose mesh is gone is let go.
        let other = Arc::new(grid(50));
        waiting.add(PreparedMesh::new(&other, Parts::default()));
        assert_eq!(waiting.take_coarse(&other), Coarse::NotMade);
        assert_eq!(waiting.take_shadow_bvh(&other), None);
        assert_eq!(waiting.len(), 1, "its vertices are still waiting");
        drop(other);
        waiting.add(PreparedMesh::new(&mesh, Parts::default()));
        assert_eq!(waiting.len(), 1, "the one for the dropped mesh is gone");
    }
}
