//! Geometry helpers for the importers: polygon triangulation by ear clipping (`earcut`), and
//! repair of unusable normals.

use glam::{DVec3, Vec3};

/// The polygon's normal by Newell's method: robust for concave and slightly non-planar
/// polygons; its length is twice the polygon's area.
pub fn newell_normal(corners: &[DVec3]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for (i, a) in corners.iter().enumerate() {
        let b = corners[(i + 1) % corners.len()];
        n += DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    n
}

/// A fresh [`Triangulator`]'s triangles of `corners` (the tests compare kept ones against it).
#[cfg(test)]
pub fn triangulate_polygon(corners: &[DVec3], out: &mut Vec<[usize; 3]>) -> bool {
    Triangulator::default().triangulate(corners, out)
}

/// Triangulates simple polygons (convex or concave), its buffers (and the ear clipper's) kept
/// from one polygon to the next: a file of a million small n-gons allocated and freed them for
/// each.
#[derive(Default)]
pub struct Triangulator {
    earcut: earcut::Earcut<f64>,
    projected: Vec<[f64; 2]>,
    triangles: Vec<u32>,
}

impl Triangulator {
    /// Appends the triangles of the polygon `corners` (in order) to `out`.
    ///
    /// The polygon is projected onto the plane of its Newell normal and cut into ears; the
    /// triangles keep the polygon's winding. Falls back to a fan where ear clipping cannot
    /// produce `n - 2` triangles (self-intersecting or degenerate polygons), and says so by
    /// returning `false`.
    pub fn triangulate(&mut self, corners: &[DVec3], out: &mut Vec<[usize; 3]>) -> bool {
        let n = corners.len();
        if n == 3 {
            out.push([0, 1, 2]);
            return true;
        }
        let normal = newell_normal(corners);
        let fan = |out: &mut Vec<[usize; 3]>| out.extend((1..n - 1).map(|i| [0, i, i + 1]));
        let Some(normal) = normal.try_normalize() else {
            fan(out);
            return false;
        };
        // An orthonormal basis of the polygon's plane with (u, v, normal) right-handed, so the
        // projected polygon keeps its counter-clockwise winding.
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        self.projected.clear();
        self.projected.extend(corners.iter().map(|p| [p.dot(u), p.dot(v)]));
        self.earcut.earcut_slice(&self.projected, &[] as &[u32], &mut self.triangles);
        if self.triangles.len() != 3 * (n - 2) {
            fan(out);
            return false;
        }
        for t in self.triangles.chunks_exact(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            // earcut may emit either winding; keep the polygon's.
            let face = (corners[b] - corners[a]).cross(corners[c] - corners[a]);
            if face.dot(normal) < 0.0 { out.push([a, c, b]) } else { out.push([a, b, c]) }
        }
        true
    }
}

/// Replaces zero-length and non-finite vertex normals by the area-weighted normal of the
/// triangles around the vertex (zero when those have no area either). Returns how many
/// vertices were repaired.
pub fn repair_normals(mesh: &mut crate::assets::mesh::MeshData) -> usize {
    let bad = |n: &[f32; 3]| {
        let v = Vec3::from(*n);
        !v.is_finite() || v.length_squared() == 0.0
    };
    let count = mesh.normals.iter().filter(|n| bad(n)).count();
    if count == 0 {
        return 0;
    }
    let mut sums = vec![Vec3::ZERO; mesh.normals.len()];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.positions[i as usize]));
        let area_normal = (b - a).cross(c - a);
        if area_normal.is_finite() {
            for &i in t {
                sums[i as usize] += area_normal;
            }
        }
    }
    for (n, sum) in mesh.normals.iter_mut().zip(sums) {
        if bad(n) {
            *n = sum.normalize_or_zero().to_array();
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_concave_polygon_is_cut_into_triangles_inside_it() {
        // An L shape: a fan from corner 0 would cover the notch.
        let l = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]
            .map(|(x, y)| DVec3::new(x, y, 0.0));
        let mut triangles = Vec::new();
        assert!(triangulate_polygon(&l, &mut triangles));
        assert_eq!(triangles.len(), 4);
        let area: f64 = triangles
            .iter()
            .map(|t| {
                let n = (l[t[1]] - l[t[0]]).cross(l[t[2]] - l[t[0]]);
                assert!(n.z > 0.0, "winding kept");
                n.z / 2.0
            })
            .sum();
        assert!((area - 3.0).abs() < 1e-12, "area {area}");
    }

    #[test]
    fn a_triangulator_kept_between_polygons_cuts_each_as_a_fresh_one_does() {
        // Polygons of 4 to 14 corners, star-shaped around their centre with random radii (convex
        // and concave), tilted out of every axis plane, and a few degenerate ones; cut by one
        // triangulator in turn and each by a fresh one.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut random = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut kept = Triangulator::default();
        for case in 0..2000u32 {
            let n = 4 + case % 11;
            let tilt = DVec3::new(random(), random(), 1.0 + random()).normalize();
            let (u, v) = tilt.any_orthonormal_pair();
            let corners: Vec<DVec3> = (0..n)
                .map(|i| {
                    let angle = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                    let radius = if case % 97 == 0 { 0.0 } else { 0.2 + random() };
                    (u * angle.cos() + v * angle.sin()) * radius + tilt * 0.01 * random()
                })
                .collect();
            let (mut with_kept, mut fresh) = (Vec::new(), Vec::new());
            let kept_simple = kept.triangulate(&corners, &mut with_kept);
            assert_eq!(kept_simple, triangulate_polygon(&corners, &mut fresh), "case {case}");
            assert_eq!(with_kept, fresh, "case {case}");
        }
    }

    #[test]
    fn unusable_normals_take_the_normal_of_their_faces() {
        let mut mesh = crate::assets::mesh::MeshData {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
            normals: vec![[0.0, 0.0, 0.0], [f32::NAN, 0.0, 1.0], [0.0, 0.5, 0.0]],
            uvs: Vec::new(),
            colors: Vec::new(),
            indices: vec![0, 1, 2],
            closed: false,
        };
        assert_eq!(repair_normals(&mut mesh), 2);
        assert_eq!(mesh.normals, [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 0.0]]);
        assert_eq!(repair_normals(&mut mesh), 0, "a usable normal is left as the file has it");
    }
}
