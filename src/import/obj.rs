//! OBJ/MTL import: `tobj` parses; Lantern triangulates polygons by ear clipping, generates
//! missing normals honouring smoothing groups, maps MTL to Phong and reports errors by line.
//!
//! tobj does not report smoothing groups, line numbers or more than one file per `mtllib`: a
//! scan beside tobj's parse (`obj_stream`) records them, matched face by face with tobj's
//! output. The meshes are built by `obj_mesh`.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::obj_mesh::{Findings, MAX_EAR_CLIPPED_CORNERS, build_mesh};
use super::obj_stream::{self, Source};
use super::{ImportError, ImportOptions, Model, ModelNode, resolve_reference};
use crate::assets::texture::{Sampler, TextureData, UvTransform};
use crate::elements::{PhongMaterial, TextureBinding, Transform};

pub(super) fn load(
    path: &Path,
    source: Source<'_>,
    options: ImportOptions,
    progress: &super::Progress,
) -> Result<Model, ImportError> {
    let warnings = RefCell::new(Vec::new());
    let load_options =
        tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    let material_loader = |name: &Path| load_mtl_files(path, name, options, &warnings);
    let (parsed, scan) = obj_stream::parse_scanned(path, source, progress, (0.1, 0.7), |reader| {
        tobj::load_obj_buf(reader, &load_options, material_loader)
    });
    if progress.is_cancelled() {
        return Err(ImportError::Cancelled { path: path.into() });
    }
    let scan = scan?;
    let (models, materials) = match parsed {
        Ok(parsed) if scan.misread_index_line.is_none() => parsed,
        parsed => {
            // The error path reads the whole text again, to name the line.
            let bytes = match source {
                Source::Bytes(bytes) => std::borrow::Cow::Borrowed(bytes),
                Source::File(file) => std::borrow::Cow::Owned(
                    super::read_limited(file).map_err(|source| ImportError::Read { path: path.into(), source })?,
                ),
            };
            if scan.misread_index_line.is_some()
                && let Some((line, message)) = find_bad_face(&String::from_utf8_lossy(&bytes))
            {
                return Err(ImportError::invalid(path, format!(":{line}"), message));
            }
            // Where the scan's line is fine as tobj splits it (at Unicode whitespace), tobj
            // read it right.
            parsed.map_err(|e| located_error(path, &bytes, e))?
        }
    };
    progress.set(path, "materials and textures", 0.7)?;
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
    // did not return.
    let dropped = scan.face_lines.saturating_sub(face_total);
    if dropped > 0 {
        warnings
            .push(format!("{}: {dropped} faces with fewer than 3 corners left out (a face needs 3)", path.display()));
    }
    let groups_usable = face_total == scan.faces;
    if scan.has_smoothing_groups && !groups_usable {
        warnings.push(format!(
            "{}: could not match {} faces read by tobj to the {} face lines; smoothing groups ignored",
            path.display(),
            face_total,
            scan.faces
        ));
    }
    let mut textures: HashMap<String, Option<Arc<TextureData>>> = HashMap::new();
    let phong: Vec<PhongMaterial> =
        materials.iter().map(|m| material(path, m, options, &mut textures, &mut warnings)).collect();
    progress.set(path, "building meshes", 0.75)?;
    let groups = (groups_usable && scan.has_smoothing_groups).then_some(&scan);
    let mut model = build_nodes(path, models, &materials, &phong, groups, &mut warnings);
    model.warnings = warnings;
    Ok(model)
}

/// A tobj error as one naming the line where it can be found.
fn located_error(path: &Path, bytes: &[u8], error: tobj::LoadError) -> ImportError {
    match std::str::from_utf8(bytes) {
        Ok(text) => locate_error(path, text, error),
        Err(bad) => ImportError::invalid(path, format!(":{}", line_at(bytes, bad.valid_up_to())), "not UTF-8 text"),
    }
}

