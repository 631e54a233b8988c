//! OBJ/MTL import: `tobj` parses; Lantern triangulates polygons by ear clipping, generates
//! missing normals honouring smoothing groups, maps MTL to Phong and reports errors by line.
//!
//! tobj does not report smoothing groups, line numbers or more than one file per `mtllib`, so
//! one cheap pass over the text (`scan`) records them and is matched face by face with tobj's
//! output.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::mesh_build::{SmoothNormals, triangulate_polygon};
use super::{ImportError, ImportOptions, Model, ModelNode, resolve_reference};
use crate::assets::mesh::MeshData;
use crate::assets::texture::{Sampler, TextureData, UvTransform};
use crate::scene::components::{PhongMaterial, TextureBinding, Transform};

/// What one pass over the text records that tobj does not.
#[derive(Default)]
struct Scan {
    /// For each face with three or more corners, in file order: its line and smoothing group
    /// (0 = `s off`; faces before any `s` are in group 1, smooth).
    faces: Vec<(usize, u32)>,
    has_smoothing_groups: bool,
    lines: usize,
    points: usize,
}

fn scan(text: &str) -> Scan {
    let mut scan = Scan::default();
    let mut group = 1;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("f") => match words.count() {
                0 => {}
                1 => scan.points += 1,
                2 => scan.lines += 1,
                _ => scan.faces.push((i + 1, group)),
            },
            Some("l") => scan.lines += 1,
            Some("p") => scan.points += 1,
            Some("s") => {
                scan.has_smoothing_groups = true;
                group = match words.next() {
                    None | Some("off" | "0") => 0,
                    Some(n) => n.parse().unwrap_or(1),
                };
            }
            _ => {}
        }
    }
    scan
}

/// One corner of a face: indices into tobj's per-model arrays.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Corner {
    position: u32,
    uv: Option<u32>,
    normal: NormalSource,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum NormalSource {
    File(u32),
    Smooth(u32),
    Flat(u32),
}

pub(super) fn load(path: &Path, bytes: &[u8], options: ImportOptions) -> Result<Model, ImportError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| ImportError::invalid(path, format!(":{}", line_at(bytes, e.valid_up_to())), "not UTF-8 text"))?;
    let scan = scan(text);
    let warnings = RefCell::new(Vec::new());
    let load_options =
        tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    let (models, materials) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &load_options, |name| {
        load_mtl_files(path, name, options, &warnings)
    })
    .map_err(|e| locate_error(path, text, e))?;
    let mut warnings = warnings.into_inner();
    let materials = materials.unwrap_or_default();
    if scan.lines > 0 || scan.points > 0 {
        warnings.push(format!(
            "{}: skipped {} line and {} point elements; Lantern draws only faces",
            path.display(),
            scan.lines,
            scan.points
        ));
    }

    let face_total: usize = models.iter().map(|m| face_count(&m.mesh)).sum();
    let groups_usable = face_total == scan.faces.len();
    if !groups_usable {
        warnings.push(format!(
            "{}: could not match {} faces read by tobj to the {} face lines; smoothing groups ignored",
            path.display(),
            face_total,
            scan.faces.len()
        ));
    }
    let mut textures: HashMap<String, Option<Arc<TextureData>>> = HashMap::new();
    let phong: Vec<PhongMaterial> =
        materials.iter().map(|m| material(path, m, options, &mut textures, &mut warnings)).collect();

    let mut model = Model::default();
    let mut keys: HashMap<String, usize> = HashMap::new();
    let mut face_base = 0;
    let mut i = 0;
    while i < models.len() {
        // tobj splits an object whose faces change material into consecutive models of one name.
        let name = models[i].name.clone();
        let mut end = i + 1;
        while end < models.len() && models[end].name == name {
            end += 1;
        }
        let parts: Vec<&tobj::Model> = models[i..end].iter().filter(|m| face_count(&m.mesh) > 0).collect();
        let mut faces_of_part = Vec::new();
        for m in &models[i..end] {
            faces_of_part.push(face_base);
            face_base += face_count(&m.mesh);
        }
        let part_bases: Vec<usize> = models[i..end]
            .iter()
            .zip(&faces_of_part)
            .filter(|(m, _)| face_count(&m.mesh) > 0)
            .map(|(_, base)| *base)
            .collect();
        i = end;
        if parts.is_empty() {
            continue;
        }
        let display_name = if name.is_empty() || name == "unnamed_object" { "Object".to_owned() } else { name };
        let key = unique_key(&mut keys, &display_name);
        let object_index = model.nodes.len();
        model.nodes.push(ModelNode {
            key: key.clone(),
            name: display_name.clone(),
            parent: None,
            transform: Transform::IDENTITY,
            mesh: None,
            camera: None,
            light: None,
        });
        for (part, face_start) in parts.iter().zip(part_bases) {
            let groups = groups_usable.then(|| &scan.faces[face_start..face_start + face_count(&part.mesh)]);
            let mesh = build_mesh(path, &part.mesh, groups, scan.has_smoothing_groups, &mut warnings);
            let material = match part.mesh.material_id {
                Some(id) if id < phong.len() => phong[id].clone(),
                _ => PhongMaterial::default(),
            };
            let mesh_index = model.meshes.len() as u32;
            model.meshes.push(Arc::new(mesh));
            if parts.len() == 1 {
                model.nodes[object_index].mesh = Some((mesh_index, material));
            } else {
                let material_name =
                    part.mesh.material_id.and_then(|id| materials.get(id)).map_or("default", |m| m.name.as_str());
                model.nodes.push(ModelNode {
                    key: unique_key(&mut keys, &format!("{key}/{material_name}")),
                    name: format!("{display_name} ({material_name})"),
                    parent: Some(object_index),
                    transform: Transform::IDENTITY,
                    mesh: Some((mesh_index, material)),
                    camera: None,
                    light: None,
                });
            }
        }
    }
    model.warnings = warnings;
    Ok(model)
}

