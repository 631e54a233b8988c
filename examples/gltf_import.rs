//! Imports a glTF file with `gltf::import` alone (which reads every buffer and decodes every
//! image), and prints what it read: the baseline `tools/import_speed.py` times `lantern inspect`
//! against.

fn main() {
    let path = std::env::args().nth(1).expect("usage: gltf_import FILE.gltf");
    let (document, buffers, images) = gltf::import(&path).expect("gltf imports the file");
    println!("{} meshes, {} buffers, {} images", document.meshes().len(), buffers.len(), images.len());
}
