//! Exact shadows on the GPU: the acceleration structure the shader's shadow rays traverse.
//!
//! - A bottom-level BVH per casting mesh, in the mesh's own frame and f32 (its vertices as
//!   stored), built once on the CPU the first time the mesh casts and appended to one buffer.
//! - A top-level BVH over the casting instances, in world space as high and low f32 pairs (the
//!   shader makes them relative to the camera, as it does every position). It is rebuilt only
//!   when a caster was added, removed or changed, and only the runs of it that differ are
//!   written: a static scene uploads 0 bytes, and a moved instance rewrites little more than
//!   its own entry and the nodes above it.
//! - Nothing is built or uploaded while no light has shadows on.
//!
//! Layouts are described in `shaders/phong.wgsl` beside `shadow_blas` and `shadow_tlas`.

use std::collections::HashMap;

use glam::{DMat3, DVec3, Vec3};

use super::culling::world_bounds;
use super::gpu_buffer::MirroredBuffer;
use super::gpu_data::split_f64;
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::scene::view::DrawItem;

/// Four 32-bit words: the unit of both shadow buffers.
pub type Quad = [u32; 4];

/// Most triangles per bottom-level leaf, and instances per top-level leaf.
const MESH_LEAF_SIZE: usize = 4;
const INSTANCE_LEAF_SIZE: usize = 1;

fn quad(v: Vec3, w: u32) -> Quad {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits(), w]
}

/// A BVH node as built, in f64: an interior node's first child follows it and `index` is its
/// second; a leaf holds `count` items from `index` of the build order. On the GPU an interior
/// node's `index` is replaced by its skip link (see [`skip_links`]): traversal needs no stack.
#[derive(Clone, Copy, Debug)]
struct BuildNode {
    min: DVec3,
    max: DVec3,
    index: u32,
    count: u32,
}

