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

use rustc_hash::FxHashMap;

use super::mesh_build::triangulate_polygon;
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

/// Scans the bytes (no UTF-8 check: only ASCII keywords matter) line by line. Lines are found
/// with `memchr` and most (`v`, `vt`, `vn`) are dismissed by their first bytes.
fn scan(bytes: &[u8]) -> Scan {
    let mut scan = Scan::default();
    let mut group = 1;
    let mut start = 0;
    let mut line_number = 0;
    let ends = memchr::memchr_iter(b'\n', bytes).chain(std::iter::once(bytes.len()));
    for end in ends {
        line_number += 1;
        let line = &bytes[start..end];
        start = end + 1;
        let line = line.trim_ascii_start();
        let (Some(&keyword), rest) = (line.first(), line.get(1..).unwrap_or_default()) else {
            continue;
        };
        if !matches!(keyword, b'f' | b'l' | b'p' | b's') || !rest.first().is_none_or(u8::is_ascii_whitespace) {
            continue;
        }
        let mut words = rest.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty());
        match keyword {
            b'f' => match words.take(3).count() {
                0 => {}
                1 => scan.points += 1,
                2 => scan.lines += 1,
                _ => scan.faces.push((line_number, group)),
            },
            b'l' => scan.lines += 1,
            b'p' => scan.points += 1,
            _ => {
                scan.has_smoothing_groups = true;
                group = match words.next() {
                    None | Some(b"off" | b"0") => 0,
                    Some(n) => std::str::from_utf8(n).ok().and_then(|n| n.parse().ok()).unwrap_or(1),
                };
            }
        }
    }
    scan
}

pub(super) fn load(
    path: &Path,
    bytes: &[u8],
    options: ImportOptions,
    progress: &super::Progress,
) -> Result<Model, ImportError> {
    // Most files have no smoothing groups, lines or points: then the scan is not needed.
    let mentions =
        |keyword: u8| bytes.first() == Some(&keyword) || memchr::memmem::find(bytes, &[b'\n', keyword]).is_some();
    let scan = if mentions(b's') || mentions(b'l') || mentions(b'p') { scan(bytes) } else { Scan::default() };
    // tobj turns a relative (negative) index past the start of the file into a huge one and
    // overflows on it (a panic where overflow checks are on): such files are refused first.
    if has_relative_face_index(bytes)
        && let Some((line, message)) = find_bad_face(&String::from_utf8_lossy(bytes))
    {
        return Err(ImportError::invalid(path, format!(":{line}"), message));
    }
    let warnings = RefCell::new(Vec::new());
    let load_options =
        tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    let (models, materials) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &load_options, |name| {
        load_mtl_files(path, name, options, &warnings)
    })
    .map_err(|e| match std::str::from_utf8(bytes) {
        Ok(text) => locate_error(path, text, e),
        Err(bad) => ImportError::invalid(path, format!(":{}", line_at(bytes, bad.valid_up_to())), "not UTF-8 text"),
    })?;
    progress.set(path, "materials and textures", 0.6)?;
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
    // tobj drops faces of fewer than 3 corners without a word: counted as the face lines it
    // did not return (one fast pass; lines indented before `f` are not counted, so this never
    // reports a face that was kept).
    let dropped = face_lines(bytes).saturating_sub(face_total);
    if dropped > 0 {
        warnings
            .push(format!("{}: {dropped} faces with fewer than 3 corners left out (a face needs 3)", path.display()));
    }
    let groups_usable = face_total == scan.faces.len();
    if scan.has_smoothing_groups && !groups_usable {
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
    progress.set(path, "building meshes", 0.75)?;
    let groups = groups_usable.then_some(&scan);
    let mut model = build_nodes(path, &models, &materials, &phong, groups, &mut warnings);
    model.warnings = warnings;
    Ok(model)
}

