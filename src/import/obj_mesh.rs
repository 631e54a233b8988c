//! One tobj mesh into a [`MeshData`]: polygons triangulated, positions welded by value, normals
//! generated where the file has none (smooth across a smoothing group, flat under `s off`),
//! vertices split where texture coordinate or normal differ, and the closed-surface test.
//!
//! This runs on every import, so it is built for speed: nothing is hashed per corner, only the
//! few positions that may have a twin are hashed at all, and where every position has one
//! texture coordinate and one normal (most files) tobj's positions and indices become the mesh's
//! as they are, with no vertex splitting; where every texture coordinate has one position (a
//! textured file split only at its seams), its texture-coordinate indices do. One mesh is built
//! on one thread: on the development
//! machine these passes are bound by memory, and two threads sharing them were slower than one
//! (`docs/import.md`); separate meshes are built in parallel.

use std::borrow::Cow;

use glam::{DVec3, Vec3};
use rustc_hash::FxHashMap;

use super::mesh_build::Triangulator;
use crate::assets::mesh::MeshData;
use crate::assets::topology::{closed_surface, weld_positions};

/// Polygons with more corners than this are cut as fans instead of by ear clipping, whose time
/// grows with the square of the corners (100,000 corners took 32 s).
pub const MAX_EAR_CLIPPED_CORNERS: usize = 10_000;

/// Faces that were not cut by ear clipping, by why.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Cuts {
    /// Self-intersecting or degenerate polygons.
    pub fans: usize,
    /// Polygons past [`MAX_EAR_CLIPPED_CORNERS`].
    pub large: usize,
}

/// What building a mesh found wrong in the file.
#[derive(Debug, Default)]
pub struct Findings {
    pub cuts: Cuts,
    /// Face corners whose normal in the file is zero-length or not finite.
    pub bad_normals: usize,
    /// Some faces refer to normals the file does not have (normals were generated).
    pub missing_normals: bool,
    /// How the vertices were made.
    pub vertices: Vertices,
}

/// How a mesh's vertices were made from tobj's arrays.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub enum Vertices {
    /// One per position: tobj's positions and indices as they are.
    PerPosition,
    /// One per texture coordinate: tobj's texture coordinates and their indices as they are.
    PerTextureCoordinate,
    /// One per face corner, where no two corners share one (a normal per face, as modelling
    /// tools write flat-shaded meshes): the triangles' corners are their indices.
    PerCorner,
    /// Split per position, texture coordinate and normal (the general path).
    #[default]
    Split,
}

/// The triangles of a mesh as face-corner indices (into `tobj::Mesh::indices`).
enum Triangles {
    /// Every face is a triangle: triangle `t` is corners `3t..3t + 3`.
    Corners(usize),
    Listed(Vec<[u32; 3]>),
}

impl Triangles {
    fn len(&self) -> usize {
        match self {
            Self::Corners(n) => *n,
            Self::Listed(t) => t.len(),
        }
    }

    #[inline]
    fn get(&self, t: usize) -> [u32; 3] {
        match self {
            Self::Corners(_) => {
                let k = 3 * t as u32;
                [k, k + 1, k + 2]
            }
            Self::Listed(list) => list[t],
        }
    }
}

/// Builds the mesh of `mesh`; `face_groups` gives each face's smoothing group when the file
/// has `s` statements (faces are all smooth otherwise).
pub fn build_mesh(mesh: tobj::Mesh, face_groups: Option<&[u32]>) -> (MeshData, Findings) {
    build_mesh_by(mesh, face_groups, Paths::Fastest)
}

/// The ways [`build_mesh_by`] may build a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Paths {
    /// The fastest that fits the mesh: tobj's arrays as the mesh's where each position (or each
    /// texture coordinate) has one vertex, tobj's indices as the welded triangles, face normals
    /// summed as they are computed.
    Fastest,
    /// Only the general path, for the tests that compare the two: vertices split through a
    /// chain per position, every face normal kept, the welded triangles copied.
    #[cfg(test)]
    General,
}

