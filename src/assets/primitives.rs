//! Built-in meshes: plane, cube, UV sphere, cylinder, cone, arrow, and the meshes drawn at lights.

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use glam::{Quat, Vec3};

use super::mesh::MeshData;
use super::mesh_ref::{MAX_SEGMENTS, MIN_SEGMENTS, Shape};

/// Builds `shape` with smooth normals (flat-shaded variants come from [`MeshData::to_flat`]).
pub fn build(shape: Shape) -> MeshData {
    let clamp = |segments: u32| segments.clamp(MIN_SEGMENTS, MAX_SEGMENTS);
    let mut mesh = match shape {
        Shape::Plane => plane(),
        Shape::Cube => cube(),
        Shape::Sphere { segments } => uv_sphere(clamp(segments), 0.5),
        Shape::Cylinder { segments } => cylinder(clamp(segments)),
        Shape::Cone { segments } => cone(clamp(segments)),
        Shape::Arrow { segments } => arrow(clamp(segments)),
    };
    mesh.closed = shape != Shape::Plane;
    mesh
}

/// Unit square in XZ facing +Y.
pub fn plane() -> MeshData {
    let mut mesh = MeshData::default();
    let corners = [(-0.5, -0.5), (-0.5, 0.5), (0.5, 0.5), (0.5, -0.5)];
    for (x, z) in corners {
        mesh.push_vertex(Vec3::new(x, 0.0, z), Vec3::Y);
    }
    mesh.push_triangle(0, 1, 2);
    mesh.push_triangle(0, 2, 3);
    mesh
}

/// Unit cube with its 8 corners shared, normals pointing out of the corners.
pub fn cube() -> MeshData {
    let mut mesh = MeshData::default();
    for k in 0..8u32 {
        let corner = Vec3::new(
            if k & 1 == 0 { -0.5 } else { 0.5 },
            if k & 2 == 0 { -0.5 } else { 0.5 },
            if k & 4 == 0 { -0.5 } else { 0.5 },
        );
        mesh.push_vertex(corner, corner.normalize_or_zero());
    }
    // Each face as (normal, u, v) with u x v = normal, corners c - u - v, c + u - v, c + u + v, c - u + v.
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    let index_of =
        |p: Vec3| -> u32 { u32::from(p.x > 0.0) | (u32::from(p.y > 0.0) << 1) | (u32::from(p.z > 0.0) << 2) };
    for (n, u, v) in faces {
        let c = n * 0.5;
        let quad =
            [c - u * 0.5 - v * 0.5, c + u * 0.5 - v * 0.5, c + u * 0.5 + v * 0.5, c - u * 0.5 + v * 0.5].map(index_of);
        mesh.push_triangle(quad[0], quad[1], quad[2]);
        mesh.push_triangle(quad[0], quad[2], quad[3]);
    }
    mesh
}

/// UV sphere of `radius` with `segments` around and `segments / 2` (at least 2) rings.
pub fn uv_sphere(segments: u32, radius: f32) -> MeshData {
    let rings = (segments / 2).max(2);
    let mut mesh = MeshData::default();
    for i in 0..=rings {
        let theta = PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = TAU * j as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            mesh.push_vertex(n * radius, n);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let a = i * row + j;
            let (b, c, d) = (a + row, a + row + 1, a + 1);
            if i != 0 {
                mesh.push_triangle(a, d, c);
            }
            if i != rings - 1 {
                mesh.push_triangle(a, c, b);
            }
        }
    }
    mesh
}

/// Side of a frustum of revolution from radius `r0` at height `y0` to `r1` at `y1`, smooth normals.
fn add_side(mesh: &mut MeshData, (r0, y0): (f32, f32), (r1, y1): (f32, f32), segments: u32) {
    let normal_2d = glam::Vec2::new(y1 - y0, r0 - r1).normalize_or_zero();
    let first = mesh.positions.len() as u32;
    for (r, y) in [(r0, y0), (r1, y1)] {
        for j in 0..=segments {
            // At an apex, each triangle gets its own vertex with the normal half-way round it.
            let offset = if r == 0.0 { 0.5 } else { 0.0 };
            let phi = TAU * (j as f32 + offset) / segments as f32;
            let (s, c) = phi.sin_cos();
            let normal = Vec3::new(normal_2d.x * c, normal_2d.y, normal_2d.x * s);
            mesh.push_vertex(Vec3::new(r * c, y, r * s), normal);
        }
    }
    let row = segments + 1;
    for j in 0..segments {
        let (a, b) = (first + j, first + j + 1);
        let (c, d) = (b + row, a + row);
        if r1 != 0.0 {
            mesh.push_triangle(a, d, c);
        }
        if r0 != 0.0 {
            mesh.push_triangle(a, c, b);
        }
    }
}

/// Flat disk of radius `r` at height `y`, facing +Y if `up` else -Y.
fn add_disk(mesh: &mut MeshData, r: f32, y: f32, up: bool, segments: u32) {
    let normal = if up { Vec3::Y } else { Vec3::NEG_Y };
    let center = mesh.push_vertex(Vec3::new(0.0, y, 0.0), normal);
    for j in 0..=segments {
        let (s, c) = (TAU * j as f32 / segments as f32).sin_cos();
        mesh.push_vertex(Vec3::new(r * c, y, r * s), normal);
    }
    for j in 0..segments {
        let (p, q) = (center + 1 + j, center + 2 + j);
        if up {
            mesh.push_triangle(center, q, p);
        } else {
            mesh.push_triangle(center, p, q);
        }
    }
}