/// Builds a BVH over `boxes` by splitting at the centroid median of the longest axis. Boxes
/// more than half as long as their node on that axis (a ground plane under a grid of objects)
/// are split off first, into a subtree of their own: left in a median half they would widen
/// every node on their way down to the node's whole box, and each ray would walk that path as
/// well as its own. At most [`MAX_SPLIT_OFFS`] such splits lie on any path, so boxes nested in
/// ever smaller boxes still build in `O(n log n)`. Returns the nodes depth first and the order
/// of the boxes the leaves' ranges index.
fn build(boxes: &[(DVec3, DVec3)], leaf_size: usize) -> (Vec<BuildNode>, Vec<u32>) {
    const MAX_SPLIT_OFFS: u32 = 4;
    let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
    let mut nodes = Vec::with_capacity(2 * boxes.len() / leaf_size + 1);
    if boxes.is_empty() {
        return (nodes, order);
    }
    // Explicit stack of (range, parent slot to patch with the second child, split-offs left).
    let mut stack: Vec<(usize, usize, Option<usize>, u32)> = vec![(0, boxes.len(), None, MAX_SPLIT_OFFS)];
    while let Some((start, end, patch, split_offs)) = stack.pop() {
        let me = nodes.len();
        if let Some(parent) = patch {
            nodes[parent].index = me as u32;
        }
        let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let (mut cmin, mut cmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &i in &order[start..end] {
            let (lo, hi) = boxes[i as usize];
            min = min.min(lo);
            max = max.max(hi);
            let c = (lo + hi) / 2.0;
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
        nodes.push(BuildNode { min, max, index: start as u32, count: (end - start) as u32 });
        let extent = cmax - cmin;
        // A NaN extent (never from finite boxes) also makes a leaf.
        if end - start <= leaf_size || extent.max_element().is_nan() || extent.max_element() <= 0.0 {
            continue;
        }
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let node_extent = max[axis] - min[axis];
        let is_big = |i: u32| {
            let (lo, hi) = boxes[i as usize];
            hi[axis] - lo[axis] > 0.5 * node_extent
        };
        let big = if split_offs > 0 { order[start..end].iter().filter(|&&i| is_big(i)).count() } else { 0 };
        let split_off = big > 0 && big < end - start;
        let mid = if split_off {
            order[start..end].sort_by_key(|&i| !is_big(i));
            big
        } else {
            (end - start) / 2
        };
        let centre = |i: &u32| {
            let (lo, hi) = boxes[*i as usize];
            f64::midpoint(lo[axis], hi[axis])
        };
        if !split_off {
            order[start..end].select_nth_unstable_by(mid, |a, b| centre(a).total_cmp(&centre(b)));
        }
        nodes[me].count = 0;
        // The first child is built next (it follows its parent); the second patches `index`.
        let left = split_offs - u32::from(split_off);
        stack.push((start + mid, end, Some(me), left));
        stack.push((start, start + mid, None, left));
    }
    (nodes, order)
}

/// For each node, the node that follows its subtree in depth-first order (the node count after
/// the last): where a stackless traversal goes on when it misses the node's box. A leaf's is
/// the next node; an interior node's is its second child's.
fn skip_links(nodes: &[BuildNode]) -> Vec<u32> {
    let mut skip = vec![0u32; nodes.len()];
    for i in (0..nodes.len()).rev() {
        skip[i] = if nodes[i].count > 0 { i as u32 + 1 } else { skip[nodes[i].index as usize] };
    }
    skip
}

/// Widens an f32 box a little so slab tests in f32 never lose a ray that grazes it.
fn padded(min: DVec3, max: DVec3) -> (Vec3, Vec3) {
    let pad = (max - min) * 1e-6 + min.abs().max(max.abs()) * 2e-7;
    ((min - pad).as_vec3(), (max + pad).as_vec3())
}

/// A mesh's bottom-level BVH as the buffer holds it: its nodes (two quads each), then its
/// triangles (three each), in one array (a million triangles' 48 MB are not copied again).
#[derive(Debug, PartialEq, Eq)]
pub struct MeshBvh {
    pub quads: Vec<Quad>,
    /// How many of `quads` are the nodes'.
    pub node_quads: usize,
}

/// Gives the BVH prepared ahead for a mesh, if one was (`render::mesh_prep`).
pub type PreparedBvh<'a> = dyn FnMut(&std::sync::Arc<MeshData>) -> Option<MeshBvh> + 'a;

/// One mesh's bottom-level BVH: its nodes (two quads each) then its triangles (three each).
pub(super) fn mesh_bvh(mesh: &MeshData) -> MeshBvh {
    let corner = |i: u32| Vec3::from(mesh.positions[i as usize]);
    let triangles: Vec<[Vec3; 3]> =
        mesh.indices.chunks_exact(3).map(|t| [corner(t[0]), corner(t[1]), corner(t[2])]).collect();
    let boxes: Vec<(DVec3, DVec3)> =
        triangles.iter().map(|t| (t[0].min(t[1]).min(t[2]).as_dvec3(), t[0].max(t[1]).max(t[2]).as_dvec3())).collect();
    let (nodes, order) = build(&boxes, MESH_LEAF_SIZE);
    let skip = skip_links(&nodes);
    let mut quads = Vec::with_capacity(2 * nodes.len() + 3 * order.len());
    quads.extend(nodes.iter().zip(&skip).flat_map(|(n, &skip)| {
        let (lo, hi) = padded(n.min, n.max);
        [quad(lo, if n.count > 0 { n.index } else { skip }), quad(hi, n.count)]
    }));
    quads.extend(order.iter().flat_map(|&k| triangles[k as usize].map(|v| quad(v, 0))));
    MeshBvh { quads, node_quads: 2 * nodes.len() }
}

/// Where a mesh's BVH lies in the bottom-level buffer, in quads, and its node count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct MeshRange {
    nodes: u32,
    triangles: u32,
    node_count: u32,
}

/// One casting instance: its world bounds and its five quads.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Caster {
    min: DVec3,
    max: DVec3,
    quads: [Quad; 5],
}

/// What the last update did, for the Stats panel and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowStats {
    /// Bytes written to the two shadow buffers by the last update.
    pub bytes_uploaded: u64,
    /// Top-level BVHs built so far.
    pub tlas_builds: u64,
    /// Casting instances in the top-level BVH.
    pub casters: u32,
    /// Bytes the bottom-level BVHs take.
    pub blas_bytes: u64,
}