fn build_mesh_by(mut mesh: tobj::Mesh, face_groups: Option<&[u32]>, paths: Paths) -> (MeshData, Findings) {
    let fastest = paths == Paths::Fastest;
    let mut findings = Findings::default();
    let uv_count = mesh.texcoords.len() / 2;
    let has_file_normals = refers_everywhere(&mesh.normal_indices, mesh.indices.len(), mesh.normals.len() / 3);
    findings.missing_normals = !mesh.normal_indices.is_empty() && !has_file_normals;
    let has_uvs = refers_everywhere(&mesh.texcoord_indices, mesh.indices.len(), uv_count);
    let has_colors = mesh.vertex_color.len() == mesh.positions.len() && !mesh.vertex_color.is_empty();

    let (triangles, triangle_groups, cuts, listed_normals) = triangulate_faces(&mesh, face_groups, !has_file_normals);
    findings.cuts = cuts;
    let position_count = mesh.positions.len() / 3;
    let mut view = MeshView {
        mesh: &mesh,
        triangles: &triangles,
        groups: triangle_groups.as_deref(),
        has_uvs,
        has_file_normals,
        face_normals: Vec::new(),
    };
    // Each triangle's welded positions, once for the closed test and the smooth normals.
    let weld = weld_positions(&mesh.positions);
    let unwelded = weld.iter().enumerate().all(|(p, &w)| w == p as u32);
    let flat_faces = view.has_flat_faces();
    // With more texture coordinates than positions, some position has several.
    let uvs_split_positions = has_uvs && uv_count > position_count;
    // Only the one-vertex-per-position path can use a list of them (as its indices).
    let per_position_possible = fastest && !flat_faces && !uvs_split_positions;
    let welded = view.welded_triangles(&weld, unwelded && fastest, per_position_possible);
    let closed = closed_surface(triangles.len(), |t| view.welded(&welded, t), position_count);

    let single_group = view.groups.is_none_or(|g| g.iter().all(|&x| x == g[0]));
    let smooth = if has_file_normals {
        SmoothNormals::None
    } else {
        view.smooth_normals(listed_normals, flat_faces || !fastest, flat_faces, single_group, &welded)
    };
    let keys = if per_position_possible { view.key_per_position(single_group) } else { None };
    // Where nothing welds, the welded triangles of listed faces are the mesh's indices in the
    // one-vertex-per-position path; the other paths no longer need them, and drop them before
    // they build their vertex arrays (a million triangles' copy is 12 MB).
    let listed_positions = match welded {
        Welded::List(Cow::Owned(list)) if keys.is_some() && unwelded => Some(list),
        _ => None,
    };
    let mut out = if let Some(keys) = keys {
        findings.vertices = Vertices::PerPosition;
        // One vertex per position: tobj's arrays become the mesh's, indices as they are. A
        // position no triangle uses (tobj makes none) has no key, and gets zeros.
        let normals: Vec<[f32; 3]> = (0..position_count)
            .map(|p| match keys.get(p) {
                UNUSED => [0.0; 3],
                key if has_file_normals => view.normal_of_index(key as u32).to_array(),
                key => smooth.normal(weld[p], key as u32).to_array(),
            })
            .collect();
        let uvs: Vec<[f32; 2]> = if has_uvs {
            (0..position_count)
                .map(|p| match keys.get(p) {
                    UNUSED => [0.0; 2],
                    key => view.uv_of_index((key >> 32) as u32),
                })
                .collect()
        } else {
            Vec::new()
        };
        let indices = match (&triangles, listed_positions) {
            (Triangles::Corners(_), _) => std::mem::take(&mut mesh.indices),
            (Triangles::Listed(_), Some(positions)) => bytemuck::allocation::cast_vec(positions),
            (Triangles::Listed(list), None) => list.iter().flatten().map(|&k| mesh.indices[k as usize]).collect(),
        };
        let colors = if has_colors { take_triples(std::mem::take(&mut mesh.vertex_color)) } else { Vec::new() };
        let positions = take_triples(std::mem::take(&mut mesh.positions));
        MeshData { positions, normals, uvs, colors, indices, closed: false }
    } else if fastest && has_file_normals && !flat_faces && view.corners_apart() {
        findings.vertices = Vertices::PerCorner;
        vertex_per_corner(&mut mesh, triangles, has_uvs, has_colors)
    } else if let Some(owners) = (!flat_faces && has_uvs && fastest).then(|| view.position_per_uv()).flatten() {
        findings.vertices = Vertices::PerTextureCoordinate;
        // One vertex per texture coordinate (positions split only at texture seams, as in most
        // textured files): tobj's texture coordinates and their indices become the mesh's.
        let owned = |(p, _): (u32, u32)| p != u32::MAX;
        let positions: Vec<[f32; 3]> =
            owners.iter().map(|&o| if owned(o) { view.position(o.0).to_array() } else { [0.0; 3] }).collect();
        let normals: Vec<[f32; 3]> = owners
            .iter()
            .map(|&(p, key)| match (p, has_file_normals) {
                (u32::MAX, _) => [0.0; 3],
                (_, true) => view.normal_of_index(key).to_array(),
                (p, false) => smooth.normal(weld[p as usize], key).to_array(),
            })
            .collect();
        let colors: Vec<[f32; 3]> = if has_colors {
            let color = |p: u32| [0, 1, 2].map(|c| mesh.vertex_color[3 * p as usize + c]);
            owners.iter().map(|&o| if owned(o) { color(o.0) } else { [0.0; 3] }).collect()
        } else {
            Vec::new()
        };
        let uvs = (0..owners.len() as u32).map(|uv| view.uv_of_index(uv)).collect();
        let indices = match &triangles {
            Triangles::Corners(_) => std::mem::take(&mut mesh.texcoord_indices),
            Triangles::Listed(list) => list.iter().flatten().map(|&k| mesh.texcoord_indices[k as usize]).collect(),
        };
        MeshData { positions, normals, uvs, colors, indices, closed: false }
    } else {
        let (out, bad_normals) = view.split_vertices(&smooth, &weld);
        findings.bad_normals = bad_normals;
        out
    };
    out.closed = closed;
    (out, findings)
}

/// One vertex per face corner, in the corners' order ([`Vertices::PerCorner`]): each corner's
/// position, texture coordinate and normal gathered, nothing looked up. Each of tobj's arrays is
/// freed once gathered (the meshes of a file are built at once, and each holds its own).
fn vertex_per_corner(mesh: &mut tobj::Mesh, triangles: Triangles, has_uvs: bool, has_colors: bool) -> MeshData {
    let corners = mesh.indices.len();
    let corner_positions = std::mem::take(&mut mesh.indices);
    let gather = |flat: Vec<f32>| -> Vec<[f32; 3]> {
        corner_positions.iter().map(|&p| [0, 1, 2].map(|c| flat[3 * p as usize + c])).collect()
    };
    let positions = gather(std::mem::take(&mut mesh.positions));
    let colors = if has_colors { gather(std::mem::take(&mut mesh.vertex_color)) } else { Vec::new() };
    drop(corner_positions);
    let normals: Vec<[f32; 3]> = {
        let (flat, at) = (std::mem::take(&mut mesh.normals), std::mem::take(&mut mesh.normal_indices));
        at.iter().map(|&n| [0, 1, 2].map(|c| flat[3 * n as usize + c])).collect()
    };
    let uvs: Vec<[f32; 2]> = if has_uvs {
        let (flat, at) = (std::mem::take(&mut mesh.texcoords), std::mem::take(&mut mesh.texcoord_indices));
        // Flipped in v, as `MeshView::uv_of_index` does.
        at.iter().map(|&uv| [flat[2 * uv as usize], 1.0 - flat[2 * uv as usize + 1]]).collect()
    } else {
        Vec::new()
    };
    let indices = match triangles {
        Triangles::Corners(_) => (0..corners as u32).collect(),
        Triangles::Listed(list) => bytemuck::allocation::cast_vec(list),
    };
    MeshData { positions, normals, uvs, colors, indices, closed: false }
}

