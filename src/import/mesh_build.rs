//! Geometry helpers the importers share: polygon triangulation by ear clipping (`earcut`) and
//! generated normals (angle weighted, split by smoothing group).

use std::collections::HashMap;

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

/// Triangulates a simple polygon (convex or concave) given by its corners in order.
///
/// The polygon is projected onto the plane of its Newell normal and cut into ears; the
/// triangles keep the polygon's winding. Falls back to a fan where ear clipping cannot produce
/// `n - 2` triangles (self-intersecting or degenerate polygons), and says so by returning `false`.
pub fn triangulate_polygon(corners: &[DVec3], out: &mut Vec<[usize; 3]>) -> bool {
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
    let projected: Vec<[f64; 2]> = corners.iter().map(|p| [p.dot(u), p.dot(v)]).collect();
    let mut triangles: Vec<u32> = Vec::new();
    earcut::Earcut::new().earcut(projected.iter().copied(), &[] as &[u32], &mut triangles);
    if triangles.len() != 3 * (n - 2) {
        fan(out);
        return false;
    }
    for t in triangles.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        // earcut may emit either winding; keep the polygon's.
        let face = (corners[b] - corners[a]).cross(corners[c] - corners[a]);
        if face.dot(normal) < 0.0 { out.push([a, c, b]) } else { out.push([a, b, c]) }
    }
    true
}

/// The angle at corner `b` of the triangle `a b c`, in radians (0 when degenerate).
pub fn corner_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (u, v) = (a - b, c - b);
    let denominator = u.length() * v.length();
    if denominator > 0.0 { (u.dot(v) / denominator).clamp(-1.0, 1.0).acos() } else { 0.0 }
}

/// Accumulates angle-weighted face normals per (welded position, smoothing group).
#[derive(Default)]
pub struct SmoothNormals {
    sums: HashMap<([u32; 3], u32), DVec3>,
}

impl SmoothNormals {
    fn key(position: Vec3, group: u32) -> ([u32; 3], u32) {
        (position.to_array().map(f32::to_bits), group)
    }

    /// Adds triangle `a b c` (positions) in smoothing `group`.
    pub fn add_triangle(&mut self, [a, b, c]: [Vec3; 3], group: u32) {
        let [da, db, dc] = [a, b, c].map(Vec3::as_dvec3);
        let Some(face) = (db - da).cross(dc - da).try_normalize() else {
            return;
        };
        for (p, w) in [(a, corner_angle(dc, da, db)), (b, corner_angle(da, db, dc)), (c, corner_angle(db, dc, da))] {
            *self.sums.entry(Self::key(p, group)).or_insert(DVec3::ZERO) += face * w;
        }
    }

    /// The smooth normal at `position` in `group` (zero where every face there is degenerate).
    pub fn normal(&self, position: Vec3, group: u32) -> Vec3 {
        self.sums.get(&Self::key(position, group)).map_or(Vec3::ZERO, |n| n.normalize_or_zero().as_vec3())
    }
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
    fn smooth_normals_are_angle_weighted() {
        // A corner of a cube: three faces meet at the origin, equal angles, so the normal is the diagonal.
        let mut s = SmoothNormals::default();
        let o = Vec3::ZERO;
        s.add_triangle([o, Vec3::Y, Vec3::X], 1);
        s.add_triangle([o, Vec3::Z, Vec3::Y], 1);
        s.add_triangle([o, Vec3::X, Vec3::Z], 1);
        let n = s.normal(o, 1);
        assert!(n.abs_diff_eq(-Vec3::ONE.normalize(), 1e-6), "{n}");
        assert_eq!(s.normal(o, 2), Vec3::ZERO);
    }
}
