//! Import speed in one process: Lantern's OBJ import against tobj's parse alone on the same file
//! (the overhead is triangulation, normals, vertex welding and checks), and Lantern's glTF import
//! of `FlightHelmet` (95k triangles; the 5 base-colour PNGs of its 15 decoded, with mip chains)
//! against `gltf::import` of the same file (which decodes all 15). Whole-process figures on a
//! generated million-triangle OBJ: `tools/import_speed.py`.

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

criterion_group!(benches, obj, gltf);
criterion_main!(benches);