/// Whether `indices` give each of `corners` face corners one of `count` elements.
fn refers_everywhere(indices: &[u32], corners: usize, count: usize) -> bool {
    !indices.is_empty() && indices.len() == corners && indices.iter().all(|&i| (i as usize) < count)
}

/// An empty vector with room for `most` elements where the address space allows it (only the
/// pages written take memory), else for `some`.
fn with_room<T>(most: usize, some: usize) -> Vec<T> {
    let mut room = Vec::new();
    if room.try_reserve_exact(most).is_err() {
        room.reserve(some);
    }
    room
}

/// A flat `x y z x y z ...` array as triples, without a copy where its allocation allows.
fn take_triples(mut flat: Vec<f32>) -> Vec<[f32; 3]> {
    // A cast needs a capacity of whole triples; shrinking a large allocation moves no bytes
    // (the allocator remaps it).
    flat.shrink_to_fit();
    bytemuck::allocation::try_cast_vec(flat)
        .unwrap_or_else(|(_, flat)| flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// The key of a position no triangle uses (no real key has both halves all ones: a normal key
/// has its top bit clear).
const UNUSED: u64 = u64::MAX;

/// The key of every position's vertex: the same for all, or one each.
enum PositionKeys {
    Same(u64),
    Each(Vec<u64>),
}

impl PositionKeys {
    fn get(&self, p: usize) -> u64 {
        match self {
            Self::Same(key) => *key,
            Self::Each(keys) => keys[p],
        }
    }
}

/// A tobj mesh with its triangulation, and what it has.
struct MeshView<'a> {
    mesh: &'a tobj::Mesh,
    triangles: &'a Triangles,
    /// Each triangle's smoothing group, `None` when all are smooth (group 1).
    groups: Option<&'a [u32]>,
    has_uvs: bool,
    has_file_normals: bool,
    /// Each triangle's normal, its length twice the triangle's area (empty where the file has
    /// normals).
    face_normals: Vec<Vec3>,
}

impl<'a> MeshView<'a> {
    #[inline]
    fn position(&self, p: u32) -> Vec3 {
        Vec3::from_slice(&self.mesh.positions[3 * p as usize..3 * p as usize + 3])
    }

    #[inline]
    fn positions_of(&self, t: usize) -> [u32; 3] {
        self.triangles.get(t).map(|k| self.mesh.indices[k as usize])
    }

    /// Each triangle's welded positions (`unwelded`: no position welds to another). Where no
    /// position welds and every face is a triangle (most large files), they are tobj's indices as
    /// they are: no pass and no copy (a million triangles' copy was 12 MB of fresh pages, about
    /// 3,000 page faults). Where no position welds and faces were cut, they are read through the
    /// cut triangles, unless a list is `wanted` (the one-vertex-per-position path's indices).
    fn welded_triangles(&self, weld: &[u32], unwelded: bool, wanted: bool) -> Welded<'a> {
        match self.triangles {
            Triangles::Corners(n) if unwelded => {
                Welded::List(Cow::Borrowed(bytemuck::cast_slice(&self.mesh.indices[..3 * n])))
            }
            Triangles::Listed(_) if unwelded && !wanted => Welded::Cut,
            _ => Welded::List(
                (0..self.triangles.len()).map(|t| self.positions_of(t).map(|p| weld[p as usize])).collect(),
            ),
        }
    }

    /// Triangle `t`'s welded positions.
    #[inline]
    fn welded(&self, welded: &Welded, t: usize) -> [u32; 3] {
        match welded {
            Welded::List(list) => list[t],
            Welded::Cut => self.positions_of(t),
        }
    }

    /// The smooth normals where the file has none. Face normals are kept where cutting the faces
    /// made them (`listed`) or where flat faces use them again for their corners (`keep`);
    /// otherwise the sums take each as it is computed (a million triangles' normals were 12 MB
    /// of fresh pages).
    fn smooth_normals(
        &mut self,
        listed: Option<Vec<Vec3>>,
        keep: bool,
        flat_faces: bool,
        single_group: bool,
        welded: &Welded,
    ) -> SmoothNormals {
        self.face_normals = match listed {
            Some(normals) => normals,
            None if keep => (0..self.triangles.len()).map(|t| self.triangle_normal(t)).collect(),
            None => Vec::new(),
        };
        let count = self.mesh.positions.len() / 3;
        let triangles = self.triangles.len();
        let welded = |t| self.welded(welded, t);
        if single_group && !flat_faces {
            SmoothNormals::single(|t| self.face_normal(t), welded, triangles, count)
        } else {
            SmoothNormals::grouped(|t| self.group(t), |t| self.face_normal(t), welded, triangles, count)
        }
    }

    fn group(&self, t: usize) -> u32 {
        self.groups.map_or(1, |g| g[t])
    }

    /// Triangle `t`'s normal, its length twice the triangle's area.
    #[inline]
    fn triangle_normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.positions_of(t).map(|p| self.position(p));
        (b - a).cross(c - a)
    }

    /// Triangle `t`'s normal, from [`MeshView::face_normals`] where it is kept.
    #[inline]
    fn face_normal(&self, t: usize) -> Vec3 {
        self.face_normals.get(t).copied().unwrap_or_else(|| self.triangle_normal(t))
    }

    /// Whether some faces are flat: they have a corner whose normal in the file is unusable, or
    /// (where the file has no normals) they are in smoothing group 0 (`s off`).
    fn has_flat_faces(&self) -> bool {
        if self.has_file_normals {
            (0..self.mesh.indices.len()).any(|k| self.file_normal(k).is_none())
        } else {
            self.groups.is_some_and(|g| g.contains(&0))
        }
    }

    /// The file's normal at face corner `k`, if it is usable (finite and not zero-length).
    fn file_normal(&self, k: usize) -> Option<Vec3> {
        let normal = self.normal_of_index(self.mesh.normal_indices[k]);
        (normal.is_finite() && normal.length_squared() > 0.0).then_some(normal)
    }

    fn normal_of_index(&self, n: u32) -> Vec3 {
        Vec3::from_slice(&self.mesh.normals[3 * n as usize..3 * n as usize + 3])
    }

    /// Texture coordinate `uv` of the file, flipped: OBJ puts v = 0 at the bottom of the
    /// image, Lantern at the top.
    fn uv_of_index(&self, uv: u32) -> [f32; 2] {
        let (u, v) = (self.mesh.texcoords[2 * uv as usize], self.mesh.texcoords[2 * uv as usize + 1]);
        [u, 1.0 - v]
    }

    /// The key telling corner `k` of triangle `t` apart from other corners at its position:
    /// texture coordinate index (high half) and normal key (low half: the file's normal index,
    /// or the smoothing group; flat faces have no key, each corner is its own vertex).
    #[inline]
    fn key(&self, k: usize, t: usize) -> u64 {
        let uv = if self.has_uvs { self.mesh.texcoord_indices[k] } else { u32::MAX };
        let normal = if self.has_file_normals { self.mesh.normal_indices[k] } else { self.group(t) };
        (u64::from(uv) << 32) | u64::from(normal)
    }

    /// Every position's key, where each position has one (so one vertex each); `None` where some
    /// position needs several vertices.
    fn key_per_position(&self, single_group: bool) -> Option<PositionKeys> {
        if !self.has_uvs && !self.has_file_normals && single_group {
            return Some(PositionKeys::Same(self.key(0, 0)));
        }
        let mut keys = vec![UNUSED; self.mesh.positions.len() / 3];
        for t in 0..self.triangles.len() {
            for k in self.triangles.get(t) {
                let key = self.key(k as usize, t);
                let slot = &mut keys[self.mesh.indices[k as usize] as usize];
                if *slot == UNUSED {
                    *slot = key;
                } else if *slot != key {
                    return None;
                }
            }
        }
        Some(PositionKeys::Each(keys))
    }

    /// Each texture coordinate's position and normal key, where each texture coordinate has
    /// one of each (so one vertex per texture coordinate); `None` where one has several. A
    /// texture coordinate no triangle uses has the position `u32::MAX`.
    fn position_per_uv(&self) -> Option<Vec<(u32, u32)>> {
        let mut owners = vec![(u32::MAX, 0); self.mesh.texcoords.len() / 2];
        for t in 0..self.triangles.len() {
            for k in self.triangles.get(t) {
                let k = k as usize;
                let normal = if self.has_file_normals { self.mesh.normal_indices[k] } else { self.group(t) };
                let owner = (self.mesh.indices[k], normal);
                let slot = &mut owners[self.mesh.texcoord_indices[k] as usize];
                if slot.0 == u32::MAX {
                    *slot = owner;
                } else if *slot != owner {
                    return None;
                }
            }
        }
        Some(owners)
    }

    /// Whether no two face corners share a vertex, so that each can be its own: each of the
    /// file's normals belongs to the corners of one face, and those are at different positions
    /// (flat shading as modelling tools write it, a normal per face). Faces of more than 16
    /// corners are not checked (the general path takes them).
    fn corners_apart(&self) -> bool {
        let mesh = self.mesh;
        let mut face_of_normal = vec![u32::MAX; mesh.normals.len() / 3];
        let mut start = 0;
        let face_count = if mesh.face_arities.is_empty() { mesh.indices.len() / 3 } else { mesh.face_arities.len() };
        for face in 0..face_count {
            let arity = mesh.face_arities.get(face).map_or(3, |&a| a as usize);
            if arity > 16 {
                return false;
            }
            let corners = start..start + arity;
            start += arity;
            for k in corners.clone() {
                let owner = &mut face_of_normal[mesh.normal_indices[k] as usize];
                if *owner == u32::MAX {
                    *owner = face as u32;
                } else if *owner != face as u32 {
                    return false;
                }
                if mesh.indices[k + 1..corners.end].contains(&mesh.indices[k]) {
                    return false;
                }
            }
        }
        true
    }

    /// Vertices made per (position, texture coordinate, normal key) through a chain per
    /// position of the variants made so far; returns the mesh and how many corners had an
    /// unusable normal in the file.
    fn split_vertices(&self, smooth: &SmoothNormals, weld: &[u32]) -> (MeshData, usize) {
        let mesh = self.mesh;
        let has_colors = mesh.vertex_color.len() == mesh.positions.len() && !mesh.vertex_color.is_empty();
        // Room for the most vertices there can be, one per triangle corner: pages never written
        // take no memory, and no array grows by copying (growing from a guess raised the peak by
        // a quarter of the arrays, and the copies cost time). Shrunk to what was made at the end.
        let most = 3 * self.triangles.len();
        let guess = mesh.positions.len() / 3 * 5 / 4;
        let mut out = MeshData {
            positions: with_room(most, guess),
            normals: with_room(most, guess),
            uvs: if self.has_uvs { with_room(most, guess) } else { Vec::new() },
            colors: if has_colors { with_room(most, guess) } else { Vec::new() },
            indices: Vec::with_capacity(most),
            closed: false,
        };
        let mut head: Vec<u32> = vec![u32::MAX; mesh.positions.len() / 3];
        let mut variants: Vec<(u64, u32, u32)> = with_room(most, guess); // (key, next, vertex)
        let mut bad_normals = 0usize;
        for t in 0..self.triangles.len() {
            let group = self.group(t);
            let mut tri = [0u32; 3];
            let mut corner_keys = [(u32::MAX, 0u64); 3];
            for (slot, k) in self.triangles.get(t).into_iter().enumerate() {
                let k = k as usize;
                let p = mesh.indices[k];
                // A zero-length or non-finite normal in the file is replaced by the face's normal.
                let file_normal = if self.has_file_normals { self.file_normal(k) } else { None };
                bad_normals += usize::from(self.has_file_normals && file_normal.is_none());
                let flat = file_normal.is_none() && (self.has_file_normals || group == 0);
                let key = if flat {
                    let uv = if self.has_uvs { mesh.texcoord_indices[k] } else { u32::MAX };
                    (u64::from(uv) << 32) | u64::from((1 << 31) | t as u32)
                } else {
                    self.key(k, t)
                };
                // A flat corner's key holds its triangle, so only an earlier corner of the same
                // triangle can share its vertex: it is looked for there, and kept out of the
                // position's chain (a flat band's chains were walked by every corner after).
                let mut at = u32::MAX;
                if flat {
                    if let Some(earlier) = (0..slot).find(|&e| corner_keys[e] == (p, key)) {
                        at = tri[earlier];
                    }
                } else {
                    let mut variant = head[p as usize];
                    while variant != u32::MAX && variants[variant as usize].0 != key {
                        variant = variants[variant as usize].1;
                    }
                    if variant != u32::MAX {
                        at = variants[variant as usize].2;
                    }
                }
                corner_keys[slot] = (p, key);
                if at == u32::MAX {
                    let n = if let Some(n) = file_normal {
                        n
                    } else if flat {
                        self.face_normal(t).normalize_or_zero()
                    } else {
                        smooth.normal(weld[p as usize], group)
                    };
                    at = out.push_vertex(self.position(p), if n.is_finite() { n } else { Vec3::ZERO });
                    if !flat {
                        let next = head[p as usize];
                        head[p as usize] = variants.len() as u32;
                        variants.push((key, next, at));
                    }
                    if self.has_uvs {
                        out.uvs.push(self.uv_of_index(mesh.texcoord_indices[k]));
                    }
                    if has_colors {
                        out.colors.push([0, 1, 2].map(|c| mesh.vertex_color[3 * p as usize + c]));
                    }
                }
                tri[slot] = at;
            }
            out.push_triangle(tri[0], tri[1], tri[2]);
        }
        out.positions.shrink_to_fit();
        out.normals.shrink_to_fit();
        out.uvs.shrink_to_fit();
        out.colors.shrink_to_fit();
        (out, bad_normals)
    }
}