/// The GPU's copy of every caster's geometry, for shadow rays.
pub struct ShadowScene {
    blas: MirroredBuffer<Quad>,
    meshes: HashMap<MeshKey, MeshRange>,
    /// Instances in top-level order, then the top-level nodes.
    tlas: MirroredBuffer<Quad>,
    casters: Vec<Option<Caster>>,
    /// Some light has shadows on: the structure is kept up to date.
    active: bool,
    /// First quad of the top-level nodes, and their count.
    pub tlas_base: u32,
    pub tlas_nodes: u32,
    /// Meshes too large for one storage binding: they cast no shadow on the GPU.
    pub skipped_meshes: Vec<MeshKey>,
    /// The top-level structure of the last build did not fit one storage binding (the quads it
    /// needed): the pass draws this scene's shadows with maps instead.
    pub too_many_casters: Option<usize>,
    max_quads: usize,
    pub stats: ShadowStats,
}

impl ShadowScene {
    pub fn new(device: &wgpu::Device) -> Self {
        let max_bytes = device.limits().max_storage_buffer_binding_size.min(device.limits().max_buffer_size);
        Self {
            blas: MirroredBuffer::new(device, "shadow::blas", 64),
            meshes: HashMap::new(),
            tlas: MirroredBuffer::new(device, "shadow::tlas", 64),
            casters: Vec::new(),
            active: false,
            tlas_base: 0,
            tlas_nodes: 0,
            skipped_meshes: Vec::new(),
            too_many_casters: None,
            max_quads: max_bytes as usize / size_of::<Quad>(),
            stats: ShadowStats::default(),
        }
    }

    /// Keeps the structure within `max_bytes` a binding (see `PhongPass::limit_bindings`).
    pub(crate) fn limit_binding(&mut self, max_bytes: u64) {
        self.max_quads = self.max_quads.min(max_bytes as usize / size_of::<Quad>());
    }

    /// The buffers the shader binds: bottom level, top level.
    pub fn buffers(&self) -> [&wgpu::Buffer; 2] {
        [self.blas.buffer(), self.tlas.buffer()]
    }

    /// Brings the structure up to date with draw slots `items`, of which `dirty` changed since
    /// the last call; `enabled` says whether any light has shadows on. Returns whether a buffer
    /// was reallocated (the bind group must be made again).
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        items: &[Option<DrawItem>],
        dirty: &[u32],
        (meshes, prepared): (&HashMap<MeshKey, std::sync::Arc<MeshData>>, &mut PreparedBvh<'_>),
        enabled: bool,
    ) -> bool {
        self.stats.bytes_uploaded = 0;
        if !enabled {
            if self.active {
                self.active = false;
                self.casters.clear();
            }
            return false;
        }
        let full = !self.active;
        self.active = true;
        let mut changed = full;
        if self.casters.len() > items.len() {
            changed |= self.casters[items.len()..].iter().any(Option::is_some);
            self.casters.truncate(items.len());
        }
        self.casters.resize(items.len(), None);
        let all: Vec<u32>;
        let work: &[u32] = if full {
            all = (0..items.len() as u32).collect();
            &all
        } else {
            dirty
        };
        let mut rebind = false;
        for &slot in work {
            let Some(item) = items.get(slot as usize) else { continue };
            let caster = match item.as_ref().filter(|d| d.blocks_shadow_rays()) {
                Some(item) => {
                    let (range, grown) = self.mesh_range(device, queue, &item.mesh, (meshes, &mut *prepared));
                    rebind |= grown;
                    range.map(|range| caster(item, range, &meshes[&item.mesh]))
                }
                None => None,
            };
            if self.casters[slot as usize] != caster {
                self.casters[slot as usize] = caster;
                changed = true;
            }
        }
        if changed {
            rebind |= self.rebuild_tlas(device, queue);
        }
        self.stats.blas_bytes = size_of_val(self.blas.contents()) as u64;
        rebind
    }

