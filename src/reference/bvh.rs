//! A bounding volume hierarchy over world-space f64 triangles, and closest-hit ray queries.

use glam::DVec3;

/// A triangle in world space with its vertex normals (already transformed to world space).
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    pub p0: DVec3,
    pub edge1: DVec3,
    pub edge2: DVec3,
    pub normals: [DVec3; 3],
    /// Index of the draw it came from in the [`crate::scene::view::SceneView`].
    pub draw: u32,
    /// -1 where the draw's transform mirrors (reverses the winding), else 1.
    pub det_sign: f64,
    /// Skip the triangle when seen from behind (it belongs to a closed mesh).
    pub cull_back: bool,
    /// The mesh vertices of its corners, for texture coordinates and colours.
    pub vertices: [u32; 3],
    /// Its smooth patch in the mesh: triangles joined through shared edges (both corners the
    /// same vertices, so the same normals) form one; the normal field is continuous inside a
    /// patch and may jump between two (see [`crate::reference::smooth_patches`]).
    pub patch: u32,
}

impl Triangle {
    fn centroid(&self) -> DVec3 {
        self.p0 + (self.edge1 + self.edge2) / 3.0
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let (p1, p2) = (self.p0 + self.edge1, self.p0 + self.edge2);
        (self.p0.min(p1).min(p2), self.p0.max(p1).max(p2))
    }

    /// Whether the ray along `dir` sees the triangle's outside (its front, winding counted
    /// after the draw's transform).
    pub fn faces(&self, dir: DVec3) -> bool {
        self.edge1.cross(self.edge2).dot(dir) * self.det_sign < 0.0
    }

    /// Barycentrics `(u, v)` where the ray meets the triangle's plane, inside the triangle or
    /// not: how the rasteriser extrapolates attributes to a quad's helper pixels.
    pub fn plane_barycentrics(&self, origin: DVec3, dir: DVec3) -> Option<(f64, f64)> {
        let p = dir.cross(self.edge2);
        let det = self.edge1.dot(p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let s = origin - self.p0;
        Some((s.dot(p) / det, dir.dot(s.cross(self.edge1)) / det))
    }

    /// Möller-Trumbore: `(t, u, v)` with the hit at `p0 + u edge1 + v edge2`. Back faces of
    /// closed meshes are skipped, as the rasteriser culls them.
    fn intersect(&self, origin: DVec3, dir: DVec3) -> Option<(f64, f64, f64)> {
        if self.cull_back && !self.faces(dir) {
            return None;
        }
        let p = dir.cross(self.edge2);
        let det = self.edge1.dot(p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let s = origin - self.p0;
        let u = s.dot(p) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(self.edge1);
        let v = dir.dot(q) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        Some((self.edge2.dot(q) * inv_det, u, v))
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// Leaf: first triangle; interior: index of the second child (the first follows the node).
    index: u32,
    /// Leaf: number of triangles; interior: 0.
    count: u32,
}

/// The closest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub u: f64,
    pub v: f64,
    pub triangle: u32,
}

/// Triangles ordered for traversal, with the tree over them.
pub struct Bvh {
    pub triangles: Vec<Triangle>,
    nodes: Vec<Node>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the tree by splitting at the centroid median of the longest axis.
    pub fn build(mut triangles: Vec<Triangle>) -> Self {
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            build_node(&mut triangles, 0, &mut nodes);
        }
        Self { triangles, nodes }
    }

    /// The nearest hit with `t` in `[t_min, t_max]`.
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv_dir = dir.recip();
        let mut best: Option<Hit> = None;
        let mut far = t_max;
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            if !slab_test(node.min, node.max, origin, inv_dir, t_min, far) {
                continue;
            }
            if node.count > 0 {
                for k in node.index..node.index + node.count {
                    if let Some((t, u, v)) = self.triangles[k as usize].intersect(origin, dir)
                        && t >= t_min
                        && t <= far
                    {
                        far = t;
                        best = Some(Hit { t, u, v, triangle: k });
                    }
                }
            } else {
                stack.push(node.index);
                stack.push(index + 1);
            }
        }
        best
    }
}