/// One node per object (tobj model name) and, where an object's faces change material, a child
/// per material. `scan` is `Some` when its faces match tobj's and the file has smoothing groups.
/// The meshes are built in parallel.
fn build_nodes(
    path: &Path,
    models: Vec<tobj::Model>,
    materials: &[tobj::Material],
    phong: &[PhongMaterial],
    scan: Option<&obj_stream::Scan>,
    warnings: &mut Vec<String>,
) -> Model {
    let mut model = Model::default();
    let mut keys: HashMap<String, usize> = HashMap::new();
    // (the tobj mesh, the index of its first face in the file's faces), in node order.
    let mut parts_to_build: Vec<(tobj::Mesh, usize)> = Vec::new();
    let mut face_base = 0;
    let mut models = models.into_iter().peekable();
    while let Some(first) = models.next() {
        // tobj splits an object whose faces change material into consecutive models of one name.
        let name = first.name.clone();
        let mut group = vec![first];
        while let Some(next) = models.next_if(|m| m.name == name) {
            group.push(next);
        }
        let mut parts: Vec<(tobj::Mesh, usize)> = Vec::new();
        for m in group {
            let faces = face_count(&m.mesh);
            if faces > 0 {
                parts.push((m.mesh, face_base));
            }
            face_base += faces;
        }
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
            casts_shadows: true,
        });
        let single = parts.len() == 1;
        for (part, face_start) in parts {
            let material = match part.material_id {
                Some(id) if id < phong.len() => phong[id].clone(),
                _ => PhongMaterial::default(),
            };
            let mesh_index = (parts_to_build.len()) as u32;
            if single {
                model.nodes[object_index].mesh = Some((mesh_index, material));
            } else {
                let material_name =
                    part.material_id.and_then(|id| materials.get(id)).map_or("default", |m| m.name.as_str());
                model.nodes.push(ModelNode {
                    key: unique_key(&mut keys, &format!("{key}/{material_name}")),
                    name: format!("{display_name} ({material_name})"),
                    parent: Some(object_index),
                    transform: Transform::IDENTITY,
                    mesh: Some((mesh_index, material)),
                    camera: None,
                    light: None,
                    casts_shadows: true,
                });
            }
            parts_to_build.push((part, face_start));
        }
    }
    let build = |(mesh, face_start): (tobj::Mesh, usize)| {
        let groups = scan.map(|s| s.groups(face_start, face_count(&mesh)));
        build_mesh(mesh, groups.as_deref())
    };
    for (mesh, findings) in build_all(parts_to_build, build) {
        report_findings(path, &findings, warnings);
        model.meshes.push(Arc::new(mesh));
    }
    model
}

/// `build` of each part, in order: on this thread and, where there are several parts, on
/// helper threads beside it (one fewer than the cores), each taking the next part left.
///
/// This thread builds too, rather than handing every part to the thread pool: its allocator
/// arena holds the memory tobj's parse freed, which only this thread's allocations reuse. With
/// every mesh built on pool threads, a file of four 250,000-triangle objects peaked at 1.5 times
/// tobj's memory; the same file run with one arena for all threads (`MALLOC_ARENA_MAX=1`) at
/// 1.27 times. A single part is built here alone: a helper's start costs tens of microseconds.
fn build_all<P: Send, B: Send>(parts: Vec<P>, build: impl Fn(P) -> B + Sync) -> Vec<B> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    if parts.len() <= 1 {
        return parts.into_iter().map(build).collect();
    }
    let count = parts.len();
    let parts: Vec<Mutex<Option<P>>> = parts.into_iter().map(|p| Mutex::new(Some(p))).collect();
    let next = AtomicUsize::new(0);
    let work = || {
        let mut built = Vec::new();
        loop {
            let at = next.fetch_add(1, Ordering::Relaxed);
            let Some(slot) = parts.get(at) else { return built };
            // The counter hands out each index once, so each slot is taken once.
            let part = slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
            if let Some(part) = part {
                built.push((at, build(part)));
            }
        }
    };
    let helpers =
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get).saturating_sub(1).min(count - 1);
    let mut built: Vec<(usize, B)> = std::thread::scope(|scope| {
        let started: Vec<_> = (0..helpers)
            .filter_map(|_| std::thread::Builder::new().name("obj mesh".into()).spawn_scoped(scope, work).ok())
            .collect();
        let mut built = work();
        for helper in started {
            // A panic in a helper is this thread's, as it was with the thread pool.
            match helper.join() {
                Ok(theirs) => built.extend(theirs),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        built
    });
    built.sort_unstable_by_key(|(at, _)| *at);
    built.into_iter().map(|(_, b)| b).collect()
}

/// Warns of what building a mesh found.
fn report_findings(path: &Path, findings: &Findings, warnings: &mut Vec<String>) {
    if findings.missing_normals {
        warnings
            .push(format!("{}: some faces refer to normals the file does not have; normals generated", path.display()));
    }
    let cuts = findings.cuts;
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
    if findings.bad_normals > 0 {
        warnings.push(format!(
            "{}: {} face corners have zero-length or non-finite normals in the file; the face's normal is used there",
            path.display(),
            findings.bad_normals
        ));
    }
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

/// The most materials one MTL file may hold (docs/robustness.md): far past what real files
/// have (thousands), and with it an MTL's materials take at most about 56 MB whatever its size.
pub const MAX_MTL_MATERIALS: usize = 65_536;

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
            // tobj holds about 850 bytes a material (a 51-byte `newmtl` block): counted before
            // it parses, so memory stays near the file's size.
            let count =
                text.split(|&b| b == b'\n').filter(|line| line.trim_ascii_start().starts_with(b"newmtl")).count();
            if count > MAX_MTL_MATERIALS {
                return Err(format!(
                    "holds {count} materials, more than the {MAX_MTL_MATERIALS} a material library may have"
                ));
            }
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
        // One decode per file, however it is spelled (`a.png`, `./a.png`).
        let key = resolve_reference(obj, &file_name, options)
            .ok()
            .and_then(|file| std::fs::canonicalize(file).ok())
            .map_or_else(|| file_name.clone(), |file| file.display().to_string());
        let texture = textures
            .entry(key)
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
