//! Import speed in one process: Lantern's OBJ import against tobj's parse alone on the same file
//! (the overhead is triangulation, normals, vertex welding and checks), and Lantern's glTF import
//! of `FlightHelmet` (95k triangles; the 5 base-colour PNGs of its 15 decoded, with mip chains)
//! against `gltf::import` of the same file (which decodes all 15), and the export of the
//! `FlightHelmet` scene beside its import. Whole-process figures on a generated million-triangle
//! OBJ: `tools/import_speed.py` and `tools/export_speed.py`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use lantern::import::{ImportOptions, load_model, load_model_bytes};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/models");

fn obj(c: &mut Criterion) {
    for file in ["obj/Teapot/teapot.obj", "obj/Spot/spot_quadrangulated.obj"] {
        let path = Path::new(MODELS).join(file);
        let bytes = std::fs::read(&path).expect("test asset");
        let mut group = c.benchmark_group(file);
        group.bench_function("tobj parse", |b| {
            b.iter(|| {
                let options = tobj::LoadOptions {
                    single_index: false,
                    triangulate: false,
                    ignore_points: true,
                    ignore_lines: true,
                };
                black_box(tobj::load_obj_buf(&mut std::io::Cursor::new(&bytes), &options, |_| {
                    Ok((Vec::new(), std::collections::HashMap::default()))
                }))
            });
        });
        group.bench_function("lantern import", |b| {
            b.iter(|| black_box(load_model_bytes(&path, &bytes, &ImportOptions::default()).expect("loads")));
        });
        group.finish();
    }
}

fn gltf(c: &mut Criterion) {
    let path = Path::new(MODELS).join("gltf/FlightHelmet/glTF/FlightHelmet.gltf");
    let mut group = c.benchmark_group("gltf/FlightHelmet");
    group.sample_size(20);
    group.bench_function("gltf::import", |b| b.iter(|| black_box(gltf::import(&path).expect("imports"))));
    group.bench_function("lantern import", |b| {
        b.iter(|| black_box(load_model(&path, &ImportOptions::default()).expect("loads")));
    });
    group.finish();
}

/// Export of the `FlightHelmet` scene laid out and written (to a sink: the file system's part is
/// in `tools/export_speed.py`), beside the import of the same model.
fn export(c: &mut Criterion) {
    let path = Path::new(MODELS).join("gltf/FlightHelmet/glTF/FlightHelmet.gltf");
    let mut scene = lantern::cli::load_scene(Some(&path)).expect("loads");
    let mut group = c.benchmark_group("export/FlightHelmet");
    group.sample_size(20);
    group.bench_function("lantern import", |b| {
        b.iter(|| black_box(load_model(&path, &ImportOptions::default()).expect("loads")));
    });
    group.bench_function("lantern export (.glb, to a sink)", |b| {
        b.iter(|| {
            let snapshot = lantern::export::gltf::ExportSnapshot::take(&mut scene);
            let out = snapshot
                .build("helmet", lantern::export::gltf::Container::Glb, glam::DVec3::ZERO, &|_, _| true)
                .expect("exports");
            out.files[0].write_to(&mut std::io::sink(), &mut |_| Ok(())).expect("writes");
            black_box(out.summary.triangles)
        });
    });
    group.finish();
}

criterion_group!(benches, obj, gltf, export);
criterion_main!(benches);