/// Each triangle's welded positions.
enum Welded<'a> {
    /// Listed, or tobj's indices as they are.
    List(Cow<'a, [[u32; 3]]>),
    /// The cut triangles' positions: no position welds.
    Cut,
}

/// Area-weighted sums of face normals per welded position and smoothing group.
enum SmoothNormals {
    /// The file has normals.
    None,
    /// One smoothing group: a sum per welded position.
    Single(Vec<Vec3>),
    /// Several groups: one slot per welded position for the first group seen there, a map for
    /// the rare positions shared by several groups. Group 0 (`s off`) is flat and not summed.
    Grouped { first: Vec<(u32, Vec3)>, more: FxHashMap<(u32, u32), Vec3> },
}

impl SmoothNormals {
    /// Sums of `face_normal(t)` per welded position, over the `triangles` whose welded positions
    /// `welded` gives.
    fn single(
        face_normal: impl Fn(usize) -> Vec3,
        welded: impl Fn(usize) -> [u32; 3],
        triangles: usize,
        count: usize,
    ) -> Self {
        let mut sums = vec![Vec3::ZERO; count];
        for t in 0..triangles {
            let n = face_normal(t);
            for w in welded(t) {
                sums[w as usize] += n;
            }
        }
        Self::Single(sums)
    }