fn face_count(mesh: &tobj::Mesh) -> usize {
    if mesh.face_arities.is_empty() { mesh.indices.len() / 3 } else { mesh.face_arities.len() }
}

fn unique_key(keys: &mut HashMap<String, usize>, base: &str) -> String {
    let count = keys.entry(base.to_owned()).or_insert(0);
    *count += 1;
    if *count == 1 { base.to_owned() } else { format!("{base}#{count}") }
}

fn line_at(bytes: &[u8], offset: usize) -> usize {
    bytes[..offset].split(|&b| b == b'\n').count()
}

/// Loads every file an `mtllib` statement names. tobj passes the whole rest of the line, so
/// `mtllib a.mtl b.mtl` arrives as one name: try it whole (names may hold spaces), then split.
#[expect(clippy::unnecessary_wraps, reason = "the signature of tobj's material loader")]
fn load_mtl_files(
    obj: &Path,
    names: &Path,
    options: ImportOptions,
    warnings: &RefCell<Vec<String>>,
) -> tobj::MTLLoadResult {
    let whole = names.to_string_lossy().into_owned();
    let candidates: Vec<String> = match resolve_reference(obj, &whole, options) {
        Ok(p) if p.is_file() => vec![whole],
        _ => whole.split_whitespace().map(str::to_owned).collect(),
    };
    let mut materials = Vec::new();
    let mut by_name = HashMap::new();
    for name in candidates {
        let loaded = resolve_reference(obj, &name, options).and_then(|file| {
            let text = std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
            tobj::load_mtl_buf(&mut std::io::Cursor::new(text)).map_err(|e| format!("cannot parse {name}: {e}"))
        });
        match loaded {
            Ok((list, _)) => {
                for m in list {
                    by_name.insert(m.name.clone(), materials.len());
                    materials.push(m);
                }
            }
            Err(message) => warnings.borrow_mut().push(format!(
                "{}: material library {name:?}: {message}; its materials are drawn with the default material",
                obj.display()
            )),
        }
    }
    Ok((materials, by_name))
}

/// MTL to Phong: `Ka`, `Kd`, `Ks`, `Ns` and `Ke` as they are; `map_Kd` becomes the diffuse texture.
fn material(
    obj: &Path,
    m: &tobj::Material,
    options: ImportOptions,
    textures: &mut HashMap<String, Option<Arc<TextureData>>>,
    warnings: &mut Vec<String>,
) -> PhongMaterial {
    let default = PhongMaterial::default();
    let color = |c: Option<[f32; 3]>, fallback: DVec3| {
        c.map(|c| Vec3::from(c).as_dvec3()).filter(|c| c.is_finite()).map_or(fallback, |c| c.max(DVec3::ZERO))
    };
    let diffuse_texture = m.diffuse_texture.as_ref().and_then(|name| {
        // Options such as `-s 1 1 1` may precede the file name; the name is the last word.
        let file_name = name.split_whitespace().last().unwrap_or(name).replace('\\', "/");
        let texture = textures
            .entry(file_name.clone())
            .or_insert_with(|| {
                let loaded = resolve_reference(obj, &file_name, options).and_then(|file| {
                    let bytes = std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
                    TextureData::decode(&bytes, file_name.clone()).map_err(|e| e.to_string())
                });
                loaded
                    .map_err(|message| {
                        warnings.push(format!(
                            "{}: material {:?}: texture {file_name:?}: {message}; drawn without it",
                            obj.display(),
                            m.name
                        ));
                    })
                    .ok()
                    .map(Arc::new)
            })
            .clone()?;
        Some(TextureBinding { texture, path: None, sampler: Sampler::default(), uv_transform: UvTransform::default() })
    });
    PhongMaterial {
        ambient: color(m.ambient, default.ambient),
        diffuse: color(m.diffuse, default.diffuse),
        specular: color(m.specular, default.specular),
        shininess: m.shininess.map(f64::from).filter(|p| p.is_finite() && *p >= 0.0).unwrap_or(default.shininess),
        emissive: color(m.emissive, DVec3::ZERO),
        diffuse_texture,
    }
}