impl Bvh {
    /// Whether any triangle meets the ray with `t` in `(t_min, t_max)`, from either side: a
    /// shadow ray's query (back faces block light too).
    pub fn any_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv_dir = dir.recip();
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            if !slab_test(node.min, node.max, origin, inv_dir, t_min, t_max) {
                continue;
            }
            if node.count > 0 {
                let hit = (node.index..node.index + node.count).any(|k| {
                    self.triangles[k as usize].intersect(origin, dir).is_some_and(|(t, _, _)| t > t_min && t < t_max)
                });
                if hit {
                    return true;
                }
            } else {
                stack.push(node.index);
                stack.push(index + 1);
            }
        }
        false
    }

    /// Triangles whose bounds come within `pad(distance)` of the ray, where `distance` bounds
    /// how far from `origin` the box reaches: candidates for what lies near a pixel.
    pub fn near_ray(&self, origin: DVec3, dir: DVec3, pad: impl Fn(f64) -> f64) -> Vec<u32> {
        let mut out = Vec::new();
        if self.nodes.is_empty() {
            return out;
        }
        let inv_dir = dir.recip();
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            let centre = (node.min + node.max) / 2.0;
            let reach = (centre - origin).length() + (node.max - node.min).length() / 2.0;
            let grow = DVec3::splat(pad(reach));
            if !slab_test(node.min - grow, node.max + grow, origin, inv_dir, 0.0, f64::INFINITY) {
                continue;
            }
            if node.count > 0 {
                out.extend(node.index..node.index + node.count);
            } else {
                stack.push(node.index);
                stack.push(index + 1);
            }
        }
        out
    }
}

fn build_node(triangles: &mut [Triangle], first: u32, nodes: &mut Vec<Node>) {
    let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let (mut cmin, mut cmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for tri in triangles.iter() {
        let (lo, hi) = tri.bounds();
        min = min.min(lo);
        max = max.max(hi);
        let c = tri.centroid();
        cmin = cmin.min(c);
        cmax = cmax.max(c);
    }
    let me = nodes.len();
    nodes.push(Node { min, max, index: first, count: triangles.len() as u32 });
    let extent = cmax - cmin;
    if triangles.len() <= LEAF_SIZE || extent.max_element() <= 0.0 {
        return;
    }
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = triangles.len() / 2;
    triangles.select_nth_unstable_by(mid, |a, b| a.centroid()[axis].total_cmp(&b.centroid()[axis]));
    let (left, right) = triangles.split_at_mut(mid);
    build_node(left, first, nodes);
    let second = nodes.len() as u32;
    build_node(right, first + mid as u32, nodes);
    nodes[me].index = second;
    nodes[me].count = 0;
}

fn slab_test(min: DVec3, max: DVec3, origin: DVec3, inv_dir: DVec3, t_min: f64, t_max: f64) -> bool {
    let t0 = (min - origin) * inv_dir;
    let t1 = (max - origin) * inv_dir;
    // NaN (0 * inf on a slab face) must not exclude the box: fall back to the full range.
    let lo = t0.min(t1);
    let hi = t0.max(t1);
    let near = [lo.x, lo.y, lo.z].into_iter().filter(|v| !v.is_nan()).fold(t_min, f64::max);
    let far = [hi.x, hi.y, hi.z].into_iter().filter(|v| !v.is_nan()).fold(t_max, f64::min);
    near <= far
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle(p0: DVec3, p1: DVec3, p2: DVec3, draw: u32) -> Triangle {
        Triangle {
            p0,
            edge1: p1 - p0,
            edge2: p2 - p0,
            normals: [DVec3::Z; 3],
            draw,
            det_sign: 1.0,
            cull_back: false,
            vertices: [0, 1, 2],
            patch: 0,
        }
    }

    #[test]
    fn finds_the_same_closest_hit_as_brute_force() {
        // A stack of unit triangles at z = 0..100 in shuffled order.
        let mut tris: Vec<Triangle> = (0..100)
            .map(|k| {
                let z = f64::from((k * 37) % 100);
                triangle(DVec3::new(-1.0, -1.0, z), DVec3::new(2.0, -1.0, z), DVec3::new(-1.0, 2.0, z), k)
            })
            .collect();
        tris.push(triangle(DVec3::new(5.0, 5.0, 3.5), DVec3::new(6.0, 5.0, 3.5), DVec3::new(5.0, 6.0, 3.5), 999));
        let bvh = Bvh::build(tris.clone());
        let hit = bvh.closest_hit(DVec3::new(0.0, 0.0, -10.0), DVec3::Z, 0.0, f64::INFINITY).unwrap();
        assert_eq!(bvh.triangles[hit.triangle as usize].draw, 0);
        assert!((hit.t - 10.0).abs() < 1e-12);
        let hit = bvh.closest_hit(DVec3::new(5.2, 5.2, 50.0), DVec3::NEG_Z, 0.0, f64::INFINITY).unwrap();
        assert_eq!(bvh.triangles[hit.triangle as usize].draw, 999);
        // t_min skips what is too near: the near plane.
        let hit = bvh.closest_hit(DVec3::new(0.0, 0.0, -10.0), DVec3::Z, 10.5, f64::INFINITY).unwrap();
        assert!((hit.t - 11.0).abs() < 1e-12);
        assert!(bvh.closest_hit(DVec3::new(0.0, 0.0, -10.0), DVec3::NEG_Z, 0.0, f64::INFINITY).is_none());
    }
}