    fn grouped(
        group: impl Fn(usize) -> u32,
        face_normal: impl Fn(usize) -> Vec3,
        welded: impl Fn(usize) -> [u32; 3],
        triangles: usize,
        count: usize,
    ) -> Self {
        let mut first = vec![(u32::MAX, Vec3::ZERO); count];
        let mut more: FxHashMap<(u32, u32), Vec3> = FxHashMap::default();
        for t in 0..triangles {
            let group = group(t);
            if group == 0 {
                continue;
            }
            let n = face_normal(t);
            for w in welded(t) {
                let slot = &mut first[w as usize];
                if slot.0 == u32::MAX || slot.0 == group {
                    *slot = (group, slot.1 + n);
                } else {
                    *more.entry((w, group)).or_insert(Vec3::ZERO) += n;
                }
            }
        }
        Self::Grouped { first, more }
    }

    fn normal(&self, welded: u32, group: u32) -> Vec3 {
        let sum = match self {
            Self::None => Vec3::ZERO,
            Self::Single(sums) => sums[welded as usize],
            Self::Grouped { first, more } => {
                let slot = first[welded as usize];
                if slot.0 == group { slot.1 } else { more.get(&(welded, group)).copied().unwrap_or(Vec3::ZERO) }
            }
        };
        let n = sum.normalize_or_zero();
        if n.is_finite() { n } else { Vec3::ZERO }
    }
}

/// How one face was cut.
enum Cut {
    Clipped,
    Fan,
    LargeFan,
}

/// The faces of `mesh` in triangles, each triangle's smoothing group (`None` when all are
/// smooth), how many faces were not cut by ear clipping, and with `want_normals` each listed
/// triangle's normal as [`MeshView::triangle_normal`] computes it (while its corners are at hand).
fn triangulate_faces(
    mesh: &tobj::Mesh,
    face_groups: Option<&[u32]>,
    want_normals: bool,
) -> (Triangles, Option<Vec<u32>>, Cuts, Option<Vec<Vec3>>) {
    if mesh.face_arities.is_empty() {
        // tobj leaves the arities out when every face is a triangle.
        let triangles = Triangles::Corners(mesh.indices.len() / 3);
        return (triangles, face_groups.map(<[u32]>::to_vec), Cuts::default(), None);
    }
    let position = |i: u32| Vec3::from_slice(&mesh.positions[3 * i as usize..3 * i as usize + 3]);
    let estimate = mesh.indices.len().saturating_sub(2 * mesh.face_arities.len());
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(estimate);
    let mut triangle_groups: Vec<u32> = Vec::with_capacity(if face_groups.is_some() { estimate } else { 0 });
    let mut normals: Vec<Vec3> = Vec::with_capacity(if want_normals { estimate } else { 0 });
    let mut polygon = Polygon::default();
    let mut start = 0usize;
    let mut cuts = Cuts::default();
    for (face, &arity) in mesh.face_arities.iter().enumerate() {
        let arity = arity as usize;
        let first = triangles.len();
        let normals = want_normals.then_some(&mut normals);
        match polygon.triangulate(start, arity, |k| position(mesh.indices[k]), &mut triangles, normals) {
            Cut::Clipped => {}
            Cut::Fan => cuts.fans += 1,
            Cut::LargeFan => cuts.large += 1,
        }
        if let Some(groups) = face_groups {
            triangle_groups.resize(triangle_groups.len() + triangles.len() - first, groups[face]);
        }
        start += arity;
    }
    (Triangles::Listed(triangles), face_groups.map(|_| triangle_groups), cuts, want_normals.then_some(normals))
}