/// Builds one mesh from a tobj model: polygons triangulated, vertices split where position,
/// texture coordinate or normal differ, normals generated where the file has none.
fn build_mesh(
    path: &Path,
    mesh: &tobj::Mesh,
    groups: Option<&[(usize, u32)]>,
    has_smoothing_groups: bool,
    warnings: &mut Vec<String>,
) -> MeshData {
    let position = |i: u32| {
        Vec3::new(
            mesh.positions[3 * i as usize],
            mesh.positions[3 * i as usize + 1],
            mesh.positions[3 * i as usize + 2],
        )
    };
    let normal_count = (mesh.normals.len() / 3) as u32;
    let uv_count = (mesh.texcoords.len() / 2) as u32;
    let has_file_normals = !mesh.normal_indices.is_empty()
        && mesh.normal_indices.len() == mesh.indices.len()
        && mesh.normal_indices.iter().all(|&n| n < normal_count);
    if !mesh.normal_indices.is_empty() && !has_file_normals {
        warnings
            .push(format!("{}: some faces refer to normals the file does not have; normals generated", path.display()));
    }
    let has_uvs = !mesh.texcoord_indices.is_empty()
        && mesh.texcoord_indices.len() == mesh.indices.len()
        && mesh.texcoord_indices.iter().all(|&t| t < uv_count);
    let has_colors = mesh.vertex_color.len() == mesh.positions.len() && !mesh.vertex_color.is_empty();

    // Faces as corner ranges, and each one's triangles (indices into `mesh.indices`).
    let mut triangles: Vec<([usize; 3], u32, u32)> = Vec::new(); // corners, group, face
    let mut start = 0;
    let mut fan_faces = 0;
    let mut local = Vec::new();
    for face in 0..face_count(mesh) {
        let arity = if mesh.face_arities.is_empty() { 3 } else { mesh.face_arities[face] as usize };
        // Without `s` statements (or when they cannot be matched) every face is smooth.
        let group = match groups {
            Some(g) if has_smoothing_groups => g[face].1,
            _ => 1,
        };
        let corners: Vec<DVec3> = (start..start + arity).map(|k| position(mesh.indices[k]).as_dvec3()).collect();
        local.clear();
        if arity >= 3 && !triangulate_polygon(&corners, &mut local) {
            fan_faces += 1;
        }
        for t in &local {
            triangles.push(([start + t[0], start + t[1], start + t[2]], group, face as u32));
        }
        start += arity;
    }
    if fan_faces > 0 {
        warnings.push(format!(
            "{}: {fan_faces} self-intersecting or degenerate polygons triangulated as fans",
            path.display()
        ));
    }

    let mut smooth = SmoothNormals::default();
    if !has_file_normals {
        for (corners, group, _) in &triangles {
            if *group != 0 {
                smooth.add_triangle(corners.map(|k| position(mesh.indices[k])), *group);
            }
        }
    }
    let mut out = MeshData::default();
    let mut vertex_of: HashMap<Corner, u32> = HashMap::new();
    let mut face_normals: HashMap<u32, Vec3> = HashMap::new();
    for (corners, group, face) in &triangles {
        let flat = || {
            let [a, b, c] = corners.map(|k| position(mesh.indices[k]));
            (b - a).cross(c - a).normalize_or_zero()
        };
        let mut tri = [0; 3];
        for (slot, &k) in corners.iter().enumerate() {
            let p = mesh.indices[k];
            let normal = if has_file_normals {
                NormalSource::File(mesh.normal_indices[k])
            } else if *group == 0 {
                NormalSource::Flat(*face)
            } else {
                NormalSource::Smooth(*group)
            };
            let corner = Corner { position: p, uv: has_uvs.then(|| mesh.texcoord_indices[k]), normal };
            tri[slot] = *vertex_of.entry(corner).or_insert_with(|| {
                let n = match normal {
                    NormalSource::File(n) => Vec3::from_slice(&mesh.normals[3 * n as usize..3 * n as usize + 3]),
                    NormalSource::Smooth(g) => smooth.normal(position(p), g),
                    NormalSource::Flat(f) => *face_normals.entry(f).or_insert_with(flat),
                };
                let index = out.push_vertex(position(p), if n.is_finite() { n } else { Vec3::ZERO });
                if let Some(t) = corner.uv {
                    let (u, v) = (mesh.texcoords[2 * t as usize], mesh.texcoords[2 * t as usize + 1]);
                    // OBJ puts v = 0 at the bottom of the image; Lantern at the top.
                    out.uvs.push([u, 1.0 - v]);
                }
                if has_colors {
                    out.colors.push([0, 1, 2].map(|c| mesh.vertex_color[3 * p as usize + c]));
                }
                index
            });
        }
        out.push_triangle(tri[0], tri[1], tri[2]);
    }
    out.closed = out.is_closed_surface();
    out
}