/// One node per object (tobj model name) and, where an object's faces change material, a child
/// per material. `scan` is `Some` when its faces match tobj's, for smoothing groups.
fn build_nodes(
    path: &Path,
    models: &[tobj::Model],
    materials: &[tobj::Material],
    phong: &[PhongMaterial],
    scan: Option<&Scan>,
    warnings: &mut Vec<String>,
) -> Model {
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
            let face_groups = scan.map(|s| &s.faces[face_start..face_start + face_count(&part.mesh)]);
            let mesh =
                build_mesh(path, &part.mesh, face_groups, scan.is_some_and(|s| s.has_smoothing_groups), warnings);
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
    model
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
            let text = super::read_limited(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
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
    // NaN or a value past f32 (tobj reads `1e39` as infinity) is reported, and the default used.
    let unusable = std::cell::RefCell::new(Vec::new());
    let color = |key: &str, c: Option<[f32; 3]>, fallback: DVec3| match c.map(|c| Vec3::from(c).as_dvec3()) {
        Some(c) if c.is_finite() => c.max(DVec3::ZERO),
        Some(_) => {
            unusable.borrow_mut().push(key.to_owned());
            fallback
        }
        None => fallback,
    };
    let diffuse_texture = m.diffuse_texture.as_ref().and_then(|name| {
        // Options such as `-s 1 1 1` may precede the file name; the name is the last word.
        let file_name = name.split_whitespace().last().unwrap_or(name).replace('\\', "/");
        let texture = textures
            .entry(file_name.clone())
            .or_insert_with(|| {
                let loaded = resolve_reference(obj, &file_name, options).and_then(|file| {
                    let bytes =
                        super::read_limited(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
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
    let (ambient, diffuse, specular) = (
        color("Ka", m.ambient, default.ambient),
        color("Kd", m.diffuse, default.diffuse),
        color("Ks", m.specular, default.specular),
    );
    let emissive = color("Ke", m.emissive, DVec3::ZERO);
    let shininess = match m.shininess.map(f64::from) {
        Some(p) if p.is_finite() && p >= 0.0 => p,
        Some(_) => {
            unusable.borrow_mut().push("Ns".to_owned());
            default.shininess
        }
        None => default.shininess,
    };
    let material = PhongMaterial { ambient, diffuse, specular, shininess, emissive, diffuse_texture };
    let unusable = unusable.into_inner();
    if !unusable.is_empty() {
        warnings.push(format!(
            "{}: material {:?}: {} not a finite number >= 0 (NaN, or past what f32 holds); the default is used",
            obj.display(),
            m.name,
            unusable.join(", "),
        ));
    }
    material
}

/// Builds one mesh from a tobj model: polygons triangulated, vertices split where position,
/// texture coordinate or normal differ, normals generated where the file has none.
///
/// This runs once per model on every import, so it avoids hashing per corner: vertices are
/// found through a chain per position index, and smooth normals are summed per welded position.
fn build_mesh(
    path: &Path,
    mesh: &tobj::Mesh,
    groups: Option<&[(usize, u32)]>,
    has_smoothing_groups: bool,
    warnings: &mut Vec<String>,
) -> MeshData {
    let position = |i: u32| Vec3::from_slice(&mesh.positions[3 * i as usize..3 * i as usize + 3]);
    let position_count = mesh.positions.len() / 3;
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

    let (triangles, triangle_groups, cuts) = triangulate_faces(mesh, groups, has_smoothing_groups);
    report_cuts(path, &cuts, warnings);

    // Positions welded by exact value, so smooth normals also blend across duplicated
    // positions (unwelded seams, as in the Utah teapot).
    let mut welded_of_bits: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    welded_of_bits.reserve(position_count);
    let weld: Vec<u32> = (0..position_count as u32)
        .map(|i| {
            let next = welded_of_bits.len() as u32;
            *welded_of_bits.entry(position(i).to_array().map(f32::to_bits)).or_insert(next)
        })
        .collect();
    let face_normals: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| position(mesh.indices[k as usize]));
            (b - a).cross(c - a)
        })
        .collect();
    let smooth = if has_file_normals {
        SmoothNormals::default()
    } else {
        SmoothNormals::new(&triangles, &triangle_groups, &face_normals, welded_of_bits.len(), |k| {
            weld[mesh.indices[k as usize] as usize]
        })
    };

    // Vertices: a chain per position index of the (uv, normal) variants made so far.
    let mut out = MeshData::default();
    let mut head: Vec<u32> = vec![u32::MAX; position_count];
    let mut variants: Vec<(u32, u32, u32)> = Vec::with_capacity(position_count); // (uv, normal key, next)
    let mut bad_normals = 0usize;
    for (t, (&group, &face_normal)) in triangles.iter().zip(triangle_groups.iter().zip(&face_normals)) {
        let mut tri = [0u32; 3];
        for (slot, &k) in t.iter().enumerate() {
            let k = k as usize;
            let p = mesh.indices[k];
            let uv = if has_uvs { mesh.texcoord_indices[k] } else { u32::MAX };
            // Normal keys: file normal index; or group (smooth); or a flat face, keyed by its
            // triangle index with the top bit set.
            let triangle_index = out.indices.len() / 3;
            // A zero-length or non-finite normal in the file is replaced by the face's normal.
            let file_normal = if has_file_normals { usable_file_normal(mesh, k) } else { None };
            bad_normals += usize::from(has_file_normals && file_normal.is_none());
            let normal_key = if file_normal.is_some() {
                mesh.normal_indices[k]
            } else if has_file_normals || group == 0 {
                (1 << 31) | triangle_index as u32
            } else {
                group
            };
            let mut at = head[p as usize];
            while at != u32::MAX && (variants[at as usize].0 != uv || variants[at as usize].1 != normal_key) {
                at = variants[at as usize].2;
            }
            if at == u32::MAX {
                let n = if let Some(n) = file_normal {
                    n
                } else if has_file_normals || group == 0 {
                    face_normal.normalize_or_zero()
                } else {
                    smooth.normal(weld[p as usize], group)
                };
                at = out.push_vertex(position(p), if n.is_finite() { n } else { Vec3::ZERO });
                variants.push((uv, normal_key, head[p as usize]));
                head[p as usize] = at;
                if has_uvs {
                    let (u, v) = (mesh.texcoords[2 * uv as usize], mesh.texcoords[2 * uv as usize + 1]);
                    // OBJ puts v = 0 at the bottom of the image; Lantern at the top.
                    out.uvs.push([u, 1.0 - v]);
                }
                if has_colors {
                    out.colors.push([0, 1, 2].map(|c| mesh.vertex_color[3 * p as usize + c]));
                }
            }
            tri[slot] = at;
        }
        out.push_triangle(tri[0], tri[1], tri[2]);
    }
    if bad_normals > 0 {
        warnings.push(format!("{}: {bad_normals} face corners have zero-length or non-finite normals in the file; the face's normal is used there", path.display()));
    }
    out.closed = closed_surface(&triangles, |k| weld[mesh.indices[k as usize] as usize], welded_of_bits.len());
    out
}

/// The file's normal at face corner `k`, if it is usable (finite and not zero-length).
fn usable_file_normal(mesh: &tobj::Mesh, k: usize) -> Option<Vec3> {
    let n = mesh.normal_indices[k] as usize;
    let normal = Vec3::from_slice(&mesh.normals[3 * n..3 * n + 3]);
    (normal.is_finite() && normal.length_squared() > 0.0).then_some(normal)
}

/// [`MeshData::is_closed_surface`] on corner triangles, with positions already welded: every
/// directed edge a -> b appears once, and so does b -> a. Checked through each vertex's list
/// of outgoing edges (compressed rows), which needs no hashing.
fn closed_surface(triangles: &[[u32; 3]], welded: impl Fn(u32) -> u32, vertex_count: usize) -> bool {
    if triangles.is_empty() {
        return false;
    }
    let mut row_start = vec![0u32; vertex_count + 1];
    for t in triangles {
        let [a, b, c] = t.map(&welded);
        if a == b || b == c || c == a {
            return false;
        }
        for v in [a, b, c] {
            row_start[v as usize + 1] += 1;
        }
    }
    for v in 0..vertex_count {
        row_start[v + 1] += row_start[v];
    }
    let mut fill = row_start.clone();
    let mut targets = vec![0u32; triangles.len() * 3];
    for t in triangles {
        let [a, b, c] = t.map(&welded);
        for (from, to) in [(a, b), (b, c), (c, a)] {
            targets[fill[from as usize] as usize] = to;
            fill[from as usize] += 1;
        }
    }
    let row = |v: u32| &targets[row_start[v as usize] as usize..row_start[v as usize + 1] as usize];
    (0..vertex_count as u32).all(|a| {
        row(a).iter().all(|&b| {
            row(a).iter().filter(|&&x| x == b).count() == 1 && row(b).iter().filter(|&&x| x == a).count() == 1
        })
    })
}

/// Area-weighted sums of face normals per (welded position, smoothing group): one slot per
/// welded position for the first group seen there, a map for the rare positions shared by
/// several groups. Group 0 (`s off`) is flat and not summed.
#[derive(Default)]
struct SmoothNormals {
    first: Vec<(u32, Vec3)>,
    more: FxHashMap<(u32, u32), Vec3>,
}

impl SmoothNormals {
    fn new(
        triangles: &[[u32; 3]],
        groups: &[u32],
        face_normals: &[Vec3],
        welded_count: usize,
        welded: impl Fn(u32) -> u32,
    ) -> Self {
        let mut sums = Self { first: vec![(u32::MAX, Vec3::ZERO); welded_count], more: FxHashMap::default() };
        for (t, (&group, &n)) in triangles.iter().zip(groups.iter().zip(face_normals)) {
            if group == 0 {
                continue;
            }
            for &k in t {
                let w = welded(k);
                let slot = &mut sums.first[w as usize];
                if slot.0 == u32::MAX || slot.0 == group {
                    *slot = (group, slot.1 + n);
                } else {
                    *sums.more.entry((w, group)).or_insert(Vec3::ZERO) += n;
                }
            }
        }
        sums
    }

    fn normal(&self, welded: u32, group: u32) -> Vec3 {
        let slot = self.first[welded as usize];
        let sum = if slot.0 == group { slot.1 } else { self.more.get(&(welded, group)).copied().unwrap_or(Vec3::ZERO) };
        sum.normalize_or_zero()
    }
}

/// Warns of the faces that were not cut by ear clipping.
fn report_cuts(path: &Path, cuts: &Cuts, warnings: &mut Vec<String>) {
    if cuts.fans > 0 {
        warnings.push(format!(
            "{}: {} self-intersecting or degenerate polygons triangulated as fans",
            path.display(),
            cuts.fans
        ));
    }
    if cuts.large > 0 {
        warnings.push(format!(
            "{}: {} polygons of more than {MAX_EAR_CLIPPED_CORNERS} corners triangulated as fans (ear clipping \
             grows with the square of the corners)",
            path.display(),
            cuts.large
        ));
    }
}

/// Polygons with more corners than this are cut as fans instead of by ear clipping, whose time
/// grows with the square of the corners (100,000 corners took 32 s).
pub const MAX_EAR_CLIPPED_CORNERS: usize = 10_000;

/// Faces that were not cut by ear clipping, by why.
#[derive(Default)]
struct Cuts {
    /// Self-intersecting or degenerate polygons.
    fans: usize,
    /// Polygons past [`MAX_EAR_CLIPPED_CORNERS`].
    large: usize,
}

/// How one face was cut.
enum Cut {
    Clipped,
    Fan,
    LargeFan,
}

/// Every face of `mesh` as triangles of corner indices (into `mesh.indices`), each with its
/// smoothing group, and how many faces were not cut by ear clipping.
fn triangulate_faces(
    mesh: &tobj::Mesh,
    groups: Option<&[(usize, u32)]>,
    has_smoothing_groups: bool,
) -> (Vec<[u32; 3]>, Vec<u32>, Cuts) {
    let position = |i: u32| Vec3::from_slice(&mesh.positions[3 * i as usize..3 * i as usize + 3]);
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(mesh.indices.len());
    let mut triangle_groups: Vec<u32> = Vec::with_capacity(mesh.indices.len());
    let mut polygon = Polygon::default();
    let mut start = 0usize;
    let mut cuts = Cuts::default();
    for face in 0..face_count(mesh) {
        let arity = if mesh.face_arities.is_empty() { 3 } else { mesh.face_arities[face] as usize };
        // Without `s` statements (or when they cannot be matched) every face is smooth.
        let group = match groups {
            Some(g) if has_smoothing_groups => g[face].1,
            _ => 1,
        };
        let first = triangles.len();
        match polygon.triangulate(start, arity, |k| position(mesh.indices[k]), &mut triangles) {
            Cut::Clipped => {}
            Cut::Fan => cuts.fans += 1,
            Cut::LargeFan => cuts.large += 1,
        }
        triangle_groups.resize(triangle_groups.len() + triangles.len() - first, group);
        start += arity;
    }
    (triangles, triangle_groups, cuts)
}

/// Triangulates one face, reusing buffers between faces.
#[derive(Default)]
struct Polygon {
    corners: Vec<DVec3>,
    triangles: Vec<[usize; 3]>,
}

impl Polygon {
    /// Appends the triangles of the face whose corners are `start..start + arity` (as corner
    /// indices), and says how it was cut.
    fn triangulate(
        &mut self,
        start: usize,
        arity: usize,
        position: impl Fn(usize) -> Vec3,
        out: &mut Vec<[u32; 3]>,
    ) -> Cut {
        let corner = |i: usize| (start + i) as u32;
        match arity {
            // tobj returns no such faces (they are counted in `load`); nothing to draw.
            0..=2 => Cut::Clipped,
            3 => {
                out.push([corner(0), corner(1), corner(2)]);
                Cut::Clipped
            }
            4 => {
                // A quad is cut along the diagonal whose two triangles both face the quad's
                // way; for a concave quad only the diagonal through its reflex corner does.
                let [a, b, c, d] = [0, 1, 2, 3].map(|i| position(start + i));
                let normal = (c - a).cross(d - b);
                let first = (b - a).cross(c - a).dot(normal) > 0.0 && (c - a).cross(d - a).dot(normal) > 0.0;
                if first {
                    out.extend([[corner(0), corner(1), corner(2)], [corner(0), corner(2), corner(3)]]);
                } else {
                    out.extend([[corner(1), corner(2), corner(3)], [corner(1), corner(3), corner(0)]]);
                }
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
                let simple = triangulate_polygon(&self.corners, &mut self.triangles);
                out.extend(self.triangles.iter().map(|t| t.map(corner)));
                if simple { Cut::Clipped } else { Cut::Fan }
            }
        }
    }
}

/// Lines that start with `f` and whitespace: the face elements of the file.
fn face_lines(bytes: &[u8]) -> usize {
    let is_face = |rest: &[u8]| rest.first() == Some(&b'f') && rest.get(1).is_some_and(u8::is_ascii_whitespace);
    usize::from(is_face(bytes))
        + memchr::memmem::find_iter(bytes, b"\nf").filter(|&at| is_face(&bytes[at + 1..])).count()
}

/// Turns a tobj error into one naming the line, found by checking the text again.
/// Whether a face, line or point element uses a relative (negative) index: a `-` on an `f`, `l`
/// or `p` line. Found with `memchr`, so files without them pay one fast pass.
fn has_relative_face_index(bytes: &[u8]) -> bool {
    let mut start = 0;
    while let Some(at) = memchr::memchr(b'-', &bytes[start..]) {
        let at = start + at;
        let line_start = memchr::memrchr(b'\n', &bytes[..at]).map_or(0, |n| n + 1);
        let keyword = bytes[line_start..].iter().position(|b| !b.is_ascii_whitespace()).map(|i| line_start + i);
        if let Some(k) = keyword
            && matches!(bytes[k], b'f' | b'l' | b'p')
            && bytes.get(k + 1).is_some_and(u8::is_ascii_whitespace)
        {
            return true;
        }
        // Skip to the next line: one check per line is enough.
        start = memchr::memchr(b'\n', &bytes[at..]).map_or(bytes.len(), |n| at + n + 1);
    }
    false
}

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

#[cfg(test)]
mod tests {
    use super::has_relative_face_index;

    #[test]
    fn relative_face_indices_are_found_and_negative_coordinates_are_not() {
        assert!(!has_relative_face_index(b"v -1 -2 -3\nvn 0 -1 0\nvt -0.5 1\nf 1 2 3\n"));
        assert!(has_relative_face_index(b"v -1 -2 -3\nf -1 -2 -3\n"));
        assert!(has_relative_face_index(b"v 0 0 0\n  f 1/-1 2 3"));
        assert!(has_relative_face_index(b"l 1 -2"));
        assert!(!has_relative_face_index(b"# f -1\nusemtl a-b\nfoo -1\n"));
    }
}