/// Triangulates one face, reusing buffers between faces.
#[derive(Default)]
struct Polygon {
    corners: Vec<DVec3>,
    triangles: Vec<[usize; 3]>,
    triangulator: Triangulator,
}

impl Polygon {
    /// Appends the triangles of the face whose corners are `start..start + arity` (as corner
    /// indices), and their normals to `normals` if given; says how it was cut.
    fn triangulate(
        &mut self,
        start: usize,
        arity: usize,
        position: impl Fn(usize) -> Vec3,
        out: &mut Vec<[u32; 3]>,
        normals: Option<&mut Vec<Vec3>>,
    ) -> Cut {
        let first = out.len();
        if arity == 4 {
            // A quad is cut along the diagonal whose two triangles both face the quad's way; for
            // a concave quad only the diagonal through its reflex corner does. The normals are
            // those of the triangles as listed, `(b - a) x (c - a)` for `[a, b, c]`.
            let [a, b, c, d] = [0, 1, 2, 3].map(|i| position(start + i));
            let normal = (c - a).cross(d - b);
            let (abc, acd) = ((b - a).cross(c - a), (c - a).cross(d - a));
            let corner = |i: usize| (start + i) as u32;
            if abc.dot(normal) > 0.0 && acd.dot(normal) > 0.0 {
                out.extend([[corner(0), corner(1), corner(2)], [corner(0), corner(2), corner(3)]]);
                if let Some(normals) = normals {
                    normals.extend([abc, acd]);
                }
            } else {
                out.extend([[corner(1), corner(2), corner(3)], [corner(1), corner(3), corner(0)]]);
                if let Some(normals) = normals {
                    normals.extend([(c - b).cross(d - b), (d - b).cross(a - b)]);
                }
            }
            return Cut::Clipped;
        }
        let cut = self.triangulate_other(start, arity, &position, out);
        if let Some(normals) = normals {
            normals.extend(out[first..].iter().map(|t| {
                let [a, b, c] = t.map(|k| position(k as usize));
                (b - a).cross(c - a)
            }));
        }
        cut
    }