/// Cylinder of radius 0.5 and height 1 centred on the origin.
pub fn cylinder(segments: u32) -> MeshData {
    let mut mesh = MeshData::default();
    add_side(&mut mesh, (0.5, -0.5), (0.5, 0.5), segments);
    add_disk(&mut mesh, 0.5, 0.5, true, segments);
    add_disk(&mut mesh, 0.5, -0.5, false, segments);
    mesh
}

/// Cone of radius 0.5 and height 1 centred on the origin, apex at +Y.
pub fn cone(segments: u32) -> MeshData {
    let mut mesh = MeshData::default();
    add_side(&mut mesh, (0.5, -0.5), (0.0, 0.5), segments);
    add_disk(&mut mesh, 0.5, -0.5, false, segments);
    mesh
}

/// Arrow along +Y from 0 to 1.
pub fn arrow(segments: u32) -> MeshData {
    let (shaft_radius, head_radius, head_start) = (0.04, 0.1, 0.7);
    let mut mesh = MeshData::default();
    add_side(&mut mesh, (shaft_radius, 0.0), (shaft_radius, head_start), segments);
    add_disk(&mut mesh, shaft_radius, 0.0, false, segments);
    add_disk(&mut mesh, head_radius, head_start, false, segments);
    add_side(&mut mesh, (head_radius, head_start), (0.0, 1.0), segments);
    mesh
}

fn rotated(mesh: MeshData, rotation: Quat, scale: f32, offset: Vec3) -> MeshData {
    closed(mesh.map(|p| rotation * (p * scale + offset * scale), |n| rotation * n))
}

fn closed(mesh: MeshData) -> MeshData {
    MeshData { closed: true, ..mesh }
}

/// Drawn where a model's mesh is missing: the unit cube (drawn unlit in a warning colour).
pub fn placeholder() -> MeshData {
    cube()
}

/// Point light: a small sphere.
pub fn light_point() -> MeshData {
    closed(uv_sphere(16, 0.08))
}

/// Spot light: a cone with its apex at the origin opening along -Z.
pub fn light_spot() -> MeshData {
    // Apex at 0 and base at y = -1, then -Y turned onto -Z.
    rotated(cone(24), Quat::from_rotation_x(FRAC_PI_2), 0.3, Vec3::new(0.0, -0.5, 0.0))
}

/// Directional light: an arrow from the origin along -Z.
pub fn light_directional() -> MeshData {
    rotated(arrow(16), Quat::from_rotation_x(-FRAC_PI_2), 0.6, Vec3::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_meshes() -> Vec<(&'static str, MeshData)> {
        vec![
            ("plane", plane()),
            ("cube", cube()),
            ("sphere", uv_sphere(12, 0.5)),
            ("cylinder", cylinder(12)),
            ("cone", cone(12)),
            ("arrow", arrow(12)),
            ("light_point", light_point()),
            ("light_spot", light_spot()),
            ("light_directional", light_directional()),
        ]
    }

    #[test]
    fn triangles_wind_counter_clockwise_towards_their_normals() {
        for (name, mesh) in all_meshes() {
            for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
                let p = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(mesh.positions[i as usize]));
                let face = (p[1] - p[0]).cross(p[2] - p[0]);
                assert!(face.length() > 1e-7, "{name}: triangle {t} is degenerate");
                let mean_normal: Vec3 = tri.iter().map(|&i| Vec3::from(mesh.normals[i as usize])).sum();
                assert!(face.dot(mean_normal) > 0.0, "{name}: triangle {t} winds away from its normals");
            }
        }
    }

    #[test]
    fn primitives_fill_the_unit_cube() {
        for (name, mesh) in all_meshes().into_iter().take(5) {
            let (lo, hi) = mesh.bounds().unwrap();
            assert!(
                lo.abs_diff_eq(Vec3::new(-0.5, if name == "plane" { 0.0 } else { -0.5 }, -0.5), 1e-6),
                "{name}: {lo}"
            );
            assert!(hi.abs_diff_eq(Vec3::new(0.5, if name == "plane" { 0.0 } else { 0.5 }, 0.5), 1e-6), "{name}: {hi}");
        }
    }

    #[test]
    fn flat_normals_are_face_normals() {
        let flat = cube().to_flat();
        assert_eq!(flat.triangle_count(), 12);
        for n in &flat.normals {
            let n = Vec3::from(*n);
            assert!((n.length() - 1.0).abs() < 1e-6);
            assert_eq!(n.abs().max_element(), 1.0, "{n} is not axis-aligned");
        }
    }

    #[test]
    fn sphere_normals_point_out_of_the_centre() {
        let mesh = uv_sphere(32, 0.5);
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            assert!((Vec3::from(*p) * 2.0).abs_diff_eq(Vec3::from(*n), 1e-6));
        }
    }

    #[test]
    fn light_meshes_point_along_minus_z() {
        let (lo, hi) = light_spot().bounds().unwrap();
        assert!(hi.z.abs() < 1e-6 && (lo.z + 0.3).abs() < 1e-6, "{lo} {hi}");
        let (lo, hi) = light_directional().bounds().unwrap();
        assert!(hi.z.abs() < 1e-6 && (lo.z + 0.6).abs() < 1e-6, "{lo} {hi}");
    }
}
