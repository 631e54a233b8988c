//! Parses an OBJ file with `tobj` alone, with the options Lantern's importer uses, and prints
//! its triangle count: the baseline `tools/import_speed.py` times `lantern inspect` against.

fn main() {
    let path = std::env::args().nth(1).expect("usage: tobj_parse FILE.obj");
    let options =
        tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    let (models, _materials) = tobj::load_obj(&path, &options).expect("tobj parses the file");
    let corners: usize = models.iter().map(|m| m.mesh.indices.len()).sum();
    println!("{} models, {corners} face corners", models.len());
}