    /// [`Polygon::triangulate`] for faces other than quads.
    fn triangulate_other(
        &mut self,
        start: usize,
        arity: usize,
        position: impl Fn(usize) -> Vec3,
        out: &mut Vec<[u32; 3]>,
    ) -> Cut {
        let corner = |i: usize| (start + i) as u32;
        match arity {
            // tobj returns no such faces (they are counted while scanning); nothing to draw.
            0..=2 => Cut::Clipped,
            3 => {
                out.push([corner(0), corner(1), corner(2)]);
                Cut::Clipped
            }
            _ if arity > MAX_EAR_CLIPPED_CORNERS => {
                out.extend((1..arity - 1).map(|i| [corner(0), corner(i), corner(i + 1)]));
                Cut::LargeFan
            }
            _ => {
                self.corners.clear();
                self.corners.extend((0..arity).map(|i| position(start + i).as_dvec3()));
                self.triangles.clear();
                let simple = self.triangulator.triangulate(&self.corners, &mut self.triangles);
                out.extend(self.triangles.iter().map(|t| t.map(corner)));
                if simple { Cut::Clipped } else { Cut::Fan }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;
    use std::path::Path;

    use super::*;

    fn parse(text: &str) -> tobj::Mesh {
        let options =
            tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
        let (mut models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| Ok(Default::default())).unwrap();
        models.remove(0).mesh
    }

    /// `mesh` (textured, smooth, one group) built through the general path, vertices split per
    /// position and texture coordinate.
    fn split_smooth(mesh: &tobj::Mesh) -> MeshData {
        let (triangles, groups, _, _) = triangulate_faces(mesh, None, false);
        let mut view = MeshView {
            mesh,
            triangles: &triangles,
            groups: groups.as_deref(),
            has_uvs: true,
            has_file_normals: false,
            face_normals: Vec::new(),
        };
        view.face_normals = (0..triangles.len()).map(|t| view.triangle_normal(t)).collect();
        let weld = weld_positions(&mesh.positions);
        let welded: Vec<[u32; 3]> =
            (0..triangles.len()).map(|t| view.positions_of(t).map(|p| weld[p as usize])).collect();
        let smooth =
            SmoothNormals::single(|t| view.face_normal(t), |t| welded[t], welded.len(), mesh.positions.len() / 3);
        view.split_vertices(&smooth, &weld).0
    }

    #[test]
    fn the_normals_made_while_cutting_faces_are_the_listed_triangles_normals() {
        // Quads cut along either diagonal (a convex one, one concave at each end of the first
        // diagonal), a pentagon and a triangle.
        let text = "v 0 0 0\nv 2 0 0\nv 2 2 0.5\nv 0 2 0\nv 0.8 0.8 0\nv 1.2 1.2 0\nv 3 1 1\n\
                    f 1 2 3 4\nf 1 2 5 4\nf 2 3 4 6\nf 1 2 7 3 4\nf 1 2 3\n";
        let mesh = parse(text);
        let (triangles, _, _, normals) = triangulate_faces(&mesh, None, true);
        let view = MeshView {
            mesh: &mesh,
            triangles: &triangles,
            groups: None,
            has_uvs: false,
            has_file_normals: false,
            face_normals: Vec::new(),
        };
        let Triangles::Listed(list) = &triangles else { panic!("faces other than triangles are listed") };
        assert!(list.contains(&[9, 10, 11]), "the third quad is cut along its second diagonal: {list:?}");
        let normals = normals.expect("asked for");
        assert_eq!(normals.len(), triangles.len());
        let listed: Vec<Vec3> = (0..triangles.len()).map(|t| view.triangle_normal(t)).collect();
        assert_eq!(normals, listed, "bit for bit");
        assert!(triangulate_faces(&mesh, None, false).3.is_none());
    }

    /// Each index's position, normal and texture coordinate, in order.
    fn drawn(m: &MeshData) -> Vec<([f32; 3], [f32; 3], [f32; 2])> {
        m.indices.iter().map(|&i| (m.positions[i as usize], m.normals[i as usize], m.uv(i))).collect()
    }

    #[test]
    fn one_vertex_per_position_draws_what_split_vertices_draw() {
        // A grid of quads with texture coordinates shared per position (so the fast path
        // applies), and the same grid split through the general path.
        let mut text = String::new();
        let n = 12;
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                writeln!(text, "v {x} {y} {}\nvt {x} {y}", (x * 3.0).sin() * 0.2).unwrap();
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i + 1;
                let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
                writeln!(text, "f {a}/{a} {b}/{b} {c}/{c} {d}/{d}").unwrap();
            }
        }
        let mesh = parse(&text);
        let (fast, findings) = build_mesh(mesh.clone(), None);
        assert_eq!(findings.bad_normals, 0);
        assert_eq!(fast.positions.len(), ((n + 1) * (n + 1)) as usize, "one vertex per position");
        assert_eq!(drawn(&fast), drawn(&split_smooth(&mesh)));
        assert!(!fast.closed, "a grid is open");
    }

    #[test]
    fn triangles_without_twins_use_tobj_indices_and_draw_what_split_vertices_draw() {
        // An octahedron of triangles: its welded triangles are tobj's indices as they are (no
        // copy) and its face normals are summed as they are computed. The same octahedron with
        // one position written twice (a twin to weld) takes the copying path. Both are closed,
        // and both draw what the general path, with its kept face normals, draws.
        let corners = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n";
        let faces = [[1, 3, 5], [3, 2, 5], [2, 4, 5], [4, 1, 5], [3, 1, 6], [2, 3, 6], [4, 2, 6], [1, 4, 6]];
        for twin in [false, true] {
            let mut text = corners.to_owned();
            if twin {
                text.push_str("v 1 0 0\n");
            }
            for p in 1..=if twin { 7 } else { 6 } {
                writeln!(text, "vt 0.{p} 0.5").unwrap();
            }
            for (f, face) in faces.iter().enumerate() {
                // With a twin, the last four faces take position 7 for position 1.
                let at = |p: u32| if twin && f >= 4 && p == 1 { 7 } else { p };
                let [a, b, c] = face.map(at);
                writeln!(text, "f {a}/{a} {b}/{b} {c}/{c}").unwrap();
            }
            let mesh = parse(&text);
            assert!(mesh.face_arities.is_empty(), "tobj lists no arities for triangles");
            let weld = weld_positions(&mesh.positions);
            assert_eq!(weld.iter().enumerate().all(|(p, &w)| w == p as u32), !twin);
            let (fast, _) = build_mesh(mesh.clone(), None);
            assert!(fast.closed, "an octahedron is closed (twin {twin})");
            assert_eq!(drawn(&fast), drawn(&split_smooth(&mesh)), "twin {twin}");
            // Smooth: the tip at +z has the mean of its four faces' normals, straight up.
            let tip = fast.positions.iter().position(|&p| p == [0.0, 0.0, 1.0]).unwrap();
            assert!(Vec3::from(fast.normals[tip]).abs_diff_eq(Vec3::Z, 1e-6), "{:?}", fast.normals[tip]);
        }
    }

    /// Each index's position, normal, texture coordinate and colour as bits, in order.
    fn drawn_bits(m: &MeshData) -> Vec<[u32; 11]> {
        m.indices
            .iter()
            .map(|&i| {
                let i = i as usize;
                let color = m.colors.get(i).copied().unwrap_or([0.0; 3]);
                let uv = m.uvs.get(i).copied().unwrap_or([0.0; 2]);
                let mut bits = [0u32; 11];
                for (slot, value) in m.positions[i].iter().chain(&m.normals[i]).chain(&uv).chain(&color).enumerate() {
                    bits[slot] = value.to_bits();
                }
                bits
            })
            .collect()
    }

    /// Builds every mesh of the OBJ `text` (with its smoothing groups, as the import matches them
    /// to tobj's faces) both ways, and asserts they draw the same triangles, bit for bit, and
    /// find the same; returns how the fastest path made each mesh's vertices.
    fn assert_fastest_draws_what_general_draws(file: &Path, text: &str) -> Vec<Vertices> {
        let options =
            tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
        // Materials are loaded where they can be: tobj splits an object where its material changes.
        let folder = file.parent().unwrap();
        let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl| {
            Ok(tobj::load_mtl(folder.join(mtl)).unwrap_or_default())
        })
        .unwrap();
        let name = file.display();
        let scan = super::super::obj_stream::Scan::of(text.as_bytes());
        let mut face_start = 0;
        let mut made = Vec::new();
        for model in models {
            let faces = if model.mesh.face_arities.is_empty() {
                model.mesh.indices.len() / 3
            } else {
                model.mesh.face_arities.len()
            };
            let groups = scan.has_smoothing_groups.then(|| scan.groups(face_start, faces));
            face_start += faces;
            if faces == 0 {
                // The import makes no mesh of a model without faces.
                continue;
            }
            let (fast, fast_findings) = build_mesh(model.mesh.clone(), groups.as_deref());
            let (general, general_findings) = build_mesh_by(model.mesh, groups.as_deref(), Paths::General);
            let what = format!("{name}, {}", model.name);
            assert!(!general.indices.is_empty(), "{what}: draws something");
            assert!(drawn_bits(&fast) == drawn_bits(&general), "{what}: the paths draw different triangles");
            assert_eq!(fast.closed, general.closed, "{what}");
            assert_eq!(
                (fast_findings.cuts, fast_findings.bad_normals, fast_findings.missing_normals),
                (general_findings.cuts, general_findings.bad_normals, general_findings.missing_normals),
                "{what}"
            );
            assert_eq!(general_findings.vertices, Vertices::Split);
            made.push(fast_findings.vertices);
        }
        made
    }