/// Turns a tobj error into one naming the line, found by checking the text again.
fn locate_error(path: &Path, text: &str, error: tobj::LoadError) -> ImportError {
    use tobj::LoadError as E;
    let keyword = match error {
        E::PositionParseError | E::ScalingByZeroError | E::ColorParseError => "v",
        E::NormalParseError => "vn",
        E::TexcoordParseError => "vt",
        E::FaceParseError
        | E::FaceVertexOutOfBounds
        | E::FaceTexCoordOutOfBounds
        | E::FaceNormalOutOfBounds
        | E::FaceColorOutOfBounds => "f",
        _ => return ImportError::invalid(path, "", error.to_string()),
    };
    if keyword == "f" {
        if let Some((line, message)) = find_bad_face(text) {
            return ImportError::invalid(path, format!(":{line}"), message);
        }
    } else {
        let expected = match keyword {
            "v" => "`v x y z` with optional `w` or `r g b`, all numbers (w not 0)",
            "vn" => "`vn x y z` with three numbers",
            _ => "`vt u [v [w]]` with numbers",
        };
        for (i, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            if words.next() == Some(keyword) {
                let values: Vec<&str> = words.collect();
                let numbers = values.iter().all(|w| w.parse::<f32>().is_ok());
                let count_ok = match keyword {
                    "v" => matches!(values.len(), 3 | 4 | 6) && !(values.len() == 4 && values[3].parse() == Ok(0.0f32)),
                    "vn" => values.len() >= 3,
                    _ => !values.is_empty(),
                };
                if !numbers || !count_ok {
                    return ImportError::invalid(path, format!(":{}", i + 1), format!("{error}; expected {expected}"));
                }
            }
        }
    }
    ImportError::invalid(path, "", error.to_string())
}

/// The first face whose corner refers to a vertex, texture coordinate or normal the file
/// does not have (OBJ indices count from 1; negative ones count back from the latest).
fn find_bad_face(text: &str) -> Option<(usize, String)> {
    let mut totals = [0i64; 3];
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => totals[0] += 1,
            Some("vt") => totals[1] += 1,
            Some("vn") => totals[2] += 1,
            _ => {}
        }
    }
    let mut seen = [0i64; 3];
    let kinds = ["vertex", "texture coordinate", "normal"];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => seen[0] += 1,
            Some("vt") => seen[1] += 1,
            Some("vn") => seen[2] += 1,
            Some("f" | "l" | "p") => {
                for corner in words {
                    for (slot, part) in corner.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let Ok(index) = part.parse::<i64>() else {
                            return Some((
                                i + 1,
                                format!("face corner {corner:?} is not of the form v, v/vt, v//vn or v/vt/vn"),
                            ));
                        };
                        let resolved = if index < 0 { seen[slot] + index } else { index - 1 };
                        // tobj tolerates normal indices when the file has no normals at all.
                        if slot == 2 && totals[2] == 0 {
                            continue;
                        }
                        if index == 0 || resolved < 0 || resolved >= totals[slot] {
                            return Some((
                                i + 1,
                                format!(
                                    "face corner {corner:?} refers to {} {index}, but the file has {} (indices count from 1)",
                                    kinds[slot], totals[slot]
                                ),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}
