//! Geometry helpers for the importers: polygon triangulation by ear clipping (`earcut`).

use glam::DVec3;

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
}