    #[test]
    fn every_kind_of_file_draws_the_same_by_the_fastest_path_as_by_the_general_one() {
        use Vertices::{PerCorner, PerPosition, PerTextureCoordinate, Split};
        // The kinds of file `tools/dcc_obj.py` writes (quads with `v/vt/vn` in several objects,
        // flat and smooth; quads with `v//vn`; n-gons with `v/vt`; triangles with materials; smoothing
        // groups with `s off`), and every OBJ file of the test assets.
        let kinds = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/obj-kinds");
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/obj");
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&kinds).unwrap() {
            files.push(entry.unwrap().path());
        }
        let mut folders = vec![assets];
        while let Some(folder) = folders.pop() {
            for entry in std::fs::read_dir(folder).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    folders.push(path);
                } else {
                    files.push(path);
                }
            }
        }
        files.retain(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")));
        files.sort();
        let mut made_by_kind = Vec::new();
        let mut compared = 0;
        for file in &files {
            let Ok(text) = std::fs::read_to_string(file) else { continue };
            // Files the import refuses (the invalid assets) have no meshes to compare.
            if file.to_string_lossy().contains("Invalid") {
                continue;
            }
            let made = assert_fastest_draws_what_general_draws(file, &text);
            if file.starts_with(&kinds) {
                made_by_kind.push((file.file_stem().unwrap().to_string_lossy().into_owned(), made));
            }
            compared += 1;
        }
        assert!(compared >= 20, "{compared} files compared");
        // Each kind is built the way its shape allows, so the comparison covers every path.
        let made = |kind: &str| made_by_kind.iter().find(|(k, _)| k == kind).map(|(_, m)| m.clone()).unwrap();
        assert_eq!(made("quads-vn"), [PerPosition]);
        assert_eq!(made("quads-vt-vn-smooth"), [PerTextureCoordinate; 4]);
        assert_eq!(made("quads-vt-vn"), [PerCorner; 4], "one normal per face");
        assert_eq!(made("ngons-vt"), [PerTextureCoordinate]);
        assert_eq!(made("smoothing-groups"), [Split], "`s off` faces are flat");
        // `--faces triangles --corners v//vn --normals flat --objects 2`, and n-gons so with `v/vt/vn`.
        assert_eq!(made("triangles-flat"), [PerCorner; 2]);
        assert_eq!(made("ngons-flat"), [PerCorner]);
        assert!(made("triangles-materials").len() >= 4, "a mesh per object and material");
    }

    #[test]
    fn flat_corners_share_a_vertex_only_within_their_triangle() {
        // Two flat (`s off`) quads sharing an edge, a smooth quad beside them sharing another,
        // and a flat triangle with a corner repeated (degenerate): flat corners of different
        // triangles never share (each takes its triangle's normal), the repeated corner's two uses
        // do, and smooth corners share across triangles.
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0 0\nv 3 1 0\n\
                    s off\nf 1 2 3 4\nf 2 5 6 3\nf 1 2 2\ns 1\nf 5 7 8 6\n";
        let mesh = parse(text);
        let groups = [0, 0, 0, 1];
        for paths in [Paths::Fastest, Paths::General] {
            let (built, findings) = build_mesh_by(mesh.clone(), Some(&groups), paths);
            assert_eq!(findings.vertices, Vertices::Split);
            // Triangles 0..4 are the flat quads', 4 the degenerate one's, 5..7 the smooth quad's.
            let corners = |t: usize| &built.indices[3 * t..3 * t + 3];
            let flat: Vec<u32> = (0..4).flat_map(|t| corners(t).to_vec()).collect();
            let mut distinct = flat.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert_eq!(distinct.len(), 12, "each flat triangle has its own 3 vertices: {flat:?}");
            let degenerate = corners(4);
            assert_eq!(degenerate[1], degenerate[2], "a repeated corner of one flat face shares");
            assert!(!flat.contains(&degenerate[0]), "flat faces never share");
            let smooth: Vec<u32> = (5..7).flat_map(|t| corners(t).to_vec()).collect();
            let mut distinct = smooth.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert_eq!(distinct.len(), 4, "the smooth quad's two triangles share their diagonal");
            assert!(smooth.iter().all(|v| !flat.contains(v)), "smooth and flat corners never share");
            assert_eq!(built.positions.len(), 12 + 2 + 4, "{paths:?}");
        }
    }

    #[test]
    fn one_vertex_per_texture_coordinate_draws_what_split_vertices_draw() {
        // Two quads sharing an edge whose positions take other texture coordinates in each (a
        // seam): more texture coordinates than positions, each with one position.
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0.2\nv 0 1 0\nv 2 0 0\nv 2 1 0\n\
                    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0 0\nvt 0 1\nvt 1 0\nvt 1 1\n\
                    f 1/1 2/2 3/3 4/4\nf 2/5 5/7 6/8 3/6\n";
        let mesh = parse(text);
        let (fast, _) = build_mesh(mesh.clone(), None);
        assert_eq!(fast.positions.len(), 8, "one vertex per texture coordinate");
        assert_eq!(drawn(&fast), drawn(&split_smooth(&mesh)));
        // Normals are smooth across the seam: the shared edge's two vertices agree.
        let normal_at = |m: &MeshData, p: [f32; 3]| -> Vec<[f32; 3]> {
            (0..m.positions.len()).filter(|&v| m.positions[v] == p).map(|v| m.normals[v]).collect()
        };
        let at_seam = normal_at(&fast, [1.0, 1.0, 0.2]);
        assert_eq!(at_seam.len(), 2);
        assert_eq!(at_seam[0], at_seam[1]);
    }
}
