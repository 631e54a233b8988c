//! Triangle meshes on the CPU: the data both the GPU renderer and the reference renderer draw.

use glam::Vec3;

/// An indexed triangle list in the mesh's local frame.
///
/// Positions and normals are f32 because that is what the GPU receives; the reference renderer
/// widens the same values to f64, so both draw exactly the same geometry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    /// One per position; need not be unit length (zero means "no normal").
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, one per position, or empty (all zero). `(0, 0)` is the image's
    /// top-left corner, as in glTF; the OBJ importer flips `v`.
    pub uvs: Vec<[f32; 2]>,
    /// Linear vertex colours multiplying `k_a` and `k_d`, one per position, or empty (all white).
    pub colors: Vec<[f32; 3]>,
    /// Three per triangle, counter-clockwise seen from the front.
    pub indices: Vec<u32>,
    /// The surface encloses a volume, so its back faces are never seen from outside: both
    /// renderers skip them. That keeps a silhouette from showing the far side of the mesh where
    /// the rasteriser's sub-pixel snapping lets it peek past the front. Open meshes are drawn
    /// two-sided.
    pub closed: bool,
}

impl MeshData {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Pushes a vertex and returns its index.
    pub fn push_vertex(&mut self, position: Vec3, normal: Vec3) -> u32 {
        let index = self.positions.len() as u32;
        self.positions.push(position.to_array());
        self.normals.push(normal.to_array());
        index
    }

    pub fn push_triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// The same surface with one vertex per triangle corner and the face normal on each.
    pub fn to_flat(&self) -> Self {
        let mut flat = Self { closed: self.closed, ..Self::default() };
        let has_uvs = !self.uvs.is_empty();
        let has_colors = !self.colors.is_empty();
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(self.positions[tri[k] as usize]));
            let normal = (b - a).cross(c - a).normalize_or_zero();
            let ia = flat.push_vertex(a, normal);
            let ib = flat.push_vertex(b, normal);
            let ic = flat.push_vertex(c, normal);
            for &k in tri {
                if has_uvs {
                    flat.uvs.push(self.uv(k));
                }
                if has_colors {
                    flat.colors.push(self.color(k));
                }
            }
            flat.push_triangle(ia, ib, ic);
        }
        flat
    }

    /// Applies `f` to every position and `g` to every normal.
    pub fn map(mut self, f: impl Fn(Vec3) -> Vec3, g: impl Fn(Vec3) -> Vec3) -> Self {
        for p in &mut self.positions {
            *p = f(Vec3::from(*p)).to_array();
        }
        for n in &mut self.normals {
            *n = g(Vec3::from(*n)).to_array();
        }
        self
    }

    /// Smallest box holding every vertex, `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut iter = self.positions.iter().map(|p| Vec3::from(*p));
        let first = iter.next()?;
        Some(iter.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Whether some triangle uses each vertex.
    pub fn used_vertices(&self) -> Vec<bool> {
        let mut used = vec![false; self.positions.len()];
        for &i in &self.indices {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
        used
    }

    /// Texture coordinate of vertex `i` (zero when the mesh has none).
    pub fn uv(&self, i: u32) -> [f32; 2] {
        self.uvs.get(i as usize).copied().unwrap_or([0.0; 2])
    }

    /// Vertex colour of vertex `i` (white when the mesh has none).
    pub fn color(&self, i: u32) -> [f32; 3] {
        self.colors.get(i as usize).copied().unwrap_or([1.0; 3])
    }

    /// Whether the triangles enclose a volume: every edge, with vertices welded by exact
    /// position, is used exactly once in each direction. Only then may back faces be culled.
    pub fn is_closed_surface(&self) -> bool {
        let weld = super::topology::weld_positions(bytemuck::cast_slice(&self.positions));
        let corner = |k: usize| self.indices.get(k).and_then(|&i| weld.get(i as usize)).copied().unwrap_or(u32::MAX);
        let welded = |t: usize| [corner(3 * t), corner(3 * t + 1), corner(3 * t + 2)];
        let used = self.indices.iter().all(|&i| (i as usize) < self.positions.len());
        used && super::topology::closed_surface(self.indices.len() / 3, welded, self.positions.len())
    }
}