    /// The mesh's BVH range, building and uploading it on first use; `None` for a mesh too
    /// large to bind. Also says whether the buffer was reallocated.
    fn mesh_range(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        key: &MeshKey,
        (meshes, prepared): (&HashMap<MeshKey, std::sync::Arc<MeshData>>, &mut PreparedBvh<'_>),
    ) -> (Option<MeshRange>, bool) {
        if let Some(&range) = self.meshes.get(key) {
            return (Some(range), false);
        }
        if self.skipped_meshes.contains(key) {
            return (None, false);
        }
        let bvh = prepared(&meshes[key]).unwrap_or_else(|| mesh_bvh(&meshes[key]));
        let start = self.blas.contents().len();
        if start + bvh.quads.len() > self.max_quads {
            tracing::warn!(
                "mesh {key:?} is too large for the GPU's shadow buffer ({} MiB at most): it casts no shadow in \
                 the exact technique",
                (self.max_quads * size_of::<Quad>()) >> 20
            );
            self.skipped_meshes.push(key.clone());
            return (None, false);
        }
        let range = MeshRange {
            nodes: start as u32,
            triangles: (start + bvh.node_quads) as u32,
            node_count: (bvh.node_quads / 2) as u32,
        };
        let (bytes, reallocated) = self.blas.append(device, queue, &bvh.quads);
        self.stats.bytes_uploaded += bytes;
        self.meshes.insert(key.clone(), range);
        (Some(range), reallocated)
    }

    /// Builds the top-level BVH over the casters and writes what differs from the last one.
    fn rebuild_tlas(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> bool {
        let casters: Vec<&Caster> = self.casters.iter().flatten().collect();
        let boxes: Vec<(DVec3, DVec3)> = casters.iter().map(|c| (c.min, c.max)).collect();
        let (nodes, order) = build(&boxes, INSTANCE_LEAF_SIZE);
        let mut quads: Vec<Quad> = Vec::with_capacity(order.len() * 5 + nodes.len() * 4);
        for &k in &order {
            quads.extend(casters[k as usize].quads);
        }
        self.tlas_base = quads.len() as u32;
        self.tlas_nodes = nodes.len() as u32;
        let skip = skip_links(&nodes);
        for (node, &skip) in nodes.iter().zip(&skip) {
            let (lo, hi) = world_box(node.min, node.max);
            let link = if node.count > 0 { node.index } else { skip };
            quads.extend([quad(lo, link), quad(hi, node.count)]);
        }
        if quads.is_empty() {
            quads.push([0; 4]);
        }
        self.stats.tlas_builds += 1;
        self.stats.casters = casters.len() as u32;
        if quads.len() > self.max_quads {
            if self.too_many_casters.is_none() {
                tracing::warn!(
                    "exact shadows: {} casters need {} MiB of top-level structure, past the GPU's {} MiB binding; \
                     drawing the shadows with shadow maps instead",
                    casters.len(),
                    (quads.len() * size_of::<Quad>()) >> 20,
                    (self.max_quads * size_of::<Quad>()) >> 20
                );
            }
            self.too_many_casters = Some(quads.len());
            self.tlas_nodes = 0;
            return false;
        }
        self.too_many_casters = None;
        let (bytes, reallocated) = self.tlas.update(device, queue, &quads);
        self.stats.bytes_uploaded += bytes;
        reallocated
    }
}

/// A top-level box in world f32, widened so it holds every point the shader may compute for a
/// ray inside it: the shader's world position of a ray origin (the camera's high and low parts
/// plus a camera-relative offset) is within an ulp or two of the exact one, so the box grows by
/// 2^-20 of its coordinates' magnitude (eight ulps) and a millionth of its size.
fn world_box(min: DVec3, max: DVec3) -> (Vec3, Vec3) {
    let pad = min.abs().max(max.abs()) * 2f64.powi(-20) + (max - min) * 1e-6;
    ((min - pad).as_vec3(), (max + pad).as_vec3())
}

/// An instance's entry: world bounds, the inverse of its linear part, its translation.
fn caster(item: &DrawItem, range: MeshRange, mesh: &MeshData) -> Caster {
    let (lo, hi) = mesh.bounds().map_or((DVec3::ZERO, DVec3::ZERO), |(lo, hi)| (lo.as_dvec3(), hi.as_dvec3()));
    let (min, max) = world_bounds(&item.world_from_local, lo, hi);
    let inverse: DMat3 = item.world_from_local.matrix3.inverse();
    let (hi, lo) = split_f64(item.world_from_local.translation);
    Caster {
        min,
        max,
        quads: [
            quad(inverse.x_axis.as_vec3(), range.nodes),
            quad(inverse.y_axis.as_vec3(), range.triangles),
            quad(inverse.z_axis.as_vec3(), range.node_count),
            quad(hi, 0),
            quad(lo, 0),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_build_covers_every_box_once_and_stays_shallow() {
        let boxes: Vec<(DVec3, DVec3)> = (0..1000)
            .map(|i| {
                let c = DVec3::new(f64::from(i * 37 % 101), f64::from(i * 11 % 53), f64::from(i % 7));
                (c, c + DVec3::ONE)
            })
            .collect();
        let (nodes, order) = build(&boxes, 2);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..1000).collect::<Vec<u32>>());
        // Walk the tree: every leaf's boxes lie in every ancestor's bounds; depth stays small.
        let mut stack = vec![(0usize, 1usize)];
        let mut seen = 0;
        let mut deepest = 0;
        while let Some((i, depth)) = stack.pop() {
            deepest = deepest.max(depth);
            let n = nodes[i];
            if n.count == 0 {
                for child in [i + 1, n.index as usize] {
                    assert!(nodes[child].min.cmpge(n.min).all() && nodes[child].max.cmple(n.max).all());
                    stack.push((child, depth + 1));
                }
            } else {
                for &k in &order[n.index as usize..(n.index + n.count) as usize] {
                    let (lo, hi) = boxes[k as usize];
                    assert!(lo.cmpge(n.min).all() && hi.cmple(n.max).all());
                    seen += 1;
                }
            }
        }
        assert_eq!(seen, 1000);
        assert!(deepest <= 11, "depth {deepest}");
    }

    #[test]
    fn a_box_spanning_the_others_gets_its_own_leaf_under_the_root() {
        // A ground plane under a 20 x 20 grid of unit boxes: its leaf is the root's first child.
        let mut boxes = vec![(DVec3::new(-1.0, -0.01, -1.0), DVec3::new(41.0, 0.0, 41.0))];
        for i in 0..400 {
            let c = DVec3::new(f64::from(i % 20) * 2.0, 0.0, f64::from(i / 20) * 2.0);
            boxes.push((c, c + DVec3::ONE));
        }
        let (nodes, order) = build(&boxes, 1);
        assert_eq!(nodes[0].count, 0);
        assert_eq!((nodes[1].count, order[nodes[1].index as usize]), (1, 0));
        // The rest are split at medians below the second child: no node there holds the plane.
        let second = nodes[0].index as usize;
        assert!(nodes[second].max.x <= 40.0 && nodes[second].min.x >= 0.0);
    }

    #[test]
    fn boxes_nested_in_ever_smaller_boxes_build_shallow() {
        // Each box half the size of the one before: only a few are split off one by one.
        let boxes: Vec<(DVec3, DVec3)> = (0..2000)
            .map(|i| {
                let half = 0.5f64.powi(i % 60) * (1.0 + f64::from(i) * 1e-3);
                (DVec3::splat(-half), DVec3::splat(half))
            })
            .collect();
        let (nodes, _) = build(&boxes, 1);
        let mut stack = vec![(0usize, 1usize)];
        let mut deepest = 0;
        while let Some((i, depth)) = stack.pop() {
            deepest = deepest.max(depth);
            if nodes[i].count == 0 {
                stack.push((i + 1, depth + 1));
                stack.push((nodes[i].index as usize, depth + 1));
            }
        }
        assert!(deepest <= 12 + 4, "depth {deepest}");
    }
}
